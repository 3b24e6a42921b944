#pragma once
// Observers are read-only views of a run (SPEC §7, STYLE 3): they are told about wall contacts and
// are handed streamed copies of the particles at their sampling instants. Nothing they do can
// reach the particles' stored states, so observing never changes the trajectory.
#include <cstdint>
#include <span>

#include "engine/core/vec.hpp"
#include "engine/particles/particle.hpp"
#include "engine/scene/config.hpp"

namespace shearcell {

struct WallContact {
  double t = 0.0;
  WallId wall = WallId::top;
  bool glued = false;
  std::int32_t pid = -1;
  double d = 0.0;
  Vec3 point = Vec3::Zero();    // contact point
  Vec3 impulse = Vec3::Zero();  // on the particle
  double vb = 0.0;              // bottom-wall velocity at t
};

// One step of the stress-controlled bottom wall (SPEC §4, the /controller rows): from time t on
// the wall moves with velocity vb from position yb, chosen from sigma, the normal stress on the
// bottom wall measured over the interval before t.
struct ControllerStep {
  double t = 0.0;
  double yb = 0.0;
  double vb = 0.0;
  double sigma = 0.0;
};

class Observer {
 public:
  virtual ~Observer() = default;
  // Sampling interval in simulated seconds; 0 = this observer does not sample.
  virtual double sample_interval() const { return 0.0; }
  // Called at t = k * interval with every particle streamed to t (copies).
  virtual void sample(double /*t*/, std::span<const Particle> /*particles*/) {}
  // Whether on_wall_contact wants calls, and for which wall.
  virtual bool wants_wall(WallId) const { return false; }
  virtual void on_wall_contact(const WallContact&) {}
  // Called at every step of the stress-controlled bottom wall.
  virtual void on_controller(const ControllerStep&) {}
};

}  // namespace shearcell

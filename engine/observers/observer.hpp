#pragma once
// Observers are read-only views of a run (docs/checkpoints.md, docs/architecture.md, Observers): they are told about wall contacts and
// are handed the particles at their sampling instants as a read-only view. Nothing they do can
// reach the particles' stored states, so observing never changes the trajectory.
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <span>
#include <vector>

#include "core/vec.hpp"
#include "physics/particle.hpp"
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

// One step of the stress-controlled bottom wall (docs/model.md, the /controller rows): from time t on
// the wall moves with velocity vb from position yb, chosen from sigma, the normal stress on the
// bottom wall measured over the interval before t.
struct ControllerStep {
  double t = 0.0;
  double yb = 0.0;
  double vb = 0.0;
  double sigma = 0.0;
};

// The particles at a sampling instant t without copying them: the engine's stored states (each at
// its own local time p.t) and t. Element i, by value, is particle i streamed to t, bit for bit what
// Particle::stream_to(t) makes of it (position_at is the same expression r + v (t - t_p)); the
// iteration yields such streamed copies one at a time, so a whole-array copy is never made.
class SampleView {
 public:
  SampleView(double t, std::span<const Particle> stored) : t_(t), stored_(stored) {}

  double time() const { return t_; }
  std::size_t size() const { return stored_.size(); }
  bool empty() const { return stored_.empty(); }
  // The stored states (r at the local time p.t): for what free flight does not change (v, w,
  // radius, mass, inertia).
  std::span<const Particle> stored() const { return stored_; }
  Vec3 position(std::size_t i) const { return stored_[i].position_at(t_); }
  Particle operator[](std::size_t i) const {
    Particle p = stored_[i];
    p.stream_to(t_);
    return p;
  }
  // Every particle streamed to t (a full copy: for tests and tools, not for the program's observers).
  std::vector<Particle> streamed() const {
    std::vector<Particle> out(stored_.begin(), stored_.end());
    for (Particle& p : out) p.stream_to(t_);
    return out;
  }

  class iterator {
   public:
    using iterator_category = std::input_iterator_tag;
    using value_type = Particle;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = Particle;
    iterator(const SampleView* view, std::size_t i) : view_(view), i_(i) {}
    Particle operator*() const { return (*view_)[i_]; }
    iterator& operator++() {
      ++i_;
      return *this;
    }
    iterator operator++(int) {
      iterator old = *this;
      ++i_;
      return old;
    }
    bool operator==(const iterator& o) const { return i_ == o.i_; }
    bool operator!=(const iterator& o) const { return i_ != o.i_; }

   private:
    const SampleView* view_;
    std::size_t i_;
  };
  iterator begin() const { return {this, 0}; }
  iterator end() const { return {this, stored_.size()}; }

 private:
  double t_;
  std::span<const Particle> stored_;
};

class Observer {
 public:
  virtual ~Observer() = default;
  // Sampling interval in simulated seconds; 0 = this observer does not sample.
  virtual double sample_interval() const { return 0.0; }
  // Called at t = k * interval with every particle as it is at t (particles.time() == t).
  virtual void sample(double /*t*/, const SampleView& /*particles*/) {}
  // Whether on_wall_contact wants calls, and for which wall.
  virtual bool wants_wall(WallId) const { return false; }
  virtual void on_wall_contact(const WallContact&) {}
  // Called at every step of the stress-controlled bottom wall.
  virtual void on_controller(const ControllerStep&) {}
};

}  // namespace shearcell

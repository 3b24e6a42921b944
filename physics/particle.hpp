#pragma once
// The stored state of one free particle. Positions are lazy: r is the position at the particle's
// local time t; the position at a later time is r + v (t' - t). The stored state changes only when
// the particle takes part in an event that changes its motion (a collision, a periodic wrap), so
// every prediction is a canonical function of the stored states (docs/checkpoints.md).
#include <cstdint>

#include "core/units.hpp"
#include "core/vec.hpp"

namespace shearcell {

// Hot/cold layout: the first cache line (64 B, the struct is aligned to it) holds what every pair
// prediction reads of a candidate (r, t, v, radius); the rest is read only at the particle's own
// events.
struct alignas(64) Particle {
  Vec3 r = Vec3::Zero();  // position at local time t (<d>)
  double t = 0.0;         // local time (s)
  Vec3 v = Vec3::Zero();  // velocity (<d>/s)
  double radius = 0.5;    // <d>
  Vec3 w = Vec3::Zero();  // angular velocity (rad/s)
  double mass = 0.0;      // rho_s <d>^3
  double inertia = 0.0;   // m d^2 / 10
  double t_collision = -1e300;  // time of the last collision (TC model)
  std::uint64_t counter = 0;  // number of state changes: invalidates predictions involving it
  std::int32_t cell = -1;     // index of the cell the particle belongs to

  // A free sphere of diameter d of the solid material (mass and inertia from units.hpp).
  static Particle sphere(double d, const Vec3& r = Vec3::Zero(), const Vec3& v = Vec3::Zero(),
                         const Vec3& w = Vec3::Zero()) {
    Particle p;
    p.r = r;
    p.v = v;
    p.w = w;
    p.radius = 0.5 * d;
    p.mass = units::sphere_mass(d);
    p.inertia = units::sphere_inertia(p.mass, d);
    return p;
  }

  Vec3 position_at(double time) const { return r + v * (time - t); }
  // Advance the stored state to `time` (free flight). Only events that change the motion call it.
  void stream_to(double time) {
    r += v * (time - t);
    t = time;
  }
};
static_assert(sizeof(Particle) == 128, "Particle: two cache lines");

}  // namespace shearcell

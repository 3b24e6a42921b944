#pragma once
// Horizontal walls: the rotating top plane and the fixed bottom plane. A particle of radius a
// touches the top wall when y = y_top - a and the bottom wall when y = y_b + a. The moving bottom
// walls (oscillating_wall.hpp, stress_wall.hpp) offer the same interface as FixedBottomWall:
//   predict(p, t_in, t_out)  earliest contact (absolute time, or +inf) of the stored state p;
//                            [t_in, t_out] is the stretch of p's flight inside its current cell,
//                            a canonical search window for walls that need a root search
//   contact(p, t)            normal, point and surface velocity, p streamed to the contact time t
//   position(t), velocity(t) the wall's height and vertical velocity
#include "physics/free_flight.hpp"
#include "physics/particle.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

struct TopWall {
  double y = 0.0;      // plane position
  double omega = 0.0;  // rotation about +y (rad/s)

  // Absolute contact time, or +inf.
  double predict(const Particle& p) const {
    return p.t + flight::plane_from_below(p.r.y(), p.v.y(), y - p.radius);
  }
  // p is at the contact instant.
  SurfaceContact contact(const Particle& p) const {
    const Vec3 point(p.r.x(), y, p.r.z());
    return {Vec3(0.0, -1.0, 0.0), point, rotating_surface_velocity(omega, point)};
  }
};

struct FixedBottomWall {
  double y = 0.0;
  double omega = 0.0;  // rotation about +y (rad/s)

  double predict(const Particle& p, double /*t_in*/, double /*t_out*/) const {
    return p.t + flight::plane_from_above(p.r.y(), p.v.y(), y + p.radius);
  }
  SurfaceContact contact(const Particle& p, double /*t*/) const {
    const Vec3 point(p.r.x(), y, p.r.z());
    return {Vec3(0.0, 1.0, 0.0), point, rotating_surface_velocity(omega, point)};
  }
  double position(double) const { return y; }
  double velocity(double) const { return 0.0; }
};

}  // namespace shearcell

#pragma once
// The stationary side walls: cylinders about the y axis. A particle of radius a touches the inner
// cylinder at rho = R_i + a (from outside) and the outer one at rho = R_o - a (from inside).
#include <algorithm>
#include <cmath>

#include "physics/free_flight.hpp"
#include "physics/particle.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

struct InnerCylinder {
  double radius = 0.0;
  double predict(const Particle& p) const {
    // An inward speed below the velocities' round-off is no approach (flight::resolution).
    const double b = p.r.x() * p.v.x() + p.r.z() * p.v.z();
    if (!(b < -flight::resolution * (radius + p.radius) * std::max(std::abs(p.v.x()), std::abs(p.v.z()))))
      return flight::never;
    return p.t + flight::cylinder_from_outside(p.r.x(), p.r.z(), p.v.x(), p.v.z(), radius + p.radius);
  }
  SurfaceContact contact(const Particle& p) const {
    const double rho = std::hypot(p.r.x(), p.r.z());
    const Vec3 n(p.r.x() / rho, 0.0, p.r.z() / rho);
    return {n, Vec3(n.x() * radius, p.r.y(), n.z() * radius), Vec3::Zero()};
  }
};

struct OuterCylinder {
  double radius = 0.0;
  double predict(const Particle& p) const {
    return p.t + flight::cylinder_from_inside(p.r.x(), p.r.z(), p.v.x(), p.v.z(), radius - p.radius);
  }
  // Round-off can leave a particle at the wall just outside its contact circle, where a straight
  // flight moving inwards may never come back inside (the wall is concave): predicted "collide
  // now", a collision would turn that separating motion into an approaching one and back, at the
  // same instant, forever. A particle at its contact is therefore put back on the circle (moved
  // by round-off only); true if it was outside.
  bool project(Particle& p) const {
    const double R = radius - p.radius;
    const double rho2 = p.r.x() * p.r.x() + p.r.z() * p.r.z();
    if (!(rho2 > R * R)) return false;
    const double f = R / std::sqrt(rho2);
    p.r.x() *= f;
    p.r.z() *= f;
    while (p.r.x() * p.r.x() + p.r.z() * p.r.z() > R * R) {
      p.r.x() *= 1.0 - 0x1p-52;
      p.r.z() *= 1.0 - 0x1p-52;
    }
    return true;
  }
  // Whether p (at the wall) moves into it: the only case that is a collision.
  // An outward speed below the velocities' round-off is none (flight::resolution).
  bool approaching(const Particle& p) const {
    return p.r.x() * p.v.x() + p.r.z() * p.v.z() >
           flight::resolution * radius * std::max(std::abs(p.v.x()), std::abs(p.v.z()));
  }
  SurfaceContact contact(const Particle& p) const {
    const double rho = std::hypot(p.r.x(), p.r.z());
    const Vec3 n(-p.r.x() / rho, 0.0, -p.r.z() / rho);
    return {n, Vec3(-n.x() * radius, p.r.y(), -n.z() * radius), Vec3::Zero()};
  }
};

}  // namespace shearcell

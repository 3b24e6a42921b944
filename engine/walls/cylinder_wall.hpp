#pragma once
// The stationary side walls: cylinders about the y axis. A particle of radius a touches the inner
// cylinder at rho = R_i + a (from outside) and the outer one at rho = R_o - a (from inside).
#include <cmath>

#include "engine/dynamics/free_flight.hpp"
#include "engine/particles/particle.hpp"
#include "engine/walls/surface_contact.hpp"

namespace shearcell {

struct InnerCylinder {
  double radius = 0.0;
  double predict(const Particle& p) const {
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
  SurfaceContact contact(const Particle& p) const {
    const double rho = std::hypot(p.r.x(), p.r.z());
    const Vec3 n(-p.r.x() / rho, 0.0, -p.r.z() / rho);
    return {n, Vec3(-n.x() * radius, p.r.y(), -n.z() * radius), Vec3::Zero()};
  }
};

}  // namespace shearcell

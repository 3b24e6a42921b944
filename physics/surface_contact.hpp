#pragma once
// Where and how a particle touches a wall: the unit normal from the wall into the particle's
// centre, the contact point and the wall's surface velocity there.
#include "physics/contact_law.hpp"
#include "core/vec.hpp"

namespace shearcell {

struct SurfaceContact {
  Vec3 normal;    // from the surface into the particle
  Vec3 point;     // contact point (lab frame)
  Vec3 velocity;  // surface velocity at the contact point
};

// Surface velocity of a body rotating about the y axis with angular velocity omega: omega y x r.
inline Vec3 rotating_surface_velocity(double omega, const Vec3& r) {
  return Vec3(omega * r.z(), 0.0, -omega * r.x());
}

}  // namespace shearcell

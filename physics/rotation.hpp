#pragma once
// Rotations about the cell's axis +y, and the rotation angle of a wall at a time: what the
// rotating walls, the glued particles' path and the oscillating bottom's phase share.
#include <cmath>

#include "core/vec.hpp"

namespace shearcell {

// Rotation about +y by the angle alpha (right-handed, so a small positive alpha takes x-hat
// towards -z-hat): (x, z) -> (x cos(alpha) + z sin(alpha), -x sin(alpha) + z cos(alpha)).
// The azimuth theta = atan2(z, x) of the point therefore decreases by alpha.
struct Turn {
  double c = 1.0, s = 0.0;  // cos(alpha), sin(alpha)
  explicit Turn(double alpha) : c(std::cos(alpha)), s(std::sin(alpha)) {}
  Vec3 apply(const Vec3& p) const { return Vec3(p.x() * c + p.z() * s, p.y(), -p.x() * s + p.z() * c); }
};
inline Vec3 rotate_about_y(const Vec3& p, double alpha) { return Turn(alpha).apply(p); }

// omega * t + phi reduced to [0, 2 pi), with the product and the reduction in long double: the
// oscillating wall's phase stays accurate to ~1e-15 rad at t of hundreds of seconds, where the
// double product omega * t alone would be off by ~1e-12 rad (1e-12 <d> of wall height).
double reduced_phase(double omega, double t, double phi);

}  // namespace shearcell

#pragma once
// Contact times of straight-line (zero-gravity) trajectories: pairs of spheres, planes and
// cylinders about the y axis. All return the time from the reference instant (>= 0), 0 for
// "collide now" (stable event detection, Bannerman et al. 2014: an overlapping pair that is
// approaching collides now, an overlapping pair that is separating is left alone), or +inf.
#include <cmath>
#include <limits>

#include "core/vec.hpp"

namespace shearcell::flight {

inline constexpr double never = std::numeric_limits<double>::infinity();

// Relative size of the smallest normal approach speed a collision can still reverse, against the
// speeds involved: below ~1e-16 of them the impulse is lost in the velocities' last bits. The
// engine treats slower approaches as none (a 50-fold margin).
inline constexpr double resolution = 1e-14;

// Two spheres at separation dr (1 minus 2) with relative velocity dv and contact distance sigma.
inline double pair_contact(const Vec3& dr, const Vec3& dv, double sigma) {
  const double b = dr.dot(dv);
  if (b >= 0.0) return never;  // separating or sliding past: no future contact
  const double c = dr.squaredNorm() - sigma * sigma;
  if (c <= 0.0) return 0.0;    // overlapping and approaching
  const double a = dv.squaredNorm();
  const double disc = b * b - a * c;
  if (disc < 0.0) return never;
  return c / (-b + std::sqrt(disc));  // smaller root, in the cancellation-free form
}

// The pair rule the engine uses (every pair kernel, scalar and SIMD, is tested against it): as
// above, with an approach slower than the round-off of the velocities themselves taken as none
// (b >= -resolution sigma v_scale, v_scale the largest velocity component of either sphere): a
// collision could not reverse it, and a touching pair moving fast together would "collide now"
// forever.
inline double pair_contact(const Vec3& dr, const Vec3& dv, double sigma, double v_scale) {
  if (!(dr.dot(dv) < -resolution * sigma * v_scale)) return never;
  return pair_contact(dr, dv, sigma);
}

// A centre at height y moving with vy reaching the plane y = y_contact from below (vy > 0).
inline double plane_from_below(double y, double vy, double y_contact) {
  if (!(vy > 0.0)) return never;
  const double gap = y_contact - y;
  return gap <= 0.0 ? 0.0 : gap / vy;
}
// ... reaching y = y_contact from above (vy < 0).
inline double plane_from_above(double y, double vy, double y_contact) {
  if (!(vy < 0.0)) return never;
  const double gap = y - y_contact;
  return gap <= 0.0 ? 0.0 : gap / -vy;
}

// Horizontal motion (x, z) + (vx, vz) t reaching rho = R from inside (outer cylinder).
inline double cylinder_from_inside(double x, double z, double vx, double vz, double R) {
  const double b = x * vx + z * vz;
  const double a = vx * vx + vz * vz;
  if (!(a > 0.0)) return never;
  const double c = x * x + z * z - R * R;
  if (c >= 0.0) {
    // At or (by round-off) beyond the wall. Moving outwards: collide now. Moving inwards: the
    // wall is concave, so the chord brings the particle back; the contact is the far root. A
    // line that never enters the circle (b^2 < a c) collides now.
    if (b > 0.0) return 0.0;
    const double disc = b * b - a * c;
    return disc > 0.0 ? (std::sqrt(disc) - b) / a : 0.0;
  }
  const double disc = b * b - a * c;  // > 0 since c < 0
  const double s = std::sqrt(disc);
  return b > 0.0 ? -c / (b + s) : (s - b) / a;
}

// Horizontal motion reaching rho = R from outside (inner cylinder).
inline double cylinder_from_outside(double x, double z, double vx, double vz, double R) {
  const double b = x * vx + z * vz;
  if (!(b < 0.0)) return never;
  const double c = x * x + z * z - R * R;
  if (c <= 0.0) return 0.0;  // at or inside the wall and approaching
  const double a = vx * vx + vz * vz;
  const double disc = b * b - a * c;
  if (disc < 0.0) return never;
  return c / (-b + std::sqrt(disc));
}

}  // namespace shearcell::flight

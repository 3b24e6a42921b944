#pragma once
// The oscillating bottom wall y_b(t) = A sin(omega t + phi) (Oscillation, bottom_motion.hpp), optionally rotating about
// +y. Contact times come from the earliest-root finder (root_finder.hpp) on the gap
// f(s) = y(s) - a - y_b(s), which never misses a grazing contact and reports a contact only while
// the particle approaches the wall (f' < 0): a particle that has just bounced off (f ~ 0, f' > 0)
// is not re-collided. The contact velocity and position are evaluated with the phase reduced at
// the contact time, the same expression the next prediction starts from, so a particle leaves
// each collision separating from the wall by the rule's own numbers.
#include <algorithm>
#include <cmath>

#include "physics/bottom_motion.hpp"
#include "physics/contact_functions.hpp"
#include "physics/free_flight.hpp"
#include "physics/particle.hpp"
#include "physics/resolved_gap.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

struct OscillatingBottomWall {
  Oscillation motion;              // y_b(t)
  double omega = 0.0;              // rotation about +y (rad/s)
  double tolerance = 1e-12;        // <d>: contact tolerance of the root search

  // Earliest contact of the stored state p within its cell window [t_in, t_out] (absolute
  // times), or +inf. The wall never leaves [-A, A], so the search starts when the particle's
  // underside comes down to +A and ends when it rises above +A.
  double predict(const Particle& p, double t_in, double t_out) const {
    const double A = motion.amplitude, angular_frequency = motion.angular_frequency;
    const double h = p.r.y() - p.radius;  // underside height at p.t
    const double vy = p.v.y();
    double s_lo = std::max(0.0, t_in - p.t);
    double s_hi = t_out - p.t;
    if (vy < 0.0) {
      if (h > A) s_lo = std::max(s_lo, (h - A) / -vy);
    } else {
      if (h > A) return flight::never;
      if (vy > 0.0) s_hi = std::min(s_hi, (A - h) / vy);
    }
    // A particle at rest in the band: the wall reaches it within one period.
    if (!std::isfinite(s_hi)) s_hi = s_lo + 2.0 * 3.14159265358979323846 / angular_frequency;
    if (!(s_hi >= s_lo)) return flight::never;
    const OscillatingPlaneGap gap(p.r.y(), vy, p.radius, A, angular_frequency, motion.phase_at(p.t));
    const auto root = earliest_resolved_contact(gap, std::abs(vy) + std::abs(A * angular_frequency), s_lo,
                                                s_hi, tolerance);
    return root ? p.t + *root : flight::never;
  }
  SurfaceContact contact(const Particle& p, double t) const {
    const double psi = motion.phase_at(t);
    const Vec3 point(p.r.x(), motion.height_at_phase(psi), p.r.z());
    Vec3 u = rotating_surface_velocity(omega, point);
    u.y() = motion.velocity_at_phase(psi);
    return {Vec3(0.0, 1.0, 0.0), point, u};
  }
  double position(double t) const { return motion.position(t); }
  double velocity(double t) const { return motion.velocity(t); }
};

}  // namespace shearcell

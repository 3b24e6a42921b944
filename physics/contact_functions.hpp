#pragma once
// The two non-polynomial contact functions of the Couette cell (docs/model.md), each with its value,
// derivative and guaranteed bounds for earliest_root (root_finder.hpp), and a plain reference
// solver in long double that the tests and benchmarks hold the fast path against.
//
// Both are written in the particle's local time s = t - t0 (the instant t0 at which the
// particle's stored state is valid), so that the search variable stays small and its ulp fine;
// the caller adds t0 to the returned root. Derivations of the bounds: docs/root-finder.md.
#include <optional>

#include "core/vec.hpp"
#include "physics/glued_path.hpp"
#include "physics/root_finder.hpp"
#include "physics/rotation.hpp"
#include "physics/surface_contact.hpp"  // rotating_surface_velocity: omega y-hat x r

namespace shearcell {


// Particle of radius a above the oscillating bottom wall y_b(s) = A sin(omega s + phase0):
//   f(s)  = y0 + vy s - A sin(omega s + phase0) - a
//   f'(s) = vy - A omega cos(omega s + phase0)
// Bounds for every s: |f'| <= |vy| + A omega, |f''| = |A omega^2 sin(...)| <= A omega^2.
// phase0 = omega t0 + phi of the wall at the particle's local time origin (reduced_phase).
class OscillatingPlaneGap {
 public:
  OscillatingPlaneGap(double y0, double vy, double radius, double amplitude,
                      double angular_frequency, double phase0);

  GapSample operator()(double s) const;
  GapBounds bounds() const;
  double wall_height(double s) const;
  double wall_velocity(double s) const;

  // Reference: the gap in long double, and the exact earliest contact (f <= 0 and f' < 0) found
  // by splitting [s_lo, s_hi] at the analytic critical points cos(omega s + phase0) = vy/(A
  // omega), between which f is monotone, and bisecting the first decreasing piece that reaches 0.
  long double reference_gap(long double s) const;
  std::optional<long double> reference_earliest_root(long double s_lo, long double s_hi) const;

 private:
  double y0_, vy_, radius_, amplitude_, omega_, phase0_;
};

// Free sphere r(s) = r0 + v s against a glued sphere whose centre rides on the top wall,
// rotating about +y with angular velocity omega: c(s) = rotate_about_y(c0, omega s). The
// contact distance is sigma = a + a_g. With dr = r - c, D = |dr|, n = dr / D, dv = v - c',
// da = -c'' = omega^2 (c_x, 0, c_z):
//   f(s)   = D - sigma                                (a distance, like the tolerance)
//   f'(s)  = n . dv
//   f''(s) = (|dv|^2 - (n . dv)^2) / D + n . da       >= -omega^2 R_g
// with R_g = sqrt(c0x^2 + c0z^2) the radius of the glued centre's circle. Bounds for every s:
//   |f'| <= |dv| <= V = sqrt(vy^2 + (|v_h| + |omega| R_g)^2),   f'' >= -omega^2 R_g
// (and f'' <= V^2 / sigma + omega^2 R_g wherever f >= 0, not needed by the search).
class GluedSphereGap {
 public:
  GluedSphereGap(const Vec3& r0, const Vec3& v, const Vec3& c0, double omega,
                 double contact_distance);

  GapSample operator()(double s) const;
  GapBounds bounds() const;
  double curvature_upper_bound() const;  // V^2 / sigma + omega^2 R_g, valid where f >= 0
  Vec3 glued_centre(double s) const { return GluedPath{omega_}.advance(c0_, s); }
  Vec3 glued_velocity(double s) const { return GluedPath{omega_}.velocity(glued_centre(s)); }
  Vec3 free_centre(double s) const { return r0_ + v_ * s; }

  // Reference, written independently of the fast path: the glued centre from its azimuth,
  // c = (R_g cos(theta0 - omega s), c0y, R_g sin(theta0 - omega s)), the squared gap
  // F(s) = |r - c|^2 - sigma^2 (same sign as f) in long double, and the earliest s with F <= 0
  // by recursive bisection of [s_lo, s_hi], discarding a piece when the interpolation bound
  // min(F(a), F(b)) - M (b - a)^2 / 8 > 0 proves it free of roots (|F''| <= M =
  // 2 V^2 + 2 D_max omega^2 R_g). Pieces narrower than the resolution where F stays positive
  // but unproven (|min F| below ~1e-16) are reported as ambiguous.
  struct Reference {
    std::optional<long double> root;
    bool ambiguous = false;
  };
  long double reference_gap_squared(long double s) const;
  long double reference_gap(long double s) const;  // D - sigma = F / (sqrt(F + sigma^2) + sigma)
  Reference reference_earliest_root(long double s_lo, long double s_hi) const;

 private:
  Vec3 r0_, v_, c0_;
  double omega_, sigma_;
  double glued_radius_;                              // R_g
  double speed_bound_;                               // V
  // The reference's polar form of c0: R_g and theta0 = atan2(c0z, c0x) in long double, made
  // when a reference asks (the engine never does: a prediction constructs one gap per glued
  // candidate, and the two long-double calls were ~5 % of the typical Couette cell's time).
  struct Polar {
    long double radius, theta0;
  };
  Polar reference_polar() const;
  long double reference_gap_squared(long double s, const Polar& c0) const;
};

// earliest_root with the contact function's own bounds.
template <class Gap>
std::optional<double> earliest_contact(const Gap& gap, double s_lo, double s_hi, double tolerance,
                                       RootSearchStats* stats = nullptr) {
  const GapBounds b = gap.bounds();
  return earliest_root(gap, s_lo, s_hi, b.slope, b.curvature, tolerance, stats);
}

}  // namespace shearcell

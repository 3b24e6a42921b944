#pragma once
// The angle convention of every sector (docs/analysis.md, "Conventions"): theta = atan2(z, x) in
// [0, 2 pi), and sector k of M covers the half-open interval [2 pi k / M, 2 pi (k+1) / M). The
// edges are the doubles 2 pi k / M, and the index is corrected against them, so a point whose
// theta equals an edge belongs to the sector that starts there, and every point belongs to exactly
// one sector. The last sector ends at 2 pi itself (the double 2 pi M / M may round below 2 pi).
#include <cmath>
#include <limits>
#include <vector>

#include "core/units.hpp"

namespace shearcell::analysis {

inline constexpr double two_pi = 2.0 * units::pi;

// theta = atan2(z, x) mapped to [0, 2 pi). An angle just below 2 pi that rounds up to 2 pi stays
// in the last sector (it is the largest double below 2 pi), never wraps to sector 0.
inline double angle_of(double x, double z) {
  double th = std::atan2(z, x);
  if (th < 0.0) th += two_pi;
  if (th >= two_pi) th = std::nextafter(two_pi, 0.0);
  return th;
}

// An approximation of angle_of(x, z) without atan2, within angle_guard of it: the ratio of the
// smaller to the larger of |x|, |z|, reduced to |t| <= tan(pi/8) by atan(a) = pi/4 +
// atan((a-1)/(a+1)), and the odd Taylor series of atan to t^23 (its truncation error is below
// |t|^25/25 < 1.2e-11; the rounding errors of the few steps are ~1e-15, those of atan2 < 1 ulp).
// (0, 0) gives NaN. The result may fall just outside [0, 2 pi) near theta = 0.
inline constexpr double angle_guard = 1e-10;
inline double approx_angle(double x, double z) {
  constexpr double pi = units::pi, tan_pi_8 = 0.41421356237309503;
  const double ax = std::abs(x), az = std::abs(z);
  const bool swap = az > ax;
  const double a = swap ? ax / az : az / ax;  // in [0, 1]; NaN for (0, 0)
  const bool reduce = a > tan_pi_8;
  const double t = reduce ? (a - 1.0) / (a + 1.0) : a;
  const double s = t * t;
  double p = -1.0 / 23.0;
  p = p * s + 1.0 / 21.0;
  p = p * s - 1.0 / 19.0;
  p = p * s + 1.0 / 17.0;
  p = p * s - 1.0 / 15.0;
  p = p * s + 1.0 / 13.0;
  p = p * s - 1.0 / 11.0;
  p = p * s + 1.0 / 9.0;
  p = p * s - 1.0 / 7.0;
  p = p * s + 1.0 / 5.0;
  p = p * s - 1.0 / 3.0;
  p = p * s + 1.0;
  double r = t * p + (reduce ? pi / 4.0 : 0.0);  // atan(a) in [0, pi/4]
  if (swap) r = pi / 2.0 - r;                     // [0, pi/2]: the first quadrant
  if (x < 0.0) r = pi - r;                        // [0, pi]
  if (z < 0.0) r = two_pi - r;                    // (pi, 2 pi]
  return r;
}

class AngularGrid {
 public:
  explicit AngularGrid(int m)
      : m_(m), scale_(m / two_pi), margin_(1e-14 * (m + 1.0)), guard_(margin_ + angle_guard * scale_), edges_(m + 1) {
    for (int k = 0; k <= m; ++k) edges_[k] = two_pi * k / m;
  }
  int size() const { return m_; }
  double edge(int k) const { return edges_[k]; }
  const double* edges() const { return edges_.data(); }  // m + 1 values, edges()[m] = 2 pi
  double scale() const { return scale_; }                 // m / (2 pi)
  double margin() const { return margin_; }
  // theta in [0, 2 pi) -> sector index in [0, M). Without a table look-up when theta is not
  // within rounding of an edge: u = theta * M / (2 pi) differs from theta's exact position
  // k + f by at most ~1e-15 M, and so does every edge 2 pi k / M (as a double) from k, so a
  // fraction of u at least `margin` (1e-14 (M + 1)) away from 0 and 1 gives the sector directly.
  int index(double th) const {
    const double u = th * scale_;
    const int k = static_cast<int>(u);
    const double f = u - k;
    if (f >= margin_ && f <= 1.0 - margin_ && k < m_) [[likely]]
      return k;
    return index_by_edges(th);
  }
  // The sector of the point (x, z), = index(angle_of(x, z)), mostly without atan2: from
  // approx_angle when that is more than its error away from every edge.
  int index_xz(double x, double z) const {
    const double u = approx_angle(x, z) * scale_;
    const int k = static_cast<int>(u);
    const double f = u - k;
    if (u >= 0.0 && f >= guard_ && f <= 1.0 - guard_ && k < m_) [[likely]]
      return k;
    return index(angle_of(x, z));
  }
  // The same by comparison against the edges (the definition).
  // The last sector ends at 2 pi itself: the double 2 pi M / M can round below 2 pi (M = 11,
  // 15, ...), and theta in [edge(M), 2 pi) belongs to sector M - 1 (never to a sector M).
  int index_by_edges(double th) const {
    int k = static_cast<int>(th * scale_);
    if (k >= m_) k = m_ - 1;
    if (th < edges_[k]) {
      --k;
    } else if (k + 1 < m_ && th >= edges_[k + 1]) {
      ++k;
    }
    return k;
  }

 private:
  int m_;
  double scale_;
  double margin_;
  double guard_;  // index_xz: margin_ plus the error of approx_angle, in units of sectors
  std::vector<double> edges_;
};

}  // namespace shearcell::analysis

#pragma once
// The angle convention of every sector (SPEC §10): theta = atan2(z, x) in [0, 2 pi), and sector k
// of M covers the half-open interval [2 pi k / M, 2 pi (k+1) / M). The edges are the doubles
// 2 pi k / M, and the index is corrected against them, so a point whose theta equals an edge
// belongs to the sector that starts there, and every point belongs to exactly one sector.
#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/units.hpp"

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

class AngularGrid {
 public:
  explicit AngularGrid(int m) : m_(m), scale_(m / two_pi), edges_(m + 1) {
    for (int k = 0; k <= m; ++k) edges_[k] = two_pi * k / m;
  }
  int size() const { return m_; }
  double edge(int k) const { return edges_[k]; }
  // theta in [0, 2 pi) -> sector index in [0, M).
  int index(double th) const {
    int k = static_cast<int>(th * scale_);
    if (k >= m_) k = m_ - 1;
    if (th < edges_[k]) {
      --k;
    } else if (th >= edges_[k + 1]) {
      ++k;
    }
    return k;
  }

 private:
  int m_;
  double scale_;
  std::vector<double> edges_;
};

}  // namespace shearcell::analysis

#pragma once
// Streaming stress binning (docs/analysis.md): feed the wall log in chunks of any size, in any order;
// memory is the binned n_sensors x n_windows array. For a contact at r = (x, y, z) with impulse J
// on the particle:
//   J_n = |J_y| on the top and bottom walls, |J . r_hat| on the side walls (r_hat horizontal);
//   J_t = J . e_t with e_t = sign(Omega_top) y_hat x r_hat = sign(Omega_top) (z, 0, -x) / rho,
//         the direction of the top wall's motion at the contact point.
// sigma_n = sum J_n / (A_s dt), sigma_t = sum J_t / (A_s dt).
#include <cmath>
#include <span>

#include "analysis/hit.hpp"
#include "analysis/sensor_layout.hpp"
#include "analysis/stress_series.hpp"
#include "analysis/window_grid.hpp"

namespace shearcell::analysis {

// Normal and tangential impulse components of one contact (see above).
struct ImpulseParts {
  double n;
  double t;
};
inline ImpulseParts impulse_parts(bool horizontal, double sign, double x, double z, double jx,
                                  double jy, double jz) {
  const double rho = std::sqrt(x * x + z * z);
  if (!(rho > 0.0)) return {horizontal ? std::abs(jy) : 0.0, 0.0};
  const double jt = sign * (jx * z - jz * x) / rho;
  const double jn = horizontal ? std::abs(jy) : std::abs(jx * x + jz * z) / rho;
  return {jn, jt};
}

struct StressSpec {
  WallSelection wall;
  double t_from = 0.0;  // s
  double t_to = 0.0;    // s
  double dt = 0.0;      // s
};

class StressBinner {
 public:
  StressBinner(const SensorLayout& layout, const CellGeometry& cell, const StressSpec& spec);

  template <class R>
  void add(const R& r) {
    if (!sel_.accepts(r)) return;
    const std::int64_t w = grid_.index(r.t);
    if (w < 0) return;
    const ImpulseParts p = impulse_parts(horizontal_, sign_, r.x, r.z, r.jx, r.jy, r.jz);
    out_.total_jn += p.n;
    out_.total_jt += p.t;
    ++out_.total_records;
    const int s = layout_.index(r.x, r.y, r.z);
    if (s < 0) return;
    const std::size_t i = out_.at(s, w);
    out_.jn[i] += p.n;
    out_.jt[i] += p.t;
    ++out_.count[i];
    ++out_.sensor_records;
  }
  template <class R>
  void add(std::span<const R> records) {
    for (const R& r : records) add(r);
  }

  const WindowGrid& grid() const { return grid_; }
  const StressSeries& series() const { return out_; }
  StressSeries take() { return std::move(out_); }

 private:
  const SensorLayout& layout_;
  WallSelection sel_;
  WindowGrid grid_;
  bool horizontal_;
  double sign_;
  StressSeries out_;
};

// The oracle for tests: every record against every sensor's bounds (SensorLayout::contains) and
// every window's [start, end) in turn. Deliberately plain and slow.
StressSeries reference_binning(std::span<const Hit> records, const SensorLayout& layout,
                               const CellGeometry& cell, const StressSpec& spec);

}  // namespace shearcell::analysis

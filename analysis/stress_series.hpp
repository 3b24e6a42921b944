#pragma once
// The binned stresses of one sensor layout: per (sensor, window) the sums of |J_n| and J_t and
// the number of contacts, plus the wall totals of eq. (avs). Values are stored window-major
// (index w * n_sensors + s, see at()): a time-ordered log then writes within a small, cached
// region of the arrays.
#include <cstdint>
#include <vector>

#include "analysis/wall_selection.hpp"

namespace shearcell::analysis {

struct StressSeries {
  int n_sensors = 0;
  std::int64_t n_windows = 0;
  double t_from = 0.0;  // s
  double dt = 0.0;      // s
  double base_area = 0.0;  // <d>^2: A_base (horizontal) or 2 pi R H (side wall), for eq. (avs)
  std::vector<double> area;           // per sensor, <d>^2
  std::vector<double> jn;             // [at(s, w)]: sum |J_n|, rho_s <d>^4/s
  std::vector<double> jt;             // [at(s, w)]: sum J . e_t
  std::vector<std::uint32_t> count;   // [at(s, w)]: contacts
  // Over every selected-wall record in [t_from, t_from + n_windows dt), on a sensor or not.
  double total_jn = 0.0;
  double total_jt = 0.0;
  std::uint64_t total_records = 0;
  std::uint64_t sensor_records = 0;  // of which on a sensor

  std::size_t at(int s, std::int64_t w) const {
    return static_cast<std::size_t>(w) * static_cast<std::size_t>(n_sensors) + static_cast<std::size_t>(s);
  }
  double span() const { return static_cast<double>(n_windows) * dt; }
  // eq. (avs): <sigma> = sum J / (A_base Delta T).
  double mean_sigma_n() const { return total_jn / (base_area * span()); }
  double mean_sigma_t() const { return total_jt / (base_area * span()); }
  double sigma_n(int s, std::int64_t w) const { return jn[at(s, w)] / (area[s] * dt); }
  double sigma_t(int s, std::int64_t w) const { return jt[at(s, w)] / (area[s] * dt); }
};

}  // namespace shearcell::analysis

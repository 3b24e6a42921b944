#pragma once
// Statistics of binned stresses (docs/analysis.md). sigma~ = sigma / <sigma> with <sigma> from eq. (avs).
// A (sensor, window) value is "zero" when the sensor had no contact in the window; the non-zero
// values are those with at least one contact (a contact with J_n = 0 exactly is measure-zero).
//   zero_fraction   zero values / all values
//   mean_nz         <sigma~>_nz, mean over the non-zero values
//   width           population standard deviation / mean of sigma~ over all values, zeros included
//   mean_contacts   contacts per sensor per window
#include <cstdint>
#include <span>
#include <vector>

#include "analysis/stress_series.hpp"

namespace shearcell::analysis {

enum class Component { normal, tangential };

struct StressStatistics {
  double mean_sigma_n = 0.0;  // eq. (avs), rho_s <d>^2/s^2
  double mean_sigma_t = 0.0;
  double mean_nz_n = 0.0, width_n = 0.0;
  double mean_nz_t = 0.0, width_t = 0.0;
  double zero_fraction = 0.0;
  double mean_contacts = 0.0;
  std::uint64_t n_values = 0;
  std::uint64_t n_nonzero = 0;
};

StressStatistics compute_statistics(const StressSeries& s);

// sigma~ for every (sensor, window), sensor-major: [s * n_windows + w] (zeros included).
std::vector<double> scaled_values(const StressSeries& s, Component c);
// sigma~ of the non-zero values only.
std::vector<double> nonzero_scaled_values(const StressSeries& s, Component c);

// Population standard deviation / mean of values, with `zeros` extra zero values (two-pass).
double width_of(std::span<const double> values, std::uint64_t zeros = 0);

struct Histogram {
  std::vector<double> edges;    // bins + 1
  std::vector<double> counts;   // per bin
  std::vector<double> density;  // counts / (total * bin width): a PDF
  std::uint64_t total = 0;      // values inside [edges.front(), edges.back()]
  std::uint64_t outside = 0;    // values outside the range
  double centre(std::size_t b) const { return 0.5 * (edges[b] + edges[b + 1]); }
};

// `bins` equal bins on [lo, hi] (the last closed). lo == hi: the range of the data
// ([0, max] for non-negative data, [min, max] otherwise).
Histogram make_histogram(std::span<const double> values, int bins, double lo = 0.0, double hi = 0.0);

}  // namespace shearcell::analysis

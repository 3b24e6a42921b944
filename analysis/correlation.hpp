#pragma once
// Time correlations of stress signals (docs/analysis.md, the paper's fig. time_sig):
//   C_ab(tau) = < a(t0) b(t0 + tau) >, averaged over t0 and sensors,
// for a = sigma~_n and b = sigma~_n (auto) or sigma~_t (cross), at lags tau = 0 .. max_lag
// windows. The unbiased normalisation divides each lag by its number of overlapping pairs,
// n_sensors * (n_windows - tau), so for uncorrelated signals of mean 1 the value is 1.
// Computed with FFTW: each series zero-padded to L >= n_windows + max_lag (no wrap-around),
// conj(A) B summed over sensors in Fourier space, one inverse transform.
#include <cstdint>
#include <span>
#include <vector>

#include "analysis/stress_series.hpp"

namespace shearcell::analysis {

struct Correlation {
  std::vector<double> lag;     // s: tau * dt
  std::vector<double> nn;      // < sigma~_n(t0) sigma~_n(t0 + tau) >
  std::vector<double> nt;      // < sigma~_n(t0) sigma~_t(t0 + tau) >
  std::vector<std::uint64_t> pairs;  // overlapping pairs per lag
};

// Series are [sensor][window] in one flat array, sensor-major: a[s * n + w].
// Returns C_ab(tau) for tau = 0 .. max_lag (max_lag < n).
std::vector<double> cross_correlation(std::span<const double> a, std::span<const double> b, int n_sensors,
                                      std::int64_t n, std::int64_t max_lag);
// The plain O(n_sensors n max_lag) sum, the oracle for tests.
std::vector<double> reference_cross_correlation(std::span<const double> a, std::span<const double> b,
                                                int n_sensors, std::int64_t n, std::int64_t max_lag);

// Auto- and cross-correlation of sigma~ for every sensor of a binned series. max_lag < 0: n/2.
Correlation stress_correlations(const StressSeries& s, std::int64_t max_lag = -1);

}  // namespace shearcell::analysis

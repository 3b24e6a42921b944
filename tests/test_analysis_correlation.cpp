// Correlations: the FFT path against the plain sum, and planted correlations recovered
// (an AR(1) signal of known autocorrelation, sigma_t = K sigma_n + noise, a pure lag).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/correlation.hpp"
#include "analysis/stress_statistics.hpp"
#include "core/error.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

// Per sensor: x_w = 1 + y_w, y_w = phi y_{w-1} + sqrt(1 - phi^2) s e_w, so var y = s^2 and
// <x(t0) x(t0 + tau)> = 1 + s^2 phi^tau.
std::vector<double> ar1(int sensors, std::int64_t n, double phi, double s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> e(0.0, 1.0);
  std::vector<double> x(static_cast<std::size_t>(sensors) * n);
  for (int k = 0; k < sensors; ++k) {
    double y = s * e(rng);
    for (std::int64_t w = 0; w < n; ++w) {
      x[k * n + w] = 1.0 + y;
      y = phi * y + std::sqrt(1.0 - phi * phi) * s * e(rng);
    }
  }
  return x;
}

}  // namespace

TEST(AnalysisCorrelation, FftMatchesThePlainSum) {
  const std::vector<double> a = ar1(3, 1000, 0.7, 0.5, 1), b = ar1(3, 1000, 0.2, 0.3, 2);
  for (std::int64_t lag : {0, 1, 17, 999}) {
    const auto f = cross_correlation(a, b, 3, 1000, lag);
    const auto r = reference_cross_correlation(a, b, 3, 1000, lag);
    ASSERT_EQ(f.size(), r.size());
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(f[i], r[i], 1e-11) << "lag " << i;
  }
  EXPECT_THROW(cross_correlation(a, b, 3, 1000, 1000), InputError);
}

TEST(AnalysisCorrelation, PlantedAutocorrelationAndCrossCorrelationAreRecovered) {
  const int sensors = 20;
  const std::int64_t n = 20000;
  const double phi = 0.8, s = 0.5, K = 1.0;
  const std::vector<double> a = ar1(sensors, n, phi, s, 5);
  // sigma_t = K sigma_n + R with <R> = 0 (the paper's eq. corr): cross = auto.
  std::mt19937_64 rng(6);
  std::normal_distribution<double> e(0.0, 0.4);
  std::vector<double> b(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) b[i] = K * a[i] + e(rng);
  const auto nn = cross_correlation(a, a, sensors, n, 40);
  const auto nt = cross_correlation(a, b, sensors, n, 40);
  const double tol = 4.0 * s * s / std::sqrt(sensors * n / ((1 + phi) / (1 - phi)));
  for (int tau = 0; tau <= 40; ++tau) {
    EXPECT_NEAR(nn[tau], 1.0 + s * s * std::pow(phi, tau), tol) << "tau = " << tau;
    EXPECT_NEAR(nt[tau], nn[tau], 0.01) << "tau = " << tau;
  }
  EXPECT_NEAR(nn[40], 1.0, tol);  // the uncorrelated value is 1
}

TEST(AnalysisCorrelation, PlantedLagPeaksAtTheLag) {
  const std::int64_t n = 5000, lag = 12;
  const std::vector<double> a = ar1(4, n, 0.0, 1.0, 8);
  std::vector<double> b(a.size(), 1.0);
  for (int k = 0; k < 4; ++k)
    for (std::int64_t w = lag; w < n; ++w) b[k * n + w] = a[k * n + w - lag];
  const auto c = cross_correlation(a, b, 4, n, 30);
  for (std::int64_t tau = 0; tau <= 30; ++tau) {
    if (tau == lag) EXPECT_NEAR(c[tau], 2.0, 0.05);
    else EXPECT_NEAR(c[tau], 1.0, 0.05) << "tau = " << tau;
  }
}

TEST(AnalysisCorrelation, StressSeriesCorrelationsAreScaledToOne) {
  // A series whose sigma~ is the planted signal: area 1, dt 1, totals making <sigma> = 1.
  const int sensors = 4;
  const std::int64_t n = 4000;
  const std::vector<double> a = ar1(sensors, n, 0.5, 0.3, 10);
  StressSeries s;
  s.n_sensors = sensors;
  s.n_windows = n;
  s.dt = 0.5;
  s.area.assign(sensors, 2.0);
  s.base_area = sensors * 2.0;
  s.jn.resize(a.size());
  s.jt.resize(a.size());
  s.count.assign(a.size(), 1);
  for (int k = 0; k < sensors; ++k)
    for (std::int64_t w = 0; w < n; ++w) {
      const double x = a[k * n + w];
      s.jn[s.at(k, w)] = x;
      s.jt[s.at(k, w)] = -2.0 * x;  // bottom-wall-like: negative mean, sigma~_t = sigma~_n
      s.total_jn += x;
      s.total_jt += -2.0 * x;
    }
  // sigma~_n comes back as the planted signal (sensor-major).
  const std::vector<double> back = scaled_values(s, Component::normal);
  const double mean = s.total_jn / static_cast<double>(a.size());
  for (std::size_t i = 0; i < a.size(); i += 997) EXPECT_NEAR(back[i], a[i] / mean, 1e-12);
  const Correlation c = stress_correlations(s, 10);
  ASSERT_EQ(c.lag.size(), 11u);
  EXPECT_DOUBLE_EQ(c.lag[3], 1.5);
  EXPECT_EQ(c.pairs[3], static_cast<std::uint64_t>(sensors * (n - 3)));
  for (int tau = 0; tau <= 10; ++tau) EXPECT_NEAR(c.nt[tau], c.nn[tau], 1e-9);
  EXPECT_NEAR(c.nn[10], 1.0, 0.01);
}

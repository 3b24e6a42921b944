// n-fits (the paper's eq. fdist): planted Gamma stresses recovered by maximum likelihood and by
// least squares on the histogram, within the errors the fits state; the predicted width
// sqrt(sigma0 + <sigma~>_nz - 1) against the measured one on synthetic Poisson impacts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/n_fit.hpp"
#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "core/error.hpp"
#include "test_analysis_synthetic.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

std::vector<double> gamma_samples(double n, double mean, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::gamma_distribution<double> g(n + 1.0, mean / (n + 1.0));
  std::vector<double> v(count);
  for (auto& x : v) x = g(rng);
  return v;
}

}  // namespace

TEST(AnalysisNFit, DensityIsNormalisedWithThePinnedMean) {
  for (double n : {-0.5, 0.0, 1.0, 4.5}) {
    double integral = 0.0, mean = 0.0;
    const double h = 1e-4;
    for (double s = 0.5 * h; s < 60.0; s += h) {
      integral += nfit_density(s, n, 3.0) * h;
      mean += s * nfit_density(s, n, 3.0) * h;
    }
    EXPECT_NEAR(integral, 1.0, 2e-3) << "n = " << n;
    EXPECT_NEAR(mean, 3.0, 6e-3) << "n = " << n;
  }
}

TEST(AnalysisNFit, MaximumLikelihoodRecoversNWithinItsStatedError) {
  // Pulls (n_hat - n) / n_error over independent seeds: mean ~ 0, spread ~ 1.
  const double n_true = 1.5;
  double sum = 0.0, sum2 = 0.0;
  const int runs = 40;
  for (int seed = 1; seed <= runs; ++seed) {
    const std::vector<double> v = gamma_samples(n_true, 2.0, 4000, 1000 + seed);
    const NFit f = fit_n_mle(v);
    const double pull = (f.n - n_true) / f.n_error;
    sum += pull;
    sum2 += pull * pull;
    EXPECT_LT(std::abs(pull), 4.0) << "seed " << 1000 + seed << ": n = " << f.n << " +- " << f.n_error;
    EXPECT_NEAR(f.sigma0, f.mean_nz / (f.n + 1.0), 1e-12);
    EXPECT_NEAR(f.c, 1.0 / (std::tgamma(f.n + 1.0) * std::pow(f.sigma0, f.n + 1.0)), 1e-9 * f.c);
  }
  const double mean = sum / runs, sd = std::sqrt(sum2 / runs - mean * mean);
  EXPECT_LT(std::abs(mean), 0.5) << "pull mean";
  EXPECT_GT(sd, 0.7) << "pull spread: the stated error is too large";
  EXPECT_LT(sd, 1.3) << "pull spread: the stated error is too small";
}

TEST(AnalysisNFit, LeastSquaresOnTheHistogramAgreesWithinItsError) {
  for (double n_true : {0.5, 2.0, 6.0}) {
    const std::vector<double> v = gamma_samples(n_true, 1.0, 50000, 77);
    const NFit mle = fit_n_mle(v);
    const Histogram h = make_histogram(v, 60);
    const NFit lsq = fit_n_lsq(h, mle.mean_nz, v.size());
    EXPECT_NEAR(lsq.n, n_true, 4.0 * lsq.n_error) << "lsq n = " << lsq.n << " +- " << lsq.n_error;
    EXPECT_NEAR(mle.n, n_true, 4.0 * mle.n_error) << "mle n = " << mle.n << " +- " << mle.n_error;
    EXPECT_GT(lsq.n_error, 0.0);
    EXPECT_LT(lsq.n_error, 0.2 * (n_true + 1.0));
  }
}

TEST(AnalysisNFit, PoissonImpactsGiveTheSingleContactExponentAndTheWidthFormula) {
  // Rare impacts (0.5% of sensor-windows hit, so < 0.3% of the non-zero ones are double hits)
  // with |J_y| ~ Gamma(shape 2): the non-zero PDF is eq. fdist with n = n0 = 1, and the width
  // of all values (zeros included) follows eq. a_width2. Bias from double hits: ~0.003 in n.
  const CellGeometry cell{8.0, 12.0, 10.54, 10.0, 0.0};
  const SensorLayout layout = SensorLayout::square(1.09, cell, Wall::bottom);
  const double dt = 0.001, lambda = 0.005, t_end = 80.0;
  const double rate = lambda / (layout.area(0) * dt);
  const std::vector<Hit> log = synth::make_log(cell, {.rate = rate, .t_end = t_end, .shape = 2.0, .seed = 5});
  StressBinner b(layout, cell, {{Wall::bottom, true}, 0.0, t_end, dt});
  b.add(std::span<const Hit>(log));
  const StressStatistics st = compute_statistics(b.series());
  const std::vector<double> nz = nonzero_scaled_values(b.series(), Component::normal);
  const NFit f = fit_n_mle(nz);
  EXPECT_NEAR(f.n, 1.0, 3.0 * f.n_error + 0.005) << "n = " << f.n << " +- " << f.n_error;
  // sigma0 = <sigma~>_nz / (n+1), <sigma~>_nz ~ 1 / (1 - exp(-lambda)).
  EXPECT_NEAR(f.mean_nz, 1.0 / (1.0 - std::exp(-lambda)), 0.02 * f.mean_nz);
  EXPECT_NEAR(f.sigma0, f.mean_nz / 2.0, 0.03 * f.sigma0);
  EXPECT_NEAR(f.predicted_width, st.width_n, 0.02 * st.width_n)
      << "predicted " << f.predicted_width << " measured " << st.width_n;
  const NFit l = fit_n_lsq(make_histogram(nz, 50), f.mean_nz, nz.size());
  EXPECT_NEAR(l.n, 1.0, 4.0 * l.n_error + 0.005) << "lsq n = " << l.n << " +- " << l.n_error;
}

TEST(AnalysisNFit, TooFewValuesIsAnInputError) {
  EXPECT_THROW(fit_n_mle(std::vector<double>{1.0}), InputError);
  EXPECT_THROW(fit_n_mle(std::vector<double>{0.0, 0.0, -1.0}), InputError);
}

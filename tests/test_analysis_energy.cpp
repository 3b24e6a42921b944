// Energy: the steady level with its blocking error, and the tangent method on a sigmoid of
// known tangent: E = L / (1 + exp(-(t - t0)/tau)) has its maximum slope L/(4 tau) at t0, where
// E = L/2, so the tangent crosses 0 at t_c = t0 - 2 tau and L at t_e = t0 + 2 tau.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/energy_analysis.hpp"
#include "core/error.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {
struct Series {
  std::vector<double> t, e;
};
Series sigmoid(double L, double t0, double tau, double t_end, double dt, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  Series s;
  for (double t = 0.0; t <= t_end; t += dt) {
    s.t.push_back(t);
    s.e.push_back(L / (1.0 + std::exp(-(t - t0) / tau)) + (noise > 0.0 ? g(rng) : 0.0));
  }
  return s;
}
}  // namespace

TEST(AnalysisEnergy, TangentOfANoiseFreeSigmoid) {
  const Series s = sigmoid(1.5, 60.0, 5.0, 200.0, 0.01, 0.0, 1);
  const TangentResult r = tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 11});
  EXPECT_NEAR(r.t_max_slope, 60.0, 0.011);
  EXPECT_NEAR(r.slope, 1.5 / 20.0, 1e-5);
  EXPECT_NEAR(r.t_c, 50.0, 0.01);
  EXPECT_NEAR(r.t_e, 70.0, 0.01);
  EXPECT_NEAR(r.steady.mean, 1.5, 1e-6);
}

TEST(AnalysisEnergy, TangentOfANoisySigmoid) {
  // Noise 0.01 on every sample; a 2 s moving average. Smoothing bias on t_c, t_e: ~0.07 s.
  const Series s = sigmoid(1.5, 60.0, 5.0, 200.0, 0.01, 0.01, 2);
  const TangentResult r = tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 201});
  EXPECT_NEAR(r.t_c, 50.0, 0.3);
  EXPECT_NEAR(r.t_e, 70.0, 0.3);
  EXPECT_NEAR(r.steady.mean, 1.5, 3.0 * r.steady.error);
  EXPECT_NEAR(r.steady.error, 0.01 / std::sqrt(5000.0), 0.3 * 0.01 / std::sqrt(5000.0));
}

// A fluctuation on the plateau steeper than the rise (a Gaussian bump at t = 120 s, before the
// steady window, with slopes up to 0.2/(0.5 e^0.5) = 0.24 against the rise's L/(4 tau) = 0.075)
// is not the transition: the tangent stays the sigmoid's. (Searching the whole span before the
// steady window, as the method did, it took the bump: t_c = 112.8 s.)
TEST(AnalysisEnergy, TangentIgnoresASteeperFluctuationOnThePlateau) {
  Series s = sigmoid(1.5, 60.0, 5.0, 200.0, 0.01, 0.0, 1);
  for (std::size_t i = 0; i < s.t.size(); ++i)
    s.e[i] += 0.2 * std::exp(-0.5 * std::pow((s.t[i] - 120.0) / 0.5, 2));
  const TangentResult r = tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 11});
  EXPECT_NEAR(r.t_max_slope, 60.0, 0.011);
  EXPECT_NEAR(r.t_c, 50.0, 0.01);
  EXPECT_NEAR(r.t_e, 70.0, 0.01);
}

// A start far above the steady level (the initial velocities' energy falling away, as in every
// run from a packing) does not move the tangent of the rise that follows.
TEST(AnalysisEnergy, TangentAfterAnInitialFall) {
  Series s = sigmoid(1.5, 60.0, 5.0, 200.0, 0.01, 0.0, 1);
  for (std::size_t i = 0; i < s.t.size(); ++i) s.e[i] += 4.0 * std::exp(-s.t[i] / 2.0);
  const TangentResult r = tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 11});
  EXPECT_NEAR(r.t_c, 50.0, 0.01);
  EXPECT_NEAR(r.t_e, 70.0, 0.01);
}

// A cell whose energy only falls to its level (the very frictional side walls of bsw (c)) has no
// rise: its lowest dip on the plateau is noise, and the method says so instead of drawing a
// tangent through the noise.
TEST(AnalysisEnergy, AFallToANoisyPlateauHasNoTransition) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 0.01);
  std::vector<double> t, e;
  for (double x = 0.0; x <= 200.0; x += 0.01) {
    t.push_back(x);
    e.push_back(1.0 + 4.0 * std::exp(-x / 2.0) + g(rng));
  }
  EXPECT_THROW(tangent_method(t, e, {.steady_fraction = 0.25, .smooth = 201}), NoTransition);
}

// A smoothing wider than the series leaves no sample with a full slope window: no transition,
// and no read past the series' end (the search's minimum was taken at the half-width).
TEST(AnalysisEnergy, ASmoothingWiderThanTheSeriesHasNoTransition) {
  const Series s = sigmoid(1.5, 6.0, 0.5, 20.0, 0.2, 0.0, 1);  // 101 samples
  EXPECT_THROW(tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 1001}), NoTransition);
  EXPECT_THROW(tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 151}), NoTransition);
}

TEST(AnalysisEnergy, BlockingErrorSeesCorrelations) {
  // AR(1) with phi = 0.9: the naive error underestimates by sqrt((1+phi)/(1-phi)) = 4.36.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 1 << 17;
  std::vector<double> x(n);
  double y = 0.0;
  for (auto& v : x) {
    y = 0.9 * y + g(rng);
    v = y;
  }
  const double var = 1.0 / (1.0 - 0.81);
  const double expected = std::sqrt(var / n * (1.9 / 0.1));
  EXPECT_NEAR(blocking_error(x), expected, 0.25 * expected);
}

TEST(AnalysisEnergy, BadSeriesAreInputErrors) {
  const std::vector<double> t{0.0, 1.0, 2.0, 3.0}, flat{1.0, 1.0, 1.0, 1.0};
  EXPECT_THROW(tangent_method(t, flat), InputError);
  EXPECT_THROW(steady_level(t, std::vector<double>{1.0}, 0.25), InputError);
  EXPECT_THROW(steady_level(t, flat, 0.0), InputError);
}

// A rise under way when the series starts: the tangent crosses 0 at t0 - 2 tau = -4 s, before the
// series' first sample at 0. That is no time the run shows: t_c is none (NaN) with the reason,
// the crossing itself kept; t_e = t0 + 2 tau = 16 s is inside and stays.
TEST(AnalysisEnergy, ACrossingBeforeTheSeriesIsNone) {
  const Series s = sigmoid(1.5, 6.0, 5.0, 200.0, 0.01, 0.0, 1);
  const TangentResult r = tangent_method(s.t, s.e, {.steady_fraction = 0.25, .smooth = 11});
  EXPECT_TRUE(std::isnan(r.t_c));
  EXPECT_NEAR(r.tangent_zero, -4.0, 0.02);
  EXPECT_NE(r.t_c_none.find("before the series [0, 200"), std::string::npos) << r.t_c_none;
  EXPECT_NEAR(r.t_e, 16.0, 0.02);
  EXPECT_TRUE(r.t_e_none.empty());
}


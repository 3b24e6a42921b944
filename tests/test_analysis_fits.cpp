// Fits across runs: planted parameters recovered within the stated errors, and the stated
// errors checked by pulls over many seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "analysis/run_fits.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {
struct Pulls {
  double sum = 0.0, sum2 = 0.0;
  int n = 0, within2 = 0;
  void add(double p) {
    sum += p;
    sum2 += p * p;
    ++n;
    within2 += std::abs(p) < 2.0;
  }
  double fraction2() const { return static_cast<double>(within2) / n; }
};
}  // namespace

TEST(AnalysisFits, BagnoldPowerLaw) {
  // The paper's fig. cv: a = 0.015, b = 2.2, V from 1 to 35 rad/s.
  const std::vector<double> v{1, 2, 5, 10, 15, 20, 25, 30, 35};
  Pulls pa, pb;
  for (int seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 0.05);
    std::vector<double> s;
    for (double x : v) s.push_back(0.015 * std::pow(x, 2.2) * std::exp(g(rng)));
    const PowerLawFit f = fit_power_law(v, s);
    pa.add((f.a - 0.015) / f.a_error);
    pb.add((f.b - 2.2) / f.b_error);
    if (seed == 1) {
      EXPECT_NEAR(f.b, 2.2, 3.0 * f.b_error);
      EXPECT_NEAR(f.a, 0.015, 3.0 * f.a_error);
    }
  }
  // Student t with 7 dof: 91% within 2 sigma.
  EXPECT_GT(pb.fraction2(), 0.85);
  EXPECT_GT(pa.fraction2(), 0.85);
  EXPECT_THROW(fit_power_law(std::vector<double>{1, 2, 3}, std::vector<double>{1, -1, 2}), InputError);
}

TEST(AnalysisFits, TransitionTimeInverseSquare) {
  // The paper's fig. bnosh4(d): a = 1.07, mu_c = 0.33.
  const std::vector<double> mu{0.40, 0.45, 0.50, 0.55, 0.60, 0.70, 0.80, 0.90};
  Pulls pa, pm;
  for (int seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 0.03);
    std::vector<double> t;
    for (double m : mu) t.push_back(1.07 / ((m - 0.33) * (m - 0.33)) * (1.0 + g(rng)));
    const TransitionFit f = fit_transition(mu, t);
    pa.add((f.a - 1.07) / f.a_error);
    pm.add((f.mu_c - 0.33) / f.mu_c_error);
    if (seed == 1) {
      EXPECT_NEAR(f.a, 1.07, 3.0 * f.a_error);
      EXPECT_NEAR(f.mu_c, 0.33, 3.0 * f.mu_c_error);
      EXPECT_LT(f.mu_c_error, 0.01);
    }
  }
  EXPECT_GT(pa.fraction2(), 0.85);
  EXPECT_GT(pm.fraction2(), 0.85);
}

TEST(AnalysisFits, EquilibrationTimeInverseInV) {
  const std::vector<double> v{0.5, 1, 2, 5, 10, 20, 35};
  Pulls p;
  for (int seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 2.0);
    std::vector<double> te;
    for (double x : v) te.push_back(180.0 / x + g(rng));
    const InverseFit f = fit_inverse(v, te);
    p.add((f.a - 180.0) / f.a_error);
  }
  EXPECT_GT(p.fraction2(), 0.85);
  EXPECT_LT(std::abs(p.sum / p.n), 0.3);
}

TEST(AnalysisFits, VolumeFractionFromTheSettledWall) {
  // N = 2000 of d in [0.9, 1.1]: V_free = 2000 (pi/6) <d^3> = 1000 pi/3 * 1.01 (uniform d).
  const double v_free = 2000.0 * units::pi / 6.0 * 1.01;
  const double h = v_free / (0.40 * units::pi * (144.0 - 64.0));
  EXPECT_NEAR(volume_fraction(v_free, 8.0, 12.0, h, 0.0), 0.40, 1e-12);
  EXPECT_NEAR(volume_fraction(v_free, 8.0, 12.0, h, h * 0.2), 0.50, 1e-12);
  EXPECT_THROW(volume_fraction(v_free, 8.0, 12.0, 1.0, 1.0), InputError);
}

// Runs that all share the abscissa leave every fit undefined: refused with the reason (before,
// `fit bagnold` on three runs at one V exited 0 with a = b = null).
TEST(AnalysisFits, OneAbscissaIsRefusedWithTheReason) {
  const std::vector<double> x{5.0, 5.0, 5.0}, y{1.0, 1.2, 0.9};
  for (const auto& f : std::vector<std::function<void()>>{[&] { (void)shearcell::analysis::fit_power_law(x, y); },
                                                          [&] { (void)shearcell::analysis::fit_inverse(x, y); },
                                                          [&] { (void)shearcell::analysis::fit_transition(x, y); }}) {
    try {
      f();
      ADD_FAILURE() << "a fit on one abscissa was accepted";
    } catch (const shearcell::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("every point has x = 5; the fit needs runs at two or more different values"),
                std::string::npos)
          << e.what();
    }
  }
}

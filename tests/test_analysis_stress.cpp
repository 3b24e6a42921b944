// Stress binning (docs/analysis.md, "Conventions"): the streaming binner against the naive reference, the window
// convention, the direction of e_t, eq. (avs) and the statistics of the binned values.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "core/error.hpp"
#include "test_analysis_synthetic.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

const CellGeometry typical{8.0, 12.0, 10.54, 10.0, 0.0};

// Random records on every wall, glued or not, some outside the range and some exactly on
// window starts and sensor borders.
std::vector<Hit> messy_log(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Hit> log;
  for (int i = 0; i < n; ++i) {
    Hit h;
    h.t = -0.1 + 1.3 * u(rng);
    if (i % 17 == 0) h.t = 0.05 * (i % 23);  // window starts for dt = 0.05
    h.wall = static_cast<std::uint8_t>(i % 4);
    h.glued = h.wall == 0 && i % 3 == 0;
    const double rho = 7.5 + 5.0 * u(rng), th = 2.0 * units::pi * u(rng);
    h.x = rho * std::cos(th);
    h.z = rho * std::sin(th);
    if (i % 29 == 0) {  // a square corner
      h.x = 1.09 * (i % 11);
      h.z = 1.09 * 8;
    }
    h.y = 10.54 * u(rng);
    h.jx = u(rng) - 0.5;
    h.jy = 2.0 * u(rng) - 1.0;
    h.jz = u(rng) - 0.5;
    log.push_back(h);
  }
  return log;
}

void expect_same(const StressSeries& a, const StressSeries& b, const std::string& what) {
  ASSERT_EQ(a.n_sensors, b.n_sensors) << what;
  ASSERT_EQ(a.n_windows, b.n_windows) << what;
  EXPECT_EQ(a.total_records, b.total_records) << what;
  EXPECT_EQ(a.sensor_records, b.sensor_records) << what;
  EXPECT_DOUBLE_EQ(a.total_jn, b.total_jn) << what;
  EXPECT_DOUBLE_EQ(a.total_jt, b.total_jt) << what;
  for (std::size_t i = 0; i < a.jn.size(); ++i) {
    ASSERT_EQ(a.count[i], b.count[i]) << what << " value " << i;
    ASSERT_EQ(a.jn[i], b.jn[i]) << what << " value " << i;
    ASSERT_EQ(a.jt[i], b.jt[i]) << what << " value " << i;
  }
}

}  // namespace

TEST(AnalysisStress, StreamingBinnerMatchesNaiveReference) {
  const std::vector<Hit> log = messy_log(7, 6000);
  struct Case {
    const char* sensors;
    WallSelection wall;
  };
  const Case cases[] = {{"square:1.09", {Wall::bottom, true}}, {"square:1.09", {Wall::top, false}},
                        {"sector:7", {Wall::top, true}},       {"ring:3", {Wall::bottom, true}},
                        {"wall", {Wall::top, false}},          {"sector:5", {Wall::outer, true}},
                        {"ring:2", {Wall::inner, true}},       {"wall", {Wall::inner, true}}};
  for (const Case& c : cases) {
    const SensorLayout layout = SensorLayout::parse(c.sensors, typical, c.wall.wall);
    const StressSpec spec{c.wall, 0.0, 1.0, 0.05};
    StressBinner fast(layout, typical, spec);
    // Chunks of uneven size: streaming must not depend on the chunking.
    std::size_t i = 0, step = 1;
    while (i < log.size()) {
      const std::size_t n = std::min(step, log.size() - i);
      fast.add(std::span<const Hit>(log.data() + i, n));
      i += n;
      step = step * 3 + 1;
    }
    const StressSeries ref = reference_binning(log, layout, typical, spec);
    expect_same(fast.series(), ref, std::string(c.sensors) + " on " + to_string(c.wall.wall));
    EXPECT_GT(ref.sensor_records, 0u) << c.sensors;
  }
}

TEST(AnalysisStress, WindowsStartAtTFromAndOnlyWholeWindowsCount) {
  const SensorLayout layout = SensorLayout::whole_wall(typical, Wall::bottom);
  // [2, 2.105) with dt = 0.01: 10 whole windows, the last partial one is dropped.
  StressBinner b(layout, typical, {{Wall::bottom, true}, 2.0, 2.105, 0.01});
  EXPECT_EQ(b.grid().size(), 10);
  Hit h;
  h.wall = 1;
  h.x = 10.0;
  h.jy = 1.0;
  for (int w = 0; w <= 10; ++w) {
    h.t = b.grid().start(w);  // exactly on a window start: belongs to window w
    b.add(h);
  }
  h.t = std::nextafter(2.0, 0.0);  // before t_from
  b.add(h);
  const StressSeries& s = b.series();
  for (int w = 0; w < 10; ++w) EXPECT_EQ(s.count[s.at(0, w)], 1u) << "window " << w;
  EXPECT_EQ(s.total_records, 10u);  // t = 2.1 is in the partial window, t < 2 outside
  EXPECT_DOUBLE_EQ(s.mean_sigma_n(), 10.0 / (typical.base_area() * 0.1));
  // A range within 1e-9 of a whole number of windows keeps the last one.
  EXPECT_EQ(WindowGrid::count(10.0, 20.0, 0.01), 1000);
  EXPECT_EQ(WindowGrid::count(0.0, 0.3, 0.1), 3);
  EXPECT_THROW(WindowGrid(0.0, 1.0, 0.0), InputError);
  EXPECT_THROW(WindowGrid(0.0, 1.0, -0.1), InputError);
  EXPECT_THROW(WindowGrid(1.0, 1.0, 0.1), InputError);
  EXPECT_THROW(WindowGrid(0.0, 0.05, 0.1), InputError);
}

TEST(AnalysisStress, TangentialDirectionFollowsTheTopWall) {
  // y x r_hat at (10, 0, 0) is (0, 0, -1): the top wall (Omega > 0) moves along -z there.
  const SensorLayout layout = SensorLayout::whole_wall(typical, Wall::top);
  Hit h;
  h.wall = 0;
  h.t = 0.5;
  h.x = 10.0;
  h.jz = -2.0;  // dragged along the wall's motion
  h.jy = -1.0;
  for (double omega : {10.0, -10.0}) {
    CellGeometry cell = typical;
    cell.top_omega = omega;
    StressBinner b(layout, cell, {{Wall::top, true}, 0.0, 1.0, 1.0});
    Hit g = h;
    if (omega < 0.0) g.jz = 2.0;  // the wall now moves along +z
    b.add(g);
    EXPECT_DOUBLE_EQ(b.series().jt[0], 2.0) << "Omega_top = " << omega;
    EXPECT_DOUBLE_EQ(b.series().jn[0], 1.0);
  }
  // At (0, 0, 10): y x r_hat = (1, 0, 0).
  const ImpulseParts p = impulse_parts(true, 1.0, 0.0, 10.0, 3.0, 0.5, 0.0);
  EXPECT_DOUBLE_EQ(p.t, 3.0);
  EXPECT_DOUBLE_EQ(p.n, 0.5);
  // Side wall: the normal is radial.
  const ImpulseParts q = impulse_parts(false, 1.0, 0.0, 8.0, 0.0, 5.0, -4.0);
  EXPECT_DOUBLE_EQ(q.n, 4.0);
}

TEST(AnalysisStress, StatisticsOfPoissonImpacts) {
  // Sectors tile the wall, so the mean of sigma~ over all values is exactly 1 (eq. avs).
  const std::vector<Hit> log = synth::make_log(typical, {.rate = 40.0, .t_end = 2.0, .seed = 11});
  const SensorLayout layout = SensorLayout::sectors(32, typical, Wall::bottom);
  StressBinner b(layout, typical, {{Wall::bottom, true}, 0.0, 2.0, 0.01});
  b.add(std::span<const Hit>(log));
  const StressSeries& s = b.series();
  const StressStatistics st = compute_statistics(s);
  const std::vector<double> all = scaled_values(s, Component::normal);
  double mean = 0.0;
  for (double v : all) mean += v;
  mean /= static_cast<double>(all.size());
  EXPECT_NEAR(mean, 1.0, 1e-12);
  // Poisson: contacts per sensor-window lambda = rate A_s dt, zero fraction exp(-lambda).
  const double lambda = 40.0 * layout.area(0) * 0.01;
  EXPECT_NEAR(st.mean_contacts, lambda, 4.0 * std::sqrt(lambda / all.size()));
  EXPECT_NEAR(st.zero_fraction, std::exp(-lambda), 0.01);
  EXPECT_NEAR(st.mean_nz_n, 1.0 / (1.0 - st.zero_fraction), 1e-9);
  // width: population std / mean, zeros included, computed two ways.
  double ss = 0.0;
  for (double v : all) ss += (v - mean) * (v - mean);
  EXPECT_NEAR(st.width_n, std::sqrt(ss / all.size()) / mean, 1e-12);
  // Compound Poisson: var = lambda E[J^2] -> width^2 = E[J^2] / (lambda E[J]^2) = (1 + 1/k)/lambda.
  EXPECT_NEAR(st.width_n, std::sqrt(1.5 / lambda), 0.03 * std::sqrt(1.5 / lambda));
  EXPECT_GT(st.mean_sigma_t, 0.0);
  EXPECT_NEAR(st.mean_sigma_t / st.mean_sigma_n, 0.5, 0.01);  // the planted J_t = 0.5 J_n
  EXPECT_EQ(nonzero_scaled_values(s, Component::normal).size(), st.n_nonzero);
}

TEST(AnalysisStress, HistogramIsANormalisedPdf) {
  const std::vector<double> v{0.1, 0.2, 0.2, 0.5, 0.99, 1.0};
  const Histogram h = make_histogram(v, 4);
  EXPECT_DOUBLE_EQ(h.edges.front(), 0.0);
  EXPECT_DOUBLE_EQ(h.edges.back(), 1.0);
  EXPECT_EQ(h.total, 6u);
  EXPECT_DOUBLE_EQ(h.counts[0], 3.0);
  EXPECT_DOUBLE_EQ(h.counts[2], 1.0);  // 0.5 is on an edge: the bin starting there
  EXPECT_DOUBLE_EQ(h.counts[3], 2.0);  // the last bin is closed
  double integral = 0.0;
  for (std::size_t b = 0; b < h.density.size(); ++b) integral += h.density[b] * (h.edges[b + 1] - h.edges[b]);
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_THROW(make_histogram(v, 0), InputError);
}

// The widths table: one pass over the log, aggregated in time, against direct binning with
// StressBinner for every (m, dt); thread independence; the A_s^-1/2 law of rare impacts.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "analysis/widths_table.hpp"
#include "core/error.hpp"
#include "test_analysis_synthetic.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {
const CellGeometry typical{8.0, 12.0, 10.54, 10.0, 0.0};

WidthsTable build(const std::vector<Hit>& log, const WidthsSpec& spec, std::size_t chunk) {
  WidthsTableBuilder b(typical, spec);
  for (std::size_t i = 0; i < log.size(); i += chunk)
    b.add(std::span<const Hit>(log.data() + i, std::min(chunk, log.size() - i)));
  return b.finish();
}
}  // namespace

TEST(AnalysisWidths, TableEqualsDirectBinningForEverySectorCountAndDt) {
  const std::vector<Hit> log = synth::make_log(typical, {.rate = 30.0, .t_end = 3.0, .seed = 3});
  const double dt0 = 0.002;
  WidthsSpec spec{{Wall::bottom, true}, 0.1, 2.95, {2, 3, 7, 64, 251, 252}, {dt0, 10 * dt0, 20 * dt0, 3.3 * dt0, 6.6 * dt0}, 2};
  const WidthsTable t = build(log, spec, 4099);
  ASSERT_EQ(t.dts.size(), 5u);
  for (std::size_t j = 0; j < t.dts.size(); ++j) {
    for (std::size_t i = 0; i < t.sectors.size(); ++i) {
      const WidthsRow& r = t.row(j, i);
      const SensorLayout layout = SensorLayout::sectors(r.m, typical, Wall::bottom);
      StressBinner b(layout, typical, {{Wall::bottom, true}, 0.1, 2.95, t.dts[j]});
      b.add(std::span<const Hit>(log));
      const StressStatistics st = compute_statistics(b.series());
      const std::string what = "m = " + std::to_string(r.m) + ", dt = " + std::to_string(r.dt);
      ASSERT_EQ(r.n_windows, b.series().n_windows) << what;
      EXPECT_NEAR(r.width_n, st.width_n, 1e-9 * st.width_n) << what;
      EXPECT_NEAR(r.width_t, st.width_t, 1e-9 * st.width_t) << what;
      EXPECT_NEAR(r.mean_nz_n, st.mean_nz_n, 1e-9 * st.mean_nz_n) << what;
      EXPECT_NEAR(r.mean_nz_t, st.mean_nz_t, 1e-9 * st.mean_nz_t) << what;
      EXPECT_NEAR(r.mean_contacts, st.mean_contacts, 1e-12) << what;
      EXPECT_NEAR(r.zero_fraction, st.zero_fraction, 1e-12) << what;
      EXPECT_NEAR(r.mean_sigma_n, st.mean_sigma_n, 1e-12 * st.mean_sigma_n) << what;
      EXPECT_DOUBLE_EQ(r.area, typical.base_area() / r.m);
    }
  }
  // 10 dt0 and 20 dt0 are aggregated, 3.3 dt0 is direct, 6.6 dt0 aggregated from 3.3 dt0.
  EXPECT_FALSE(t.row(0, 0).aggregated);
  EXPECT_FALSE(t.row(1, 0).aggregated);
  EXPECT_TRUE(t.row(2, 0).aggregated);
  EXPECT_TRUE(t.row(3, 0).aggregated);
  EXPECT_TRUE(t.row(4, 0).aggregated);
}

TEST(AnalysisWidths, ResultDoesNotDependOnThreadsOrChunks) {
  const std::vector<Hit> log = synth::make_log(typical, {.rate = 20.0, .t_end = 1.0, .seed = 9});
  WidthsSpec spec{{Wall::bottom, true}, 0.0, 1.0, {}, {0.001, 0.01, 0.1}, 1};
  for (int m = 2; m <= 252; m += 5) spec.sectors.push_back(m);
  const WidthsTable a = build(log, spec, 1000000);
  spec.threads = 2;
  const WidthsTable b = build(log, spec, 777);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    EXPECT_EQ(a.rows[i].width_n, b.rows[i].width_n) << i;
    EXPECT_EQ(a.rows[i].mean_nz_n, b.rows[i].mean_nz_n) << i;
    EXPECT_EQ(a.rows[i].mean_contacts, b.rows[i].mean_contacts) << i;
  }
}

TEST(AnalysisWidths, EveryWindowKindEqualsDirectBinning) {
  // Dense enough that the windows of the three dt are of every kind the builder has: sparse
  // (<= 128 records: pairs and walks), sorted with edge positions (> 128), and streamed dense
  // sums (> window_limit, here 700); batches of 5000 records so that windows span batches.
  const std::vector<Hit> log = synth::make_log(typical, {.rate = 200.0, .t_end = 2.0, .seed = 5});
  const double dt0 = 0.0025;  // ~ 63 records per window
  WidthsSpec spec{{Wall::bottom, true}, 0.05, 1.95, {2, 3, 5, 17, 63, 64, 100, 127, 200, 251, 252},
                  {dt0, 4 * dt0, 12 * dt0}, 2};
  spec.batch_records = 5000;
  spec.window_limit = 700;
  const WidthsTable t = build(log, spec, 3001);
  ASSERT_EQ(t.dts.size(), 3u);
  for (std::size_t j = 0; j < t.dts.size(); ++j)
    for (std::size_t i = 0; i < t.sectors.size(); ++i) {
      const WidthsRow& r = t.row(j, i);
      const SensorLayout layout = SensorLayout::sectors(r.m, typical, Wall::bottom);
      StressBinner b(layout, typical, {{Wall::bottom, true}, 0.05, 1.95, t.dts[j]});
      b.add(std::span<const Hit>(log));
      const StressStatistics st = compute_statistics(b.series());
      const std::string what = "m = " + std::to_string(r.m) + ", dt = " + std::to_string(r.dt);
      ASSERT_EQ(r.n_windows, b.series().n_windows) << what;
      EXPECT_NEAR(r.width_n, st.width_n, 1e-9 * st.width_n) << what;
      EXPECT_NEAR(r.width_t, st.width_t, 1e-9 * st.width_t) << what;
      EXPECT_NEAR(r.mean_nz_n, st.mean_nz_n, 1e-9 * st.mean_nz_n) << what;
      EXPECT_NEAR(r.mean_nz_t, st.mean_nz_t, 1e-9 * std::abs(st.mean_nz_t)) << what;
      EXPECT_NEAR(r.mean_contacts, st.mean_contacts, 1e-12) << what;
      EXPECT_NEAR(r.zero_fraction, st.zero_fraction, 1e-12) << what;
    }
  // The same with the default batch and window limit: equal to rounding.
  spec.batch_records = 0;
  spec.window_limit = 0;
  const WidthsTable d = build(log, spec, 1 << 20);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_NEAR(d.rows[i].width_n, t.rows[i].width_n, 1e-12 * t.rows[i].width_n) << i;
    EXPECT_EQ(d.rows[i].zero_fraction, t.rows[i].zero_fraction) << i;
  }
}

TEST(AnalysisWidths, PointsOnSectorEdgesAreBinnedLikeTheSectorLayout) {
  // Contacts placed exactly on (and one ulp beside) the sector edges of several m, many per
  // window, so the sparse pairs, the walks and the edge positions all meet them.
  std::vector<Hit> log;
  double t = 0.0;
  std::uint64_t k = 0;
  for (int rep = 0; rep < 400; ++rep)
    for (int m : {3, 4, 6, 11, 12, 15, 60}) {
      const AngularGrid gm(m);
      for (int e = 0; e <= m; ++e)
        for (int s = -1; s <= 1; ++s) {
          // edge(m) may round below 2 pi: theta in [edge(m), 2 pi) is in the last sector.
          double th = e == m ? std::nextafter(two_pi, 0.0) : gm.edge(e);
          if (s < 0) th = std::nextafter(th, -1.0);
          if (s > 0) th = std::nextafter(th, 10.0);
          if (!(th >= 0.0) || !(th < two_pi)) continue;
          const double rho = 10.0;
          Hit h;
          h.t = t;
          t += 1e-5;
          h.wall = 1;
          h.x = rho * std::cos(th);
          h.z = rho * std::sin(th);
          h.jy = 1.0 + 0.001 * static_cast<double>(k++ % 17);
          h.jx = 0.1;
          log.push_back(h);
        }
    }
  // Just below theta = 2 pi (atan2 of a tiny negative z): the last sector; and on theta = 0.
  for (int rep = 0; rep < 400; ++rep)
    for (const double z : {-1e-300, -1e-15, -1e-14, 0.0, 1e-300}) {
      Hit h;
      h.t = t;
      t += 1e-5;
      h.wall = 1;
      h.x = 10.0;
      h.z = z;
      h.jy = 1.0 + 0.01 * (rep % 7);
      log.push_back(h);
    }
  ASSERT_EQ(angle_of(10.0, -1e-300), std::nextafter(two_pi, 0.0));
  std::sort(log.begin(), log.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
  const double t_end = t;
  WidthsSpec spec{{Wall::bottom, true}, 0.0, t_end, {3, 4, 6, 11, 12, 15, 60, 61, 252}, {0.0005, 0.005, 0.05}, 1};
  const WidthsTable w = build(log, spec, 1 << 20);
  for (std::size_t j = 0; j < w.dts.size(); ++j)
    for (std::size_t i = 0; i < w.sectors.size(); ++i) {
      const WidthsRow& r = w.row(j, i);
      const SensorLayout layout = SensorLayout::sectors(r.m, typical, Wall::bottom);
      StressBinner b(layout, typical, {{Wall::bottom, true}, 0.0, t_end, w.dts[j]});
      b.add(std::span<const Hit>(log));
      const StressStatistics st = compute_statistics(b.series());
      const std::string what = "m = " + std::to_string(r.m) + ", dt = " + std::to_string(r.dt);
      EXPECT_NEAR(r.width_n, st.width_n, 1e-9 * st.width_n) << what;
      EXPECT_NEAR(r.zero_fraction, st.zero_fraction, 1e-12) << what;
    }
}

TEST(AnalysisWidths, RareImpactsGiveTheInverseSquareRootLaw) {
  // With few contacts per sensor-window, width^2 = (1 + 1/k) / lambda and lambda ~ A_s: slope -1/2.
  const std::vector<Hit> log = synth::make_log(typical, {.rate = 10.0, .t_end = 20.0, .seed = 21});
  WidthsSpec spec{{Wall::bottom, true}, 0.0, 20.0, {16, 32, 64, 128, 252}, {0.0005}, 0};
  const WidthsTable t = build(log, spec, 100000);
  for (std::size_t i = 1; i + 1 < t.sectors.size(); ++i) EXPECT_NEAR(t.row(0, i).slope, -0.5, 0.06) << t.sectors[i];
  const Collapse c = t.collapse();
  EXPECT_EQ(c.x.size(), t.rows.size());
  for (double s : c.bin_slope) EXPECT_NEAR(s, -0.5, 0.1);
}

TEST(AnalysisWidths, OutOfOrderLogAndBadSpecsAreInputErrors) {
  std::vector<Hit> log = synth::make_log(typical, {.rate = 10.0, .t_end = 1.0, .seed = 2});
  std::swap(log[10], log[200]);
  WidthsSpec spec{{Wall::bottom, true}, 0.0, 1.0, {4}, {0.01}, 1};
  EXPECT_THROW(build(log, spec, 100000), InputError);
  spec.dts = {0.0};
  EXPECT_THROW(WidthsTableBuilder(typical, spec), InputError);
  spec.dts = {2.0};
  EXPECT_THROW(WidthsTableBuilder(typical, spec), InputError);
  spec.dts = {0.01};
  spec.sectors = {};
  EXPECT_THROW(WidthsTableBuilder(typical, spec), InputError);
}

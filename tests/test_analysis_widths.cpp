// The widths table: one pass over the log, aggregated in time, against direct binning with
// StressBinner for every (m, dt); thread independence; the A_s^-1/2 law of rare impacts.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "analysis/widths_table.hpp"
#include "engine/core/error.hpp"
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

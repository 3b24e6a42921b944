// Analysis throughput on synthetic wall logs (Poisson impacts on the bottom wall of the typical
// cell). Goals (task brief): stress binning >= 2e7 records/s; the full widths table (m = 2..252,
// dt = T_w/100, T_w/10, T_w, 10 T_w, 20 T_w) on a 10^7-record log in <= 10 s. Measured numbers:
// docs/analysis-methods.md, "Performance".
#include <benchmark/benchmark.h>

#include "analysis/stress_binner.hpp"
#include "analysis/widths_table.hpp"
#include "tests/test_analysis_synthetic.hpp"

using namespace shearcell::analysis;

namespace {

const CellGeometry typical{8.0, 12.0, 10.54, 10.0, 0.0};
const double t_w = 2.0 * shearcell::units::pi / 230.0;

// 10^7 records over 100 s: ~27 records per T_w/100 window on the whole wall.
const std::vector<Hit>& big_log() {
  static const std::vector<Hit> log = synth::make_log(typical, {.rate = 1e7 / (100.0 * typical.base_area()), .t_end = 100.0, .seed = 42});
  return log;
}

void BM_StressBinning(benchmark::State& state, const char* sensors) {
  const std::vector<Hit>& log = big_log();
  const SensorLayout layout = SensorLayout::parse(sensors, typical, Wall::bottom);
  for (auto _ : state) {
    StressBinner b(layout, typical, {{Wall::bottom, true}, 0.0, 100.0, t_w / 10.0});
    b.add(std::span<const Hit>(log));
    benchmark::DoNotOptimize(b.series().total_jn);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(log.size()));
}
BENCHMARK_CAPTURE(BM_StressBinning, square, "square:1.09")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StressBinning, sector252, "sector:252")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StressBinning, wall, "wall")->Unit(benchmark::kMillisecond);

void BM_WidthsTable(benchmark::State& state) {
  const std::vector<Hit>& log = big_log();
  WidthsSpec spec{{Wall::bottom, true}, 0.0, 100.0, {}, {t_w / 100, t_w / 10, t_w, 10 * t_w, 20 * t_w}, static_cast<int>(state.range(0))};
  for (int m = 2; m <= 252; ++m) spec.sectors.push_back(m);
  for (auto _ : state) {
    WidthsTableBuilder b(typical, spec);
    b.add(std::span<const Hit>(log));
    const WidthsTable t = b.finish();
    benchmark::DoNotOptimize(t.rows.front().width_n);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(log.size()));
}
BENCHMARK(BM_WidthsTable)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();

// The fast stress binning against the naive reference on a real run's wall log, for every
// sensor layout and every wall (glued impulses included and excluded).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "analysis/sensor_layout.hpp"
#include "analysis/wall_selection.hpp"
#include "analysis/stress_binner.hpp"
#include "checkpoints/run_file.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;
using namespace shearcell;
using namespace shearcell::analysis;

TEST(AnalysisRealLog, FastBinningEqualsTheNaiveReferenceForEveryLayout) {
  const fs::path dir = fs::temp_directory_path() / ("shearcell-real-log-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "empty.ini") << "";
  const auto r = shearcell::testing::run_command(shearcell::testing::shearcell_bin() + " run " + (dir / "empty.ini").string() +
                                      " --set run.duration=0.25 --set top.glued=100 --set bottom.mode=oscillating"
                                      " --set bottom.omega=-3 --set run.seed=4 --out " + (dir / "run").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const RunFileReader reader(dir / "run" / "run.h5");
  const RunHeader& h = reader.header();
  const WallColumns cols = reader.read_walls(0, reader.wall_count());
  std::vector<Hit> log(cols.size());
  std::size_t glued = 0;
  for (std::size_t i = 0; i < cols.size(); ++i) {
    log[i] = Hit{cols.t[i], cols.wall[i], cols.glued[i], cols.x[i], cols.y[i], cols.z[i], cols.jx[i], cols.jy[i], cols.jz[i]};
    glued += cols.glued[i];
  }
  ASSERT_GT(glued, 100u);
  const CellGeometry cell{h.r_inner, h.r_outer, h.height, h.top_omega, h.bottom_omega};
  const double tw = h.wall_period;
  struct Case {
    std::string sensors;
    Wall wall;
    bool glued;
  };
  std::vector<Case> cases;
  for (const std::string s : {"square:1.09", "square:2", "sector:2", "sector:11", "sector:252", "ring:1", "ring:4", "wall"}) {
    cases.push_back({s, Wall::top, true});
    cases.push_back({s, Wall::top, false});
    cases.push_back({s, Wall::bottom, true});
  }
  for (const std::string s : {"sector:7", "ring:3", "wall"}) {
    cases.push_back({s, Wall::inner, true});
    cases.push_back({s, Wall::outer, true});
  }
  for (const Case& c : cases) {
    const SensorLayout layout = SensorLayout::parse(c.sensors, cell, c.wall);
    for (double dt : {tw / 10, tw, 0.05}) {
      const StressSpec spec{{c.wall, c.glued}, 0.01, 0.24, dt};
      StressBinner fast(layout, cell, spec);
      fast.add(std::span<const Hit>(log));
      const StressSeries ref = reference_binning(log, layout, cell, spec);
      const StressSeries& got = fast.series();
      const std::string what = c.sensors + " on wall " + std::to_string(static_cast<int>(c.wall)) +
                               (c.glued ? "" : " without glued") + ", dt " + std::to_string(dt);
      ASSERT_EQ(got.n_sensors, ref.n_sensors) << what;
      ASSERT_EQ(got.n_windows, ref.n_windows) << what;
      EXPECT_EQ(got.sensor_records, ref.sensor_records) << what;
      EXPECT_GT(ref.sensor_records, 0u) << what;
      for (std::size_t i = 0; i < ref.jn.size(); ++i) {
        ASSERT_EQ(got.count[i], ref.count[i]) << what << " value " << i;
        ASSERT_EQ(got.jn[i], ref.jn[i]) << what << " value " << i;
        ASSERT_EQ(got.jt[i], ref.jt[i]) << what << " value " << i;
      }
    }
  }
  fs::remove_all(dir);
}

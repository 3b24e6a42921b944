// The inelastic-collapse guard (docs/model.md "Stability", docs/walls.md): a run that collapses stops
// with one line naming the particle and exit status 3 instead of hanging; the TC model (run.tc)
// removes that collapse and the same run goes on.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

// The typical cell with 100 glued particles and very inelastic, very rough side walls: a free
// particle wedged between a side wall and a glued sphere riding along it is plowed forward in a
// two-contact cycle of vanishing gap (docs/walls.md), within ~1e5 events of the start.
const std::string kCollapsing =
    " --set top.glued=100 --set side.epsilon=0.1 --set side.mu=0.9 --set run.checkpoint_wall=0"
    " --set output.log_walls=none";

TEST(CollapseGuard, ACollapsingRunStopsWithOneLineAndStatusThree) {
  const fs::path out = testing::scratch_path("collapse", "without-tc");
  const auto r = run_command(shearcell_bin() + " run " + testing::empty_config_file("collapse") + kCollapsing +
                             " --set run.duration=0.05 --out " + out.string());
  EXPECT_EQ(r.status, 3) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find("inelastic collapse: particle "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at ever shorter intervals"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run.tc"), std::string::npos) << "the message names the remedy: " << r.output;
  // What was written stays a valid run at its last checkpoint (here the start).
  const RunFileReader reader(out / "run.h5");
  EXPECT_EQ(reader.header().t_end, 0.0);
  EXPECT_EQ(load_engine_state(CheckpointStore(out).load_newest_valid().data).time, 0.0);
}

TEST(CollapseGuard, TheTcModelLetsTheSameRunGoOn) {
  const fs::path out = testing::scratch_path("collapse", "with-tc");
  const auto r = run_command(shearcell_bin() + " run " + testing::empty_config_file("collapse") + kCollapsing +
                             " --set run.tc=1e-6 --set run.duration=0.02 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const EngineState s = load_engine_state(CheckpointStore(out).load_newest_valid().data);
  EXPECT_EQ(s.time, 0.02);
  EXPECT_GT(s.totals.glued_collisions, 0u);
}

// The other guard, the event rate: a small cell with glued particles (500 spheres between R = 3
// and 6, 30 glued) compressed from nu = 0.40 to 0.53 starts nearly jammed, and its dissipative
// collisions pile up without a single particle's intervals shrinking 1e5 times in a row: ~2e7
// events within 2e-6 s, then more than 2^20 events within 1e-9 s. One line, status 3, naming the
// remedy; the state written before stays the run's last checkpoint.
TEST(CollapseGuard, AnExplodingEventRateStopsTheRunWithOneLineNamingTheRemedy) {
  const std::string empty = testing::empty_config_file("collapse-rate");
  const std::string cell =
      " --set particles.n=500 --set cell.r_inner=3 --set cell.r_outer=6 --set top.glued=30"
      " --set output.log_walls=none --set run.checkpoint_wall=0";
  const fs::path source = testing::scratch_path("collapse", "rate-source");
  const fs::path out = testing::scratch_path("collapse", "rate");
  auto r = run_command(shearcell_bin() + " run " + empty + cell + " --set run.duration=0.002 --out " + source.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " run " + empty + cell + " --set cell.nu=0.53 --set init.from=" + source.string() +
                  " --set run.duration=0.01 --out " + out.string());
  EXPECT_EQ(r.status, 3) << r.output;
  // The nearly jammed start's warning, then the guard's line; on a machine slow enough for the
  // crawl check's 2 s window before the collapse, the crawl warning (after the start line) too,
  // and a status line after 30 s (docs/run-status.md).
  std::string lines_but_crawl;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);)
    if (!line.starts_with("shearcell: start (") && !line.starts_with("shearcell: t = ") &&
        line.find("warning: the run crawls: ") == std::string::npos)
      lines_but_crawl += line + "\n";
  EXPECT_EQ(std::count(lines_but_crawl.begin(), lines_but_crawl.end(), '\n'), 2) << r.output;
  EXPECT_NE(r.output.find("warning: the initial state from init.from"), std::string::npos) << r.output;
  const auto guard = r.output.find("inelastic collapse: ");
  ASSERT_NE(guard, std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" events within ", guard), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("enable the TC model (run.tc", guard), std::string::npos) << r.output;
  EXPECT_EQ(load_engine_state(CheckpointStore(out).load_newest_valid().data).time, 0.0);
}

// Which scenes can collapse at all (Scene::dissipates: the rate guard's remedy and the CLI's
// nearly-jammed warning ask it): any contact with epsilon < 1 or mu > 0 makes a scene lose energy,
// every wall of the Couette cell counted and none in the periodic box.
TEST(CollapseGuard, ASceneDissipatesExactlyWhenOneOfItsContactsLosesEnergy) {
  const std::vector<double> d(100, 1.0);
  const auto scene = [&](std::vector<std::string> keys) { return make_scene(parse_config_text("", keys), d); };
  const std::vector<std::string> elastic_particles{"particles.epsilon=1", "particles.mu=0"};
  std::vector<std::string> all = elastic_particles;
  for (const char* wall : {"top", "bottom", "inner", "outer"}) {
    all.push_back(std::string(wall) + ".epsilon=1");
    all.push_back(std::string(wall) + ".mu=0");
  }
  EXPECT_TRUE(scene({}).dissipates());
  EXPECT_FALSE(scene(all).dissipates());
  // Each contact alone: one lossy law in an otherwise elastic, smooth cell.
  for (const char* law : {"particles", "top", "bottom", "inner", "outer"})
    for (const char* loss : {".epsilon=0.9", ".mu=0.1"}) {
      std::vector<std::string> keys = all;
      keys.push_back(std::string(law) + loss);
      EXPECT_TRUE(scene(keys).dissipates()) << law << loss;
    }
  // The periodic box has no walls: its wall laws (lossy by default) do not count.
  std::vector<std::string> box = elastic_particles;
  box.push_back("cell.geometry=periodic");
  box.push_back("particles.n=100");
  EXPECT_FALSE(scene(box).dissipates());
  box.push_back("particles.mu=0.1");
  EXPECT_TRUE(scene(box).dissipates());
}

}  // namespace
}  // namespace shearcell

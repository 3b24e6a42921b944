// What a run says while it runs (docs/run-status.md): the start line, a
// status line every output.status_wall s on stderr and in DIR/run.log (appended by a resume), the
// end summary, `shearcell watch` on a finished and on a live run, the crawl warning, and the
// refusal of a run of one particle.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "checkpoints/run_file.hpp"
#include "engine/app/run_status.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int occurrences(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}

// A small cell (500 spheres between R_i = 3 and R_o = 6 at nu = 0.4, 2.3e4 collisions per simulated
// second): 10 s of it take 0.4-0.8 s of wall-clock time.
const std::string kSmall =
    " --set particles.n=500 --set cell.r_inner=3 --set cell.r_outer=6 --set run.checkpoint_wall=0";

std::string run_cmd(const fs::path& out, const std::string& extra) {
  return shearcell_bin() + " run " + testing::empty_config_file("status") + kSmall + extra + " --out " + out.string();
}

void expect_status_fields(const std::string& text) {
  EXPECT_NE(text.find("shearcell: t = "), std::string::npos) << text;
  EXPECT_NE(text.find(" events/s, ETA "), std::string::npos) << text;
  EXPECT_NE(text.find(", E* = "), std::string::npos) << text;
  EXPECT_NE(text.find(", sigma_n top "), std::string::npos) << text;
  EXPECT_NE(text.find(" MB"), std::string::npos) << text;
}

TEST(Status, LinesGoToStderrAndRunLogAndAResumeAppends) {
  const fs::path out = testing::scratch_path("status", "lines");
  auto r = run_command(run_cmd(out, " --set run.duration=10 --set output.status_wall=0.05"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("shearcell: start (run) shearcell "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("N = 500, couette R_i = 3, R_o = 6"), std::string::npos) << r.output;
  expect_status_fields(r.output);
  EXPECT_NE(r.output.find("shearcell: end at t = 10 s: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" collisions, wall "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" s, CPU "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" MB written (run.h5 "), std::string::npos) << r.output;
  {  // the peak resident memory: more than the particles' 400 B each, less than 2 GB for 500 of them
    const auto at = r.output.find("), peak memory ");
    ASSERT_NE(at, std::string::npos) << r.output;
    const double mb = std::stod(r.output.substr(at + 15));
    EXPECT_GT(mb, 500 * 400e-6) << r.output;
    EXPECT_LT(mb, 2000.0) << r.output;
  }
  EXPECT_EQ(r.output.find("crawls"), std::string::npos) << "a normal run does not crawl: " << r.output;
  const std::string log1 = read_text(out / "run.log");
  EXPECT_EQ(occurrences(log1, "shearcell: start (run)"), 1) << log1;
  expect_status_fields(log1);
  EXPECT_EQ(occurrences(log1, "shearcell: end at t = 10 s"), 1) << log1;
  EXPECT_GE(occurrences(log1, "shearcell: t = "), 2) << log1;
  EXPECT_EQ(log1.find("crawls"), std::string::npos) << log1;
  // Every run.log line starts with its UTC time.
  std::istringstream in(log1);
  for (std::string line; std::getline(in, line);) EXPECT_TRUE(line.starts_with("20")) << line;

  r = run_command(shearcell_bin() + " resume " + out.string() + " --until 11");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string log2 = read_text(out / "run.log");
  ASSERT_GT(log2.size(), log1.size());
  EXPECT_EQ(log2.substr(0, log1.size()), log1) << "a resume appends to run.log";
  EXPECT_EQ(occurrences(log2, "shearcell: start (resume)"), 1) << log2;
  EXPECT_NE(log2.find("t = 10 -> 11 s"), std::string::npos) << log2;
  EXPECT_EQ(occurrences(log2, "shearcell: end at t = 11 s"), 1) << log2;
}

// Status lines every 10 ms (the event loop interrupted ~100 times a second) leave the trajectory
// as it is: the same series and wall log bit for bit.
TEST(Status, ObservingDoesNotChangeTheTrajectory) {
  const fs::path a = testing::scratch_path("status", "observed");
  const fs::path b = testing::scratch_path("status", "unobserved");
  ASSERT_EQ(run_command(run_cmd(a, " --set run.duration=4 --set output.status_wall=0.01")).status, 0);
  ASSERT_EQ(run_command(run_cmd(b, " --set run.duration=4")).status, 0);
  const RunFileReader ra(a / "run.h5"), rb(b / "run.h5");
  EXPECT_EQ(ra.series(), rb.series());
  ASSERT_EQ(ra.wall_count(), rb.wall_count());
  const WallColumns wa = ra.read_walls(), wb = rb.read_walls();
  EXPECT_TRUE(wa.t == wb.t && wa.jy == wb.jy);
}

// A run shorter than one status interval says nothing on stderr (an error stays one line); its
// run.log still has the start and the end.
TEST(Status, AShortRunIsQuietOnStderrAndLoggedInRunLog) {
  const fs::path out = testing::scratch_path("status", "quiet");
  const auto r = run_command(run_cmd(out, " --set run.duration=0.01"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, "");
  const std::string log = read_text(out / "run.log");
  EXPECT_EQ(occurrences(log, "shearcell: start (run)"), 1) << log;
  EXPECT_EQ(occurrences(log, "shearcell: end at t = 0.01 s"), 1) << log;
}

TEST(Status, WatchAFinishedRunPrintsOneLineAndEnds) {
  const fs::path out = testing::scratch_path("status", "watch-done");
  ASSERT_EQ(run_command(run_cmd(out, " --set run.duration=0.02")).status, 0);
  const auto r = run_command(shearcell_bin() + " watch " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("not running: committed t = 0.02 s, series t = 0.0191"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("last status: end at t = 0.02 s"), std::string::npos) << r.output;
  const auto bad = run_command(shearcell_bin() + " watch " + (out / "missing").string());
  EXPECT_EQ(bad.status, 4) << bad.output;
  EXPECT_EQ(lines(bad.output), 1) << bad.output;
}

// Started in the background: watch follows it while it runs (a line per refresh) and ends with it;
// the run is undisturbed.
TEST(Status, WatchFollowsALiveRunUntilItEnds) {
  const fs::path out = testing::scratch_path("status", "watch-live");
  const fs::path run_out = testing::scratch_path("status", "watch-live.out");
  std::ostringstream cmd;
  cmd << "(" << run_cmd(out, " --set run.duration=15 --set run.checkpoint_wall=0.2") << " > " << run_out.string()
      << " 2>&1; echo $? >> " << run_out.string() << ") & while [ ! -e " << (out / "run.h5").string()
      << " ]; do sleep 0.02; done; " << shearcell_bin() << " watch " << out.string() << " --interval 0.2; wait";
  const auto r = run_command(cmd.str());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GE(occurrences(r.output, "running (pid "), 2) << r.output;
  EXPECT_EQ(occurrences(r.output, "not running: committed t = 15 s"), 1) << r.output;
  EXPECT_EQ(lines(r.output), occurrences(r.output, "running")) << "one line per refresh: " << r.output;
  const std::string run_text = read_text(run_out);
  EXPECT_EQ(run_text, "0\n") << "the run itself is undisturbed: " << run_text;
}

// The crawl criterion: the Enskog rate at the typical cell's nu and speed.
TEST(Status, PredictedCollisionRate) {
  // 24 nu g0 V / sqrt(pi), g0 = (1 - nu/2) / (1 - nu)^3.
  EXPECT_NEAR(RunStatus::predicted_collision_rate(0.4, 120.0), 24 * 0.4 * (0.8 / 0.216) * 120 / 1.7724538509, 1e-6);
  EXPECT_EQ(RunStatus::predicted_collision_rate(0.4, 0.0), 0.0);
}

// 300 spheres at nu = 0.53 under a bottom oscillating by 0.2 <d> at 230 rad/s: a nearly jammed
// start (packed in ~4 s) whose clusters collide ~1e10 times per particle and simulated second,
// ~5e6 times the Enskog rate. Stopped by SIGINT after 12 s (the warning comes ~2 s into the run).
const std::string kCrawling =
    " --set particles.n=300 --set cell.r_inner=3 --set cell.r_outer=5 --set cell.nu=0.53"
    " --set bottom.mode=oscillating --set bottom.amplitude=0.2 --set output.log_walls=none"
    " --set run.checkpoint_wall=0 --set run.duration=0.3";

TEST(Status, ACrawlingRunSaysSoInOneLineWithCauseAndRemedy) {
  const fs::path out = testing::scratch_path("status", "crawl");
  const auto r = run_command("timeout -s INT 12 " + shearcell_bin() + " run " + testing::empty_config_file("status") +
                             kCrawling + " --out " + out.string());
  EXPECT_EQ(occurrences(r.output, "warning: the run crawls: "), 1) << r.output;
  EXPECT_NE(r.output.find("most collisions: particle "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("contacts "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("% pair, "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the remedy: the TC model, run.tc"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" away at this pace"), std::string::npos) << r.output;
  // It collapses about 4e6 events in (exit 3) unless the signal comes first (exit 124 of timeout).
  EXPECT_TRUE(r.status == 3 || r.status == 124) << r.status << " " << r.output;
  EXPECT_EQ(occurrences(read_text(out / "run.log"), "warning: the run crawls: "), 1);
}

TEST(Status, ASingleParticleRunIsRefused) {
  const fs::path out = testing::scratch_path("status", "one");
  const auto r = run_command(run_cmd(out, " --set particles.n=1"));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("particles.n = 1: a run needs >= 2 particles"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "run.h5"));
}

}  // namespace
}  // namespace shearcell

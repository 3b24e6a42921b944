// Exact restart (docs/checkpoints.md): a run stopped and resumed, or killed with SIGKILL at random moments
// and resumed, writes the same wall log and reaches the same final state, bit for bit, as one
// that ran straight through; observing never changes the trajectory; damaged checkpoints and
// files from the future are handled.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/run_compare.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

// A short typical-cell run with every observer on, checkpoints every 0.05 s.
const std::string kSettings =
    " --set run.seed=5 --set run.duration=0.4 --set run.checkpoint_every=0.05 --set run.checkpoint_wall=0"
    " --set output.profile_window=0.1 --set output.profile_dt=0.01 --set output.snapshot_dt=0.1";

fs::path scratch(const std::string& name) { return testing::scratch_path("restart", name); }

std::string empty_config() { return testing::empty_config_file("restart"); }

using testing::expect_same_log;

EngineState final_state(const fs::path& dir) {
  return load_engine_state(CheckpointStore(dir).load_newest_valid().data);
}

// Every total of the reproducible trajectory; totals.stale_events (predictions found stale when
// they reached the queue's top) is a queue artefact, exempt: a resumed queue is built afresh.
void expect_same_totals(const Totals& a, const Totals& b) {
  ASSERT_EQ(a.events, b.events);
  EXPECT_EQ(a.pair_collisions, b.pair_collisions);
  EXPECT_EQ(a.wall_collisions, b.wall_collisions);
  EXPECT_EQ(a.glued_collisions, b.glued_collisions);
  EXPECT_EQ(a.cell_crossings, b.cell_crossings);
  EXPECT_EQ(a.work, b.work);
  EXPECT_EQ(a.work_glued, b.work_glued);
  EXPECT_EQ(a.dissipated_wall, b.dissipated_wall);
  EXPECT_EQ(a.dissipated_glued, b.dissipated_glued);
  EXPECT_EQ(a.dissipated_pp, b.dissipated_pp);
  EXPECT_EQ(a.torque, b.torque);
  EXPECT_EQ(a.torque_glued, b.torque_glued);
  EXPECT_EQ(a.virial, b.virial);
  EXPECT_EQ(a.ke_integral, b.ke_integral);
  EXPECT_EQ(a.measure_from, b.measure_from);
}

void expect_same_state(const EngineState& a, const EngineState& b) {
  ASSERT_EQ(a.time, b.time);
  expect_same_totals(a.totals, b.totals);
  ASSERT_EQ(a.particles.size(), b.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    ASSERT_EQ(a.particles[i].r, b.particles[i].r) << i;
    ASSERT_EQ(a.particles[i].v, b.particles[i].v) << i;
    ASSERT_EQ(a.particles[i].w, b.particles[i].w) << i;
    ASSERT_EQ(a.particles[i].t, b.particles[i].t) << i;
  }
}

class Restart : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    straight_ = new fs::path(scratch("straight"));
    const auto start = std::chrono::steady_clock::now();
    const auto r = run_command(shearcell_bin() + " run " + empty_config() + kSettings + " --out " + straight_->string());
    straight_ms_ = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count());
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete straight_; }
  static fs::path* straight_;
  static int straight_ms_;  // wall-clock duration of the straight run on this machine
};
fs::path* Restart::straight_ = nullptr;
int Restart::straight_ms_ = 0;

TEST_F(Restart, StopAndResumeAtSeveralPointsIsBitIdentical) {
  const fs::path dir = scratch("stepwise");
  auto r = run_command(shearcell_bin() + " run " + empty_config() + kSettings + " --until 0.07 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* until : {"0.13", "0.2101", "0.33"}) {
    r = run_command(shearcell_bin() + " resume " + dir.string() + " --until " + until);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  r = run_command(shearcell_bin() + " resume " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  expect_same_log(*straight_, dir);
  expect_same_state(final_state(*straight_), final_state(dir));
}

// kill -9 at random moments (fixed seed), then resume until done: nothing is lost but the work
// since the last checkpoint, and the result is the straight run's.
TEST(WallClockCheckpoints, NeverChangeTheRun) {
  // Checkpoints every 50 ms of wall-clock time (and none by simulated time), at whatever events the
  // clock falls on, against none: the same wall log and final state.
  const std::string settings = " --set run.seed=9 --set run.duration=1.5 --set run.checkpoint_every=0"
                               " --set run.checkpoint_keep=1000 --set output.log_walls=bottom";
  const fs::path plain = scratch("wall-clock-off"), ticking = scratch("wall-clock-on");
  auto r = run_command(shearcell_bin() + " run " + empty_config() + settings + " --set run.checkpoint_wall=0 --out " +
                       plain.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " run " + empty_config() + settings + " --set run.checkpoint_wall=0.05 --out " +
                  ticking.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(CheckpointStore(plain, 1000).list().size(), 2u) << "the start and the end";
  EXPECT_GE(CheckpointStore(ticking, 1000).list().size(), 3u) << "and wall-clock ones";
  expect_same_log(plain, ticking);
  expect_same_state(final_state(plain), final_state(ticking));
}

TEST_F(Restart, SigkillAtRandomMomentsThenResumeIsBitIdentical) {
  std::mt19937_64 rng(20261213);
  // Kill moments within half the straight run's duration here, so most attempts are killed on a
  // fast machine as on a slow one (the straight run may have been timed under other load).
  std::uniform_int_distribution<int> delay_ms(10, std::max(20, straight_ms_ / 2));
  const int trials = 10;
  int total_kills = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const fs::path dir = scratch("killed-" + std::to_string(trial));
    int kills = 0;
    for (int attempt = 0; attempt < 50; ++attempt) {
      // A new run unless the directory holds one, as `run` decides: a run file, or checkpoints (a
      // run killed between its first checkpoint and its run file's rename is resumed from them).
      const bool fresh = !fs::exists(dir / "run.h5") && CheckpointStore(dir, 1).list().empty();
      const std::string cmd = fresh ? shearcell_bin() + " run " + empty_config() + kSettings + " --out " + dir.string()
                                    : shearcell_bin() + " resume " + dir.string();
      const pid_t pid = ::fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>" + (dir.string() + ".stderr")).c_str(),
                static_cast<char*>(nullptr));
        ::_exit(127);
      }
      const int wait_ms = attempt < 2 ? delay_ms(rng) : 1000000;  // at most two kills per trial
      int status = 0;
      bool exited = false;
      for (int waited = 0; waited < wait_ms; waited += 5) {
        if (::waitpid(pid, &status, WNOHANG) == pid) {
          exited = true;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      if (!exited) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        ++kills;
        continue;
      }
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
          << "trial " << trial << " attempt " << attempt << " (" << cmd << "): status " << status << ", stderr: "
          << [&] {
               std::ifstream in(dir.string() + ".stderr");
               return std::string(std::istreambuf_iterator<char>(in), {});
             }();
      break;
    }
    total_kills += kills;
    SCOPED_TRACE("trial " + std::to_string(trial) + " with " + std::to_string(kills) + " kills");
    expect_same_log(*straight_, dir);
    expect_same_state(final_state(*straight_), final_state(dir));
  }
  // The trials must really have been interrupted, or they test nothing.
  EXPECT_GE(total_kills, trials / 2) << "too few runs were killed before they finished";
}

TEST_F(Restart, SigtermCheckpointsAndExitsWithTheRequeueStatus) {
  const fs::path dir = scratch("term");
  const std::string cmd = shearcell_bin() + " run " + empty_config() + kSettings + " --set run.duration=50 --out " + dir.string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  while (!fs::exists(dir / "run.h5")) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 75);
  const EngineState s = final_state(dir);
  EXPECT_GT(s.time, 0.0);
  EXPECT_EQ(RunFileReader(dir / "run.h5").header().t_end, s.time);
}

TEST_F(Restart, DamagedNewestCheckpointFallsBackToThePreviousOne) {
  const fs::path dir = scratch("damaged");
  auto r = run_command(shearcell_bin() + " run " + empty_config() + kSettings + " --until 0.2 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto list = CheckpointStore(dir).list();
  ASSERT_GE(list.size(), 2u);
  // Truncate the newest checkpoint to half its size.
  const auto size = fs::file_size(list[0].path);
  fs::resize_file(list[0].path, size / 2);
  r = run_command(shearcell_bin() + " resume " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("skipped checkpoint"), std::string::npos) << r.output;
  expect_same_log(*straight_, dir);
  expect_same_state(final_state(*straight_), final_state(dir));
}

TEST_F(Restart, NoCheckpointLeftIsRefusedAndFromStartRunsTheStoredConfigurationAgain) {
  const fs::path dir = scratch("no-checkpoints");
  auto r = run_command(shearcell_bin() + " run " + empty_config() + kSettings + " --until 0.12 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& e : CheckpointStore(dir).list()) fs::resize_file(e.path, 100);  // every one damaged
  // Starting again would cut the whole run file: only when asked.
  r = run_command(shearcell_bin() + " resume " + dir.string());
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_NE(r.output.find("--from-start"), std::string::npos) << r.output;
  r = run_command(shearcell_bin() + " resume " + dir.string() + " --from-start");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("starting the run again from t = 0"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "run.h5.aside-1"));
  expect_same_log(*straight_, dir);
  expect_same_state(final_state(*straight_), final_state(dir));
}

TEST_F(Restart, RunFileFromTheFutureIsRefused) {
  const fs::path dir = scratch("future");
  fs::create_directories(dir);
  fs::copy_file(*straight_ / "run.h5", dir / "run.h5");
  {
    h5::File f = h5::File::open_write(dir / "run.h5");
    f.root().set_attr("format_version", 2);
  }
  for (const std::string& cmd : {shearcell_bin() + " info " + dir.string(), shearcell_bin() + " resume " + dir.string()}) {
    const auto r = run_command(cmd);
    EXPECT_NE(r.status, 0) << cmd;
    EXPECT_NE(r.output.find("newer than this program supports"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
}

// Every feature's state goes through the checkpoint file: glued particles with an oscillating
// bottom, and the stress controller.
class RestartFeatures : public ::testing::TestWithParam<std::string> {};

TEST_P(RestartFeatures, StopAndResumeIsBitIdentical) {
  const std::string settings = kSettings + " --set run.duration=0.3 " + GetParam();
  const fs::path straight = scratch("feature-straight"), stepwise = scratch("feature-stepwise");
  auto r = run_command(shearcell_bin() + " run " + empty_config() + settings + " --out " + straight.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " run " + empty_config() + settings + " --until 0.11 --out " + stepwise.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " resume " + stepwise.string() + " --until 0.2");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " resume " + stepwise.string());
  ASSERT_EQ(r.status, 0) << r.output;
  expect_same_log(straight, stepwise);
  expect_same_state(final_state(straight), final_state(stepwise));
  RunFileReader a(straight / "run.h5"), b(stepwise / "run.h5");
  const auto ca = a.controller(), cb = b.controller();
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t i = 0; i < ca.size(); ++i) ASSERT_EQ(ca[i], cb[i]) << "controller row " << i;
}

INSTANTIATE_TEST_SUITE_P(Features, RestartFeatures,
                         ::testing::Values("--set top.glued=100 --set bottom.mode=oscillating --set bottom.omega=-2",
                                           "--set top.glued=60 --set bottom.mode=stress --set bottom.dtau=0.005"));

class Observation : public ::testing::TestWithParam<const char*> {};

// Every observer of a run (wall log, series, profiles, snapshots) on or off: the same events and
// state, in the default cell and with glued particles over an oscillating bottom.
TEST_P(Observation, AllObserversOnExecutesTheSameEventsAsAllOff) {
  std::vector<std::string> sets = {"run.seed=13", "output.snapshot_dt=0.05", "output.profile_dt=0.005"};
  std::istringstream scene(GetParam());  // the scene's overrides, separated by spaces
  for (std::string set; scene >> set;) sets.push_back(set);
  const Config c = parse_config_text("", sets);
  Simulation quiet(c), watched(c);
  const fs::path file = scratch("observed") / "run.h5";
  fs::create_directories(file.parent_path());
  const Scene& s = watched.scene();
  RunLayout layout;
  layout.y_edges = profile_y_edges(s, 10);
  layout.r_edges = profile_r_edges(s, 4);
  for (const Particle& p : watched.particles()) layout.diameters.push_back(2.0 * p.radius);
  RunFileWriter writer = RunFileWriter::create(file, RunHeader{}, layout);
  auto bottom = [](double) { return 0.0; };
  WallLogObserver log(writer, {true, true, true, true});
  SeriesObserver series(writer, s, watched.totals(), c.output.series_dt, bottom);
  ProfileObserver profiles(writer, s, profile_y_edges(s, 10), profile_r_edges(s, 4), 0.05, 0.005, bottom);
  SnapshotObserver snapshots(writer, c.output.snapshot_dt);
  watched.add_observer(&log);
  watched.add_observer(&series);
  watched.add_observer(&profiles);
  watched.add_observer(&snapshots);
  quiet.run_until(0.3);
  watched.run_until(0.3);
  writer.close();
  EXPECT_EQ(quiet.totals().events, watched.totals().events);
  expect_same_state(quiet.state(), watched.state());
  EXPECT_GT(RunFileReader(file).lengths().walls, 1000u);
  EXPECT_EQ(RunFileReader(file).lengths().snapshots, 6u);  // t = 0 (the initial state), 0.05, ..., 0.25
}

INSTANTIATE_TEST_SUITE_P(Scenes, Observation, ::testing::Values("", "top.glued=100 bottom.mode=oscillating"));

TEST(Profiles, VolumeFractionsSumToTheParticlesVolume) {
  const Config c = parse_config_text("", {"run.seed=17"});
  Simulation sim(c);
  sim.run_until(0.05);
  const Scene& s = sim.scene();
  const fs::path file = scratch("profiles") / "run.h5";
  fs::create_directories(file.parent_path());
  for (int bins : {1, 7, 10, 33}) {
    RunLayout layout;
    layout.y_edges = profile_y_edges(s, bins);
    layout.r_edges = profile_r_edges(s, bins);
    RunFileWriter writer = RunFileWriter::create(file, RunHeader{}, layout);
    ProfileObserver p(writer, s, layout.y_edges, layout.r_edges, 1.0, 1.0, [](double) { return 0.0; });
    const SampleView ps(sim.time(), sim.particles());  // the particles as they are now
    p.sample(0.5, ps);
    p.sample(1.5, ps);  // closes the window [0, 1)
    writer.close();
    const Profiles prof = RunFileReader(file).profiles();
    ASSERT_EQ(prof.windows.size(), 1u);
    double volume = 0.0;
    for (const Particle& q : ps) volume += 4.0 / 3.0 * M_PI * q.radius * q.radius * q.radius;
    double from_y = 0.0, from_r = 0.0;
    for (int k = 0; k < bins; ++k) {
      from_y += prof.windows[0].y.nu[k] * s.annulus_area() * (layout.y_edges[k + 1] - layout.y_edges[k]);
      from_r += prof.windows[0].r.nu[k] * M_PI *
                (layout.r_edges[k + 1] * layout.r_edges[k + 1] - layout.r_edges[k] * layout.r_edges[k]) * s.height;
    }
    EXPECT_NEAR(from_y / volume, 1.0, 1e-12) << bins << " y bins";
    EXPECT_NEAR(from_r / volume, 1.0, 1e-12) << bins << " radial shells";
  }
}

}  // namespace
// The running kinetic-energy integral (the pressure of periodic scenes) goes through the
// checkpoint exactly: a level recomputed from the particles after a resume differs in the last
// bits from the one carried through the collisions. Smooth elastic (constant level) and rough
// inelastic (level changed at every collision) engines both keep it.
class KineticIntegral : public ::testing::TestWithParam<std::vector<std::string>> {};

TEST_P(KineticIntegral, ResumedThroughACheckpointIsBitIdentical) {
  const Config c = parse_config_text("", GetParam());
  Simulation straight(c), first(c);
  straight.run_until(0.2);
  first.run_until(0.07);
  CheckpointData data;
  store_engine_state(first.state(), data);
  Simulation resumed(c, load_engine_state(data));
  resumed.run_until(0.2);
  expect_same_state(straight.state(), resumed.state());
  if (straight.scene().geometry == Geometry::periodic) {
    EXPECT_EQ(straight.compressibility(), resumed.compressibility());
    EXPECT_EQ(straight.pressure(), resumed.pressure());
  }
}

INSTANTIATE_TEST_SUITE_P(
    Engines, KineticIntegral,
    ::testing::Values(std::vector<std::string>{"run.seed=3", "cell.geometry=periodic", "particles.n=500",
                                               "particles.d_min=1", "particles.d_max=1", "particles.epsilon=1",
                                               "particles.mu=0"},
                      std::vector<std::string>{"run.seed=4", "cell.geometry=periodic", "particles.n=500"},
                      std::vector<std::string>{"run.seed=5"}));

}  // namespace shearcell

// A new run started from another run's state (docs/model.md, `init.from`): a checkpoint's or a
// snapshot's particles carried over exactly, or compressed to another volume fraction without
// overlaps (checked by brute force); the same source and seed give the same run; every source that
// does not fit gets one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "physics/contact_functions.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"
#include "engine/simulation/simulation.hpp"
#include "physics/glued_particles.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/run_compare.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

fs::path scratch(const std::string& name) { return testing::scratch_path("init", name); }

std::string config_file() { return testing::source_dir() + "/recipes/configs/typical.ini"; }

// `shearcell run` of the typical cell with these settings into a fresh OUT; returns OUT.
fs::path run(const std::string& name, const std::string& settings) {
  const fs::path out = scratch(name);
  const auto r = run_command(shearcell_bin() + " run " + config_file() +
                             " --set run.checkpoint_wall=0 --set output.log_walls=none " + settings +
                             " --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.output;
  return out;
}

CheckpointData checkpoint(const fs::path& dir, bool newest) {
  const std::vector<CheckpointEntry> all = CheckpointStore(dir).list();
  EXPECT_FALSE(all.empty()) << dir;
  return read_checkpoint_file(newest ? all.front().path : all.back().path);
}

// The run's configuration as its run file records it, and its state at the start.
Config stored_config(const fs::path& dir) { return parse_config_text(RunFileReader(dir / "run.h5").header().config, {}); }
EngineState first_state(const fs::path& dir) { return load_engine_state(checkpoint(dir, false)); }

Scene scene_of(const Config& c, const std::vector<Particle>& ps) {
  std::vector<double> d;
  for (const Particle& p : ps) d.push_back(2.0 * p.radius);
  return make_scene(c, d);
}

// Smallest gap between a free particle and a glued one at time t (brute force).
double glued_gap(const EngineState& s, double omega, double t) {
  double gap = INFINITY;
  for (const Particle& p : s.particles)
    for (const GluedParticle& g : s.glued)
      gap = std::min(gap, (p.r - GluedPath{omega}.centre(g.c0, t)).norm() - p.radius - g.radius);
  return gap;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The source: the typical cell with its 100 glued particles over an oscillating bottom, snapshots
// every 0.02 s.
const fs::path& source() {
  static const fs::path dir = run("source", "--set run.seed=3 --set run.duration=0.06 --set top.glued=100 "
                                  "--set bottom.mode=oscillating --set output.snapshot_dt=0.02");
  return dir;
}

TEST(InitFromRun, TheNewestCheckpointWithTheWallsPositionAsTheBottom) {
  // The source ends with its oscillating wall at A sin(omega t_s); the new run starts at t = 0 with
  // it at 0: the heights above the wall are rescaled to the new cell (x, z, v, w, d carried over
  // exactly), the glued particles are the source's where they were at its end.
  const EngineState src = load_engine_state(checkpoint(source(), true));
  const Config sc = stored_config(source());
  const fs::path b = run("same", "--set run.seed=11 --set run.duration=0.01 --set top.glued=100 "
                                 "--set bottom.mode=oscillating --set init.from=" + source().string());
  const EngineState s = first_state(b);
  const Config bc = stored_config(b);
  EXPECT_EQ(bc.init.from, fs::absolute(CheckpointStore(source()).list().front().path).lexically_normal().string())
      << "the run file names the checkpoint read";
  EXPECT_EQ(s.time, 0.0);
  ASSERT_EQ(s.particles.size(), src.particles.size());
  const Scene scene = scene_of(bc, s.particles);
  const double yb0 = sc.bottom.amplitude * std::sin(reduced_phase(sc.bottom.angular_frequency, src.time, 0.0));
  const double scale = scene.y_top / (scene.y_top - yb0);
  double worst = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const Particle& p = s.particles[i];
    const Particle& q = src.particles[i];
    EXPECT_EQ(p.radius, q.radius);
    EXPECT_EQ(p.v, q.v);
    EXPECT_EQ(p.w, q.w);
    EXPECT_EQ(p.t, 0.0);
    const Vec3 at = q.position_at(src.time);
    worst = std::max({worst, std::abs(p.r.x() - at.x()), std::abs(p.r.z() - at.z()),
                      std::abs(p.r.y() - (at.y() - yb0) * scale)});
  }
  EXPECT_LT(worst, 1e-4) << "relaxation moves particles only by the margin it keeps";
  // The glued particles are the source's, where they were at its end.
  ASSERT_EQ(s.glued.size(), src.glued.size());
  for (std::size_t k = 0; k < s.glued.size(); ++k) {
    const Vec3 c = GluedPath{sc.top.omega}.centre(src.glued[k].c0, src.time);
    EXPECT_EQ(s.glued[k].c0.x(), c.x());
    EXPECT_EQ(s.glued[k].c0.z(), c.z());
    EXPECT_EQ(s.glued[k].radius, src.glued[k].radius);
  }
  EXPECT_GE(glued_gap(s, bc.top.omega, 0.0), 0.0);
}

TEST(InitFromRun, AStressControlledSourcesWallIsWhereItsControllerLeftIt) {
  // The stress-controlled wall of the source has moved into the cell (a target stress it cannot
  // reach, a fast wall: vmax = 5 <d>/s); a fixed bottom of the same height at 0: the heights above
  // the wall are stretched from the controller's position (no overlaps to relax).
  const fs::path a = run("stress-source", "--set run.seed=5 --set run.duration=0.05 --set bottom.mode=stress "
                                          "--set bottom.vmax=5 --set bottom.stress=5000 --set output.snapshot_dt=0.025");
  const EngineState src = load_engine_state(checkpoint(a, true));
  const Config sc = stored_config(a);
  const ControllerState& k = src.controller;
  ASSERT_GT(k.steps, 1);
  const double yb0 = k.y + k.v * (src.time - (k.origin + static_cast<double>(k.steps - 1) * sc.bottom.dtau));
  ASSERT_GT(yb0, 0.1) << "the wall has moved into the cell";
  const fs::path b = run("stress-fixed", "--set run.seed=5 --set run.duration=0.01 --set init.from=" + a.string());
  const EngineState s = first_state(b);
  const Scene scene = scene_of(stored_config(b), s.particles);
  const double scale = scene.y_top / (scene.y_top - yb0);
  double worst = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const Vec3 at = src.particles[i].position_at(src.time);
    worst = std::max({worst, std::abs(s.particles[i].r.x() - at.x()), std::abs(s.particles[i].r.z() - at.z()),
                      std::abs(s.particles[i].r.y() - (at.y() - yb0) * scale)});
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GE(minimum_gap(scene, s.particles), 0.0);

  // From its second snapshot (t = 0.025 s; the first is the initial state at t = 0): the wall from
  // the controller log's last step before it.
  const RunFileReader reader(a / "run.h5");
  const Snapshot snap = reader.snapshot(1);
  double yb = 0.0;
  for (const ControllerRow& row : reader.controller())
    if (row.t <= snap.t) yb = row.yb + row.vb * (snap.t - row.t);
  ASSERT_GT(yb, 0.05);
  const fs::path c = run("stress-snapshot", "--set run.seed=5 --set run.duration=0.01 --set init.snapshot=1 "
                                            "--set init.from=" + (a / "run.h5").string());
  const EngineState t = first_state(c);
  const double stretch = scene.y_top / (scene.y_top - yb);
  worst = 0.0;
  for (std::size_t i = 0; i < t.particles.size(); ++i)
    worst = std::max(worst, std::abs(t.particles[i].r.y() - (snap.r[3 * i + 1] - yb) * stretch));
  EXPECT_LT(worst, 1e-4);
}

TEST(InitFromRun, ACheckpointWithTheSameCellIsTheSourceStateBitForBit) {
  // A fixed-bottom source and a fixed-bottom run of the same height: nothing is mapped.
  const fs::path a = run("fixed-source", "--set run.seed=4 --set run.duration=0.03");
  const EngineState src = load_engine_state(checkpoint(a, true));
  const fs::path b = run("fixed-same", "--set run.seed=4 --set run.duration=0.01 --set init.from=" + a.string());
  const EngineState s = first_state(b);
  ASSERT_EQ(s.particles.size(), src.particles.size());
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    EXPECT_EQ(s.particles[i].r, src.particles[i].position_at(src.time)) << i;
    EXPECT_EQ(s.particles[i].v, src.particles[i].v) << i;
    EXPECT_EQ(s.particles[i].w, src.particles[i].w) << i;
  }
}

TEST(InitFromRun, ASnapshotCompressedToFiftyPerCent) {
  // The paper's nu = 50 % state "obtained from the typical configuration by adjusting the height of
  // the cell": snapshot 1 of the source, a fixed bottom, cell.nu = 0.5.
  const RunFileReader reader(source() / "run.h5");
  const Snapshot snap = reader.snapshot(1);
  const fs::path b = run("dense", "--set run.seed=3 --set run.duration=0.01 --set top.glued=100 --set cell.nu=0.5 "
                                  "--set init.from=" + (source() / "run.h5").string() + " --set init.snapshot=1");
  const Config bc = stored_config(b);
  EXPECT_EQ(bc.init.snapshot, 1);
  const EngineState s = first_state(b);
  const Scene scene = scene_of(bc, s.particles);
  const Scene was = scene_of(stored_config(source()), s.particles);
  EXPECT_NEAR(scene.height, was.height * 0.4 / 0.5, 1e-12 * was.height);
  const std::vector<double> d = reader.snapshot_diameters();
  ASSERT_EQ(s.particles.size(), d.size());
  // Compressed, not packed anew: the particles move little sideways and keep their order in height
  // (the whole column settles onto the bottom wall where the source's wall had left a gap).
  double sideways = 0.0, moved = 0.0;
  std::vector<double> y_new, y_image;
  const Config sc = stored_config(source());
  const double yb0 = sc.bottom.amplitude * std::sin(reduced_phase(sc.bottom.angular_frequency, snap.t, 0.0));
  const double scale = scene.height / (was.height - yb0);
  for (std::size_t i = 0; i < d.size(); ++i) {
    const Particle& p = s.particles[i];
    EXPECT_EQ(2.0 * p.radius, d[i]);
    EXPECT_EQ(p.v, Vec3(snap.v[3 * i], snap.v[3 * i + 1], snap.v[3 * i + 2]));
    EXPECT_EQ(p.w, Vec3(snap.w[3 * i], snap.w[3 * i + 1], snap.w[3 * i + 2]));
    const Vec3 image(snap.r[3 * i], (snap.r[3 * i + 1] - yb0) * scale, snap.r[3 * i + 2]);
    moved = std::max(moved, (p.r - image).norm());
    sideways += std::hypot(p.r.x() - image.x(), p.r.z() - image.z()) / static_cast<double>(d.size());
    y_new.push_back(p.r.y());
    y_image.push_back(image.y());
  }
  EXPECT_GT(moved, 0.0) << "compression makes overlaps to relax";
  EXPECT_LT(sideways, 0.25) << "mean sideways displacement (largest displacement " << moved << ")";
  EXPECT_GT(pearson(y_new, y_image), 0.99) << "heights in the source's order";
  EXPECT_GE(minimum_gap(scene, s.particles), 0.0) << "no overlaps, every particle inside the cell";
  EXPECT_GE(glued_gap(s, bc.top.omega, 0.0), 0.0);
}

// The typical cell's packing compressed in height from nu = 0.40 to 0.55, as a change of height
// does: the relaxation alone left 3.7 neighbours per sphere within 1e-5 <d> and the run stalled;
// relax_positions opens such a result like a new packing, every gap >= 5e-3 of a contact distance.
TEST(InitFromRun, ACompressionCloseToJammingIsOpened) {
  Simulation loose(parse_config_text("", {}));
  const std::vector<Particle> ps = loose.streamed_particles();
  std::vector<double> d;
  for (const Particle& p : ps) d.push_back(2.0 * p.radius);
  const Scene dense = make_scene(parse_config_text("", {"cell.nu=0.55"}), d);
  const double scale = dense.height / loose.scene().height;
  std::vector<Vec3> r;
  for (const Particle& p : ps) r.emplace_back(p.r.x(), p.r.y() * scale, p.r.z());
  relax_positions(dense, d, r, {});
  std::vector<Particle> out = ps;
  double closest = 1e300;
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].r = r[i];
    out[i].t = 0.0;
  }
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t j = i + 1; j < out.size(); ++j) {
      const double sigma = out[i].radius + out[j].radius;
      closest = std::min(closest, ((out[i].r - out[j].r).norm() - sigma) / sigma);
    }
  EXPECT_LT(near_contacts_per_sphere(dense, out, 0.0, kNearContactGap), kNearlyJammed);
  EXPECT_GE(closest, 0.5 * 1e-2 * (1.0 - 1e-9));
}

TEST(InitFromRun, TheSameSourceAndSeedGiveTheSameRun) {
  const std::string settings = "--set run.seed=8 --set run.duration=0.05 --set cell.nu=0.45 --set output.log_walls=all "
                               "--set init.from=" + source().string();
  const fs::path a = run("twice-a", settings), b = run("twice-b", settings);
  testing::expect_same_log(a, b);
}

TEST(InitFromRun, ARunWithNoCheckpointLeftStartsFromTheSourceAgain) {
  // Every checkpoint of the new run damaged: resume --from-start runs it again from its stored
  // configuration, which names the source's file, and runs the same run.
  const std::string settings = "--set run.seed=8 --set run.duration=0.05 --set cell.nu=0.45 --set output.log_walls=all "
                               "--set init.from=" + source().string();
  const fs::path a = run("again-straight", settings), b = run("again-damaged", settings);
  for (const auto& e : CheckpointStore(b).list()) fs::resize_file(e.path, 100);
  const auto r = run_command(shearcell_bin() + " resume " + b.string() + " --from-start");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("starting the run again"), std::string::npos) << r.output;
  testing::expect_same_log(a, b);
}

TEST(InitFromRun, NewGluedParticlesAreDrawnAndKeptClear) {
  const fs::path a = run("bare-source", "--set run.seed=6 --set run.duration=0.02");
  const fs::path b = run("glued-new", "--set run.seed=6 --set run.duration=0.01 --set top.glued=100 "
                                      "--set init.from=" + a.string());
  const EngineState s = first_state(b);
  ASSERT_EQ(s.glued.size(), 100u);
  EXPECT_GE(glued_gap(s, stored_config(b).top.omega, 0.0), 0.0);
  EXPECT_GE(minimum_gap(scene_of(stored_config(b), s.particles), s.particles), 0.0);
}

TEST(InitFromRun, APeriodicStateIsFoldedIntoItsBox) {
  const std::string cell = "--set cell.geometry=periodic --set particles.n=300 --set particles.d_min=1 "
                           "--set particles.d_max=1 --set particles.epsilon=1 --set particles.mu=0 ";
  const fs::path a = run("periodic-source", cell + "--set run.seed=2 --set run.duration=0.05");
  const EngineState src = load_engine_state(checkpoint(a, true));
  const fs::path b = run("periodic-new", cell + "--set run.seed=2 --set run.duration=0.01 --set init.from=" + a.string());
  const EngineState s = first_state(b);
  const Vec3 box = scene_of(stored_config(b), s.particles).box;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const Vec3 at = src.particles[i].position_at(src.time);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(s.particles[i].r[k], 0.0);
      EXPECT_LT(s.particles[i].r[k], box[k]);
      const double shift = (at[k] - s.particles[i].r[k]) / box[k];
      EXPECT_NEAR(shift, std::round(shift), 1e-12) << "the same point modulo the box";
    }
    EXPECT_EQ(s.particles[i].v, src.particles[i].v);
  }
  const auto r = run_command(shearcell_bin() + " run " + config_file() + " " + cell +
                             "--set cell.nu=0.3 --set init.from=" + a.string() + " --out " + scratch("resized").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("a periodic state is not resized"), std::string::npos) << r.output;
}

TEST(InitFromRun, SourcesThatDoNotFitGetOneLine) {
  const fs::path bare = run("no-snapshots", "--set run.seed=6 --set run.duration=0.01");
  const fs::path foreign = scratch("foreign.h5");
  std::ofstream(foreign) << "not HDF5\n";
  const fs::path empty_dir = scratch("empty-dir");
  fs::create_directories(empty_dir);
  const std::string file = (source() / "run.h5").string();
  struct Bad {
    std::string settings;
    int status;
    std::string fragment;
  };
  const std::vector<Bad> bad = {
      {"--set init.from=/nonexistent/run", 4, "no such run directory or file"},
      {"--set init.from=" + empty_dir.string(), 4, "no run here"},
      {"--set init.from=" + foreign.string(), 4, "not an HDF5 file"},
      {"--set init.from=" + file + " --set init.snapshot=7", 2, "init.snapshot = 7"},
      {"--set init.from=" + source().string() + " --set init.snapshot=1", 2, "applies to a run file"},
      {"--set init.from=" + (bare / "run.h5").string(), 2, "no snapshots"},
      {"--set init.from=" + source().string() + " --set particles.n=1999", 2, "set it to 2000"},
      {"--set init.from=" + source().string() + " --set cell.r_outer=13", 2, "only the height may change"},
      {"--set init.from=" + source().string() + " --set cell.geometry=periodic", 2, "a couette run"},
  };
  for (const Bad& c : bad) {
    const fs::path out = scratch("bad");
    const auto r = run_command(shearcell_bin() + " run " + config_file() + " " + c.settings + " --out " + out.string());
    EXPECT_EQ(r.status, c.status) << c.settings << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.settings << "\n" << r.output;
    EXPECT_NE(r.output.find("init.from = "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.settings << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out / "run.h5")) << c.settings;
  }
}

}  // namespace
}  // namespace shearcell

// `shearcell-analyze export --format extxyz|lammps-dump|xdmf|vtu|walls` on short simulated runs,
// each read back by a reader other than ours:
//  * extended XYZ by ASE (python3-ase), the LAMMPS dump by ASE's lammps-dump-text reader and by a
//    plain parser, the VTU series by meshio (python3-meshio): N, every frame, positions, radii,
//    diameters, velocities, spins, ids and times against the run file (h5py);
//  * the XDMF by the Xdmf3 library (tests/support/xdmf3_check.cpp, libxdmf-dev), the one ParaView's
//    Xdmf3 readers are built on: every frame's N points, N vertex cells, first and last point;
//  * the walls by meshio's legacy VTK reader: cylinder radii, plane heights and areas,
//    the bottom at y_b(t) of each frame for a fixed, an oscillating and a stress-controlled bottom.
// A test whose reader is not installed skips, naming the package (scripts/setup.sh installs them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "support/programs.hpp"

using namespace shearcell;
namespace fs = std::filesystem;
using shearcell::testing::run_command;

namespace {

class ParticleExport : public ::testing::Test {
 protected:
  // A 0.03 s run of the default cell with snapshots every 0.01 s ("none": without; "periodic": the
  // periodic box; "oscillating", "stress": that bottom), made once
  // per process when a test first needs it.
  static fs::path run(const std::string& name) {
    static std::map<std::string, fs::path> made;
    if (const auto it = made.find(name); it != made.end()) return it->second;
    static const std::string ini = shearcell::testing::empty_config_file("particle-export");
    const std::string sets = name == "none"       ? ""
                             : name == "fixed"    ? "--set output.snapshot_dt=0.01"
                             : name == "periodic" ? "--set output.snapshot_dt=0.01 --set cell.geometry=periodic"
                                                  : "--set output.snapshot_dt=0.01 --set bottom.mode=" + name;
    const fs::path dir = shearcell::testing::scratch_path("particle-export", name);
    const auto r = run_command(shearcell::testing::shearcell_bin() + " run " + ini + " --set run.duration=0.03 " + sets +
                               " --out " + dir.string());
    EXPECT_EQ(r.status, 0) << r.output;
    return made[name] = dir / "run.h5";
  }
  static shearcell::testing::CommandResult analyze(const std::string& args) {
    return run_command(std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze " + args);
  }
  // Runs tests/python/check_export.py; skips (status 3) when its reader is not installed.
  static shearcell::testing::CommandResult check(const std::string& mode, const fs::path& out, const fs::path& run,
                                                 const std::string& extra = "") {
    return run_command("/usr/bin/python3 " + shearcell::testing::source_dir() + "/tests/python/check_export.py " +
                       mode + " " + out.string() + " " + run.string() + (extra.empty() ? "" : " " + extra));
  }
  static fs::path out(const std::string& name) { return shearcell::testing::scratch_path("particle-export", name); }
};

// No temporary of ours is left beside the outputs.
void expect_no_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

#define SKIP_OR_PASS(r)                                                                 \
  do {                                                                                  \
    if ((r).status == 3) {                                                              \
      GTEST_SKIP() << (r).output;                                                       \
    }                                                                                   \
    ASSERT_EQ((r).status, 0) << (r).output;                                             \
  } while (0)

}  // namespace

TEST_F(ParticleExport, ExtendedXyzReadsBackInAse) {
  const fs::path xyz = out("extxyz/run.xyz");
  const auto r = analyze("export " + run("fixed").string() + " --format extxyz --summary json --out " + xyz.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"frames\": 4"), std::string::npos) << r.output;  // t = 0, 0.01, 0.02, 0.03
  EXPECT_NE(r.output.find("\"particles\": 2000"), std::string::npos) << r.output;
  expect_no_temporaries(xyz.parent_path());
  const auto c = check("extxyz", xyz, run("fixed"));
  SKIP_OR_PASS(c);
}

TEST_F(ParticleExport, LammpsDumpReadsBackInAseAndAPlainParser) {
  const fs::path dump = out("dump/run.dump");
  const auto r = analyze("export " + run("oscillating").string() + " --format lammps-dump --out " + dump.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto plain = check("lammps-plain", dump, run("oscillating"));
  ASSERT_EQ(plain.status, 0) << plain.output;
  const auto c = check("lammps-ase", dump, run("oscillating"));
  SKIP_OR_PASS(c);
}

TEST_F(ParticleExport, VtuSeriesReadsBackInMeshio) {
  const fs::path pvd = out("vtu/run.pvd");
  const auto r = analyze("export " + run("fixed").string() + " --format vtu --summary json --out " + pvd.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"files\": 5"), std::string::npos) << r.output;  // 4 frames + the collection
  for (const char* f : {"run_000000.vtu", "run_000001.vtu", "run_000002.vtu", "run_000003.vtu"})
    EXPECT_TRUE(fs::exists(pvd.parent_path() / f)) << f;
  expect_no_temporaries(pvd.parent_path());
  const auto c = check("vtu", pvd, run("fixed"));
  SKIP_OR_PASS(c);
}

// ParaView itself (Debian paraview + python3-paraview, installed by scripts/setup.sh): its Xdmf3
// reader loads every frame at its time with the run file's positions, diameters, velocities and
// spins (tests/python/check_paraview.py under pvbatch).
TEST_F(ParticleExport, XdmfLoadsEveryFrameInParaView) {
  if (run_command("command -v pvbatch").status != 0) GTEST_SKIP() << "pvbatch not installed (Debian paraview)";
  const fs::path xdmf = out("paraview/run.xdmf");
  const auto r = analyze("export " + run("stress").string() + " --format xdmf --out " + xdmf.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto c = run_command("pvbatch " + shearcell::testing::source_dir() + "/tests/python/check_paraview.py " +
                             xdmf.string() + " " + run("stress").string());
  EXPECT_EQ(c.status, 0) << c.output;
  EXPECT_NE(c.output.find("; ok"), std::string::npos) << c.output;
}

TEST_F(ParticleExport, XdmfLoadsEveryFrameInTheXdmf3Library) {
  const std::string checker = std::string(SHEARCELL_BIN_DIR) + "/xdmf3_check";
  if (!fs::exists(checker)) GTEST_SKIP() << "xdmf3_check not built: libxdmf-dev is not installed";
  const fs::path xdmf = out("xdmf/view/run.xdmf");  // another directory than the run's
  const auto r = analyze("export " + run("stress").string() + " --format xdmf --out " + xdmf.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto c = run_command(checker + " " + xdmf.string());
  ASSERT_EQ(c.status, 0) << c.output;
  const RunFileReader reader(run("stress"));
  const std::vector<double> times = reader.snapshot_times();
  const std::size_t N = reader.snapshot_diameters().size();
  ASSERT_EQ(times.size(), 4u);  // the initial state and t = 0.01, 0.02, 0.03
  std::istringstream in(c.output);
  std::string line;
  std::size_t grids = 0, attrs = 0;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string kind;
    std::size_t k = 0;
    l >> kind >> k;
    if (kind == "grid") {
      ASSERT_EQ(k, grids);
      double t = 0;
      std::size_t points = 0, cells = 0;
      std::vector<double> p(6);
      l >> t >> points >> cells >> p[0] >> p[1] >> p[2] >> p[3] >> p[4] >> p[5];
      EXPECT_EQ(t, times[k]);
      EXPECT_EQ(points, N) << line;
      EXPECT_EQ(cells, N) << line;
      const Snapshot s = reader.snapshot(k);
      EXPECT_EQ((std::vector<double>(p.begin(), p.begin() + 3)), (std::vector<double>(s.r.begin(), s.r.begin() + 3)))
          << "frame " << k << ": the first point is not snapshot k's particle 0";
      EXPECT_EQ((std::vector<double>(p.begin() + 3, p.end())), (std::vector<double>(s.r.end() - 3, s.r.end())))
          << "frame " << k;
      ++grids;
    } else if (kind == "attr") {
      std::string name;
      std::size_t size = 0;
      l >> name >> size;
      EXPECT_EQ(size, name == "diameter" ? N : 3 * N) << line;
      ++attrs;
    } else {
      ADD_FAILURE() << line;
    }
  }
  EXPECT_EQ(grids, times.size());
  EXPECT_EQ(attrs, 3 * times.size());
}

TEST_F(ParticleExport, WallsSitWhereTheRunHasThem) {
  for (const fs::path& run_file : {run("fixed"), run("oscillating"), run("stress")}) {
    const std::string mode = run_file.parent_path().filename().string();
    SCOPED_TRACE(mode);
    const fs::path series = out("walls-" + mode + "/walls.vtk.series");
    const auto r = analyze("export " + run_file.string() + " --format walls --summary json --out " + series.string());
    ASSERT_EQ(r.status, 0) << r.output;
    expect_no_temporaries(series.parent_path());
    // y_b at each snapshot, from the header's law or the controller's steps, computed here.
    const RunFileReader reader(run_file);
    const RunHeader& h = reader.header();
    const std::vector<ControllerRow> steps = reader.controller();
    std::string yb;
    for (const double t : reader.snapshot_times()) {
      double y = mode == "stress" && !steps.empty() ? steps.front().yb : 0.0;
      if (mode == "oscillating") y = h.bottom_amplitude * std::sin(h.bottom_angular_frequency * t + h.bottom_phase);
      if (mode == "stress") {
        ASSERT_FALSE(steps.empty());
        for (const ControllerRow& s : steps)
          if (s.t <= t) y = s.yb + s.vb * (t - s.t);
      }
      char num[40];
      std::snprintf(num, sizeof num, "%.17g", y);
      if (!yb.empty()) yb += ",";
      yb += num;
    }
    if (mode != "fixed") {
      EXPECT_NE(yb, "0,0,0");
    }
    const auto c = check("walls", series, run_file, yb);
    SKIP_OR_PASS(c);
  }
}

TEST_F(ParticleExport, EveryFormatOfARunWithoutSnapshotsSaysHowToGetThem) {
  for (const auto& [format, name] : std::vector<std::pair<std::string, std::string>>{
           {"extxyz", "a.xyz"}, {"lammps-dump", "a.dump"}, {"xdmf", "a.xdmf"}, {"vtu", "a.pvd"},
           {"walls", "a.vtk.series"}}) {
    SCOPED_TRACE(format);
    const fs::path o = out("none-" + format + "/" + name);
    const auto r = analyze("export " + run("none").string() + " --format " + format + " --out " + o.string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find("/snapshots is empty"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("--set output.snapshot_dt="), std::string::npos) << r.output;
    EXPECT_TRUE(fs::is_empty(o.parent_path())) << "a failed export wrote a file";
  }
}

TEST_F(ParticleExport, ASeriesRefusesAnExistingFrameWithoutForceAndWritesNothing) {
  const fs::path pvd = out("guard/run.pvd");
  const fs::path frame = pvd.parent_path() / "run_000001.vtu";
  std::ofstream(frame) << "mine";
  const auto r = analyze("export " + run("fixed").string() + " --format vtu --out " + pvd.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("run_000001.vtu: --out already exists"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(pvd));
  EXPECT_FALSE(fs::exists(pvd.parent_path() / "run_000000.vtu"));  // checked before any is written
  std::ifstream f(frame);
  std::string kept;
  f >> kept;
  EXPECT_EQ(kept, "mine");
  const auto forced = analyze("export " + run("fixed").string() + " --format vtu --force --out " + pvd.string());
  ASSERT_EQ(forced.status, 0) << forced.output;
  EXPECT_GT(fs::file_size(frame), 1000u);
  expect_no_temporaries(pvd.parent_path());
}

TEST_F(ParticleExport, APeriodicBoxExportsWithItsLatticeAndHasNoWalls) {
  const fs::path xyz = out("periodic/run.xyz");
  const auto r = analyze("export " + run("periodic").string() + " --format extxyz --out " + xyz.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream f(xyz);
  std::string count, comment;
  std::getline(f, count);
  std::getline(f, comment);
  // The box exactly: the run's L on the diagonal, 0 elsewhere, the origin at 0.
  const double L = RunFileReader(run("periodic")).header().box[0];
  const auto numbers = [&](const std::string& key) {
    const auto at = comment.find(key + "=\"");
    std::istringstream in(at == std::string::npos ? "" : comment.substr(at + key.size() + 2));
    std::vector<double> v;
    std::string item;
    while (v.size() < (key == "Lattice" ? 9u : 3u) && in >> item) v.push_back(std::strtod(item.c_str(), nullptr));
    return v;
  };
  EXPECT_EQ(numbers("Lattice"), (std::vector<double>{L, 0, 0, 0, L, 0, 0, 0, L})) << comment;
  EXPECT_EQ(numbers("Origin"), (std::vector<double>{0, 0, 0})) << comment;
  EXPECT_NE(comment.find("Origin=\"0 0 0\""), std::string::npos) << comment;
  EXPECT_NE(comment.find("pbc=\"T T T\""), std::string::npos) << comment;
  const auto walls = analyze("export " + run("periodic").string() + " --format walls --out " +
                             out("periodic/walls.vtk.series").string());
  EXPECT_EQ(walls.status, 2) << walls.output;
  EXPECT_NE(walls.output.find("has no walls to export"), std::string::npos) << walls.output;
  const auto c = check("extxyz", xyz, run("periodic"));
  SKIP_OR_PASS(c);
}

// Regression tests for what scripts/fuzz.sh found (fuzz/fuzz_*.cpp): each input that crashed a
// reader, or made it fail with anything but its own one-line error, is rebuilt here (with the
// HDF5 API, or as a file in tests/data/fuzz/) and must now be refused cleanly.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/error_of.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

fs::path test_dir() { return shearcell::testing::per_test_dir("shearcell_test_fuzz_regressions"); }

using shearcell::testing::error_of;

// The fuzz_checkpoint base state: 8 particles on a ring under a top wall with 2 glued particles.
const Config& ring_config() {
  static const Config c = parse_config_text(
      "", {"particles.n=8", "cell.height=4", "top.glued=2", "particles.d_min=1", "particles.d_max=1", "run.seed=7"});
  return c;
}

CheckpointData ring_checkpoint() {
  EngineState s;
  for (int i = 0; i < 8; ++i) {
    const double a = 2 * M_PI * i / 8;
    s.particles.push_back(Particle::sphere(1.0, Vec3(10 * std::cos(a), 2, 10 * std::sin(a)),
                                           Vec3(3 * std::sin(a), 1 - 0.25 * i, -2 * std::cos(a))));
  }
  s.glued = {GluedParticle{Vec3(10, 4, 0), 0.5}, GluedParticle{Vec3(-10, 4, 0), 0.5}};
  s.rng_state = {1, 2, 3, 4};
  Simulation sim(ring_config(), s);
  sim.run_events(100);
  CheckpointData d;
  d.t = sim.time();
  d.config = to_ini(ring_config());
  store_engine_state(sim.state(), d);
  return d;
}

// What resume does with a checkpoint file.
void resume_from(const fs::path& path) {
  const CheckpointData d = read_checkpoint_file(path);
  Simulation sim(parse_config_text(d.config, {}), load_engine_state(d));
  sim.run_events(20);
}

}  // namespace

TEST(FuzzRegressions, RingCheckpointResumes) {
  // The base of the cases below is itself a good checkpoint.
  const fs::path path = test_dir() / "ckpt.h5";
  write_checkpoint_file(path, ring_checkpoint());
  EXPECT_NO_THROW(resume_from(path));
}

// fuzz_checkpoint: a NaN velocity under a valid checksum reached the root finder, whose
// precondition check threw std::invalid_argument ("earliest_root: fprime_bound = nan").
TEST(FuzzRegressions, CheckpointWithNonFiniteStateIsRefused) {
  const fs::path dir = test_dir();
  for (const char* field : {"particles.v", "particles.r", "particles.w", "particles.t", "engine.time", "glued.c0",
                            "controller.impulse", "totals.work"}) {
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      CheckpointData d = ring_checkpoint();
      d.f64.at(field).back() = bad;
      const fs::path path = dir / (std::string(field) + ".h5");
      write_checkpoint_file(path, d);
      const std::string m = error_of<FileError>([&] { resume_from(path); });
      EXPECT_NE(m.find(std::string("field '") + field + "'"), std::string::npos) << m;
      EXPECT_NE(m.find("not finite"), std::string::npos) << m;
    }
  }
  for (const char* field : {"particles.radius", "particles.mass", "particles.inertia"}) {
    CheckpointData d = ring_checkpoint();
    d.f64.at(field)[3] = 0.0;
    const fs::path path = dir / (std::string(field) + ".h5");
    write_checkpoint_file(path, d);
    const std::string m = error_of<FileError>([&] { resume_from(path); });
    EXPECT_NE(m.find(std::string("field '") + field + "' value 3 is not a positive number"), std::string::npos) << m;
  }
}

// A cell index that passes the loader's range check (>= -1, < 2^31) but lies outside the grid of
// the scene must not be used to index the grid.
TEST(FuzzRegressions, CheckpointWithACellOutsideTheGridIsRefused) {
  CheckpointData d = ring_checkpoint();
  d.i64.at("particles.cell")[2] = 123456789;
  const fs::path path = test_dir() / "cell.h5";
  write_checkpoint_file(path, d);
  const std::string m = error_of<StateError>([&] { resume_from(path); });
  EXPECT_NE(m.find("particle 2 is in cell 123456789, outside the grid"), std::string::npos) << m;
}

namespace {

// Replaces dataset `path` of an HDF5 file by an empty chunked one of the given shape: no storage
// is allocated, so a file of a few kB can claim any number of values.
void replace_dataset(const fs::path& file, const std::string& path, std::vector<hsize_t> dims,
                     hid_t type = H5T_IEEE_F64LE) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Ldelete(f, path.c_str(), H5P_DEFAULT);
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  std::vector<hsize_t> chunk(dims.size());
  for (std::size_t i = 0; i < dims.size(); ++i) chunk[i] = std::clamp<hsize_t>(dims[i], 1, 16);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  const hid_t ds = H5Dcreate2(f, path.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << path;
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(f);
}

// A small valid run file: 3 particles, 2 y bins, 1 shell, one of each record.
void write_small_run(const fs::path& path) {
  RunHeader h;
  h.config = to_ini(parse_config_text("", {"particles.n=3"}));
  h.n_particles = 3;
  RunLayout layout;
  layout.y_edges = {0, 2.5, 5};
  layout.r_edges = {8, 12};
  layout.diameters = {1, 0.9, 1.1};
  layout.glued = {{8.5}, {5}, {0}, {1}};
  RunFileWriter w = RunFileWriter::create(path, h, layout);
  for (int i = 0; i < 3; ++i) {
    w.append_wall(WallRecord{0.01 * i, 0, 0, i, 1.0, 9, 1, 2, 0.1, 0.2, 0.3, 0});
    w.append_series(SeriesRow{});
  }
  ProfileWindow win;
  win.y = {{0.4, 0.5}, {1, 2}, {0.1, 0.2}, {1, 1}, {3, 4}};
  win.r = {{0.45}, {1.5}, {0.15}, {1}, {7}};
  w.append_profile(win);
  const std::vector<double> r(9, 1.0);
  w.append_snapshot(0.05, r, r, r);
  w.close();
}

}  // namespace

// Claimed shapes far beyond what the file holds: the readers must refuse them before allocating
// (a std::bad_alloc, an allocation the sanitizers abort on, or an overflowed size were the
// alternatives).
TEST(FuzzRegressions, HugeClaimedShapesAreRefusedBeforeAllocating) {
  const fs::path dir = test_dir();
  const hsize_t huge = hsize_t{1} << 40;
  // Checkpoint arrays: 2^62 x 4 doubles wraps the byte count of the old size guard to zero.
  for (std::vector<hsize_t> dims : {std::vector<hsize_t>{huge}, std::vector<hsize_t>{hsize_t{1} << 62, 4}}) {
    const fs::path path = dir / ("ckpt-" + std::to_string(dims.size()) + ".h5");
    write_checkpoint_file(path, ring_checkpoint());
    replace_dataset(path, "/f64/particles.v", dims);
    const std::string m = error_of<FileError>([&] { (void)read_checkpoint_file(path); });
    EXPECT_NE(m.find("particles.v"), std::string::npos) << m;
  }
  // Run-file columns read whole by series(), snapshot_times(), glued(), column().
  for (const char* column : {"/series/t", "/snapshots/t", "/glued/x", "/profiles/y_edges"}) {
    const fs::path path = dir / "run.h5";
    write_small_run(path);
    replace_dataset(path, column, {huge});
    const std::string m = error_of<FileError>([&] {
      RunFileReader r(path);
      (void)r.series();
      (void)r.snapshot_times();
      (void)r.glued();
      (void)r.profiles();
      (void)r.column<double>(column);
    });
    EXPECT_NE(m.find(column), std::string::npos) << m;
  }
}

// A profile bin family whose datasets disagree on the number of bins: profiles() copied
// `bins` values per window out of a shorter row (a heap overflow under ASan).
TEST(FuzzRegressions, ProfileBinDatasetsOfDifferentWidthsAreRefused) {
  const fs::path path = test_dir() / "run.h5";
  for (std::vector<hsize_t> dims : {std::vector<hsize_t>{1, 1}, std::vector<hsize_t>{1}, std::vector<hsize_t>{1, 2, 2}}) {
    write_small_run(path);
    replace_dataset(path, "/profiles/y_vtheta", dims);
    const std::string m = error_of<FileError>([&] { (void)RunFileReader(path).profiles(); });
    EXPECT_NE(m.find("/profiles/y_vtheta: not one row of 2 bins per window like /profiles/y_nu"), std::string::npos) << m;
  }
}

// The whole wall log read at once with every column claiming 2^40 records.
TEST(FuzzRegressions, HugeWallLogIsRefusedBeforeAllocating) {
  const fs::path path = test_dir() / "run.h5";
  write_small_run(path);
  for (const char* c : {"t", "wall", "glued", "pid", "d", "x", "y", "z", "jx", "jy", "jz", "vb"})
    replace_dataset(path, std::string("/log/walls/") + c, {hsize_t{1} << 40},
                    std::string(c) == "wall" || std::string(c) == "glued" ? H5T_STD_U8LE
                    : std::string(c) == "pid"                            ? H5T_STD_I32LE
                                                                         : H5T_IEEE_F64LE);
  RunFileReader r(path);
  EXPECT_EQ(r.wall_count(), hsize_t{1} << 40);
  EXPECT_EQ(r.read_walls(0, 2).size(), 2u);  // a small range of a huge log is fine
  const std::string m = error_of<FileError>([&] { (void)r.read_walls(); });
  EXPECT_NE(m.find("/log/walls/t: claims 1099511627776 rows"), std::string::npos) << m;
}

// A glued sphere of radius 7e307 in a checkpoint with a valid checksum (fuzz_checkpoint): finite,
// positive, and larger than any glued sphere the configuration draws (at most particles.d_max / 2),
// which the glued-contact search assumes; its predictions were NaN and the root finder threw
// std::invalid_argument ("internal error"). Now the state is refused with one line.
TEST(FuzzRegressions, AGluedSphereLargerThanTheConfigurationDrawsIsRefused) {
  for (const double radius : {7.3e307, 0.5000001}) {
    CheckpointData d = ring_checkpoint();
    d.f64.at("glued.radius")[0] = radius;
    const fs::path path = test_dir() / "ckpt.h5";
    write_checkpoint_file(path, d);
    const std::string m = error_of<StateError>([&] { resume_from(path); });
    EXPECT_NE(m.find("state: glued particle 0 has radius"), std::string::npos) << m;
    EXPECT_NE(m.find("particles.d_max/2 = 0.5"), std::string::npos) << m;
  }
  resume_from([&] {
    const fs::path path = test_dir() / "ckpt.h5";
    write_checkpoint_file(path, ring_checkpoint());
    return path;
  }());
}

// A run-file column extended (its chunks unallocated) to 2^62 rows while the rest of its table
// holds three (fuzz_run_append): resume's open_append cuts every column to its table's shortest,
// and HDF5 visits every chunk of the rows cut — 7e13 of the writer's 64 Ki-row chunks, a resume
// that never ended. Such rows cannot be in the file; the writer refuses the file, the reader
// (which counts the shortest column) still reads it.
TEST(FuzzRegressions, AColumnClaimingFarMoreRowsThanTheFileHoldsIsNotCut) {
  const fs::path path = test_dir() / "run.h5";
  write_small_run(path);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t ds = H5Dopen2(f, "/series/ke_rot", H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    const hsize_t rows = hsize_t{1} << 62;
    EXPECT_GE(H5Dset_extent(ds, &rows), 0);
    H5Dclose(ds);
    H5Fclose(f);
  }
  EXPECT_EQ(RunFileReader(path).series().size(), 3u);
  const std::string m = error_of<FileError>([&] { (void)RunFileWriter::open_append(path); });
  EXPECT_NE(m.find("/series/ke_rot: claims 4611686018427387901 rows"), std::string::npos) << m;
  EXPECT_EQ(RunFileReader(path).series().size(), 3u);
}

// An include (or the configuration file itself) that is a device: reading /dev/zero never ended
// (memory grew until the process was killed); a terminal would block. Found by review while
// setting up the config target's includes, not by the fuzzer.
TEST(FuzzRegressions, ConfigIncludeOfADeviceIsRefused) {
  for (const char* device : {"/dev/zero", "/dev/null"}) {
    const std::string m = error_of<FileError>([&] { (void)parse_config_text(std::string("include = ") + device + "\n", {}); });
    EXPECT_EQ(m, std::string("cannot read config file ") + device + ": it is a device, not a file");
    EXPECT_EQ(error_of<FileError>([&] { (void)load_config(device, {}); }), m);
  }
}

// fuzz_run_file (crash-abc873b7): /series/events replaced by a 2-D dataset of zero width; series()
// indexed the empty column it read for each of the table's rows (UBSan: reference binding to null).
// Other columns and snapshot arrays of the wrong shape are refused the same way.
TEST(FuzzRegressions, TableColumnsOfTheWrongShapeAreRefused) {
  const fs::path path = test_dir() / "run.h5";
  struct Case {
    const char* dataset;
    std::vector<hsize_t> dims;
    hid_t type;
    const char* message;
  };
  const Case cases[] = {
      {"/series/events", {3, 0}, H5T_STD_I64LE, "/series/events: has 2 dimensions, expected a column"},
      {"/series/ke_rot", {3, 2}, H5T_IEEE_F64LE, "/series/ke_rot: has 2 dimensions, expected a column"},
      {"/log/walls/pid", {3, 1}, H5T_STD_I32LE, "/log/walls/pid: has 2 dimensions, expected a column"},
      {"/profiles/t_from", {1, 4, 2}, H5T_IEEE_F64LE, "/profiles/t_from: has 3 dimensions, expected a column"},
      {"/snapshots/t", {1, 1}, H5T_IEEE_F64LE, "/snapshots/t: has 2 dimensions, expected a column"},
      {"/snapshots/v", {1, 3, 2}, H5T_IEEE_F64LE, "/snapshots/v: not one [N][3] row per snapshot like /snapshots/r"},
      {"/snapshots/w", {1, 2, 3}, H5T_IEEE_F64LE, "/snapshots/w: not one [N][3] row per snapshot like /snapshots/r"},
  };
  for (const Case& c : cases) {
    write_small_run(path);
    replace_dataset(path, c.dataset, c.dims, c.type);
    const std::string m = error_of<FileError>([&] {
      RunFileReader r(path);
      (void)r.series();
      (void)r.read_walls();
      (void)r.profiles();
      (void)r.snapshot(0);
    });
    EXPECT_NE(m.find(c.message), std::string::npos) << m;
  }
}

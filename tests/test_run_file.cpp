// The run file (docs/run-file.md): everything written reads back, appends survive reopening,
// truncation to checkpoint lengths, chunked wall-log reading equals whole reading, bad files are
// refused with one line, and a writer killed at any moment leaves a file that resumes.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "core/error.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

fs::path test_dir() { return shearcell::testing::per_test_dir("shearcell_test_run_file"); }

template <class F> std::string file_error(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a FileError";
  return {};
}

// Deterministic contents: record / row i is a fixed function of i.
WallRecord wall_record(std::uint64_t i) {
  const double s = static_cast<double>(i);
  return {1e-4 * static_cast<double>(i / 3),  // repeated times, as simultaneous events give
          static_cast<std::uint8_t>(i % 4),
          static_cast<std::uint8_t>(i % 7 == 0),
          static_cast<std::int32_t>(i % 1999),
          0.9 + 0.01 * static_cast<double>(i % 21),
          std::sin(s), std::cos(s), 0.5 * std::sin(0.1 * s),
          1e-3 * s, -2e-3 * s, std::sqrt(s),
          std::sin(230.0 * 1e-4 * s)};
}

SeriesRow series_row(std::uint64_t i) {
  SeriesRow r;
  const double s = static_cast<double>(i);
  r.t = 0.0027 * s;
  r.ke_trans = 1 + s;
  r.ke_rot = 2 + s;
  r.scaled_energy = 3 + s;
  r.Ly = -s;
  r.work_top = 10 * s;
  r.work_bottom = 11 * s;
  r.work_inner = 12 * s;
  r.work_outer = 13 * s;
  r.work_glued = 14 * s;
  r.dissipated_pp = 15 * s;
  r.torque_top = 16 * s;
  r.torque_bottom = 17 * s;
  r.torque_inner = 18 * s;
  r.torque_outer = 19 * s;
  r.torque_glued = 20 * s;
  r.events = static_cast<std::int64_t>(1000 * i);
  r.collisions_pp = static_cast<std::int64_t>(700 * i);
  r.collisions_wall = static_cast<std::int64_t>(300 * i);
  r.yb = std::sin(s);
  return r;
}

ControllerRow controller_row(std::uint64_t i) {
  const double s = static_cast<double>(i);
  return {0.001 * s, 0.1 * std::sin(s), std::cos(s), 222 + s};
}

ProfileBins bins(int n, double base) {
  ProfileBins b;
  for (int k = 0; k < n; ++k) {
    b.nu.push_back(base + 0.01 * k);
    b.vtheta.push_back(base + 1 + k);
    b.vtheta_scaled.push_back(base + 2 + k);
    b.d.push_back(base + 3 + k);
    b.count.push_back(base + 4 + k);
  }
  return b;
}

ProfileWindow profile_window(std::uint64_t i, int ybins, int rbins) {
  const double s = static_cast<double>(i);
  return {0.5 * s, 0.5 * s + 0.5, static_cast<std::int64_t>(100 + i), bins(ybins, s), bins(rbins, -s)};
}

constexpr int kN = 7;  // particles in snapshots

Snapshot snapshot(std::uint64_t k) {
  Snapshot s;
  s.t = 0.25 * static_cast<double>(k);
  for (int i = 0; i < 3 * kN; ++i) {
    s.r.push_back(100.0 * static_cast<double>(k) + i);
    s.v.push_back(-100.0 * static_cast<double>(k) - i);
    s.w.push_back(0.5 * i + static_cast<double>(k));
  }
  return s;
}

RunHeader header() {
  RunHeader h;
  h.config = "[run]\nseed = 7\nduration = 10\n";
  h.geometry = "couette";
  h.n_particles = kN;
  h.r_inner = 8;
  h.r_outer = 12;
  h.height = 11.5;
  h.y_top = 11.5;
  h.top_omega = 10;
  h.bottom_mode = "oscillating";
  h.bottom_amplitude = 1;
  h.bottom_angular_frequency = 230;
  h.bottom_phase = 0.25;
  h.wall_period = 2 * 3.141592653589793 / 230;
  h.t_start = 0;
  h.t_end = 0;
  h.walls_logged = "top,bottom";
  return h;
}

constexpr int kYbins = 10, kRbins = 4;

RunLayout layout() {
  RunLayout l;
  for (int k = 0; k <= kYbins; ++k) l.y_edges.push_back(1.15 * k);
  for (int k = 0; k <= kRbins; ++k) l.r_edges.push_back(8 + k);
  for (int i = 0; i < kN; ++i) l.diameters.push_back(0.9 + 0.03 * i);
  l.glued = {{1, 2}, {11, 11}, {3, 4}, {1, 1.05}};
  return l;
}

struct Counts {
  std::uint64_t walls, series, controller, profiles, snapshots;
};

// Appends records / rows [from, to) of every table.
void append_all(RunFileWriter& w, const RunLengths& from, const Counts& n) {
  for (std::uint64_t i = from.walls; i < from.walls + n.walls; ++i) w.append_wall(wall_record(i));
  for (std::uint64_t i = from.series; i < from.series + n.series; ++i) w.append_series(series_row(i));
  for (std::uint64_t i = from.controller; i < from.controller + n.controller; ++i) w.append_controller(controller_row(i));
  for (std::uint64_t i = from.profiles; i < from.profiles + n.profiles; ++i)
    w.append_profile(profile_window(i, kYbins, kRbins));
  for (std::uint64_t k = from.snapshots; k < from.snapshots + n.snapshots; ++k) {
    const Snapshot s = snapshot(k);
    w.append_snapshot(s.t, s.r, s.v, s.w);
  }
}

// Every table of the file holds exactly the deterministic contents up to `n`.
void expect_contents(const RunFileReader& r, const RunLengths& n) {
  ASSERT_EQ(r.lengths(), n);
  const WallColumns walls = r.read_walls();
  ASSERT_EQ(walls.size(), n.walls);
  for (std::uint64_t i = 0; i < n.walls; ++i)
    if (walls[i] != wall_record(i)) {
      ADD_FAILURE() << "wall record " << i << " differs";
      break;
    }
  const auto series = r.series();
  ASSERT_EQ(series.size(), n.series);
  for (std::uint64_t i = 0; i < n.series; ++i) ASSERT_EQ(series[i], series_row(i)) << "series row " << i;
  const auto controller = r.controller();
  ASSERT_EQ(controller.size(), n.controller);
  for (std::uint64_t i = 0; i < n.controller; ++i) ASSERT_EQ(controller[i], controller_row(i)) << "controller row " << i;
  const Profiles p = r.profiles();
  ASSERT_EQ(p.windows.size(), n.profiles);
  for (std::uint64_t i = 0; i < n.profiles; ++i)
    ASSERT_EQ(p.windows[i], profile_window(i, kYbins, kRbins)) << "profile window " << i;
  const auto times = r.snapshot_times();
  ASSERT_EQ(times.size(), n.snapshots);
  for (std::uint64_t k = 0; k < n.snapshots; ++k) {
    const Snapshot s = r.snapshot(k), e = snapshot(k);
    EXPECT_EQ(times[k], e.t);
    EXPECT_EQ(s.t, e.t);
    EXPECT_EQ(s.r, e.r);
    EXPECT_EQ(s.v, e.v);
    EXPECT_EQ(s.w, e.w);
  }
}

}  // namespace

TEST(RunFile, EverythingWrittenReadsBack) {
  const fs::path p = test_dir() / "run.h5";
  const Counts n{200000, 10000, 5000, 300, 3};  // past every buffer size
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    EXPECT_EQ(w.ybins(), kYbins);
    EXPECT_EQ(w.rbins(), kRbins);
    EXPECT_EQ(w.snapshot_particles(), kN);
    append_all(w, {}, n);
    w.set_t_end(12.5);
    EXPECT_EQ(w.lengths(), (RunLengths{n.walls, n.series, n.controller, n.profiles, n.snapshots}));
    w.close();
  }
  const RunFileReader r(p);
  RunHeader expected = header();
  expected.program_version = SHEARCELL_VERSION;
  expected.t_end = 12.5;
  EXPECT_EQ(r.header(), expected);
  expect_contents(r, {n.walls, n.series, n.controller, n.profiles, n.snapshots});
  const Profiles prof = r.profiles();
  EXPECT_EQ(prof.y_edges, layout().y_edges);
  EXPECT_EQ(prof.r_edges, layout().r_edges);
  EXPECT_EQ(r.snapshot_diameters(), layout().diameters);
  EXPECT_EQ(r.glued(), layout().glued);
  EXPECT_EQ(r.column<double>("/series/ke_rot").size(), n.series);
  EXPECT_EQ(r.column<std::int64_t>("/series/events")[3], 3000);
  // Every dataset says its units.
  EXPECT_EQ(r.file().dataset("/log/walls/jy").attr_string("units"), "rho_s <d>^4/s");
  EXPECT_EQ(r.file().dataset("/profiles/y_vtheta").attr_string("units"), "<d>/s");
  EXPECT_EQ(r.file().dataset("/log/walls/wall").type(), h5::Type::u8);
  EXPECT_EQ(r.file().dataset("/log/walls/pid").type(), h5::Type::i32);
  EXPECT_EQ(r.file().root().attr_int("format_version"), 1);
}

TEST(RunFile, AppendsGoOnAcrossReopen) {
  const fs::path p = test_dir() / "run.h5";
  const Counts first{70000, 5000, 100, 10, 1}, second{50000, 3000, 50, 5, 2};
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, first);
    w.close();
  }
  {
    RunFileWriter w = RunFileWriter::open_append(p);
    const RunLengths at = w.lengths();
    EXPECT_EQ(at, (RunLengths{first.walls, first.series, first.controller, first.profiles, first.snapshots}));
    EXPECT_EQ(w.ybins(), kYbins);
    EXPECT_EQ(w.snapshot_particles(), kN);
    append_all(w, at, second);
    w.close();
  }
  expect_contents(RunFileReader(p), {first.walls + second.walls, first.series + second.series,
                                     first.controller + second.controller, first.profiles + second.profiles,
                                     first.snapshots + second.snapshots});
}

TEST(RunFile, ResumeTruncatesPastTheCheckpointAndGoesOnAppending) {
  const fs::path p = test_dir() / "run.h5";
  RunLengths checkpoint;
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, {80000, 500, 40, 12, 2});
    checkpoint = w.flush();
    EXPECT_EQ(checkpoint, (RunLengths{80000, 500, 40, 12, 2}));
    // Records past the checkpoint, some flushed, some only buffered when the run stops.
    RunLengths more = checkpoint;
    for (std::uint64_t i = 0; i < 70000; ++i) w.append_wall({-1, 9, 9, -1, -1, -1, -1, -1, -1, -1, -1, -1});
    for (int i = 0; i < 30; ++i) w.append_series(SeriesRow{});
    w.append_profile(profile_window(999, kYbins, kRbins));
    const Snapshot bogus = snapshot(999);
    w.append_snapshot(bogus.t, bogus.r, bogus.v, bogus.w);
    more = w.lengths();
    EXPECT_EQ(more.walls, checkpoint.walls + 70000);
    w.close();
  }
  {
    RunFileWriter w = RunFileWriter::open_append(p);
    w.truncate_to(checkpoint);
    EXPECT_EQ(w.lengths(), checkpoint);
    append_all(w, checkpoint, {1000, 20, 5, 3, 1});
    w.close();
  }
  expect_contents(RunFileReader(p), {81000, 520, 45, 15, 3});
}

TEST(RunFile, TruncatingToMoreThanTheFileHoldsIsAnError) {
  const fs::path p = test_dir() / "run.h5";
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, {100, 10, 0, 0, 0});
    w.close();
  }
  RunFileWriter w = RunFileWriter::open_append(p);
  const std::string msg = file_error([&] { w.truncate_to({100, 11, 0, 0, 0}); });
  EXPECT_EQ(msg, p.string() +
                     ": dataset /series/t: has 10 rows, fewer than the 11 the checkpoint expects (run file older "
                     "than the checkpoint?)");
}

// A resume whose checkpoint is newer than the run file is refused before anything is cut: the
// wall log (cut first) keeps every record a refusal of a later table would otherwise have dropped,
// and so do the records still buffered.
TEST(RunFile, ARefusedTruncationCutsNothing) {
  const fs::path p = test_dir() / "run.h5";
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, {100, 10, 4, 2, 1});
    w.close();
  }
  {
    RunFileWriter w = RunFileWriter::open_append(p);
    append_all(w, {100, 10, 4, 2, 1}, {7, 0, 0, 0, 0});  // buffered, not yet written
    for (const RunLengths& too_long : {RunLengths{50, 10, 4, 2, 2}, RunLengths{50, 11, 4, 2, 1},
                                       RunLengths{50, 10, 5, 2, 1}, RunLengths{50, 10, 4, 3, 1}})
      EXPECT_NE(file_error([&] { w.truncate_to(too_long); }).find("the checkpoint expects"), std::string::npos);
    EXPECT_EQ(w.lengths(), (RunLengths{107, 10, 4, 2, 1}));
    w.close();
  }
  expect_contents(RunFileReader(p), {107, 10, 4, 2, 1});
}

TEST(RunFile, ChunkedWallReadingEqualsWholeReading) {
  const fs::path p = test_dir() / "run.h5";
  const std::uint64_t n = 150001;
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, {n, 0, 0, 0, 0});
    w.close();
  }
  const RunFileReader r(p);
  const WallColumns whole = r.read_walls();
  ASSERT_EQ(whole.size(), n);
  for (std::uint64_t chunk : {std::uint64_t{1} << 20, std::uint64_t{65536}, std::uint64_t{9999}, std::uint64_t{1}}) {
    const std::uint64_t i0 = chunk == 1 ? n - 50 : 0;  // one record at a time: only the tail
    WallLogCursor c = r.walls(chunk, i0);
    WallColumns part;
    std::uint64_t next = i0, chunks = 0;
    while (c.next(part)) {
      ASSERT_EQ(part.first, next);
      ASSERT_LE(part.size(), chunk);
      for (std::size_t k = 0; k < part.size(); ++k) ASSERT_EQ(part[k], whole[next + k]) << "chunk " << chunk;
      next += part.size();
      ++chunks;
    }
    EXPECT_EQ(next, n);
    EXPECT_EQ(chunks, (n - i0 + chunk - 1) / chunk);
    EXPECT_TRUE(part.empty());
  }
  // A sub-range.
  WallLogCursor c = r.walls(1000, 12345, 23456);
  WallColumns part;
  std::uint64_t next = 12345;
  while (c.next(part)) next += part.size();
  EXPECT_EQ(next, 23456u);
  EXPECT_EQ(r.read_walls(500, 510).t, std::vector<double>(whole.t.begin() + 500, whole.t.begin() + 510));
  EXPECT_EQ(file_error([&] { (void)r.read_walls(n - 1, n + 1); }),
            p.string() + ": group /log/walls: cannot read records [150000, 150002) (the log has 150001)");
}

TEST(RunFile, WallLowerBoundFindsTheFirstRecordAtATime) {
  const fs::path p = test_dir() / "run.h5";
  {
    RunFileWriter w = RunFileWriter::create(p, header(), layout());
    append_all(w, {}, {100000, 0, 0, 0, 0});
    w.close();
  }
  const RunFileReader r(p);
  const std::vector<double> t = r.read_walls().t;
  for (double time : {-1.0, 0.0, 1e-4, 0.5, 1.23456, 3.3332, 3.3333, 100.0}) {
    const auto expected = static_cast<std::uint64_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin());
    EXPECT_EQ(r.wall_lower_bound(time), expected) << "t = " << time;
  }
}

TEST(RunFile, FutureAndUnknownVersionsAreRefused) {
  const fs::path p = test_dir() / "run.h5";
  RunFileWriter::create(p, header(), layout()).close();
  {
    h5::File f = h5::File::open_write(p);
    f.root().set_attr("format_version", 2);
    f.close();
  }
  const std::string expected = p.string() + ": run file format version 2 is newer than this program supports (1)";
  EXPECT_EQ(file_error([&] { RunFileReader r(p); }), expected);
  EXPECT_EQ(file_error([&] { (void)RunFileWriter::open_append(p); }), expected);
  {
    h5::File f = h5::File::open_write(p);
    f.root().set_attr("format_version", 0);
    f.close();
  }
  EXPECT_EQ(file_error([&] { RunFileReader r(p); }),
            p.string() + ": run file format version 0 is not one this program reads (1)");
}

TEST(RunFile, OtherHdf5FilesAreNotRunFiles) {
  const fs::path dir = test_dir();
  {
    h5::File f = h5::File::create(dir / "other.h5");
    f.root().create_dataset<double>("x").append(std::vector<double>{1, 2});
    f.close();
  }
  EXPECT_EQ(file_error([&] { RunFileReader r(dir / "other.h5"); }),
            (dir / "other.h5").string() + ": not a shearcell run file (no format_version attribute)");
  {
    h5::File f = h5::File::create(dir / "versioned.h5");
    f.root().set_attr("format_version", 1);
    f.close();
  }
  EXPECT_EQ(file_error([&] { RunFileReader r(dir / "versioned.h5"); }),
            (dir / "versioned.h5").string() + ": not a shearcell run file (no group /log/walls)");
}

TEST(RunFile, ForeignMissingAndTruncatedFilesAreRefusedWithOneLine) {
  const fs::path dir = test_dir();
  const fs::path text = dir / "run.h5";
  std::ofstream(text) << "t,wall,pid\n0.1,0,3\n";
  EXPECT_EQ(file_error([&] { RunFileReader r(text); }), text.string() + ": not an HDF5 file");
  EXPECT_EQ(file_error([&] { RunFileReader r(dir / "missing.h5"); }),
            (dir / "missing.h5").string() + ": cannot open (no such file)");

  const fs::path good = dir / "good.h5";
  {
    RunFileWriter w = RunFileWriter::create(good, header(), layout());
    append_all(w, {}, {300000, 1000, 100, 10, 2});
    w.close();
  }
  const fs::path half = dir / "half.h5";
  fs::copy_file(good, half);
  fs::resize_file(half, fs::file_size(good) / 2);
  const std::string msg = file_error([&] {
    RunFileReader r(half);
    (void)r.read_walls();
    (void)r.series();
  });
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_EQ(msg.rfind(half.string() + ": ", 0), 0u) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(file_error([&] { (void)RunFileWriter::open_append(half); }).find("truncated"), std::string::npos);
}

TEST(RunFile, MismatchedProfileOrSnapshotSizesAreProgrammingErrors) {
  const fs::path p = test_dir() / "run.h5";
  RunFileWriter w = RunFileWriter::create(p, header(), layout());
  EXPECT_THROW(w.append_profile(profile_window(0, kYbins + 1, kRbins)), std::invalid_argument);
  const std::vector<double> short_r(3 * kN - 3);
  const Snapshot s = snapshot(0);
  EXPECT_THROW(w.append_snapshot(0, short_r, s.v, s.w), std::invalid_argument);
  EXPECT_EQ(w.lengths(), RunLengths{});
}

TEST(RunFile, NoProfileBinsAndNoGluedParticles) {
  const fs::path p = test_dir() / "run.h5";
  {
    RunLayout l;
    l.diameters = {1.0};
    RunFileWriter w = RunFileWriter::create(p, header(), l);
    EXPECT_EQ(w.ybins(), 0);
    EXPECT_EQ(w.rbins(), 0);
    w.append_profile({0, 0.5, 10, {}, {}});
    const std::vector<double> r{1, 2, 3}, v{4, 5, 6}, om{7, 8, 9};
    w.append_snapshot(0.5, r, v, om);
    w.close();
  }
  const RunFileReader r(p);
  const Profiles prof = r.profiles();
  ASSERT_EQ(prof.windows.size(), 1u);
  EXPECT_EQ(prof.windows[0].n_samples, 10);
  EXPECT_TRUE(prof.windows[0].y.nu.empty());
  EXPECT_TRUE(r.glued().x.empty());
  EXPECT_EQ(r.snapshot(0).w, (std::vector<double>{7, 8, 9}));
}

// A child process appends and flushes without end and reports each flush's lengths through a
// pipe; it is killed with SIGKILL at a different moment each round. The file must then open,
// hold every reported record, truncate to the last report and go on appending.
TEST(RunFile, WriterKilledAtAnyMomentLeavesAResumableFile) {
  const fs::path dir = test_dir();
  for (int round = 0; round < 6; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const fs::path p = dir / ("run" + std::to_string(round) + ".h5");
    RunFileWriter::create(p, header(), layout()).close();
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(fds[0]);
      try {
        RunFileWriter w = RunFileWriter::open_append(p);
        RunLengths at{};
        for (;;) {
          append_all(w, at, {7001, 13, 3, 1, (at.walls / 7001) % 4 == 0 ? 1u : 0u});
          at = w.flush();
          if (write(fds[1], &at, sizeof at) != sizeof at) _exit(3);
        }
      } catch (...) {
        _exit(2);
      }
    }
    close(fds[1]);
    // Kills and reaps the writer if the test stops early; once reaped (pid = 0) its pid may
    // already belong to another process, which must not be signalled.
    struct Reaper {
      pid_t pid;
      ~Reaper() {
        if (pid <= 0) return;
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
      }
    } reaper{child};
    RunLengths last{};
    for (int reports = 0; reports < 2 + round; ++reports)
      ASSERT_EQ(read(fds[0], &last, sizeof last), static_cast<ssize_t>(sizeof last)) << "the writer died early";
    usleep(static_cast<useconds_t>(round * 1300));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    reaper.pid = 0;
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer exited by itself, status " << status;
    // It may have flushed once more after the last report we read.
    RunLengths extra;
    while (read(fds[0], &extra, sizeof extra) == static_cast<ssize_t>(sizeof extra)) last = extra;
    close(fds[0]);

    {
      const RunFileReader r(p);
      const RunLengths on_disk = r.lengths();
      EXPECT_GE(on_disk.walls, last.walls);
      EXPECT_GE(on_disk.series, last.series);
      const WallColumns w = r.read_walls(0, last.walls);
      for (std::uint64_t i = 0; i < last.walls; ++i) ASSERT_EQ(w[i], wall_record(i)) << "record " << i;
    }
    RunFileWriter w = RunFileWriter::open_append(p);
    w.truncate_to(last);
    append_all(w, last, {5000, 7, 2, 1, 1});
    w.close();
    expect_contents(RunFileReader(p), {last.walls + 5000, last.series + 7, last.controller + 2, last.profiles + 1,
                                       last.snapshots + 1});
  }
}

// While a writer runs (here: a child holding the file open with appends past its last flush),
// readers see the file as of that flush, and a second writer is locked out with one line.
TEST(RunFile, ReadersSeeTheLastFlushWhileAWriterRuns) {
  const fs::path p = test_dir() / "run.h5";
  RunFileWriter::create(p, header(), layout()).close();
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(fds[0]);
    try {
      RunFileWriter w = RunFileWriter::open_append(p);
      append_all(w, {}, {1000, 10, 2, 1, 1});
      const RunLengths at = w.flush();
      append_all(w, at, {140000, 5000, 0, 0, 1});  // whole chunks written, not flushed
      if (write(fds[1], &at, sizeof at) != sizeof at) _exit(3);
      pause();
    } catch (...) {
      _exit(2);
    }
    _exit(0);
  }
  close(fds[1]);
  struct Reaper {
    pid_t pid;
    ~Reaper() {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  } reaper{child};
  RunLengths flushed{};
  ASSERT_EQ(read(fds[0], &flushed, sizeof flushed), static_cast<ssize_t>(sizeof flushed));
  close(fds[0]);
  expect_contents(RunFileReader(p), flushed);
  const std::string msg = file_error([&] { (void)RunFileWriter::open_append(p); });
  EXPECT_EQ(msg.rfind(p.string() + ": cannot open for writing (file is locked", 0), 0u) << msg;
}

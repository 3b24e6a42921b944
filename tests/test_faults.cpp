// Faults (docs/checkpoints.md): a full disk, a read-only output directory and SIGKILL at random
// moments, also in the middle of a checkpoint write and at every single write of a run-file
// flush. Each time: one clear error line (exit 4), the newest complete checkpoint intact, no
// half-written file that looks valid, and a resume that ends bit-identical to a straight run.
//
// The disk-full and read-only cases use a small tmpfs in a private mount namespace
// (`unshare -m`, or `unshare -rm` without root); where mounting is not allowed (a container
// without CAP_SYS_ADMIN) they skip with the reason, and the file-size-limit cases (RLIMIT_FSIZE,
// SIGXFSZ ignored, so writes fail with EFBIG) still exercise the run's own writes everywhere.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <dlfcn.h>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/run_compare.hpp"

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// pwrite interposer: a forked writer can be made to die (SIGKILL) right before its K-th write.
// Unarmed (always, except in that child) it only forwards to the C library.
namespace {
long g_kill_before_write = -1;
}
extern "C" ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  using Fn = ssize_t (*)(int, const void*, size_t, off_t);
  static const Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pwrite"));
  if (g_kill_before_write >= 0 && g_kill_before_write-- == 0) raise(SIGKILL);
  return real(fd, buf, n, off);
}
extern "C" ssize_t pwrite64(int fd, const void* buf, size_t n, off_t off) { return pwrite(fd, buf, n, off); }

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

const double kEvery = 0.04;  // s, run.checkpoint_every of the runs below
const std::string kSettings =
    " --set run.seed=5 --set run.duration=0.32 --set run.checkpoint_every=0.04 --set run.checkpoint_wall=0"
    " --set output.profile_window=0.08 --set output.profile_dt=0.01 --set output.snapshot_dt=0.08";

fs::path scratch(const std::string& name) { return testing::scratch_path("faults", name); }

std::string empty_config() { return testing::empty_config_file("faults"); }

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

using testing::expect_same_log;

// The newest checkpoint, which must load (and pass its checksum) without skipping any.
LoadedCheckpoint newest(const fs::path& dir) {
  LoadedCheckpoint c = CheckpointStore(dir).load_newest_valid();
  EXPECT_TRUE(c.skipped.empty()) << dir << ": " << c.skipped.front().reason;
  return c;
}

void expect_same_state(const fs::path& a, const fs::path& b) {
  const EngineState x = load_engine_state(newest(a).data), y = load_engine_state(newest(b).data);
  ASSERT_EQ(x.time, y.time);
  ASSERT_EQ(x.totals.events, y.totals.events);
  ASSERT_EQ(x.particles.size(), y.particles.size());
  for (std::size_t i = 0; i < x.particles.size(); ++i) {
    ASSERT_EQ(x.particles[i].r, y.particles[i].r) << i;
    ASSERT_EQ(x.particles[i].v, y.particles[i].v) << i;
    ASSERT_EQ(x.particles[i].w, y.particles[i].w) << i;
    ASSERT_EQ(x.particles[i].t, y.particles[i].t) << i;
  }
}

// No temporary or part file is left that could be mistaken for output.
void expect_no_leftovers(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    EXPECT_FALSE(n.ends_with(".tmp") || n.ends_with(".part") || n.ends_with(".journal")) << e.path();
  }
}

// What a run left after it stopped on a full disk: the newest complete checkpoint loads and
// passes its checksum, the run file holds at least what it claims and that is the straight
// run's, and nothing half-written stays.
void expect_consistent_after_failure(const fs::path& dir, const fs::path& straight) {
  expect_no_leftovers(dir);
  if (!fs::exists(dir / "run.h5")) {
    EXPECT_FALSE(fs::exists(dir / "checkpoints")) << "a run that never started leaves no checkpoints";
    return;
  }
  const LoadedCheckpoint c = newest(dir);
  const RunFileReader r(dir / "run.h5");
  const RunLengths have = r.lengths(), claimed = c.data.run_lengths;
  EXPECT_GE(have.walls, claimed.walls);
  EXPECT_GE(have.series, claimed.series);
  EXPECT_GE(have.profiles, claimed.profiles);
  EXPECT_GE(have.snapshots, claimed.snapshots);
  const RunFileReader ref(straight / "run.h5");
  const WallColumns a = r.read_walls(0, claimed.walls), b = ref.read_walls(0, claimed.walls);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "wall record " << i;
  const auto sa = r.series(), sb = ref.series();
  for (std::size_t i = 0; i < claimed.series; ++i) ASSERT_EQ(sa[i], sb[i]) << "series row " << i;
}

class Faults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    straight_ = new fs::path(scratch("straight"));
    const auto r = run_command(shearcell_bin() + " run " + empty_config() + kSettings + " --out " + straight_->string());
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { delete straight_; }
  static fs::path* straight_;
};
fs::path* Faults::straight_ = nullptr;

// ------------------------------------------------------------------------------ mount helpers

using shearcell::testing::analyze_bin;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// "unshare -m" (root) or "unshare -rm" (user namespaces) if either may mount a tmpfs here,
// else empty and `why` says what failed.
std::string mount_namespace(std::string& why) {
  static std::string prefix, reason;
  static bool probed = false;
  if (!probed) {
    probed = true;
    const fs::path mnt = scratch("probe-mnt");
    fs::create_directories(mnt);
    for (const char* p : {"unshare -m", "unshare -rm"}) {
      const auto r = run_command(std::string(p) + " sh -c " +
                                 quoted("mount -t tmpfs -o size=64k tmpfs " + mnt.string() + " && mount -o remount,ro " +
                                        mnt.string()));
      if (r.status == 0) {
        prefix = p;
        break;
      }
      reason += std::string(reason.empty() ? "" : "; ") + p + ": " + r.output;
    }
    while (!reason.empty() && reason.back() == '\n') reason.pop_back();
  }
  why = "cannot mount a tmpfs in a private mount namespace (" + reason + ")";
  return prefix;
}

// Runs `script` in a private mount namespace with a tmpfs of `kib` KiB mounted on `mnt`; the
// mount vanishes with the namespace, so the script copies out what is to be checked.
testing::CommandResult in_tmpfs(const std::string& ns, const fs::path& mnt, int kib, const std::string& script) {
  fs::create_directories(mnt);
  return run_command(ns + " sh -c " +
                     quoted("set -u; mount -t tmpfs -o size=" + std::to_string(kib) + "k tmpfs " + mnt.string() +
                            " || exit 90; " + script));
}

// ---------------------------------------------------------------------------------- disk full

// A tmpfs too small for the whole run, at several sizes so that the disk fills during a log
// flush at some and during a checkpoint write at others; then the tmpfs grows and the run
// resumes in place.
TEST_F(Faults, DiskFullStopsWithOneLineKeepsTheNewestCheckpointAndResumesIdentically) {
  std::string why;
  const std::string ns = mount_namespace(why);
  if (ns.empty()) GTEST_SKIP() << why;
  const std::uintmax_t full = fs::file_size(*straight_ / "run.h5");
  int in_log = 0, in_checkpoint = 0;
  for (double fraction : {0.45, 0.6, 0.75, 0.9, 1.05}) {
    const int kib = static_cast<int>(fraction * static_cast<double>(full) / 1024.0);
    SCOPED_TRACE("tmpfs of " + std::to_string(kib) + " KiB");
    const fs::path mnt = scratch("mnt"), out = scratch("out-" + std::to_string(kib));
    fs::create_directories(out);
    const std::string run = mnt.string() + "/run";
    const auto r = in_tmpfs(
        ns, mnt, kib,
        shearcell_bin() + " run " + empty_config() + kSettings + " --out " + run + " >" + out.string() +
            "/first.log 2>&1; echo $? >" + out.string() + "/first.rc; cp -a " + run + " " + out.string() +
            "/failed; mount -o remount,size=64m " + mnt.string() + " && " + shearcell_bin() + " resume " + run +
            " >" + out.string() + "/resume.log 2>&1; echo $? >" + out.string() + "/resume.rc; cp -a " + run + " " +
            out.string() + "/resumed");
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string msg = read_text(out / "first.log");
    ASSERT_EQ(std::stoi(read_text(out / "first.rc")), 4) << msg;
    EXPECT_EQ(lines(msg), 1) << msg;
    EXPECT_NE(msg.find("No space left on device"), std::string::npos) << msg;
    const bool log = msg.find("run.h5") != std::string::npos, ckpt = msg.find("ckpt-") != std::string::npos;
    EXPECT_TRUE(log || ckpt) << "names the file: " << msg;
    in_log += log && !ckpt;
    in_checkpoint += ckpt;
    expect_consistent_after_failure(out / "failed", *straight_);
    const std::string resumed = read_text(out / "resume.log");
    ASSERT_EQ(std::stoi(read_text(out / "resume.rc")), 0) << resumed;
    expect_same_log(*straight_, out / "resumed");
    expect_same_state(*straight_, out / "resumed");
    expect_no_leftovers(out / "resumed");
  }
  std::cout << "[ disk full ] failures in a run-file write: " << in_log << ", in a checkpoint write: " << in_checkpoint
            << "\n";
  EXPECT_GT(in_log + in_checkpoint, 0);
}

// Runs `cmd` through /bin/sh with RLIMIT_FSIZE = limit bytes and SIGXFSZ ignored, so a write
// past the limit fails with EFBIG ("File too large") as one past a full disk fails with ENOSPC.
testing::CommandResult run_with_file_limit(const std::string& cmd, rlim_t limit) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec
    const struct rlimit rl{limit, limit};
    if (::setrlimit(RLIMIT_FSIZE, &rl) != 0) ::_exit(91);
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  testing::CommandResult r;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) r.output.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int st = 0;
  ::waitpid(pid, &st, 0);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST_F(Faults, FileSizeLimitStopsWithOneLineAndResumesIdentically) {
  const std::uintmax_t full = fs::file_size(*straight_ / "run.h5");
  for (double fraction : {0.35, 0.7}) {
    SCOPED_TRACE("limit " + std::to_string(fraction) + " of the run file");
    const fs::path dir = scratch("limited-" + std::to_string(fraction));
    const auto r = run_with_file_limit(shearcell_bin() + " run " + empty_config() + kSettings + " --out " + dir.string(),
                                       static_cast<rlim_t>(fraction * static_cast<double>(full)));
    ASSERT_EQ(r.status, 4) << r.output;
    EXPECT_EQ(lines(r.output), 1) << r.output;
    EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find((dir / "run.h5").string()), std::string::npos) << "names the file: " << r.output;
    ASSERT_TRUE(fs::exists(dir / "run.h5")) << "failed past the first checkpoint";
    expect_consistent_after_failure(dir, *straight_);
    const auto again = run_command(shearcell_bin() + " resume " + dir.string());
    ASSERT_EQ(again.status, 0) << again.output;
    expect_same_log(*straight_, dir);
    expect_same_state(*straight_, dir);
    expect_no_leftovers(dir);
  }
}

// A checkpoint that does not fit: the store throws one line naming the file, removes the
// half-written .tmp and keeps every older checkpoint loadable.
TEST(CheckpointStoreFaults, ACheckpointWriteThatFailsLeavesTheOlderOnesIntact) {
  const fs::path dir = scratch("store");
  CheckpointData d;
  d.config = "[run]\n";
  d.f64["big"] = std::vector<double>(200000, 1.5);  // 1.6 MB
  d.u64["n"] = {7};
  CheckpointStore store(dir, 3);
  d.t = 1.0;
  store.save(d);
  d.t = 2.0;
  store.save(d);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const struct rlimit rl{500000, 500000};
    ::setrlimit(RLIMIT_FSIZE, &rl);
    d.t = 3.0;
    try {
      store.save(d);
    } catch (const FileError& e) {
      const std::string m = e.what();
      const bool ok = m.find("ckpt-000003.h5.tmp") != std::string::npos && m.find("File too large") != std::string::npos &&
                      m.find('\n') == std::string::npos;
      ::_exit(ok ? 0 : 2);
    }
    ::_exit(1);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  ASSERT_EQ(WEXITSTATUS(st), 0) << "1: the save succeeded; 2: wrong message";
  EXPECT_FALSE(fs::exists(dir / "checkpoints" / "ckpt-000003.h5.tmp"));
  const auto list = store.list();
  ASSERT_EQ(list.size(), 2u);
  const LoadedCheckpoint c = store.load_newest_valid();
  EXPECT_TRUE(c.skipped.empty());
  EXPECT_EQ(c.data.t, 2.0);
  EXPECT_EQ(c.data.f64.at("big").size(), 200000u);
}

// ------------------------------------------------------------------------ read-only directory

TEST_F(Faults, ReadOnlyOutputIsRefusedWithOneLineAndNothingHalfWritten) {
  std::string why;
  const std::string ns = mount_namespace(why);
  if (ns.empty()) GTEST_SKIP() << why;
  const fs::path mnt = scratch("ro-mnt"), out = scratch("ro-out");
  fs::create_directories(out);
  const std::string m = mnt.string(), o = out.string();
  // Into a read-only file system: a new run (into an existing and a new directory), resuming a
  // run kept there, and analysis results (HDF5 and CSV) written there.
  const auto r = in_tmpfs(
      ns, mnt, 16384,
      "mkdir " + m + "/empty && cp -a " + straight_->string() + " " + m + "/done && " + shearcell_bin() +
          " run " + empty_config() + kSettings + " --until 0.2 --out " + m + "/half >/dev/null 2>&1 && "
          "mount -o remount,ro " + m + " && "
          "(" + shearcell_bin() + " run " + empty_config() + kSettings + " --out " + m + "/empty; echo $? >" + o + "/run.rc) >" + o + "/run.log 2>&1; "
          "(" + shearcell_bin() + " run " + empty_config() + kSettings + " --out " + m + "/new; echo $? >" + o + "/new.rc) >" + o + "/new.log 2>&1; "
          "(" + shearcell_bin() + " resume " + m + "/half; echo $? >" + o + "/resume.rc) >" + o + "/resume.log 2>&1; "
          "(" + analyze_bin() + " energy " + m + "/done/run.h5 --out " + m + "/energy.h5; echo $? >" + o + "/energy.rc) >" + o + "/energy.log 2>&1; "
          "(" + analyze_bin() + " export " + m + "/done/run.h5 --dataset /series --out " + m + "/series.csv; echo $? >" + o + "/export.rc) >" + o + "/export.log 2>&1; "
          "ls -R " + m + " >" + o + "/after.ls; cp -a " + m + "/half " + o + "/half");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* what : {"run", "new", "resume", "energy", "export"}) {
    SCOPED_TRACE(what);
    const std::string msg = read_text(out / (std::string(what) + ".log"));
    EXPECT_EQ(std::stoi(read_text(out / (std::string(what) + ".rc"))), 4) << msg;
    EXPECT_EQ(lines(msg), 1) << msg;
    EXPECT_NE(msg.find("Read-only file system"), std::string::npos) << msg;
    EXPECT_NE(msg.find(m), std::string::npos) << "names the file: " << msg;
  }
  // Nothing was written: the listing holds only what was there before the remount.
  const std::string ls = read_text(out / "after.ls");
  for (const char* name : {"energy", "series", ".tmp", ".part", ".journal", "new:"})
    EXPECT_EQ(ls.find(name), std::string::npos) << name << " in\n" << ls;
  // The run kept there still resumes once it is writable again.
  const auto again = run_command(shearcell_bin() + " resume " + (out / "half").string());
  ASSERT_EQ(again.status, 0) << again.output;
  expect_same_log(*straight_, out / "half");
  expect_same_state(*straight_, out / "half");
}

// ---------------------------------------------------------------------------- SIGKILL trials

// Exhaustively: a writer killed right before each single write (data, journal or in-place
// metadata) of one run-file flush leaves a file that opens, holds everything of the flush before,
// truncates to it and goes on. Without the flush journal (docs/checkpoints.md) a handful of these
// kill points leave a file whose wall log cannot be read.
WallRecord record(std::uint64_t i) {
  const double s = static_cast<double>(i);
  return {1e-4 * s, static_cast<std::uint8_t>(i % 4), static_cast<std::uint8_t>(i % 5 == 0),
          static_cast<std::int32_t>(i % 997), 1.0 + 0.01 * (i % 7), std::sin(s), std::cos(s), 0.1 * s,
          s, -s, 2 * s, std::sin(0.3 * s)};
}

void append_some(RunFileWriter& w, RunLengths& at, std::uint64_t walls, double t) {
  for (std::uint64_t i = 0; i < walls; ++i) w.append_wall(record(at.walls + i));
  at.walls += walls;
  for (int k = 0; k < 5; ++k) {
    SeriesRow r;
    r.t = static_cast<double>(at.series);
    r.events = static_cast<std::int64_t>(at.series);
    w.append_series(r);
    ++at.series;
  }
  ProfileWindow p;
  p.t_from = t;
  p.t_to = t + 1;
  for (ProfileBins* b : {&p.y, &p.r}) b->nu = b->vtheta = b->vtheta_scaled = b->d = b->count = {t, 2 * t};
  w.append_profile(p);
  ++at.profiles;
  const std::vector<double> v(6, t);
  w.append_snapshot(t, v, v, v);
  ++at.snapshots;
  w.set_t_end(t);
}

TEST(FlushKills, AKillBeforeWritesOfAFlushLeavesAResumableFile) {
  const fs::path file = scratch("flush-kill") / "run.h5";
  fs::create_directories(file.parent_path());
  RunHeader h;
  h.n_particles = 2;
  RunLayout layout;
  layout.y_edges = layout.r_edges = {0, 1, 2};
  layout.diameters = {1, 1};
  const fs::path pristine = file.parent_path() / "pristine.h5";
  int points = 0;
  // Three flushes of `before` wall records each, then one of `batch` more: within one wall chunk
  // of the file (8192 records: 9000 to 12000), and across a chunk boundary and the writer's
  // 65536-record buffer (63000 to 66000).
  for (const auto& [before, batch] : {std::pair<std::uint64_t, std::uint64_t>{3000, 3000}, {21000, 3000}}) {
    RunLengths base{};
    {
      RunFileWriter w = RunFileWriter::create(pristine, h, layout);
      for (int f = 0; f < 3; ++f) {
        append_some(w, base, before, f);
        w.flush();
      }
      w.close();
    }
    // Every one of the first 32 writes of the flush, then every 8th (a flush makes ~200 writes;
    // each point costs a run-file copy and a fork).
    const long stride = 8;
    const int points_before = points;
    for (long k = 0;; k += k < 32 ? 1 : stride) {
      SCOPED_TRACE("batch " + std::to_string(batch) + ", killed before write " + std::to_string(k));
      fs::copy_file(pristine, file, fs::copy_options::overwrite_existing);
      const pid_t pid = ::fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        RunFileWriter w = RunFileWriter::open_append(file);
        w.truncate_to(base);
        RunLengths at = base;
        append_some(w, at, batch, 9);
        g_kill_before_write = k;
        w.flush();
        g_kill_before_write = -1;
        ::_exit(0);
      }
      int st = 0;
      ::waitpid(pid, &st, 0);
      const bool finished = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      ASSERT_TRUE(finished || (WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL)) << st;
      {
        const RunFileReader r(file);
        const RunLengths l = r.lengths();
        ASSERT_GE(l.walls, base.walls);
        ASSERT_GE(l.snapshots, base.snapshots);
        ASSERT_GE(l.profiles, base.profiles);
        const WallColumns c = r.read_walls(0, base.walls);
        for (std::uint64_t i = 0; i < base.walls; i += 97) ASSERT_EQ(c[i], record(i)) << i;
        ASSERT_EQ(r.series().size() >= base.series, true);
        ASSERT_EQ(r.snapshot(base.snapshots - 1).t, 2.0);
      }
      {
        RunFileWriter w = RunFileWriter::open_append(file);
        w.truncate_to(base);
        RunLengths at = base;
        append_some(w, at, 10, 5);
        w.close();
        const RunFileReader r(file);
        ASSERT_EQ(r.lengths(), at);
        const WallColumns c = r.read_walls(0, at.walls);
        for (std::uint64_t i = 0; i < at.walls; i += 97) ASSERT_EQ(c[i], record(i)) << i;
        ASSERT_EQ(c[at.walls - 1], record(at.walls - 1));
      }
      ++points;
      if (finished) {
        std::cout << "[ flush kills ] " << points - points_before << " kill points among the " << k << " writes of a flush of "
                  << batch << " records after " << base.walls << "\n";
        break;
      }
    }
  }
  EXPECT_GT(points, 80) << "a flush has many writes: the interposer did not see them";
}


// Seeded SIGKILL trials of whole runs (the long version is scripts/kill-trials.sh): half at a
// random moment of the run, half in the middle of a checkpoint write, held open there by the
// test hook SHEARCELL_TEST_CHECKPOINT_PAUSE_MS. Each resumes from the newest complete
// checkpoint there was at the kill (so it loses less than run.checkpoint_every of simulated
// time) and finishes bit-identical to the straight run.
struct Killed {
  std::uint64_t newest_seq = 0;  // newest complete checkpoint at the kill
  double newest_t = 0;
  bool mid_checkpoint = false;   // a .tmp checkpoint existed at the kill
};

pid_t spawn(const std::string& cmd, const char* pause_ms) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (pause_ms) ::setenv("SHEARCELL_TEST_CHECKPOINT_PAUSE_MS", pause_ms, 1);
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

bool has_tmp(const fs::path& ckpts) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(ckpts, ec))
    if (e.path().filename().string().ends_with(".h5.tmp")) return true;
  return false;
}

TEST_F(Faults, SigkillTrialsResumeFromTheNewestCheckpointAndEndIdentical) {
  std::mt19937_64 rng(20261213);
  const int trials = 6;
  int mid = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const bool in_checkpoint = trial % 2 == 1;
    const fs::path dir = scratch("kill-" + std::to_string(trial));
    const fs::path ckpts = dir / "checkpoints";
    SCOPED_TRACE("trial " + std::to_string(trial) + (in_checkpoint ? " (mid-checkpoint)" : " (run)"));
    // A kill at a random moment of the run: on a fast machine the run may end first, so the
    // window shrinks until the kill lands (the harness's timing, not a result of the run).
    const int k = std::uniform_int_distribution<int>(2, 6)(rng);  // the k-th checkpoint write
    const int at_ms = std::uniform_int_distribution<int>(0, 140)(rng);
    int delay_ms = std::uniform_int_distribution<int>(0, 600)(rng);
    Killed at;
    int st = 0;
    for (int attempt = 0; attempt < 8; ++attempt, delay_ms /= 2) {
      fs::remove_all(dir);
      const pid_t pid = spawn(shearcell_bin() + " run " + empty_config() + kSettings + " --out " + dir.string(),
                              in_checkpoint ? "150" : nullptr);
      ASSERT_GT(pid, 0);
      if (in_checkpoint) {
        // Killed at a random moment of the k-th checkpoint write's first pause.
        for (int seen = 0; seen < k;) {
          while (!has_tmp(ckpts)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
          if (++seen == k) break;
          while (has_tmp(ckpts)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(at_ms));
      } else {
        while (!fs::exists(dir / "run.h5")) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      }
      at.mid_checkpoint = has_tmp(ckpts);
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      if (WIFSIGNALED(st)) break;
      ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "the run failed before the kill";
    }
    ASSERT_TRUE(WIFSIGNALED(st)) << "the run always finished before the kill";
    mid += at.mid_checkpoint;
    const auto list = CheckpointStore(dir).list();
    ASSERT_FALSE(list.empty());
    at.newest_seq = list.front().seq;
    at.newest_t = read_checkpoint_file(list.front().path).t;
    const auto r = run_command(shearcell_bin() + " resume " + dir.string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.output.find("skipped"), std::string::npos) << "resumed from the newest: " << r.output;
    expect_same_log(*straight_, dir);
    expect_same_state(*straight_, dir);
    expect_no_leftovers(dir);
    if (in_checkpoint) {
      // The checkpoint being written was at t = (seq - 1) * every; the one resumed from is it (the
      // kill came after its rename) or the one before.
      EXPECT_GE(at.newest_t, (static_cast<double>(at.newest_seq) - 1.0) * kEvery - 1e-12);
    }
  }
  EXPECT_GE(mid, trials / 2) << "the mid-checkpoint kills did not land in a checkpoint write";
}

}  // namespace
}  // namespace shearcell

// Ordinary mistakes must never destroy or silently change a run (docs/reliability.md): a second
// process on the same directory, deleted or damaged checkpoints, a flipped bit, a run file cut
// short or grown, a closed terminal, reading a run while it is written, and a second writer
// arriving during a flush. Each test checks the run's files before and after and that what
// survives resumes bit for bit.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/run_lock.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/run_compare.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

std::string bin() { return shearcell_bin(); }
using shearcell::testing::analyze_bin;

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A shell command in the background, its output to `log`.
class Background {
 public:
  Background(const std::string& cmd, const fs::path& log) {
    const std::string full = "exec " + cmd + " >" + log.string() + " 2>&1";
    const char* argv[] = {"/bin/sh", "-c", full.c_str(), nullptr};
    if (posix_spawn(&pid_, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) pid_ = -1;
  }
  ~Background() {
    if (pid_ > 0 && status_ < -1) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  pid_t pid() const { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }
  // The exit status (-1: not a normal exit).
  int wait() {
    if (status_ >= -1) return status_;
    int st = 0;
    ::waitpid(pid_, &st, 0);
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return status_;
  }
  bool running() {
    if (status_ >= -1) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == 0) return true;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return false;
  }

 private:
  pid_t pid_ = -1;
  int status_ = -2;
};

// Waits until `p` exists (a run's file appears only after its first checkpoint).
bool wait_for(const fs::path& p, std::chrono::milliseconds limit = 20000ms) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!fs::exists(p)) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

class RunSafety : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::per_test_dir("run-safety");
    std::ofstream(dir_ / "empty.ini") << "";
  }
  fs::path path(const std::string& name) const { return dir_ / name; }
  std::string cfg() const { return (dir_ / "empty.ini").string(); }
  // A run of the default cell into `name` (checkpoints every 0.1 s of simulated time).
  testing::CommandResult run(const std::string& name, double until, const std::string& extra = "") const {
    return run_command(bin() + " run " + cfg() + " --set run.checkpoint_every=0.1 " + extra + " --out " +
                       path(name).string() + " --until " + std::to_string(until));
  }
  testing::CommandResult resume(const std::string& name, const std::string& args) const {
    return run_command(bin() + " resume " + path(name).string() + " " + args);
  }
  fs::path dir_;
};

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST_F(RunSafety, ResumeWithoutCheckpointsRefusesAndKeepsTheWholeRunFile) {
  ASSERT_EQ(run("a", 0.5).status, 0);
  const std::string before = bytes_of(path("a/run.h5"));
  fs::remove_all(path("a/checkpoints"));
  for (const char* args : {"--until 0.2", ""}) {
    const auto r = resume("a", args);
    EXPECT_EQ(r.status, 4) << r.output;
    EXPECT_EQ(lines(r.output), 1) << r.output;
    EXPECT_NE(r.output.find("the directory is missing"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("--from-start"), std::string::npos) << r.output;
    EXPECT_EQ(bytes_of(path("a/run.h5")), before) << "resume changed the run file";
  }
}

TEST_F(RunSafety, EveryCheckpointDamagedIsRefusedNamingEachOne) {
  ASSERT_EQ(run("a", 0.3).status, 0);
  const std::string before = bytes_of(path("a/run.h5"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(path("a/checkpoints"))) {
    names.push_back(e.path().filename().string());
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(e.path()) / 2));
    f.put('\x5a');  // inside the particle arrays: the checksum no longer matches
  }
  ASSERT_EQ(names.size(), 3u);
  const auto r = resume("a", "--until 0.5");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  for (const std::string& n : names) EXPECT_NE(r.output.find(n), std::string::npos) << n << ": " << r.output;
  EXPECT_EQ(bytes_of(path("a/run.h5")), before);
}

TEST_F(RunSafety, FromStartRunsAgainKeepingTheOldRunAside) {
  ASSERT_EQ(run("a", 0.3).status, 0);
  ASSERT_EQ(run("reference", 0.4).status, 0);
  const std::string before = bytes_of(path("a/run.h5"));
  fs::remove_all(path("a/checkpoints"));
  const auto r = resume("a", "--from-start --until 0.4");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(bytes_of(path("a/run.h5.aside-1")), before) << "the old run is not kept whole";
  testing::expect_same_log(path("a"), path("reference"));
}

TEST_F(RunSafety, ASecondRunIntoARunningOneIsRefusedWithinASecondNamingThePid) {
  Background first(bin() + " run " + cfg() + " --set run.checkpoint_every=0.1 --out " + path("a").string() +
                       " --until 1.5",
                   path("first.log"));
  std::this_thread::sleep_for(150ms);  // the first is packing: no run.h5 yet
  for (const std::string& cmd : {bin() + " run " + cfg() + " --out " + path("a").string() + " --until 0.5",
                                bin() + " resume " + path("a").string() + " --until 0.5"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = run_command(cmd);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(lines(r.output), 1) << r.output;
    EXPECT_NE(r.output.find("in use"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("pid " + std::to_string(first.pid())), std::string::npos) << r.output;
    EXPECT_LT(took, 1.0) << "refused only after " << took << " s";
  }
  ASSERT_EQ(first.wait(), 0) << bytes_of(path("first.log"));
  // The survivor resumes bit for bit.
  ASSERT_EQ(resume("a", "--until 1.7").status, 0);
  ASSERT_EQ(run("reference", 1.7).status, 0);
  testing::expect_same_log(path("a"), path("reference"));
}

TEST_F(RunSafety, SimultaneousStartsLeaveOneWholeRun) {
  Background a(bin() + " run " + cfg() + " --out " + path("r").string() + " --until 0.4", path("a.log"));
  Background b(bin() + " run " + cfg() + " --out " + path("r").string() + " --until 0.4", path("b.log"));
  const int sa = a.wait(), sb = b.wait();
  EXPECT_TRUE((sa == 0 && sb == 2) || (sa == 2 && sb == 0)) << sa << " " << sb << "\n"
                                                            << bytes_of(path("a.log")) << bytes_of(path("b.log"));
  ASSERT_EQ(run("reference", 0.4).status, 0);
  testing::expect_same_log(path("r"), path("reference"));
  const auto v = run_command(bin() + " verify " + path("r").string());
  EXPECT_EQ(v.status, 0) << v.output;
}

// Flips one bit in the middle of chunk `k` of a dataset, as stored.
void flip_bit_in_chunk(const fs::path& file, const std::string& dataset, std::uint64_t k) {
  std::uint64_t at = 0;
  {
    const h5::File f = h5::File::open_read(file);
    const h5::Dataset::ChunkLocation loc = f.dataset(dataset).chunk_location(k);
    ASSERT_GT(loc.size, 16u);
    at = loc.address + loc.size / 2;
  }
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(at));
  const char c = static_cast<char>(f.get());
  f.seekp(static_cast<std::streamoff>(at));
  f.put(static_cast<char>(c ^ 0x10));
}

TEST_F(RunSafety, AFlippedBitIsReportedWithItsDatasetAndTimes) {
  ASSERT_EQ(run("a", 1.0).status, 0);
  auto v = run_command(bin() + " verify " + path("a").string());
  ASSERT_EQ(v.status, 0) << v.output;
  EXPECT_NE(v.output.find(": ok:"), std::string::npos) << v.output;
  flip_bit_in_chunk(path("a/run.h5"), "/log/walls/jy", 1);
  const auto s = run_command(analyze_bin() + " stress " + path("a/run.h5").string() + " --from 0 --summary json");
  EXPECT_EQ(s.status, 4) << s.output;
  EXPECT_EQ(lines(s.output), 1) << s.output;
  for (const char* fragment : {"/log/walls/jy", "rows [8192, 16384)", "t = ", "checksum"})
    EXPECT_NE(s.output.find(fragment), std::string::npos) << fragment << ": " << s.output;
  v = run_command(bin() + " verify " + path("a").string());
  EXPECT_EQ(v.status, 4) << v.output;
  EXPECT_EQ(lines(v.output), 1) << v.output;
  EXPECT_NE(v.output.find("damaged"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("/log/walls/jy"), std::string::npos) << v.output;
}

TEST_F(RunSafety, ALiveRunIsReadWithoutFalseAlarms) {
  // A slow scene (glued particles, oscillating bottom) that commits a flush every 0.2 s of wall time.
  Background live(bin() + " run " + cfg() +
                      " --set top.glued=100 --set bottom.mode=oscillating --set run.checkpoint_wall=0.2"
                      " --set output.snapshot_dt=0.01 --out " + path("live").string() + " --until 1000",
                  path("live.log"));
  ASSERT_TRUE(wait_for(path("live/run.h5")));
  std::this_thread::sleep_for(1500ms);
  int reads = 0;
  for (int k = 0; k < 12 && live.running(); ++k) {
    for (const std::string& cmd :
         {analyze_bin() + " stress " + path("live/run.h5").string() + " --from 0 --summary json",
          analyze_bin() + " profiles " + path("live/run.h5").string() + " --source snapshots --summary json",
          bin() + " info " + path("live").string() + " --json"}) {
      const auto r = run_command(cmd);
      EXPECT_EQ(r.status, 0) << cmd << "\n" << r.output;
      ++reads;
    }
  }
  const auto v = run_command(bin() + " verify " + path("live").string());
  EXPECT_EQ(v.status, 0) << v.output;
  EXPECT_NE(v.output.find("running (pid " + std::to_string(live.pid()) + ")"), std::string::npos) << v.output;
  EXPECT_GE(reads, 30);
  live.signal(SIGTERM);
  EXPECT_EQ(live.wait(), 75) << bytes_of(path("live.log"));
}

TEST_F(RunSafety, H5pyReadsALiveRunThroughThePythonReader) {
  Background live(bin() + " run " + cfg() +
                      " --set top.glued=100 --set bottom.mode=oscillating --set run.checkpoint_wall=0.2 --out " +
                      path("live").string() + " --until 1000",
                  path("live.log"));
  ASSERT_TRUE(wait_for(path("live/run.h5")));
  std::this_thread::sleep_for(1000ms);
  const fs::path script = path("read.py");
  std::ofstream(script) << "import sys, time\n"
                           "sys.path.insert(0, sys.argv[1])\n"
                           "from shearcell import open_run_file\n"
                           "for k in range(15):\n"
                           "    with open_run_file(sys.argv[2]) as f:\n"
                           "        n = min(f['/log/walls/' + c].shape[0] for c in ('t', 'jy', 'pid'))\n"
                           "        jy, t = f['/log/walls/jy'][:n], f['/log/walls/t'][:n]\n"
                           "        series = f['/series/t'][:]\n"
                           "        assert n > 0 and (t[1:] >= t[:-1]).all() and len(series) > 0\n"
                           "        time.sleep(0.1)  # longer than a commit interval: the writer waits\n"
                           "print('read', k + 1)\n";
  const auto r = run_command("/usr/bin/python3 " + script.string() + " " + testing::source_dir() + "/python " +
                             path("live/run.h5").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("read 15"), std::string::npos) << r.output;
  EXPECT_TRUE(live.running()) << bytes_of(path("live.log"));
  live.signal(SIGTERM);
  EXPECT_EQ(live.wait(), 75) << bytes_of(path("live.log"));
}

TEST_F(RunSafety, SighupCheckpointsAndStopsSigusr1CheckpointsAndGoesOn) {
  ASSERT_EQ(run("reference", 2.0).status, 0);
  {
    Background a(bin() + " run " + cfg() + " --set run.checkpoint_every=0.1 --out " + path("hup").string() +
                     " --until 2",
                 path("hup.log"));
    ASSERT_TRUE(wait_for(path("hup/run.h5")));
    std::this_thread::sleep_for(300ms);
    a.signal(SIGHUP);
    EXPECT_EQ(a.wait(), 75) << bytes_of(path("hup.log"));
    EXPECT_NE(bytes_of(path("hup.log")).find("stopped by signal"), std::string::npos) << bytes_of(path("hup.log"));
    ASSERT_EQ(resume("hup", "--until 2").status, 0);
    testing::expect_same_log(path("hup"), path("reference"));
  }
  {
    Background b(bin() + " run " + cfg() + " --set run.checkpoint_every=0.1 --out " + path("usr").string() +
                     " --until 2",
                 path("usr.log"));
    ASSERT_TRUE(wait_for(path("usr/run.h5")));
    std::this_thread::sleep_for(300ms);
    b.signal(SIGUSR1);
    EXPECT_EQ(b.wait(), 0) << bytes_of(path("usr.log"));
    EXPECT_NE(bytes_of(path("usr.log")).find("checkpoint written at t = "), std::string::npos)
        << bytes_of(path("usr.log"));
    testing::expect_same_log(path("usr"), path("reference"));
  }
}

TEST_F(RunSafety, ASecondWriterNeverTouchesTheFirstsJournal) {
  ASSERT_EQ(run("a", 0.3).status, 0);
  const fs::path file = path("a/run.h5");
  // This process is the run's writer, in the middle of a flush: its journal is on disk.
  RunLock lock(path("a"), "test", false);
  RunFileWriter writer = RunFileWriter::open_append(file);
  const fs::path journal = file.string() + ".journal";
  std::ofstream(journal, std::ios::binary) << "SHJRNL01 a flush being written";
  const std::string journal_bytes = bytes_of(journal);
  // A resume started now is refused, and so is any writer that gets past the directory lock.
  const auto r = resume("a", "--until 0.5");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("in use"), std::string::npos) << r.output;
  const pid_t child = ::fork();
  if (child == 0) {
    try {
      h5::File::open_write(file);
      _exit(0);
    } catch (const FileError& e) {
      _exit(std::string(e.what()).find("locked") != std::string::npos ? 3 : 4);
    }
  }
  int st = 0;
  ::waitpid(child, &st, 0);
  EXPECT_EQ(WEXITSTATUS(st), 3) << "a second writer opened the file, or failed for another reason";
  ASSERT_TRUE(fs::exists(journal)) << "a second writer removed the first one's journal";
  EXPECT_EQ(bytes_of(journal), journal_bytes);
  fs::remove(journal);
}

TEST_F(RunSafety, ARunFileCutShortIsRepairedAndResumesBitForBit) {
  ASSERT_EQ(run("a", 1.0).status, 0);
  ASSERT_EQ(run("reference", 1.0).status, 0);
  const fs::path file = path("a/run.h5");
  const std::string whole = bytes_of(file);
  fs::resize_file(file, whole.size() - 1000);
  const std::string cut = bytes_of(file);
  auto r = resume("a", "");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_NE(r.output.find("shearcell repair"), std::string::npos) << r.output;
  EXPECT_EQ(bytes_of(file), cut) << "resume changed the damaged file";
  r = run_command(bin() + " repair " + path("a").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("repaired"), std::string::npos) << r.output;
  EXPECT_EQ(bytes_of(path("a/run.h5.damaged-1")), cut) << "the damaged file is not kept as it was";
  ASSERT_EQ(resume("a", "--until 1").status, 0);
  testing::expect_same_log(path("a"), path("reference"));
  EXPECT_EQ(run_command(bin() + " verify " + path("a").string()).status, 0);
}

TEST_F(RunSafety, ARunFileGrownAtItsEndResumesBitForBit) {
  ASSERT_EQ(run("a", 0.6).status, 0);
  ASSERT_EQ(run("reference", 0.9).status, 0);
  std::ofstream(path("a/run.h5"), std::ios::binary | std::ios::app) << std::string(1 << 20, '\x7f');
  const auto rep = run_command(bin() + " repair " + path("a").string());
  EXPECT_EQ(rep.status, 0) << rep.output;
  EXPECT_NE(rep.output.find("nothing to repair"), std::string::npos) << rep.output;
  ASSERT_EQ(resume("a", "--until 0.9").status, 0);
  testing::expect_same_log(path("a"), path("reference"));
}

TEST_F(RunSafety, ADamagedCheckpointSuperblockIsNotReportedAsLocked) {
  ASSERT_EQ(run("a", 0.3).status, 0);
  for (const auto& e : fs::directory_iterator(path("a/checkpoints"))) {
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(12);
    f.write("\xff\xff\xff\xff\xff\xff\xff\xff", 8);  // inside the superblock, past its signature
  }
  const auto r = resume("a", "--until 0.5");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_EQ(r.output.find("locked"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace shearcell

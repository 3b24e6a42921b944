// No `shearcell-analyze --out` destroys an input or a run (issue 26, docs/analysis-results.md, "Outputs").
// Every refused call ends with exit status 2 and one line on stderr naming the path, before any
// work; the run directory's files are byte-identical afterwards and no temporary is left. Writers
// replace nothing they did not create: a foreign FILE.tmp survives every call, and an output
// that appears while a result is computed is not replaced without --force.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/output_guard.hpp"
#include "core/error.hpp"
#include "support/programs.hpp"

using namespace shearcell;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

struct Call {
  int status = -1;
  std::string out, err;
};

class OutputGuard : public ::testing::Test {
 protected:
  // One short run (0.06 s of the typical cell, checkpoints every 0.02 s) for the whole suite;
  // T_w = 2 pi / 2300 s makes every subcommand's default averaging time fit into it.
  static void SetUpTestSuite() {
    dir_ = shearcell::testing::scratch_path("output_guard", "fixture");
    fs::create_directories(dir_);
    spit(dir_ / "empty.ini", "");
    const Call r = run(shearcell::testing::shearcell_bin(),
                       "run empty.ini --set run.duration=0.06 --set run.checkpoint_every=0.02"
                       " --set bottom.angular_frequency=2300 --set output.snapshot_dt=0.01 --out R");
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_TRUE(fs::exists(dir_ / "R/checkpoints/ckpt-000002.h5"));
  }

  static Call run(const std::string& program, const std::string& args) {
    static int n = 0;
    const std::string tag = "call" + std::to_string(++n);
    const std::string cmd = "cd " + dir_.string() + " && SHEARCELL_NO_FSYNC=1 " + program + " " + args + " > " + tag +
                            ".out 2> " + tag + ".err";
    const int raw = std::system(cmd.c_str());
    Call c;
    c.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    c.out = slurp(dir_ / (tag + ".out"));
    c.err = slurp(dir_ / (tag + ".err"));
    fs::remove(dir_ / (tag + ".out"));
    fs::remove(dir_ / (tag + ".err"));
    return c;
  }
  static Call analyze(const std::string& args) {
    return run(std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze", args);
  }

  // Every file under the fixture with the hash of its content.
  static std::map<std::string, std::uint64_t> state() {
    std::map<std::string, std::uint64_t> s;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      const fs::file_status st = e.symlink_status();
      if (fs::is_regular_file(st))
        s[fs::relative(e.path(), dir_).string()] = fnv1a(slurp(e.path()));
      else if (!fs::is_directory(st))
        s[fs::relative(e.path(), dir_).string()] = 0;  // links, fifos: there or not
    }
    return s;
  }

  static std::vector<std::string> temporaries() {
    std::vector<std::string> t;
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) t.push_back(e.path().string());
    return t;
  }

  // A refused call: exit 2, one line naming `out` and `why`, nothing on stdout, no file changed,
  // created or left behind.
  static void expect_refused(const std::string& args, const std::string& out, const std::string& why) {
    SCOPED_TRACE(args);
    const auto before = state();
    const Call c = analyze(args);
    EXPECT_EQ(c.status, 2) << c.err;
    EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
    EXPECT_EQ(c.err.rfind("shearcell-analyze: " + out + ": --out ", 0), 0u) << c.err;
    EXPECT_NE(c.err.find(why), std::string::npos) << "expected '" << why << "' in: " << c.err;
    EXPECT_TRUE(c.out.empty()) << c.out;
    EXPECT_TRUE(state() == before) << "a refused call changed, created or removed a file";
    EXPECT_TRUE(temporaries().empty()) << ::testing::PrintToString(temporaries());
  }

  static inline fs::path dir_;
};

const std::string kRun = "R/run.h5";

TEST_F(OutputGuard, EverySubcommandRefusesToWriteOntoItsInput) {
  for (const std::string sub : {"stress", "nfit", "widths --sectors 2-8", "corr", "energy", "profiles", "fit bagnold",
                                "fit cp", "export", "export --xdmf", "export --dataset /series"})
    expect_refused(sub + " " + kRun + " --out " + kRun, kRun, "is the input R/run.h5 (the same file)");
  // --force does not make it allowed, nor does a second input in between.
  expect_refused("stress " + kRun + " --force --out " + kRun, kRun, "is the input");
  expect_refused("fit te " + kRun + " " + kRun + " " + kRun + " --out " + kRun, kRun, "is the input");
}

TEST_F(OutputGuard, TheSameFileUnderAnotherName) {
  fs::create_directories(dir_ / "elsewhere");
  fs::create_hard_link(dir_ / kRun, dir_ / "elsewhere/hard.h5");
  fs::create_symlink(fs::absolute(dir_ / kRun), dir_ / "elsewhere/sym.h5");
  expect_refused("energy " + kRun + " --out elsewhere/hard.h5", "elsewhere/hard.h5", "is the input R/run.h5");
  expect_refused("energy " + kRun + " --force --out elsewhere/hard.h5", "elsewhere/hard.h5", "is the input");
  expect_refused("export " + kRun + " --out elsewhere/sym.h5 --force", "elsewhere/sym.h5", "is the input");
  expect_refused("stress elsewhere/sym.h5 --out R/../R/run.h5", "R/../R/run.h5", "is the input elsewhere/sym.h5");
  expect_refused("corr " + kRun + " --out ./elsewhere/../R/run.h5", "./elsewhere/../R/run.h5", "is the input");
  fs::remove(dir_ / "elsewhere/hard.h5");
  fs::remove(dir_ / "elsewhere/sym.h5");
}

TEST_F(OutputGuard, TheFilesOfARunDirectory) {
  expect_refused("energy " + kRun + " --out R/checkpoints/ckpt-000002.h5", "R/checkpoints/ckpt-000002.h5",
                 "is inside a shearcell run's checkpoints/");
  expect_refused("profiles " + kRun + " --out R/checkpoints/new.h5", "R/checkpoints/new.h5", "checkpoints/");
  expect_refused("export " + kRun + " --out R/run.h5.journal", "R/run.h5.journal", "flush journal of the input");
  for (const std::string name : {"run.h5.part", "run.lock", "run.log", "run.h5.damaged-1", "other.journal"})
    expect_refused("energy " + kRun + " --out R/" + name, "R/" + name, "is a file of a shearcell run");
  // A run known only by its lock or its checkpoints (run.h5 not written yet, or lost).
  fs::create_directories(dir_ / "L");
  spit(dir_ / "L/run.lock", "");
  expect_refused("energy " + kRun + " --out L/run.h5", "L/run.h5", "is a file of a shearcell run");
  fs::create_directories(dir_ / "C/checkpoints");
  fs::copy_file(dir_ / "R/checkpoints/ckpt-000002.h5", dir_ / "C/checkpoints/ckpt-000002.h5");
  expect_refused("energy " + kRun + " --out C/run.h5", "C/run.h5", "is a file of a shearcell run");
  expect_refused("energy " + kRun + " --out C/checkpoints/x.h5", "C/checkpoints/x.h5", "checkpoints/");
  fs::remove_all(dir_ / "L");
  fs::remove_all(dir_ / "C");
  // An input's journal outside any run directory.
  fs::create_directories(dir_ / "plain");
  fs::copy_file(dir_ / kRun, dir_ / "plain/a.h5");
  expect_refused("energy plain/a.h5 --out plain/a.h5.journal", "plain/a.h5.journal", "flush journal of the input");
  fs::remove_all(dir_ / "plain");
  // A result beside the run is fine (the README's example).
  const Call c = analyze("energy " + kRun + " --out R/energy.h5");
  EXPECT_EQ(c.status, 0) << c.err;
  fs::remove(dir_ / "R/energy.h5");
}

TEST_F(OutputGuard, AnExistingResultNeedsForce) {
  fs::create_directories(dir_ / "res");
  ASSERT_EQ(analyze("energy " + kRun + " --out res/e.h5").status, 0);
  ASSERT_EQ(analyze("export " + kRun + " --dataset /series --out res/s.csv").status, 0);
  spit(dir_ / "res/t.xdmf", "old\n");
  expect_refused("stress " + kRun + " --out res/e.h5", "res/e.h5", "already exists; give --force to replace it");
  expect_refused("export " + kRun + " --out res/s.csv", "res/s.csv", "already exists");
  expect_refused("export " + kRun + " --xdmf --out res/t.xdmf", "res/t.xdmf", "already exists");

  const std::uint64_t old_e = fnv1a(slurp(dir_ / "res/e.h5"));
  Call c = analyze("stress " + kRun + " --force --out res/e.h5");
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_NE(fnv1a(slurp(dir_ / "res/e.h5")), old_e);
  {
    const h5::File f = h5::File::open_read(dir_ / "res/e.h5");
    EXPECT_EQ(f.root().attr_string("subcommand"), "stress");
  }
  c = analyze("export " + kRun + " --force --out res/s.csv");
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_EQ(slurp(dir_ / "res/s.csv").rfind("d,glued,", 0), 0u);  // /log/walls now, not /series
  c = analyze("export " + kRun + " --xdmf --force --out res/t.xdmf");
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_EQ(slurp(dir_ / "res/t.xdmf").rfind("<?xml", 0), 0u);
  EXPECT_TRUE(temporaries().empty()) << ::testing::PrintToString(temporaries());
  fs::remove_all(dir_ / "res");
}

TEST_F(OutputGuard, ForceNeverReplacesARunFileOrACheckpoint) {
  fs::create_directories(dir_ / "copies");
  fs::copy_file(dir_ / kRun, dir_ / "copies/old-run.h5");
  fs::copy_file(dir_ / "R/checkpoints/ckpt-000003.h5", dir_ / "copies/state.h5");
  fs::create_symlink(fs::absolute(dir_ / "R/checkpoints/ckpt-000004.h5"), dir_ / "copies/link.h5");
  expect_refused("energy " + kRun + " --force --out copies/old-run.h5", "copies/old-run.h5",
                 "is a shearcell run file; --force never replaces a run file or checkpoint");
  expect_refused("export " + kRun + " --force --out copies/old-run.h5", "copies/old-run.h5", "is a shearcell run file");
  expect_refused("widths " + kRun + " --sectors 2-4 --force --out copies/state.h5", "copies/state.h5",
                 "is a shearcell checkpoint");
  expect_refused("energy " + kRun + " --force --out copies/link.h5", "copies/link.h5", "is a shearcell checkpoint");
  // Without --force the same files are refused as run files, not merely as existing ones.
  expect_refused("energy " + kRun + " --out copies/old-run.h5", "copies/old-run.h5", "is a shearcell run file");
  // HDF5 that cannot be read may be a damaged run: not replaced either.
  const std::string whole = slurp(dir_ / kRun);
  spit(dir_ / "copies/cut.h5", whole.substr(0, whole.size() / 3));
  expect_refused("energy " + kRun + " --force --out copies/cut.h5", "copies/cut.h5", "cannot be read");
  // Nor a directory (exit 4, as before) or anything but a regular file.
  fs::create_directories(dir_ / "copies/dir.h5");
  const Call c = analyze("energy " + kRun + " --force --out copies/dir.h5");
  EXPECT_EQ(c.status, 4) << c.err;
  EXPECT_NE(c.err.find("copies/dir.h5: cannot write the result: --out is a directory"), std::string::npos) << c.err;
  ASSERT_EQ(::mkfifo((dir_ / "copies/fifo").c_str(), 0600), 0);
  expect_refused("energy " + kRun + " --force --out copies/fifo", "copies/fifo", "not a regular file");
  fs::remove_all(dir_ / "copies");
}

// The old writer truncated FILE.tmp, and removed it on failure, whoever it belonged to.
TEST_F(OutputGuard, AForeignTemporaryIsNeverTouched) {
  fs::create_directories(dir_ / "tmp");
  for (const std::string name : {"e.h5.tmp", "s.csv.tmp", "f.h5.tmp", "x.xdmf.tmp"})
    spit(dir_ / "tmp" / name, "mine\n");
  fs::copy_file(dir_ / kRun, dir_ / "tmp/in.h5.tmp");  // an input named as the old temporary
  const auto before = state();
  EXPECT_EQ(analyze("energy " + kRun + " --out tmp/e.h5").status, 0);
  EXPECT_EQ(analyze("export " + kRun + " --out tmp/s.csv").status, 0);
  EXPECT_EQ(analyze("export " + kRun + " --xdmf --out tmp/x.xdmf").status, 0);
  EXPECT_EQ(analyze("energy tmp/in.h5.tmp --out tmp/in.h5").status, 0);
  // A call that fails after its writer has started: it removes its own temporary only.
  const Call failed = analyze("fit bagnold " + kRun + " --out tmp/f.h5");
  EXPECT_EQ(failed.status, 2) << failed.err;
  EXPECT_FALSE(fs::exists(dir_ / "tmp/f.h5"));
  auto after = state();
  for (const std::string name : {"tmp/e.h5", "tmp/s.csv", "tmp/x.xdmf", "tmp/in.h5"})
    EXPECT_EQ(after.erase(name), 1u) << name;
  EXPECT_TRUE(after == before) << "a writer changed a file it did not create";
  EXPECT_TRUE(temporaries().empty()) << ::testing::PrintToString(temporaries());
  fs::remove_all(dir_ / "tmp");
}

// An output that appears while the result is computed is not replaced (the check before the
// work cannot see it); the result's temporary goes away.
TEST_F(OutputGuard, AnOutputThatAppearsMeanwhileIsKept) {
  const fs::path out = dir_ / "late.h5";
  fs::path tmp;
  try {
    OutputFile f(out, /*replace=*/false);
    tmp = f.temporary();
    EXPECT_EQ(tmp.parent_path(), out.parent_path());
    EXPECT_EQ(tmp.filename().string().rfind("late.h5.tmp-", 0), 0u) << tmp;
    spit(tmp, "result\n");
    spit(out, "someone else's\n");
    EXPECT_THROW(f.commit(), FileError);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  EXPECT_EQ(slurp(out), "someone else's\n");
  EXPECT_FALSE(fs::exists(tmp));
  {
    OutputFile f(out, /*replace=*/true);
    spit(f.temporary(), "result\n");
    f.commit();
  }
  EXPECT_EQ(slurp(out), "result\n");
  fs::remove(out);
}

// SIGTERM while the output is being written: the temporary goes, nothing else changes.
TEST_F(OutputGuard, AKilledWriteRemovesItsTemporary) {
  {
    h5::File f = h5::File::create(dir_ / "big.h5");
    h5::Dataset d = f.root().create_dataset<double>("x");
    const std::vector<double> block(1 << 20, 0.1234567890123);
    for (int i = 0; i < 4; ++i) d.append(block);
    f.close();
  }
  const auto before = state();
  const std::string cmd = "cd " + dir_.string() + " && exec " + SHEARCELL_BIN_DIR +
                          "/shearcell-analyze export big.h5 " + "--dataset /x --out big.csv 2>/dev/null";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Whatever the writer names its temporary, it starts with the output's name.
  const auto written = [&] {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().rfind("big.csv", 0) == 0) v.push_back(e.path().filename().string());
    return v;
  };
  bool seen = false;
  for (int i = 0; i < 2000 && !seen; ++i) {
    seen = !written().empty();
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGTERM);
  int st = 0;
  ::waitpid(pid, &st, 0);
  ASSERT_TRUE(seen) << "the export never started writing";
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM) << "status " << st;
  EXPECT_TRUE(written().empty()) << ::testing::PrintToString(written());
  EXPECT_TRUE(state() == before);
  fs::remove(dir_ / "big.h5");
}

}  // namespace

// The tests' scratch directories (tests/support/scratch.hpp): a test process that passes leaves
// none behind; one with a failed test keeps them and says where. Each case runs this binary
// again with SHEARCELL_SCRATCH_HELPER set, which registers a helper test (passing or failing)
// and nothing else runs, and with its temporary directory (TMPDIR, and TEST_TMPDIR for
// GoogleTest's TempDir) pointed at a fresh directory.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/programs.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

// What the helpers write: a file under scratch_path and one under per_test_dir.
void make_scratch_files() {
  std::ofstream(testing::scratch_path("scratchhelper", "a.txt")) << "a\n";
  std::ofstream(testing::per_test_dir("shearcell_test_scratchhelper") / "b.txt") << "b\n";
}

// The helper test, registered only in the child process ("pass" or "fail").
const bool helper_registered = [] {
  const char* mode = std::getenv("SHEARCELL_SCRATCH_HELPER");
  if (!mode) return false;
  const bool fail = std::string(mode) == "fail";
  ::testing::RegisterTest("ScratchHelper", fail ? "MakesFilesAndFails" : "MakesFiles", nullptr, nullptr, __FILE__,
                          __LINE__, [fail]() -> ::testing::Test* {
                            struct Helper : ::testing::Test {
                              bool fail = false;
                              void TestBody() override {
                                make_scratch_files();
                                if (fail) ADD_FAILURE() << "the failure this helper is for";
                              }
                            };
                            auto* t = new Helper;
                            t->fail = fail;
                            return t;
                          });
  return true;
}();

// The regular files under dir.
int files_under(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
  return n;
}

testing::CommandResult run_helper(const std::string& mode, const fs::path& tmp) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  return testing::run_command("SHEARCELL_SCRATCH_HELPER=" + mode + " TMPDIR='" + tmp.string() + "' TEST_TMPDIR='" +
                              tmp.string() + "/' '" + self + "' --gtest_filter='ScratchHelper.*'");
}

TEST(Scratch, APassingTestProcessLeavesNoFilesBehind) {
  const fs::path tmp = testing::scratch_path("scratch", "tmp-pass");
  fs::create_directories(tmp);
  const testing::CommandResult r = run_helper("pass", tmp);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_NE(r.output.find("[  PASSED  ] 1 test"), std::string::npos) << r.output;
  EXPECT_EQ(files_under(tmp), 0) << r.output;
  EXPECT_EQ(r.output.find("scratch kept"), std::string::npos) << r.output;
}

TEST(Scratch, AFailedTestKeepsItsFilesAndSaysWhere) {
  const fs::path tmp = testing::scratch_path("scratch", "tmp-fail");
  fs::create_directories(tmp);
  const testing::CommandResult r = run_helper("fail", tmp);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_EQ(files_under(tmp), 2) << r.output;
  EXPECT_NE(r.output.find("scratch kept: " + tmp.string()), std::string::npos) << r.output;
}

}  // namespace
}  // namespace shearcell

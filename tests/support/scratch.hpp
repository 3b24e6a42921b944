#pragma once
// Scratch directories of a test process: each is removed when the process exits with every test
// passed; when a test failed they are kept for a look and their paths printed on stderr. A test
// process that is killed (a timeout) leaves its directories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace shearcell::testing {

class ScratchRoots {
 public:
  static ScratchRoots& instance() {
    static ScratchRoots roots;
    return roots;
  }
  void add(const std::filesystem::path& p) {
    if (std::find(roots_.begin(), roots_.end(), p) == roots_.end()) roots_.push_back(p);
  }
  ScratchRoots(const ScratchRoots&) = delete;
  ScratchRoots& operator=(const ScratchRoots&) = delete;
  ~ScratchRoots() {
    // GoogleTest's UnitTest is never destroyed, so it can still be asked here.
    const bool passed = ::testing::UnitTest::GetInstance()->Passed();
    for (const std::filesystem::path& p : roots_) {
      std::error_code ec;
      if (passed) std::filesystem::remove_all(p, ec);
      else if (std::filesystem::exists(p, ec)) std::fprintf(stderr, "scratch kept: %s\n", p.c_str());
    }
  }

 private:
  ScratchRoots() = default;
  std::vector<std::filesystem::path> roots_;
};

// Marks p (a directory this process made) for removal at exit; returns it.
inline const std::filesystem::path& remove_at_exit(const std::filesystem::path& p) {
  ScratchRoots::instance().add(p);
  return p;
}

// A fresh directory TMP/<group>/<suite>.<test> for the running test (GoogleTest's TempDir), made
// empty, removed at exit as above. Only the test's own directory: processes running other tests
// of the same group at the same time share <group>.
inline std::filesystem::path per_test_dir(const std::string& group) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / group /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return remove_at_exit(dir);
}

}  // namespace shearcell::testing

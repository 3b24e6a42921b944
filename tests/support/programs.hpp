#pragma once
// Running the project's programs from tests.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/scratch.hpp"

namespace shearcell::testing {

struct CommandResult {
  int status = -1;     // exit status, or -1 if it did not exit normally
  std::string output;  // stdout and stderr together
};

inline CommandResult run_command(const std::string& cmd) {
  CommandResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// A fresh path TMP/shearcell-<suite>-<pid>/<name> (removed if it exists; its parent made, and
// removed when the process exits with every test passed: scratch.hpp).
inline std::filesystem::path scratch_path(const std::string& suite, const std::string& name) {
  const std::filesystem::path root =
      remove_at_exit(std::filesystem::temp_directory_path() / ("shearcell-" + suite + "-" + std::to_string(::getpid())));
  const std::filesystem::path p = root / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p.parent_path());
  return p;
}

// An empty configuration file (all defaults) at scratch_path(suite, "empty.ini").
inline std::string empty_config_file(const std::string& suite) {
  const std::filesystem::path p = scratch_path(suite, "empty.ini");
  std::ofstream(p) << "";
  return p.string();
}

inline std::string shearcell_bin() { return std::string(SHEARCELL_BIN_DIR) + "/shearcell"; }
inline std::string analyze_bin() { return std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze"; }
inline std::string source_dir() { return SHEARCELL_SOURCE_DIR; }

}  // namespace shearcell::testing

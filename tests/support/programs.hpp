#pragma once
// Running the project's programs from tests.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <string>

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

inline std::string shearcell_bin() { return std::string(SHEARCELL_BIN_DIR) + "/shearcell"; }
inline std::string source_dir() { return SHEARCELL_SOURCE_DIR; }

}  // namespace shearcell::testing

#pragma once
// The commands of the `shearcell` program, callable from tests.
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace shearcell {

struct RunOptions {
  std::string config_path;
  std::vector<std::string> overrides;
  std::string out_dir;
  std::optional<double> until;
  bool progress = true;  // a progress line when stderr is a terminal
  bool from_start = false;  // resume: start the run again from t_start, keeping the old one aside
};

// Exit codes documented in `shearcell --help`.
inline constexpr int kExitStopped = 75;

int command_run(const RunOptions& options);
int command_resume(const RunOptions& options);
int command_info(const std::string& path, bool json, std::ostream& out);
int command_verify(const std::string& dir, std::ostream& out);  // engine/app/verify.hpp
int command_repair(const std::string& dir, std::ostream& out);  // engine/app/repair.hpp
int command_keys(std::ostream& out);

}  // namespace shearcell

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
// A run's progress every `interval` s (engine/app/watch.cpp) until no process holds DIR: one line
// per refresh (redrawn in place on a terminal).
int command_watch(const std::string& dir, double interval, std::ostream& out);
int command_verify(const std::string& dir, std::ostream& out);  // engine/app/verify.hpp
int command_repair(const std::string& dir, std::ostream& out);  // engine/app/repair.hpp
// The key table: aligned text, or one JSON document {"program_version", "keys": [{"name", "unit",
// "default", "range", "description"}, ...]} in table order.
int command_keys(std::ostream& out, bool json = false);
// The resolved configuration of CONFIG + overrides, as `run` would store it in run.h5 (to_ini),
// without running; with json, one JSON document: "config" (every stored key -> its value as the
// INI text writes it), "derived" (the wall period T_w), "files" (the INI and its includes, as
// read), "ini" (the stored text itself). Throws what load_config throws.
int command_config(const std::string& config_path, const std::vector<std::string>& overrides, bool json,
                   std::ostream& out);

}  // namespace shearcell

#pragma once
// Runs a simulation into a run directory: the run file, its observers, checkpoints by simulated
// and wall-clock interval and on SIGINT/SIGTERM, resume from the newest valid checkpoint, and the
// progress line.
#include <filesystem>
#include <optional>

#include "engine/app/commands.hpp"
#include "engine/scene/config.hpp"

namespace shearcell {

// A new run into options.out_dir (refused if it already holds a run file).
int start_run(const RunOptions& options);
// Continue the run in options.out_dir.
int resume_run(const RunOptions& options);

// Install the SIGINT/SIGTERM handlers that make a run checkpoint and exit with kExitStopped.
void install_stop_handlers();

}  // namespace shearcell

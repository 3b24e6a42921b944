// docs/tutorial.md runs as written: scripts/tutorial.py, under /usr/bin/python3, runs every ```sh
// block of the page in order with the built programs (a scratch directory laid out as a clone),
// fails on the first command that exits non-zero, naming it, and compares each block's output
// with the ```text transcript under it, times, rates and pids masked (docs/tutorial.md, "How this
// page is checked"). The engine is bit-reproducible, so a transcript left stale by a change of an
// output (the events of the seed, an analysis' numbers, a message) fails here. The Slurm block
// runs only where Slurm answers; the script says when it skipped it.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "tests/support/programs.hpp"

namespace shearcell {
namespace {

using testing::run_command;
using testing::source_dir;

TEST(Tutorial, EveryCommandRunsAndPrintsItsTranscript) {
  // kept when the test fails (scratch.hpp): the tutorial's runs and outputs, for a look
  const std::filesystem::path work = testing::scratch_path("tutorial", "work");
  const auto r = run_command("/usr/bin/python3 " + source_dir() + "/scripts/tutorial.py --bindir " +
                             SHEARCELL_BIN_DIR + " --doc " + source_dir() + "/docs/tutorial.md --work " +
                             work.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\ntutorial: ok: "), std::string::npos) << r.output;
  std::cout << r.output;  // the blocks' times and what was skipped, in the test's log
}

}  // namespace
}  // namespace shearcell

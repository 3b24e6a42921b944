// Self-describing files: units on every dataset and attribute of run files and of every analysis
// result, the wall column as an HDF5 enumeration, dimension scales on the tables, and the initial
// state as the first rows of /series and /snapshots (docs/run-file.md, docs/analysis.md). Four short
// runs (one with every table filled, three at V = 5, 10, 20 rad/s, one of them starting at
// t = 0.25 s), nine analyses of them, then tests/python/check_units.py under /usr/bin/python3.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "checkpoints/h5.hpp"
#include "checkpoints/units.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;
using testing::source_dir;

using shearcell::testing::analyze_bin;

TEST(Units, EveryDatasetAndAttributeOfRunsAndResults) {
  const fs::path work = testing::scratch_path("units", "work");
  fs::create_directories(work / "results");
  const std::string w = work.string(), run = shearcell_bin() + " run --set run.duration=0.1 ";
  auto r = run_command(run + "--set top.glued=20 --set bottom.mode=stress --set output.snapshot_dt=0.01 "
                             "--set output.profile_window=0.02 --out " + w + "/full");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* v : {"5", "10", "20"}) {
    const std::string start = std::string(v) == "10" ? " --set run.start_time=0.25 --set output.series_dt=0.0625" : "";
    r = run_command(run + "--set top.omega=" + v + " --set output.snapshot_dt=0.05" + start + " --out " + w + "/v" + v);
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const std::string A = analyze_bin() + " ", full = w + "/full ", out = " --out " + w + "/results/";
  for (const std::string& cmd :
       {A + "stress " + full + "--dt 0.005" + out + "stress.h5", A + "nfit " + full + "--dt 0.005" + out + "nfit.h5",
        A + "widths " + full + "--dts 0.005,0.01" + out + "widths.h5", A + "corr " + full + "--dt 0.005" + out + "corr.h5",
        A + "energy " + full + out + "energy.h5", A + "profiles " + full + "--from 0 " + out + "profiles.h5",
        A + "profiles " + full + "--source snapshots" + out + "profiles-snapshots.h5",
        A + "fit bagnold " + w + "/v5 " + w + "/v10 " + w + "/v20" + out + "bagnold.h5",
        A + "fit cp " + w + "/v5 " + w + "/v10 " + w + "/v20" + out + "cp.h5"}) {
    r = run_command(cmd);
    ASSERT_EQ(r.status, 0) << cmd << "\n" << r.output;
  }
  r = run_command("/usr/bin/python3 " + source_dir() + "/tests/python/check_units.py " + w);
  EXPECT_EQ(r.status, 0) << r.output;
}

// A writer that adds an attribute without saying its units is stopped, naming it.
TEST(Units, AnAttributeWithoutUnitsIsRefusedNamingIt) {
  const fs::path p = testing::scratch_path("units", "no-units.h5");
  h5::File f = h5::File::create(p);
  f.root().set_attr("known", 1.0);
  f.root().set_attr("unknown", 2.0);
  const auto lookup = [](const std::string&, const std::string& name, bool) -> std::optional<std::string> {
    if (name == "known") return "s";
    return std::nullopt;
  };
  try {
    h5units::describe_file(f, lookup);
    FAIL() << "no error";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("attribute unknown has no units"), std::string::npos) << e.what();
  }
  f.root().set_attr("unknown", std::string("now known"));
  const auto all = [](const std::string&, const std::string& name, bool) -> std::optional<std::string> {
    return name == "known" ? "s" : "text";
  };
  h5units::describe_file(f, all);
  EXPECT_EQ(f.root().attr_string("attribute_units"), "{\"known\": \"s\", \"unknown\": \"text\"}");
}

}  // namespace
}  // namespace shearcell

// The Python reader python/shearcell (docs/python.md): open_run and load_result against the
// programs. A short stress-controlled run with glued particles and snapshots (every table of the
// run file has rows), `shearcell info --json` of it and two analyses; then
// tests/python/check_reader.py, under /usr/bin/python3 (Debian's numpy and h5py), checks the
// reader against `info`, the raw datasets, `shearcell config --json`, `shearcell keys [--json]`
// and the analyses' --summary json.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;
using testing::source_dir;

using shearcell::testing::analyze_bin;

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

TEST(PythonReader, AgreesWithThePrograms) {
  const fs::path work = testing::scratch_path("python_reader", "work");
  fs::create_directories(work);
  spit(work / "empty.ini", "");
  spit(work / "base.ini", "[top]\nglued = 20\n\n[bottom]\nmode = stress\n");
  spit(work / "scene.ini", "include = base.ini\n\n[output]\nsnapshot_dt = 0.01\nprofile_window = 0.02\n");
  // numbers only: the check compares them as numbers with the stored configuration
  const std::string sets[] = {"run.duration=0.06", "bottom.angular_frequency=2300", "top.omega=12.5"};
  std::string set_args, set_lines;
  for (const std::string& s : sets) {
    set_args += " --set " + s;
    set_lines += s + "\n";
  }
  spit(work / "sets.txt", set_lines);
  const std::string w = work.string();
  auto r = run_command(shearcell_bin() + " run " + w + "/scene.ini" + set_args + " --out " + w + "/run");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " info " + w + "/run --json > " + w + "/info.json");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(analyze_bin() + " stress " + w + "/run/run.h5 --wall bottom --dt 0.002 --out " + w +
                  "/stress.h5 --summary json > " + w + "/stress.json");
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(analyze_bin() + " energy " + w + "/run/run.h5 --out " + w + "/energy.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  // A failure recorded as recipes/analyze.py --allow-failure records it: only the root attributes.
  r = run_command("/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1], 'w'); "
                  "f.attrs['failed'] = 'shearcell-analyze: no transition'; f.attrs['command_line'] = 'fit'\" " +
                  w + "/failed.h5");
  ASSERT_EQ(r.status, 0) << r.output;

  r = run_command("/usr/bin/python3 " + source_dir() + "/tests/python/check_reader.py " + source_dir() + "/python " +
                  SHEARCELL_BIN_DIR + " " + w);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\nok\n"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace shearcell

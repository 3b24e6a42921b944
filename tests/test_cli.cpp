// The `shearcell` program's command line: every bad input gets one clear line on stderr and a
// non-zero exit status; nothing already written is lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <numbers>
#include <utility>

#include "checkpoints/run_file.hpp"
#include "engine/scene/config.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/shortest.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

fs::path scratch(const std::string& name) { return testing::scratch_path("cli", name); }

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = scratch(name);
  std::ofstream(p) << text;
  return p.string();
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

struct BadCall {
  std::string args;      // after the program name
  int status;            // expected exit status
  std::string fragment;  // expected in the message
};

TEST(Cli, BadInputsGiveOneLineAndTheDocumentedStatus) {
  const std::string empty = write_file("empty.ini", "");
  const std::string unknown = write_file("unknown.ini", "[cell]\nradius = 3\n");
  const std::string malformed = write_file("malformed.ini", "[cell\nnu = 0.4\n");
  const std::string out = scratch("bad-out").string();
  const std::string foreign = write_file("foreign.h5", "this is not an HDF5 file\n");
  const std::vector<BadCall> calls = {
      {"", 2, "missing command"},
      {"fly", 2, "unknown command"},
      {"run", 2, "missing --out"},
      {"run " + empty, 2, "missing --out"},
      {"run /nonexistent/x.ini --out " + out, 4, "/nonexistent/x.ini"},
      {"run " + empty + " --set bottom.amplitude=-1 --out " + out, 2, "bottom.amplitude = -1"},
      {"run " + empty + " --set particles.n=abc --out " + out, 2, "particles.n"},
      {"run " + empty + " --set cell.nu=nan --out " + out, 2, "cell.nu"},
      {"run " + empty + " --set cell.nonsense=1 --out " + out, 2, "cell.nonsense"},
      {"run " + empty + " --set novalue --out " + out, 2, "novalue"},
      {"run " + unknown + " --out " + out, 2, "cell.radius"},
      {"run " + malformed + " --out " + out, 2, "malformed.ini"},
      {"run " + empty + " --set cell.nu=0.72 --set particles.n=300 --set cell.r_inner=3 --set cell.r_outer=7 --out " +
           out, 2, "infeasible packing"},
      {"run " + empty + " --until -1 --out " + out, 2, "--until"},
      {"run " + empty + " --until nan --out " + out, 2, "--until"},
      {"run " + empty + " --frobnicate --out " + out, 2, "frobnicate"},
      {"resume /nonexistent-dir", 4, "no such run directory"},
      {"info /nonexistent-dir", 4, "nonexistent"},
      {"info " + foreign, 4, "not an HDF5 file"},
      {"keys extra", 2, "keys: takes no arguments"},
      {"config " + empty + " --set cell.nonsense=1 --json", 2, "cell.nonsense"},
  };
  for (const BadCall& c : calls) {
    const auto r = run_command(shearcell_bin() + " " + c.args);
    EXPECT_EQ(r.status, c.status) << c.args << "\n" << r.output;
    EXPECT_EQ(lines(r.output), 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(fs::exists(fs::path(out) / "run.h5")) << "a failed start leaves no run file";
}

TEST(Cli, AnExistingRunIsNeverOverwritten) {
  const std::string empty = write_file("empty2.ini", "");
  const fs::path dir = scratch("kept");
  auto r = run_command(shearcell_bin() + " run " + empty + " --set run.duration=0.02 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto size = fs::file_size(dir / "run.h5");
  r = run_command(shearcell_bin() + " run " + empty + " --set run.duration=0.02 --out " + dir.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("already holds a run"), std::string::npos) << r.output;
  EXPECT_EQ(fs::file_size(dir / "run.h5"), size);
}

// A packing that stays close to jamming (a periodic box of 200 at nu = 0.62: ~5 neighbours per
// sphere within 1e-5 <d>, which the second relaxation cannot open) is said in one warning line
// before a dissipative run, which goes on; not before an elastic, smooth run from the same
// packing (which opens it itself), nor for the typical cell's or a dense cell's that was opened.
TEST(Cli, ANearlyJammedPackingIsSaidOnceAndTheRunGoesOn) {
  const std::string empty = write_file("empty-jam.ini", "");
  const fs::path dense = scratch("jam62"), elastic = scratch("jam62-elastic"), typical = scratch("jam40"),
                 opened = scratch("jam55");
  const std::string box = " --set cell.geometry=periodic --set particles.n=200 --set cell.nu=0.62";
  auto r = run_command(shearcell_bin() + " run " + empty + box + " --set run.duration=1e-6 --out " + dense.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("warning: the packed initial state at a volume fraction of 0.62 is nearly jammed"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(dense / "run.h5"));
  for (const auto& [dir, keys] :
       {std::pair{elastic, box + " --set particles.epsilon=1 --set particles.mu=0"}, std::pair{typical, std::string()},
        std::pair{opened, std::string(" --set cell.nu=0.55")}}) {
    r = run_command(shearcell_bin() + " run " + empty + keys + " --set run.duration=1e-6 --out " + dir.string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.output.find("warning"), std::string::npos) << keys << ": " << r.output;
  }
}

// The same for a state from another run: a small cell with glued particles (500 spheres between
// R = 3 and 6, 30 glued) compressed from nu = 0.40 to 0.53 is left nearly jammed (~3.9
// neighbours per sphere within 1e-5 <d>; the second relaxation does not converge there) and is
// said once; compressed to 0.50 it is opened (no near contacts) and is not.
TEST(Cli, ANearlyJammedStateFromAnotherRunIsSaidOnce) {
  const std::string empty = write_file("empty-jam-from.ini", "");
  const std::string cell =
      " --set particles.n=500 --set cell.r_inner=3 --set cell.r_outer=6 --set top.glued=30 --set output.log_walls=none";
  const fs::path source = scratch("jam-from-source"), dense = scratch("jam-from53"), fine = scratch("jam-from50");
  auto r = run_command(shearcell_bin() + " run " + empty + cell + " --set run.duration=0.002 --out " + source.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  r = run_command(shearcell_bin() + " run " + empty + cell + " --set cell.nu=0.53 --set init.from=" + source.string() +
                  " --until 0 --out " + dense.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("warning: the initial state from init.from = "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at a volume fraction of 0.53 is nearly jammed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run.tc = 1e-6"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dense / "run.h5"));
  r = run_command(shearcell_bin() + " run " + empty + cell + " --set cell.nu=0.50 --set init.from=" + source.string() +
                  " --until 0 --out " + fine.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
}

TEST(Cli, TruncatedRunFileIsReportedInOneLine) {
  const std::string empty = write_file("empty3.ini", "");
  const fs::path dir = scratch("truncated");
  auto r = run_command(shearcell_bin() + " run " + empty + " --set run.duration=0.05 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  fs::resize_file(dir / "run.h5", fs::file_size(dir / "run.h5") / 3);
  for (const std::string cmd : {" info ", " resume "}) {
    r = run_command(shearcell_bin() + cmd + dir.string());
    EXPECT_NE(r.status, 0) << cmd;
    EXPECT_EQ(lines(r.output), 1) << r.output;
    EXPECT_NE(r.output.find("run.h5"), std::string::npos) << r.output;
  }
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A run.h5 copied in from another run (here: another bin layout) is refused before the resume cuts
// it to the checkpoint's lengths: one line naming the file, exit 4, the file byte for byte as it
// was. (It used to be cut and appended to, then stop at its first profile window with "internal
// error".) The same run file with its own checkpoints resumes.
TEST(Cli, ARunFileFromAnotherRunIsNotResumed) {
  const std::string empty = write_file("empty4.ini", "");
  const std::string common = " --set run.duration=0.02 --set run.checkpoint_every=0.01";
  const fs::path a = scratch("mine"), b = scratch("theirs");
  auto r = run_command(shearcell_bin() + " run " + empty + common + " --set output.ybins=3 --out " + a.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " run " + empty + common + " --set output.ybins=5 --out " + b.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path mine = scratch("mine-run.h5");
  fs::copy_file(a / "run.h5", mine);
  fs::copy_file(b / "run.h5", a / "run.h5", fs::copy_options::overwrite_existing);
  const std::string before = file_bytes(a / "run.h5");
  r = run_command(shearcell_bin() + " resume " + a.string() + " --until 0.04");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find((a / "run.h5").string() + ": its configuration is not the one checkpoint ckpt-"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(file_bytes(a / "run.h5"), before);

  fs::copy_file(mine, a / "run.h5", fs::copy_options::overwrite_existing);
  r = run_command(shearcell_bin() + " resume " + a.string() + " --until 0.04");
  EXPECT_EQ(r.status, 0) << r.output;
}

TEST(Cli, HelpAndKeysDescribeTheInterface) {
  auto r = run_command(shearcell_bin() + " --help");
  EXPECT_EQ(r.status, 0);
  for (const char* word : {"run [CONFIG.ini]", "resume DIR", "info DIR", "keys", "config [CONFIG.ini]", "75", "COMMAND --help"})
    EXPECT_NE(r.output.find(word), std::string::npos) << word;
  r = run_command(shearcell_bin() + " keys");
  EXPECT_EQ(r.status, 0);
  for (const char* key : {"run.seed", "cell.nu", "bottom.amplitude", "output.log_walls", "top.glued"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
  r = run_command(shearcell_bin() + " keys --json");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.output.rfind("{\"program_version\": \"" SHEARCELL_VERSION "\", \"keys\": [{\"name\": \"run.seed\"", 0), 0u)
      << r.output;
  const auto keys = nlohmann::json::parse(r.output);
  ASSERT_EQ(keys["keys"].size(), config_keys().size());
  for (std::size_t i = 0; i < config_keys().size(); ++i) {
    EXPECT_EQ(keys["keys"][i]["name"], config_keys()[i].name);
    EXPECT_EQ(keys["keys"][i]["description"], config_keys()[i].description);
  }
  // config: the resolved configuration (derived intervals filled in) and T_w = 2 pi / 2300 s
  const std::string empty = write_file("empty-config.ini", "");
  r = run_command(shearcell_bin() + " config " + empty + " --set bottom.angular_frequency=2300");
  EXPECT_EQ(r.status, 0) << r.output;
  for (const char* line : {"[bottom]\n", "angular_frequency = 2300\n", "series_dt = 0.00027318196987737335\n",
                           "# derived (not a key): wall_period = 0.0027318196987737332 s"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << " in\n" << r.output;
  r = run_command(shearcell_bin() + " config " + empty + " --json --set top.omega=3");
  EXPECT_EQ(r.status, 0) << r.output;
  const auto config = nlohmann::json::parse(r.output);
  EXPECT_EQ(config["config"]["top.omega"], "3");
  EXPECT_EQ(config["files"], nlohmann::json::array({empty}));
  // T_w = 2 pi / 230 s (the default angular frequency), to the bit and as the shortest text
  const double tw = 2.0 * std::numbers::pi / 230.0;
  const auto& wall_period = config["derived"]["wall_period"];
  EXPECT_TRUE(testing::same_bits(wall_period["value"].get<double>(), tw)) << wall_period;
  EXPECT_EQ(wall_period["unit"], "s");
  const std::string value = "\"value\": ";
  const std::size_t at = r.output.find(value) + value.size();
  EXPECT_EQ(testing::shortest_problem(tw, r.output.substr(at, r.output.find(',', at) - at)), "") << r.output;
}

TEST(Cli, InfoReportsTimeEventsAndPressure) {
  const std::string empty = write_file("empty4.ini", "");
  const fs::path dir = scratch("periodic");
  auto r = run_command(shearcell_bin() + " run " + empty +
                       " --set cell.geometry=periodic --set particles.n=500 --set particles.epsilon=1"
                       " --set particles.mu=0 --set run.duration=0.5 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_command(shearcell_bin() + " info " + dir.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"time\": 0.5", "\"events\"", "\"collisions\"", "\"pressure\"", "\"compressibility\""})
    EXPECT_NE(r.output.find(key), std::string::npos) << key << " in " << r.output;
  // The numbers are the run file's, bit for bit.
  const auto info = nlohmann::json::parse(r.output);
  const RunFileReader reader(dir / "run.h5");
  const RunLengths n = reader.lengths();
  EXPECT_TRUE(testing::same_bits(info["t_start"].get<double>(), reader.header().t_start)) << info["t_start"];
  EXPECT_TRUE(testing::same_bits(info["time"].get<double>(), reader.header().t_end)) << info["time"];
  EXPECT_EQ(info["particles"], reader.header().n_particles);
  EXPECT_EQ(info["wall_log_length"], n.walls);
  EXPECT_EQ(info["series_length"], n.series);
  EXPECT_EQ(info["snapshots"], n.snapshots);
  EXPECT_GT(info["pressure"].get<double>(), 0.0);
}

}  // namespace
}  // namespace shearcell

// Configuration: defaults = the paper's typical cell, INI round trip, includes, --set, and a table
// of bad inputs whose one-line errors must name the key and the value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "engine/scene/config.hpp"

namespace shearcell {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test (pid in the name: test binaries may run concurrently).
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("shearcell_test_config_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  std::string write(const std::string& relative, const std::string& text) const {
    const fs::path p = path_ / relative;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  fs::path path_;
};

std::string error_of(const std::string& ini, const std::vector<std::string>& overrides = {}) {
  try {
    parse_config_text(ini, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Config, DefaultsAreThePapersTypicalConfiguration) {
  const Config c = parse_config_text("", {});
  EXPECT_EQ(c, load_config("", {}));

  EXPECT_EQ(c.cell.geometry, Geometry::couette);
  EXPECT_EQ(c.particles.n, 2000);
  EXPECT_EQ(c.cell.r_inner, 8.0);
  EXPECT_EQ(c.cell.r_outer, 12.0);
  EXPECT_EQ(c.cell.nu, 0.40);
  EXPECT_EQ(c.cell.height, 0.0);  // from nu, once the diameters are drawn
  EXPECT_EQ(c.particles.d_min, 0.9);
  EXPECT_EQ(c.particles.d_max, 1.1);
  EXPECT_EQ(c.top.omega, 10.0);
  EXPECT_EQ(c.top.glued, 0);
  EXPECT_EQ(c.bottom.omega, 0.0);

  // Table 1 of the paper.
  EXPECT_EQ(c.particles.material, (Material{0.6, 0.5, 0.35, 100.0}));
  EXPECT_EQ(c.top.material, (Material{0.1, 0.9, 0.35, 100.0}));
  EXPECT_EQ(c.bottom.material, (Material{0.1, 0.9, 0.35, 100.0}));
  EXPECT_EQ(c.inner, (Material{0.9, 0.1, 0.35, 100.0}));
  EXPECT_EQ(c.outer, (Material{0.9, 0.1, 0.35, 100.0}));

  // Oscillation and stress control (docs/model.md, "Walls", "The stress-controlled bottom wall").
  EXPECT_EQ(c.bottom.mode, BottomMode::fixed);
  EXPECT_EQ(c.bottom.amplitude, 1.0);
  EXPECT_EQ(c.bottom.angular_frequency, 230.0);
  EXPECT_EQ(c.bottom.stress, 222.0);
  EXPECT_EQ(c.bottom.tolerance, 20.0);
  const double tw = 2.0 * std::numbers::pi / 230.0;
  EXPECT_DOUBLE_EQ(c.wall_period(), tw);
  EXPECT_DOUBLE_EQ(c.bottom.dtau, tw / 25.0);
  EXPECT_DOUBLE_EQ(c.bottom.vmax, 1.0 / (tw / 25.0) / 1000.0);

  // Output defaults (docs/run-file.md).
  EXPECT_EQ(c.output.log_walls, (std::array<bool, 4>{true, true, true, true}));
  EXPECT_DOUBLE_EQ(c.output.series_dt, tw / 10.0);
  EXPECT_DOUBLE_EQ(c.output.profile_dt, tw / 10.0);
  EXPECT_EQ(c.output.profile_window, 0.5);
  EXPECT_EQ(c.output.ybins, 10);
  EXPECT_EQ(c.output.snapshot_dt, 0.0);

  EXPECT_EQ(c.run.root_tolerance, 1e-12);
  EXPECT_EQ(c.run.tc, 0.0);
}

TEST(Config, ParsesSectionsAndValues) {
  const Config c = parse_config_text(R"(# a comment
[run]
seed = 18446744073709551615   # trailing comment
duration = 2.5
[cell]
geometry = periodic
box = 10, 12.5, 14
[bottom]
angular_frequency = 100
[output]
log_walls = top, outer
ybins = 20
)",
                                     {});
  EXPECT_EQ(c.run.seed, 18446744073709551615ull);
  EXPECT_EQ(c.run.duration, 2.5);
  EXPECT_EQ(c.cell.geometry, Geometry::periodic);
  EXPECT_EQ(c.cell.box, (std::array<double, 3>{10.0, 12.5, 14.0}));
  EXPECT_EQ(c.output.log_walls, (std::array<bool, 4>{true, false, false, true}));
  EXPECT_EQ(c.output.ybins, 20);
  EXPECT_DOUBLE_EQ(c.bottom.dtau, 2.0 * std::numbers::pi / 100.0 / 25.0);  // derived from the new omega

  EXPECT_EQ(parse_config_text("[output]\nlog_walls = none\n", {}).output.log_walls,
            (std::array<bool, 4>{false, false, false, false}));
  EXPECT_EQ(parse_config_text("[cell]\nbox =\n", {}).cell.box, (std::array<double, 3>{0.0, 0.0, 0.0}));
}

TEST(Config, RoundTripThroughIni) {
  // Values with no short decimal form, so any loss of precision would show.
  const std::vector<std::string> set = {
      "run.seed=987654321987",
      "run.duration=0.30000000000000004",
      "run.start_time=1.2345678901234567",
      "run.checkpoint_every=0.1",
      "run.checkpoint_keep=5",
      "run.root_tolerance=3.3e-13",
      "run.tc=1e-7",
      "cell.r_inner=5",
      "cell.r_outer=15.000000000000002",
      "cell.nu=0.33333333333333331",
      "cell.height=20.5",
      "particles.n=5000",
      "particles.d_min=1",
      "particles.d_max=1",
      "particles.temperature=0.017",
      "particles.epsilon=0.59999999999999998",
      "particles.mu=0.45",
      "particles.beta0=-0.35",
      "particles.v0=77.7",
      "top.omega=-3.1415926535897931",
      "top.glued=250",
      "top.mu=0.3",
      "bottom.mode=oscillating",
      "bottom.amplitude=0.5",
      "bottom.angular_frequency=115",
      "bottom.phase=1.5707963267948966",
      "bottom.stress=111.1",
      "bottom.tolerance=0",
      "bottom.omega=2.7182818284590451",
      "bottom.v0=50",
      "inner.mu=0.2",
      "outer.epsilon=0.8",
      "output.log_walls=bottom,inner",
      "output.profile_window=0.25",
      "output.ybins=17",
      "output.rbins=3",
      "output.snapshot_dt=0.7",
  };
  for (const Config& c : {parse_config_text("", {}), parse_config_text("", set)}) {
    const std::string ini = to_ini(c);
    const Config back = parse_config_text(ini, {});
    EXPECT_EQ(back, c) << ini;
    EXPECT_EQ(to_ini(back), ini);  // resolving is idempotent
  }
}

TEST(Config, RoundTripOfRandomDoubles) {
  constexpr std::uint64_t seed = 20240611;  // fixed: the same values on every run
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const auto text = [](double x) {
      std::ostringstream os;
      os.precision(17);
      os << x;
      return os.str();
    };
    const Config c = parse_config_text(
        "", {"run.duration=" + text(1e-3 + 1e3 * unit(rng)), "top.omega=" + text(-50.0 + 100.0 * unit(rng)),
             "bottom.phase=" + text(std::ldexp(unit(rng), -40)), "cell.nu=" + text(0.01 + 0.7 * unit(rng)),
             "bottom.angular_frequency=" + text(1e-2 + 1e4 * unit(rng)), "output.profile_window=1e4"});
    ASSERT_EQ(parse_config_text(to_ini(c), {}), c) << "seed " << seed << ", draw " << i << "\n" << to_ini(c);
  }
}

TEST(Config, ToIniWritesEveryKeyButTheSideAliases) {
  const std::string ini = to_ini(Config{});
  for (const KeyInfo& k : config_keys()) {
    const auto dot = k.name.find('.');
    const std::string section = k.name.substr(0, dot), key = k.name.substr(dot + 1);
    const bool present = ini.find("[" + section + "]") != std::string::npos &&
                         ini.find("\n" + key + " = ") != std::string::npos;
    EXPECT_EQ(present, section != "side") << k.name;
  }
}

TEST(Config, SetOverridesTheFileAndLaterSetWins) {
  const std::string ini = "[bottom]\nmode = oscillating\namplitude = 2\n";
  const Config c = parse_config_text(ini, {"bottom.amplitude=0.5", "top.omega = 4", "top.omega=5"});
  EXPECT_EQ(c.bottom.mode, BottomMode::oscillating);
  EXPECT_EQ(c.bottom.amplitude, 0.5);
  EXPECT_EQ(c.top.omega, 5.0);
}

TEST(Config, InnerAndOuterOverrideSideWhateverTheOrder) {
  const Config c =
      parse_config_text("[inner]\nmu = 0.7\n[side]\nmu = 0.2\nepsilon = 0.5\n", {"side.beta0=0.1"});
  EXPECT_EQ(c.inner, (Material{0.5, 0.7, 0.1, 100.0}));
  EXPECT_EQ(c.outer, (Material{0.5, 0.2, 0.1, 100.0}));
}

TEST(Config, IncludeThenOverride) {
  TempDir dir("include");
  dir.write("typical.ini", "[run]\nseed = 7\nduration = 3\n[top]\nomega = 10\nglued = 100\n");
  // Nested include, relative to the including file's own directory.
  dir.write("recipes/base.ini",
            "include = ../typical.ini\n[top]\nomega = 20\n[bottom]\nmode = oscillating\n");
  const std::string recipe =
      dir.write("recipes/gb/gb.ini", "# comment first\n\ninclude = ../base.ini\n[top]\nglued = 0\n");

  const Config c = load_config(recipe, {"run.duration=4"});
  EXPECT_EQ(c.run.seed, 7u);       // from typical.ini
  EXPECT_EQ(c.run.duration, 4.0);  // --set beats every file
  EXPECT_EQ(c.top.omega, 20.0);    // base.ini beats typical.ini
  EXPECT_EQ(c.top.glued, 0);       // gb.ini beats typical.ini
  EXPECT_EQ(c.bottom.mode, BottomMode::oscillating);

  // In-memory text resolves includes against include_dir.
  EXPECT_EQ(parse_config_text("include = typical.ini\n", {}, dir.path().string()).run.seed, 7u);
}

TEST(Config, IncludeErrors) {
  TempDir dir("include_errors");
  const std::string a = dir.write("a.ini", "include = b.ini\n[run]\nseed = 1\n");
  dir.write("b.ini", "include = sub/../a.ini\n");
  try {
    load_config(a, {});
    ADD_FAILURE() << "cycle not rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("include cycle"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("b.ini"), std::string::npos) << e.what();
  }

  const std::string self = dir.write("self.ini", "include = self.ini\n");
  EXPECT_THROW(load_config(self, {}), InputError);

  const std::string late = dir.write("late.ini", "[run]\nseed = 1\ninclude = b.ini\n");
  try {
    load_config(late, {});
    ADD_FAILURE() << "late include not rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("include = b.ini"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("late.ini:3"), std::string::npos) << e.what();
  }

  const std::string missing = dir.write("missing.ini", "include = nowhere.ini\n");
  EXPECT_THROW(load_config(missing, {}), FileError);
  EXPECT_THROW(load_config((dir.path() / "absent.ini").string(), {}), FileError);
  EXPECT_THROW(load_config(dir.path().string(), {}), FileError);  // a directory

  // Errors in an included file name that file.
  dir.write("bad.ini", "[bottom]\namplitude = -1\n");
  const std::string top = dir.write("top.ini", "include = bad.ini\n");
  try {
    load_config(top, {});
    ADD_FAILURE() << "bad included value not rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ini"), std::string::npos) << e.what();
  }
}

TEST(Config, ErrorMessageFormat) {
  EXPECT_EQ(error_of("[bottom]\namplitude = -1\n"), "bottom.amplitude = -1: must be >= 0 (in <d>)");
  EXPECT_EQ(error_of("", {"bottom.amplitude=-1"}), "bottom.amplitude = -1: must be >= 0 (in <d>) [--set]");
  // Unknown keys list the close name and the valid keys of their section.
  const std::string unknown = error_of("[bottom]\namplitud = 2\n");
  EXPECT_NE(unknown.find("did you mean bottom.amplitude?"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("angular_frequency"), std::string::npos) << unknown;
  const std::string section = error_of("", {"botom.mode=fixed"});
  EXPECT_NE(section.find("did you mean [bottom]?"), std::string::npos) << section;
}

struct BadInput {
  std::string ini;
  std::vector<std::string> overrides;
  std::vector<std::string> expected;  // substrings of the message
};

TEST(Config, BadInputsThrowOneLineErrorsNamingKeyAndValue) {
  const std::vector<BadInput> cases = {
      // Unknown names.
      {"[run]\nsed = 1\n", {}, {"run.sed", "1", "run.seed"}},
      {"", {"run.sed=1"}, {"run.sed", "1", "--set"}},
      {"[botom]\nmode = fixed\n", {}, {"[botom]", "line 1", "[bottom]"}},
      {"[bottom]\n[extra]\n", {}, {"[extra]", "line 2"}},
      {"", {"botom.mode=fixed"}, {"botom.mode", "fixed", "[bottom]"}},
      {"seed = 1\n", {}, {"seed", "1", "run.seed"}},
      {"", {"seed=1"}, {"seed", "1", "run.seed"}},
      {"", {"run.seed"}, {"run.seed", "section.key=value"}},
      {"[side]\nradius = 3\n", {}, {"side.radius", "3", "epsilon"}},
      // Malformed lines and duplicates.
      {"[run]\nseed 1\n", {}, {"seed 1", "line 2"}},
      {"[run]\n= 1\n", {}, {"= 1", "line 2"}},
      {"[run\nseed = 1\n", {}, {"[run", "line 1"}},
      {"[]\n", {}, {"[]", "line 1"}},
      {"[run]\nseed = 1\nseed = 2\n", {}, {"run.seed", "2", "duplicate", "1"}},
      {"[run]\ninclude = x.ini\n", {}, {"include", "x.ini", "before"}},
      // Types and non-finite numbers.
      {"[run]\nduration = abc\n", {}, {"run.duration", "abc", "> 0"}},
      {"[run]\nduration = nan\n", {}, {"run.duration", "nan", "finite"}},
      {"[run]\nduration = inf\n", {}, {"run.duration", "inf", "finite"}},
      {"[run]\nduration = 1e999\n", {}, {"run.duration", "1e999", "finite"}},
      {"[run]\nduration = 1 s\n", {}, {"run.duration", "1 s", "> 0"}},
      {"[run]\nduration =\n", {}, {"run.duration", "''", "> 0"}},
      {"[run]\nseed = -1\n", {}, {"run.seed", "-1", "integer"}},
      {"[run]\nseed = 1.5\n", {}, {"run.seed", "1.5", "integer"}},
      {"[run]\nseed = 18446744073709551616\n", {}, {"run.seed", "18446744073709551616", "integer"}},
      {"[particles]\nn = 2.5\n", {}, {"particles.n", "2.5", "integer in [1, 2147483647]"}},
      {"[particles]\nn = 3000000000\n", {}, {"particles.n", "3000000000", "2147483647"}},
      {"[top]\nomega = fast\n", {}, {"top.omega", "fast", "finite number"}},
      {"[bottom]\nphase = -inf\n", {}, {"bottom.phase", "-inf", "finite"}},
      // Out of range, per key.
      {"[run]\nduration = 0\n", {}, {"run.duration", "0", "> 0", "(in s)"}},
      {"[run]\nstart_time = -1\n", {}, {"run.start_time", "-1", ">= 0"}},
      {"[run]\ncheckpoint_every = -0.5\n", {}, {"run.checkpoint_every", "-0.5", ">= 0"}},
      {"[run]\ncheckpoint_wall = -1\n", {}, {"run.checkpoint_wall", "-1", ">= 0"}},
      {"[run]\ncheckpoint_keep = 0\n", {}, {"run.checkpoint_keep", "0", "integer in [1, "}},
      {"[run]\nroot_tolerance = 1e-16\n", {}, {"run.root_tolerance", "1e-16", "[1e-15, 0.001]"}},
      {"[run]\nroot_tolerance = 0.01\n", {}, {"run.root_tolerance", "0.01", "[1e-15, 0.001]"}},
      {"[run]\ntc = -1e-6\n", {}, {"run.tc", "-1e-6", ">= 0"}},
      {"[cell]\ngeometry = annulus\n", {}, {"cell.geometry", "annulus", "couette, periodic"}},
      {"[cell]\nr_inner = 0\n", {}, {"cell.r_inner", "0", "> 0"}},
      {"[cell]\nnu = 0.74\n", {}, {"cell.nu", "0.74", "(0, 0.74)"}},
      {"[cell]\nnu = 0\n", {}, {"cell.nu", "0", "(0, 0.74)"}},
      {"[cell]\nheight = -2\n", {}, {"cell.height", "-2", ">= 0"}},
      {"[cell]\nbox = 10,10\n", {}, {"cell.box", "10,10", "Lx,Ly,Lz"}},
      {"[cell]\nbox = 10,-1,10\n", {}, {"cell.box", "10,-1,10", "Lx,Ly,Lz"}},
      {"[cell]\nbox = 10,x,10\n", {}, {"cell.box", "10,x,10", "Lx,Ly,Lz"}},
      {"[particles]\nn = 0\n", {}, {"particles.n", "0", "[1, "}},
      {"[particles]\nd_min = 0\n", {}, {"particles.d_min", "0", ">= 1e-09"}},
      {"[particles]\ntemperature = -1\n", {}, {"particles.temperature", "-1", ">= 0", "<d>^2/s^2"}},
      {"[particles]\nepsilon = 1.1\n", {}, {"particles.epsilon", "1.1", "[0, 1]"}},
      {"[particles]\nmu = -0.1\n", {}, {"particles.mu", "-0.1", ">= 0"}},
      {"[particles]\nbeta0 = -1.5\n", {}, {"particles.beta0", "-1.5", "[-1, 1]"}},
      {"[particles]\nv0 = 0\n", {}, {"particles.v0", "0", "> 0", "<d>/s"}},
      {"[top]\nglued = -1\n", {}, {"top.glued", "-1", "[0, "}},
      {"[top]\nepsilon = 2\n", {}, {"top.epsilon", "2", "[0, 1]"}},
      {"[bottom]\nmode = oscilating\n", {}, {"bottom.mode", "oscilating", "fixed, oscillating, stress"}},
      {"[bottom]\namplitude = -1\n", {}, {"bottom.amplitude", "-1", ">= 0", "<d>"}},
      {"[bottom]\nangular_frequency = 0\n", {}, {"bottom.angular_frequency", "0", "> 0", "rad/s"}},
      {"[bottom]\nstress = 0\n", {}, {"bottom.stress", "0", "> 0"}},
      {"[bottom]\ntolerance = -5\n", {}, {"bottom.tolerance", "-5", ">= 0"}},
      {"[bottom]\ndtau = -1\n", {}, {"bottom.dtau", "-1", ">= 0"}},
      {"[bottom]\nvmax = -1\n", {}, {"bottom.vmax", "-1", ">= 0"}},
      {"[bottom]\nmu = -1\n", {}, {"bottom.mu", "-1", ">= 0"}},
      {"[side]\nepsilon = -0.1\n", {}, {"side.epsilon", "-0.1", "[0, 1]"}},
      {"[inner]\nbeta0 = 2\n", {}, {"inner.beta0", "2", "[-1, 1]"}},
      {"[outer]\nv0 = -3\n", {}, {"outer.v0", "-3", "> 0"}},
      {"[output]\nlog_walls = top,side\n", {}, {"output.log_walls", "top,side", "top, bottom, inner, outer"}},
      {"[output]\nlog_walls =\n", {}, {"output.log_walls", "''", "none"}},
      {"[output]\nseries_dt = -1\n", {}, {"output.series_dt", "-1", ">= 0"}},
      {"[output]\nprofile_window = 0\n", {}, {"output.profile_window", "0", "> 0"}},
      {"[output]\nprofile_dt = -1\n", {}, {"output.profile_dt", "-1", ">= 0"}},
      {"[output]\nybins = 0\n", {}, {"output.ybins", "0", "[1, 10000]"}},
      {"[output]\nrbins = 10001\n", {}, {"output.rbins", "10001", "[1, 10000]"}},
      {"[output]\nsnapshot_dt = -1\n", {}, {"output.snapshot_dt", "-1", ">= 0"}},
      // Cross-key checks.
      {"[particles]\nd_min = 1.2\n", {}, {"particles.d_min", "1.2", "particles.d_max = 1.1"}},
      {"[cell]\nr_outer = 9\n", {}, {"cell.r_outer", "9", "9.1"}},
      {"", {"cell.r_inner=13"}, {"cell.r_outer", "12", "cell.r_inner + particles.d_max = 14.1"}},
      {"[cell]\nheight = 1\n", {}, {"cell.height", "1", "particles.d_max = 1.1"}},
      {"[cell]\nheight = 2\n[bottom]\nmode = oscillating\n",
       {},
       {"cell.height", "2", "bottom.amplitude = 2.1"}},
      {"[cell]\ngeometry = periodic\nbox = 3,10,10\n", {}, {"cell.box", "3,10,10", "3.3"}},
      {"[cell]\ngeometry = periodic\n[top]\nglued = 100\n", {}, {"top.glued", "100", "periodic"}},
      {"[cell]\ngeometry = periodic\n[bottom]\nmode = stress\n", {}, {"bottom.mode", "stress", "periodic"}},
      {"[output]\nprofile_dt = 0.6\n", {}, {"output.profile_dt", "0.6", "output.profile_window = 0.5"}},
      {"[output]\nprofile_window = 0.001\n", {}, {"output.profile_window", "0.001", "T_w/10"}},
      // Derived values that are no usable numbers (fuzz_config: a frequency of 1e308 gave
      // bottom.vmax = inf, which the configuration could not write back), and sampling intervals
      // too short to count over the run (k dt, exact up to 2^52 intervals).
      {"", {"bottom.angular_frequency=1e308"}, {"bottom.angular_frequency", "1e308", "bottom.dtau", "usable"}},
      {"", {"bottom.dtau=1e-320"}, {"bottom.dtau", "1e-320", "smallest normal double"}},
      {"", {"output.series_dt=1e-310"}, {"output.series_dt", "1e-310", "smallest normal double"}},
      {"", {"bottom.angular_frequency=1e300"}, {"bottom.angular_frequency", "1e300", "output.series_dt", "2^52"}},
      {"", {"output.snapshot_dt=1e-16"}, {"output.snapshot_dt", "1e-16", "run.duration = 1 s", "2^52"}},
      {"", {"bottom.mode=stress", "bottom.dtau=1e-16"}, {"bottom.dtau", "1e-16", "2^52"}},
  };
  for (const BadInput& bad : cases) {
    std::ostringstream input;
    input << "ini: '" << bad.ini << "' --set:";
    for (const std::string& o : bad.overrides) input << " '" << o << "'";
    SCOPED_TRACE(input.str());
    const std::string message = error_of(bad.ini, bad.overrides);
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    for (const std::string& part : bad.expected) EXPECT_NE(message.find(part), std::string::npos) << message;
  }
}

// Every key of the table, given values no key accepts (not finite, not a number, a broken list),
// from a file and from --set: one line that names the key and repeats the value. Integer keys
// also refuse fractions and negative counts (-1 where it is not a value of their range). A path
// (init.from) is any text until the run opens it (tests/test_initial_from_run.cpp).
TEST(Config, EveryKeyRejectsNonFiniteAndMalformedValues) {
  int checked = 0;
  for (const KeyInfo& k : config_keys()) {
    if (k.unit == "path") continue;
    std::vector<std::string> values = {"nan", "-nan", "inf", "-inf", "1e999", "abc", "0x10", "1,,2", "1 2"};
    if (k.range.find("integer") != std::string::npos) values.insert(values.end(), {"1.5", "1e3"});
    if (k.range.find("integer") != std::string::npos && k.range.find(">= -1") == std::string::npos)
      values.push_back("-1");
    const std::string section = k.name.substr(0, k.name.find('.')), key = k.name.substr(k.name.find('.') + 1);
    for (const std::string& v : values) {
      for (const bool from_set : {false, true}) {
        SCOPED_TRACE(k.name + " = " + v + (from_set ? " [--set]" : " [file]"));
        const std::string message = from_set ? error_of("", {k.name + "=" + v})
                                             : error_of("[" + section + "]\n" + key + " = " + v + "\n");
        EXPECT_NE(message, "(no InputError)");
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        EXPECT_NE(message.find(k.name), std::string::npos) << message;
        EXPECT_NE(message.find(v), std::string::npos) << message;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Config, KeyTableIsCompleteAndPrinted) {
  const auto& keys = config_keys();
  std::set<std::string> names;
  for (const KeyInfo& k : keys) {
    EXPECT_TRUE(names.insert(k.name).second) << "duplicate " << k.name;
    EXPECT_FALSE(k.unit.empty()) << k.name;
    EXPECT_FALSE(k.range.empty()) << k.name;
    EXPECT_FALSE(k.description.empty()) << k.name;
    // Each default, written back, is accepted and leaves the defaults unchanged.
    EXPECT_EQ(parse_config_text("", {k.name + "=" + k.default_value}), parse_config_text("", {})) << k.name;
  }
  for (const char* required : {"run.seed",
                               "run.duration",
                               "run.checkpoint_every",
                               "run.checkpoint_wall",
                               "cell.geometry",
                               "cell.r_inner",
                               "cell.r_outer",
                               "cell.nu",
                               "cell.height",
                               "cell.box",
                               "particles.n",
                               "particles.d_min",
                               "particles.d_max",
                               "particles.temperature",
                               "particles.epsilon",
                               "particles.mu",
                               "particles.beta0",
                               "particles.v0",
                               "top.omega",
                               "top.glued",
                               "top.epsilon",
                               "top.mu",
                               "top.beta0",
                               "bottom.mode",
                               "bottom.amplitude",
                               "bottom.angular_frequency",
                               "bottom.phase",
                               "bottom.stress",
                               "bottom.tolerance",
                               "bottom.dtau",
                               "bottom.vmax",
                               "bottom.omega",
                               "bottom.epsilon",
                               "bottom.mu",
                               "bottom.beta0",
                               "side.epsilon",
                               "side.mu",
                               "side.beta0",
                               "inner.mu",
                               "outer.mu",
                               "output.log_walls",
                               "output.series_dt",
                               "output.profile_window",
                               "output.profile_dt",
                               "output.ybins",
                               "output.rbins",
                               "output.snapshot_dt"})
    EXPECT_TRUE(names.count(required)) << required;

  std::ostringstream os;
  print_keys(os);
  for (const KeyInfo& k : keys) EXPECT_NE(os.str().find(k.name), std::string::npos) << k.name;
}

// docs/config.md carries the generated table between two markers. To regenerate it after
// changing the key table: SHEARCELL_UPDATE_DOCS=1 test_config --gtest_filter=ConfigDocs.*
TEST(ConfigDocs, TableMatchesConfigKeys) {
  const fs::path doc = fs::path(SHEARCELL_SOURCE_DIR) / "docs" / "config.md";
  std::ifstream in(doc);
  ASSERT_TRUE(in) << "cannot read " << doc;
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const std::string begin = "<!-- keys:begin -->\n", end = "<!-- keys:end -->";
  const auto b = s.find(begin), e = s.find(end);
  ASSERT_TRUE(b != std::string::npos && e != std::string::npos && b < e) << "markers missing in " << doc;
  std::ostringstream table;
  print_keys_markdown(table);
  const std::string documented = s.substr(b + begin.size(), e - b - begin.size());
  if (std::getenv("SHEARCELL_UPDATE_DOCS") && documented != table.str()) {
    std::ofstream(doc) << s.substr(0, b + begin.size()) << table.str() << s.substr(e);
    GTEST_SKIP() << "rewrote the key table in " << doc;
  }
  EXPECT_EQ(documented, table.str())
      << "regenerate: SHEARCELL_UPDATE_DOCS=1 test_config --gtest_filter=ConfigDocs.*";
}

}  // namespace
}  // namespace shearcell

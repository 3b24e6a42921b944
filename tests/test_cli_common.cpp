// The command line both programs share (cli/cli.hpp, issue 27): --help on every command
// and subcommand, one time syntax (plain seconds, "5s", "0.1Tw"), repeated options refused,
// `run` without CONFIG, a run directory wherever a run file is taken, and one default time range
// (the last quarter of the run) for every analysis.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "cli/cli.hpp"
#include "core/error.hpp"
#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace shearcell {
namespace {

using testing::run_command;
using testing::shearcell_bin;

using shearcell::testing::analyze_bin;

std::string g17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// The number `key` of a --summary json object (NaN if the text is no such object).
double json_number(const std::string& json, const std::string& key) {
  const auto j = nlohmann::json::parse(json, nullptr, false);
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}

class CommonCli : public ::testing::Test {
 protected:
  // A 0.06 s run of the default cell, made without a CONFIG file: every key its default + --set.
  static void SetUpTestSuite() {
    dir_ = testing::scratch_path("cli-common", "run");
    const auto r = run_command("SHEARCELL_NO_FSYNC=1 " + shearcell_bin() +
                               " run --set run.duration=0.06 --set bottom.angular_frequency=2300"
                               " --set output.snapshot_dt=0.01 --out " + dir_.string());
    ASSERT_EQ(r.status, 0) << r.output;
    tw_ = RunFileReader((dir_ / "run.h5").string()).header().wall_period;  // 2 pi/2300 s
  }
  static std::string analyze(const std::string& args, int expect = 0) {
    const auto r = run_command(analyze_bin() + " " + args + " --summary json");
    EXPECT_EQ(r.status, expect) << args << "\n" << r.output;
    return r.output;
  }
  static std::string run() { return dir_.string(); }
  static inline fs::path dir_;
  static inline double tw_ = 0.0;
};

TEST(CommonCliHelp, EveryCommandAndSubcommandListsItsOptions) {
  struct Help {
    std::string program, command;
    std::vector<std::string> options;
  };
  const std::vector<std::string> binning = {"wall", "glued", "sensors", "from", "to", "dt", "bins", "summary", "out", "force"};
  auto with = [](std::vector<std::string> a, std::vector<std::string> b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  const std::vector<Help> helps = {
      {shearcell_bin(), "run", {"set", "out", "until"}},
      {shearcell_bin(), "resume", {"until", "from-start"}},
      {shearcell_bin(), "verify", {}},
      {shearcell_bin(), "repair", {}},
      {shearcell_bin(), "info", {"json"}},
      {shearcell_bin(), "watch", {"interval"}},
      {shearcell_bin(), "keys", {"json"}},
      {shearcell_bin(), "config", {"set", "json"}},
      {analyze_bin(), "stress", with(binning, {"fit", "component", "no-series"})},
      {analyze_bin(), "nfit", with(binning, {"component"})},
      {analyze_bin(), "widths", {"wall", "glued", "from", "to", "sectors", "dts", "threads", "summary", "out", "force"}},
      {analyze_bin(), "corr", with(binning, {"max-lag"})},
      {analyze_bin(), "energy", {"steady-fraction", "smooth", "summary", "out", "force"}},
      {analyze_bin(), "profiles", {"from", "to", "source", "ybins", "rbins", "window", "summary", "out", "force"}},
      {analyze_bin(), "fit", {"x", "steady-fraction", "smooth", "wall", "glued", "from", "to", "summary", "out"}},
      {analyze_bin(), "export", {"dataset", "xdmf", "summary", "out", "force"}},
  };
  for (const Help& h : helps) {
    SCOPED_TRACE(h.command);
    // --help wins over anything else on the line, even a missing CONFIG or run file.
    const auto r = run_command(h.program + " " + h.command + " nothing.h5 --help");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("usage:"), std::string::npos) << r.output;
    for (const std::string& o : with(h.options, {"help"}))
      EXPECT_NE(r.output.find("--" + o + " "), std::string::npos) << "--" << o << " not in\n" << r.output;
    if (h.program == analyze_bin() && h.command != "export" && h.command != "fit") {
      EXPECT_NE(r.output.find("last quarter"), std::string::npos) << r.output;
    }
    if (h.command != "verify" && h.command != "repair" && h.command != "keys" && h.command != "info" &&
        h.command != "config" && h.command != "export") {
      EXPECT_NE(r.output.find("default"), std::string::npos) << r.output;
    }
  }
}

TEST(CommonCliTime, OneParserForSecondsUnitsAndTw) {
  EXPECT_EQ(cli::parse_time("dt", "0.5", 2.0), 0.5);
  EXPECT_EQ(cli::parse_time("dt", "0.5s", 2.0), 0.5);
  EXPECT_EQ(cli::parse_time("dt", "+0.5", 2.0), 0.5);
  EXPECT_EQ(cli::parse_time("dt", "0.25Tw", 2.0), 0.5);
  EXPECT_EQ(cli::parse_time("dt", "Tw", 2.0), 2.0);
  EXPECT_EQ(cli::parse_time("from", "-1", 2.0), -1.0);  // ranges are checked by their commands
  EXPECT_EQ(cli::parse_time_list("dts", "1Tw,3s,4", 2.0), (std::vector<double>{2.0, 3.0, 4.0}));
  for (const char* junk : {"", "s", "abc", "5min", "0.1Tws", "1Twx", "nan", "inf", "1e999", "0.1 Tw", "1,2"})
    EXPECT_THROW(cli::parse_time("dt", junk, 2.0), InputError) << junk;
  EXPECT_THROW(cli::parse_time("dt", "1Tw", 0.0), InputError);  // no T_w
  try {
    cli::parse_time("max-lag", "5min", 2.0);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--max-lag = '5min': not a time (plain seconds, e.g. 0.5, or 0.5s, or a multiple of T_w, e.g. 0.1Tw)");
  }
}

TEST_F(CommonCli, RunWithoutConfigAndUntilInTw) {
  ASSERT_TRUE(fs::exists(dir_ / "run.h5"));
  const fs::path d = testing::scratch_path("cli-common", "until");
  const auto r = run_command("SHEARCELL_NO_FSYNC=1 " + shearcell_bin() +
                             " run --set bottom.angular_frequency=2300 --until 3Tw --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NEAR(RunFileReader((d / "run.h5").string()).header().t_end, 3 * tw_, 1e-12);
}

TEST_F(CommonCli, EveryTimeOptionTakesTwSecondsAndPlainSeconds) {
  const double kTw = tw_;
  const std::string dt = g17(0.1 * kTw), from = g17(11 * kTw);
  struct Spelling {
    std::string a, b, c;  // the same time three ways
  };
  const std::vector<std::pair<std::string, Spelling>> cases = {
      {"stress " + run() + " --dt ", {"0.1Tw", dt + "s", dt}},
      {"stress " + run() + " --to 0.06 --from ", {"11Tw", from + "s", from}},
      {"stress " + run() + " --from 0.03 --to ", {"21Tw", g17(21 * kTw) + "s", g17(21 * kTw)}},
      {"corr " + run() + " --max-lag ", {"2Tw", g17(2 * kTw) + "s", g17(2 * kTw)}},
      {"widths " + run() + " --sectors 2-4 --dts ", {"0.1Tw,1Tw", dt + "s," + g17(kTw) + "s", dt + "," + g17(kTw)}},
      {"profiles " + run() + " --source snapshots --from 0 --window ", {"7Tw", g17(7 * kTw) + "s", g17(7 * kTw)}},
  };
  for (const auto& [args, t] : cases) {
    SCOPED_TRACE(args);
    const std::string a = analyze(args + t.a), b = analyze(args + t.b), c = analyze(args + t.c);
    EXPECT_EQ(a, b);
    EXPECT_EQ(a, c);
  }
  analyze("stress " + run() + " --dt 0.1Tw --dt 0.2Tw", 2);  // a repeated option is refused
}

TEST_F(CommonCli, TheDefaultDtSaysWhereItComesFrom) {
  const fs::path a = testing::scratch_path("cli-common", "dt-default.h5"), b = testing::scratch_path("cli-common", "dt.h5");
  analyze("stress " + run() + " --out " + a.string());
  analyze("stress " + run() + " --dt 0.1Tw --out " + b.string());
  const std::string rule = h5::File::open_read(a.string()).group("parameters").attr_string("dt_rule");
  EXPECT_NE(rule.find("default T_w/10"), std::string::npos) << rule;
  EXPECT_NE(rule.find("bottom.mode = fixed"), std::string::npos) << rule;
  EXPECT_EQ(h5::File::open_read(b.string()).group("parameters").attr_string("dt_rule"), "--dt");
}

TEST_F(CommonCli, ARunDirectoryStandsForItsRunFile) {
  EXPECT_EQ(analyze("stress " + run()), analyze("stress " + (dir_ / "run.h5").string()));
  EXPECT_EQ(analyze("energy " + run()), analyze("energy " + (dir_ / "run.h5").string()));
  const fs::path csv = testing::scratch_path("cli-common", "series.csv");
  EXPECT_NE(analyze("export " + run() + " --dataset /series --out " + csv.string()).find("\"rows\""), std::string::npos);
}

TEST_F(CommonCli, EveryAnalysisDefaultsToTheLastQuarter) {
  const RunHeader h = RunFileReader((dir_ / "run.h5").string()).header();
  const double from = h.t_end - 0.25 * (h.t_end - h.t_start);
  for (const std::string sub : {"stress", "nfit", "widths --dts 0.1Tw,1Tw", "corr", "profiles"}) {
    SCOPED_TRACE(sub);
    const std::string j = analyze(sub + " " + run());
    EXPECT_DOUBLE_EQ(json_number(j, "t_from"), from) << j;
  }
  // energy's steady window: the last quarter of /series (its first sample at or after `from`).
  const double steady_from = json_number(analyze("energy " + run()), "steady_from");
  EXPECT_GE(steady_from, from - 1e-12);
  EXPECT_LT(steady_from, from + 0.1 * (h.t_end - h.t_start));
}

}  // namespace
}  // namespace shearcell

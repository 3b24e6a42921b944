// shearcell-analyze end to end on synthetic run files: results and summaries of every
// subcommand, and bad inputs (one line on stderr, exit status 2; 4 when the result cannot be
// written; never a result file left behind).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "analysis/run_input.hpp"
#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "checkpoints/h5.hpp"
#include "checkpoints/run_file.hpp"
#include "test_analysis_synthetic.hpp"

using namespace shearcell;
using namespace shearcell::analysis;
namespace fs = std::filesystem;

namespace {

const CellGeometry typical{8.0, 12.0, 10.54, 10.0, 0.0};

struct Result {
  int status;
  std::string out, err;
};

class AnalyzeCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("shearcell_analysis_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    run_ = (dir_ / "run.h5").string();
    write_run(run_, 10.0, 0.30, 1);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // A 4 s run on the typical cell: Poisson impacts on top and bottom, a sigmoid scaled energy.
  // rises = false: a run whose scaled energy only decays (no transition, e.g. mu_w below mu_c).
  static void write_run(const std::string& path, double omega, double mu, std::uint64_t seed, double t_end = 4.0,
                        bool rises = true) {
    RunHeader h;
    h.config = "[top]\nomega = " + std::to_string(omega) + "\nmu = " + std::to_string(mu) + "\n";
    h.n_particles = 2000;
    h.r_inner = 8.0;
    h.r_outer = 12.0;
    h.height = h.y_top = 10.54;
    h.top_omega = omega;
    h.bottom_angular_frequency = 230.0;
    h.wall_period = 2.0 * units::pi / 230.0;
    h.t_start = 0.0;
    RunLayout layout;
    layout.diameters.assign(2000, 1.0);
    RunFileWriter w = RunFileWriter::create(path, h, layout);
    CellGeometry cell = typical;
    cell.top_omega = omega;
    std::vector<Hit> bottom = synth::make_log(cell, {.rate = 0.05 * omega * omega, .t_end = t_end, .wall = 1, .seed = seed});
    std::vector<Hit> top = synth::make_log(cell, {.rate = 3.0, .t_end = t_end, .wall = 0, .seed = seed + 100});
    std::vector<Hit> all(bottom);
    all.insert(all.end(), top.begin(), top.end());
    std::stable_sort(all.begin(), all.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
    std::int32_t pid = 0;
    for (const Hit& r : all)
      w.append_wall({r.t, r.wall, static_cast<std::uint8_t>(r.wall == 0 && (pid % 3 == 0)), pid++ % 2000, 1.0, r.x, r.y,
                     r.z, r.jx, r.jy, r.jz, 0.0});
    for (int i = 0; i <= 400; ++i) {
      SeriesRow s;
      s.t = t_end * i / 400.0;
      s.scaled_energy = rises ? 0.8 / (1.0 + std::exp(-(s.t - 0.3 * t_end) / (0.05 * t_end)))
                              : 0.8 * std::exp(-s.t / (0.2 * t_end));
      w.append_series(s);
    }
    w.set_t_end(t_end);
    w.close();
  }

  static Result run(const std::string& args) {
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    const std::string cmd = std::string(SHEARCELL_BIN_DIR) + "/shearcell-analyze " + args + " > " + out + " 2> " + err;
    const int raw = std::system(cmd.c_str());
    Result r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
    return r;
  }
  static std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  // The number `key` of a --summary json object (NaN if the text is no such object).
  static double json_number(const std::string& json, const std::string& key) {
    const auto j = nlohmann::json::parse(json, nullptr, false);
    return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
  }
  static void expect_bad_input(const std::string& args, const std::string& needle, int status = 2) {
    const Result r = run(args);
    EXPECT_EQ(r.status, status) << args << "\nstderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
  }

  static inline fs::path dir_;
  static inline std::string run_;
};

}  // namespace

TEST_F(AnalyzeCli, StressSummaryMatchesTheLibraryAndTheResultFileIsComplete) {
  const std::string out = (dir_ / "stress.h5").string();
  const Result r = run("stress " + run_ + " --wall bottom --sensors square:1.09 --from 0.5 --to 3.5 --dt 0.01 --fit mle --summary json --out " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* key : {"n_sensors", "sensor_area", "t_from", "t_to", "dt", "n_windows", "mean_sigma_n", "mean_sigma_t",
                          "mean_nz", "width", "zero_fraction", "mean_contacts", "n", "sigma0"})
    EXPECT_NE(r.out.find(std::string("\"") + key + "\""), std::string::npos) << key << " missing in " << r.out;
  EXPECT_EQ(json_number(r.out, "n_sensors"), 124);
  EXPECT_EQ(json_number(r.out, "n_windows"), 300);
  // The same numbers from the library on the same records.
  const RunInput in(run_);
  const SensorLayout layout = SensorLayout::parse("square:1.09", in.cell(), Wall::bottom);
  StressBinner b(layout, in.cell(), {{Wall::bottom, true}, 0.5, 3.5, 0.01});
  in.for_each_wall(0.0, 4.0, [&](const WallRecord& w) { b.add(w); });
  const StressStatistics st = compute_statistics(b.series());
  EXPECT_NEAR(json_number(r.out, "mean_sigma_n"), st.mean_sigma_n, 1e-12 * st.mean_sigma_n);
  EXPECT_NEAR(json_number(r.out, "width"), st.width_n, 1e-12 * st.width_n);
  EXPECT_NEAR(json_number(r.out, "zero_fraction"), st.zero_fraction, 1e-15);
  // The result file: datasets, provenance, no temporary left.
  EXPECT_FALSE(fs::exists(out + ".tmp"));
  const h5::File f = h5::File::open_read(out);
  EXPECT_EQ(f.root().attr_string("format"), "shearcell-analysis");
  EXPECT_EQ(f.root().attr_string("subcommand"), "stress");
  EXPECT_FALSE(f.root().attr_string("program_version").empty());
  EXPECT_NE(f.group("provenance").attr_string("input_files").find("run.h5"), std::string::npos);
  EXPECT_EQ(f.dataset("provenance/input_log_length").read<std::uint64_t>().at(0), in.lengths().walls);
  EXPECT_EQ(f.group("parameters").attr_string("sensors"), "square:1.09");
  EXPECT_DOUBLE_EQ(f.group("parameters").attr_double("dt"), 0.01);
  EXPECT_EQ(f.dataset("stress/sigma_n").rows(), 124u);
  EXPECT_EQ(f.dataset("sensors/area").rows(), 124u);
  EXPECT_GT(f.dataset("pdf/normal/density").rows(), 0u);
  EXPECT_TRUE(f.exists("nfit/mle"));
  EXPECT_NEAR(f.group("summary").attr_double("width"), st.width_n, 1e-12 * st.width_n);
}

TEST_F(AnalyzeCli, EverySubcommandRuns) {
  const std::string d = dir_.string();
  struct Case {
    std::string args, key;
  };
  const std::vector<Case> cases{
      {"nfit " + run_ + " --sensors sector:64 --dt 0.005 --out " + d + "/nfit.h5", "n"},
      {"widths " + run_ + " --sectors 2-20,64,252 --dts 0.1Tw,1Tw,10Tw --out " + d + "/widths.h5", "rows"},
      {"corr " + run_ + " --sensors sector:16 --dt 0.005 --max-lag 0.1 --out " + d + "/corr.h5", "nn0"},
      {"energy " + run_ + " --out " + d + "/energy.h5", "t_c"},
      {"stress " + run_ + " --wall top --glued exclude --sensors ring:4 --out " + d + "/top.h5", "mean_sigma_t"},
      {"export " + run_ + " --dataset /series --out " + d + "/series.csv", "rows"},
      {"export " + d + "/widths.h5 --dataset /widths --out " + d + "/widths.csv", "rows"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args + " --summary json");
    EXPECT_EQ(r.status, 0) << c.args << "\n" << r.err;
    EXPECT_TRUE(std::isfinite(json_number(r.out, c.key))) << c.args << "\n" << r.out;
  }
  const Result e = run("energy " + run_ + " --summary json");
  // The planted sigmoid: L = 0.8, t0 = 1.2 s, tau = 0.2 s -> t_c = 0.8 s, t_e = 1.6 s.
  EXPECT_NEAR(json_number(e.out, "t_c"), 0.8, 0.05) << e.out;
  EXPECT_NEAR(json_number(e.out, "t_e"), 1.6, 0.05) << e.out;
  const std::string csv = slurp(d + "/widths.csv");
  EXPECT_NE(csv.substr(0, csv.find('\n')).find(",area,"), std::string::npos) << csv.substr(0, 200);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3 * 21);
}

TEST_F(AnalyzeCli, FitsAcrossRuns) {
  // Bagnold: the planted bottom-wall rate grows as V^2, so <sigma_n> ~ V^2.
  std::string runs;
  for (int i = 0; i < 4; ++i) {
    const std::string p = (dir_ / ("v" + std::to_string(i) + ".h5")).string();
    write_run(p, 5.0 * (i + 1), 0.4 + 0.1 * i, 10 + i, 2.0);
    runs += " " + p;
  }
  const Result b = run("fit bagnold" + runs + " --summary json --out " + (dir_ / "bagnold.h5").string());
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_NEAR(json_number(b.out, "b"), 2.0, 3.0 * json_number(b.out, "b_error") + 0.02) << b.out;
  const Result t = run("fit te" + runs + " --summary json");
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_TRUE(std::isfinite(json_number(t.out, "a"))) << t.out;
  const Result tr = run("fit transition" + runs + " --summary json");
  EXPECT_EQ(tr.status, 0) << tr.err;
}

TEST_F(AnalyzeCli, RunsWithoutATransitionAreLeftOutOfTheFitsAndNamed) {
  // Four runs whose planted energy rises (a logistic step: t_c = t0 - 2 w = 0.4 s, t_e = 0.8 s),
  // one whose energy only decays: the tangent fits use the four and name the fifth.
  std::string rising, flat = (dir_ / "flat.h5").string();
  for (int i = 0; i < 4; ++i) {
    const std::string p = (dir_ / ("r" + std::to_string(i) + ".h5")).string();
    write_run(p, 5.0 * (i + 1), 0.4 + 0.1 * i, 20 + i, 2.0);
    rising += " " + p;
  }
  write_run(flat, 30.0, 0.3, 30, 2.0, false);
  for (const std::string kind : {"transition", "te"}) {
    SCOPED_TRACE(kind);
    const std::string out = (dir_ / (kind + "-excl.h5")).string();
    const Result r = run("fit " + kind + rising + " " + flat + " --summary json --out " + out);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(json_number(r.out, "runs"), 5) << r.out;
    EXPECT_EQ(json_number(r.out, "excluded"), 1) << r.out;
    EXPECT_NE(r.err.find("leaving out " + flat), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("never increases"), std::string::npos) << r.err;
    const h5::File f = h5::File::open_read(out);
    EXPECT_EQ(f.root().open_group("fit").open_dataset("y").read<double>().size(), 4u);
    EXPECT_NE(f.root().open_group("fit").attr_string("excluded").find(flat), std::string::npos);
    // The four rising runs give the planted t_c and t_e.
    for (const double y : f.root().open_group("fit").open_dataset("y").read<double>())
      EXPECT_NEAR(y, kind == std::string("transition") ? 0.4 : 0.8, 0.03);
  }
  // Fewer than three runs left: the fit cannot be made, and says so.
  const std::string two = (dir_ / "r0.h5").string() + " " + (dir_ / "r1.h5").string();
  const Result few = run("fit transition " + two + " " + flat + " --summary json");
  EXPECT_EQ(few.status, 2) << few.err;
  EXPECT_NE(few.err.find("need at least 3"), std::string::npos) << few.err;
  EXPECT_NE(few.err.find("1 of 3 runs left out without a transition"), std::string::npos) << few.err;
}

TEST_F(AnalyzeCli, BadInputsGiveOneLineAndStatus2) {
  const std::string d = dir_.string();
  // Missing, foreign, truncated, wrong version.
  expect_bad_input("stress " + d + "/nope.h5 --out " + d + "/x.h5", "nope.h5");
  {
    h5::File f = h5::File::create(d + "/foreign.h5");
    f.root().write_dataset<double>("data", std::vector<double>{1, 2, 3});
    f.close();
  }
  expect_bad_input("stress " + d + "/foreign.h5 --out " + d + "/x.h5", "foreign.h5");
  {
    const std::string whole = slurp(run_);
    std::ofstream(d + "/truncated.h5", std::ios::binary) << whole.substr(0, whole.size() / 2);
  }
  expect_bad_input("stress " + d + "/truncated.h5 --out " + d + "/x.h5", "truncated.h5");
  {
    std::ofstream(d + "/text.h5") << "not an HDF5 file\n";
  }
  expect_bad_input("stress " + d + "/text.h5 --out " + d + "/x.h5", "text.h5");
  {
    fs::copy_file(run_, d + "/v99.h5", fs::copy_options::overwrite_existing);
    h5::File f = h5::File::open_write(d + "/v99.h5");
    f.root().set_attr("format_version", 99);
    f.close();
  }
  expect_bad_input("stress " + d + "/v99.h5 --out " + d + "/x.h5", "version");
  // Ranges, sensors, dt, options.
  expect_bad_input("stress " + run_ + " --from 2 --to 2 --out " + d + "/x.h5", "empty");
  expect_bad_input("stress " + run_ + " --from 1 --to 99 --out " + d + "/x.h5", "beyond the end");
  expect_bad_input("stress " + run_ + " --from 1 --to 1.001 --dt 0.01 --out " + d + "/x.h5", "no whole averaging window");
  expect_bad_input("stress " + run_ + " --sensors square:30 --out " + d + "/x.h5", "larger than the cell");
  expect_bad_input("stress " + run_ + " --sensors square:-1 --out " + d + "/x.h5", "square:-1");
  expect_bad_input("stress " + run_ + " --sensors hex:3 --out " + d + "/x.h5", "hex:3");
  expect_bad_input("stress " + run_ + " --dt 0 --out " + d + "/x.h5", "--dt");
  expect_bad_input("stress " + run_ + " --dt -0.1 --out " + d + "/x.h5", "--dt");
  expect_bad_input("stress " + run_ + " --dt abc --out " + d + "/x.h5", "abc");
  expect_bad_input("stress " + run_ + " --frobnicate 3 --out " + d + "/x.h5", "unknown option --frobnicate");
  expect_bad_input("stress " + run_ + " --wall side --out " + d + "/x.h5", "side");
  expect_bad_input("stress " + run_, "--out");
  expect_bad_input("frobnicate " + run_, "unknown subcommand");
  expect_bad_input("widths " + run_ + " --sectors 0 --out " + d + "/x.h5", "sector count 0");
  expect_bad_input("fit bagnold " + run_ + " --summary json", "points");
  expect_bad_input("fit wobble " + run_ + " --summary json", "wobble");
  expect_bad_input("export " + run_ + " --dataset /nothing --out " + d + "/x.csv", "/nothing");
  // The result cannot be written: status 4, nothing left behind.
  expect_bad_input("stress " + run_ + " --out " + d + "/no/such/dir/x.h5", "x.h5", 4);
  EXPECT_FALSE(fs::exists(d + "/x.h5"));
  EXPECT_FALSE(fs::exists(d + "/x.h5.tmp"));
}

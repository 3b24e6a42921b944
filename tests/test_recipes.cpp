// The recipes' Snakemake workflow (recipes/Snakefile, docs/recipes.md):
// (1) a dry run plans every figure label at every scale;
// (2) the smoke scale of every figure label runs end to end (simulations, analyses, plots) and
//     leaves each PNG, PDF and the HDF5 file of plotted arrays, none of them empty; a second run
//     has nothing to do, and a run whose job output is removed is resumed from its checkpoint,
//     not started again;
// (3) the figure rules (docs/figures.md): every plot refuses to save a figure that is
//     unreadable at its printed size (recipes/plotlib.py check_print, so (2) fails on one), the
//     check itself refuses each kind of fault, and the smoke figures' profiles have a gap (NaN)
//     exactly where a bin holds no particle (tests/python/check_figures.py); the steady window's
//     blocks partition it (tests/python/check_blocks.py).
// (4) the cost of the simulations (recipes/cost.py, docs/cost.md): its bad inputs, a recipe's
//     prediction as the sum over its simulations, a refresh from run.log lines, the Snakefile's
//     cost=1, a long simulation as resumed segments (tests/python/check_cost.py), and a table
//     refreshed from the smoke runs predicting those runs again.
// Each test works in its own directory under the build tree (snakemake --directory), so the
// source tree is never written to.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

#include "tests/support/programs.hpp"

namespace fs = std::filesystem;
using shearcell::testing::run_command;
using shearcell::testing::source_dir;

namespace {

const std::array<const char*, 21> kLabels = {
    "gb",       "wide_01",  "bnosh1", "bnosh3", "bnosh4",    "bnosh5", "mu0.45",
    "nosh",     "bsh",      "bsw",    "forces_1", "forces_2", "rms1",  "time_sig",
    "f_base_02", "f_03",    "cp_bw",  "bagnold01", "cv",      "gb_conf", "fsensors"};

std::string quote(const std::string& s) { return "'" + s + "'"; }

fs::path work_dir(const std::string& name) {
  fs::path d = fs::path(SHEARCELL_BIN_DIR).parent_path() / "test_recipes" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string check_cost(const fs::path& work, const std::string& args = "") {
  return "/usr/bin/python3 " + quote(source_dir() + "/tests/python/check_cost.py") + " --bindir " +
         quote(SHEARCELL_BIN_DIR) + " --work " + quote(work.string()) + " " + args;
}

std::string snakemake(const fs::path& dir, const std::string& scale, const std::string& args) {
  return "cd " + quote(dir.string()) + " && snakemake -s " +
         quote(source_dir() + "/recipes/Snakefile") + " --config scale=" + scale +
         " bindir=" + quote(SHEARCELL_BIN_DIR) + " " + args;
}

// Size of a file in bytes; 0 if it does not exist.
std::uintmax_t file_bytes(const fs::path& p) {
  std::error_code ec;
  const std::uintmax_t n = fs::file_size(p, ec);
  return ec ? 0 : n;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Number of datasets (recursively) in an HDF5 file; -1 if it does not open.
long hdf5_objects(const fs::path& p) {
  H5E_auto2_t old_func;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  long n = -1;
  if (f >= 0) {
    n = 0;
    // H5O_info_t (HDF5 1.10) or H5O_info2_t (1.12+): a generic lambda converts to either
    auto count = [](hid_t, const char*, const auto* info, void* c) -> herr_t {
      if (info->type == H5O_TYPE_DATASET) ++*static_cast<long*>(c);
      return 0;
    };
#if H5_VERSION_GE(1, 12, 0)
    H5Ovisit3(f, H5_INDEX_NAME, H5_ITER_NATIVE, count, &n, H5O_INFO_BASIC);
#else
    H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, count, &n, H5O_INFO_BASIC);
#endif
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
  return n;
}

bool hdf5_has(const fs::path& p, const std::string& path) {
  H5E_auto2_t old_func;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  bool ok = false;
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f >= 0) {
    ok = true;
    std::string prefix;
    for (std::size_t i = 1; ok; i = prefix.size() + 1) {
      const std::size_t j = path.find('/', i);
      prefix = path.substr(0, j);
      ok = H5Lexists(f, prefix.c_str(), H5P_DEFAULT) > 0;
      if (j == std::string::npos) break;
    }
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
  return ok;
}

}  // namespace

TEST(Recipes, DryRunPlansEveryLabelAtEveryScale) {
  for (const std::string scale : {"smoke", "quick", "paper"}) {
    const fs::path dir = work_dir("dry-" + scale);
    const auto r = run_command(snakemake(dir, scale, "-n all"));
    ASSERT_EQ(r.status, 0) << "scale " << scale << ":\n" << r.output;
    for (const char* label : kLabels) {
      const std::string target = "results/" + scale + "/figures/" + label + ".png";
      EXPECT_NE(r.output.find(target), std::string::npos)
          << "scale " << scale << ": no job makes " << target;
    }
    EXPECT_NE(r.output.find("simulate"), std::string::npos);
  }
}

// The rules every figure is saved under (plotlib.check_print): it refuses text under 9 pt at
// the printed size (also through a figure wider than the page), an axis's offset text, an axis
// with tick labels but no label (an inset's too), a panel's text running out of it and
// overlapping texts, and passes a readable figure.
TEST(Recipes, PrintedSizeRulesRefuseUnreadableFigures) {
  const auto r = run_command("MPLBACKEND=Agg /usr/bin/python3 " + quote(source_dir() + "/tests/python/check_figures.py") +
                             " rules " + quote(source_dir() + "/recipes"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("ok:"), std::string::npos) << r.output;
}

TEST(Recipes, UnknownScaleIsAnError) {
  const fs::path dir = work_dir("bad-scale");
  const auto r = run_command(snakemake(dir, "huge", "-n"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("scale=huge"), std::string::npos) << r.output;
}

TEST(Recipes, CostTableSumsRefreshAndSegments) {
  const fs::path dir = work_dir("cost");
  const auto r = run_command(check_cost(dir));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("check_cost: ok"), std::string::npos) << r.output;
}

TEST(Recipes, SmokeFiguresRunEndToEndAndResume) {
  const fs::path dir = work_dir("smoke");
  std::string targets;
  for (const char* l : kLabels) targets += std::string(" results/smoke/figures/") + l + ".png";
  targets += " results/smoke/validation.md";
  // --keep-going: one failing recipe does not hide the others (all their errors are in the output)
  const auto r = run_command(snakemake(dir, "smoke", "-j2 --keep-going" + targets));
  ASSERT_EQ(r.status, 0) << r.output;

  const fs::path figures = dir / "results/smoke/figures";
  for (const std::string l : kLabels) {
    SCOPED_TRACE(l);
    for (const char* ext : {".png", ".pdf", ".h5"}) {
      const fs::path f = figures / (l + ext);
      EXPECT_TRUE(fs::exists(f)) << f;
      EXPECT_GT(file_bytes(f), 0u) << f;
    }
    const std::string png = slurp(figures / (l + ".png"));
    EXPECT_GT(png.size(), 1000u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(slurp(figures / (l + ".pdf")).substr(0, 5), "%PDF-");
    EXPECT_GT(hdf5_objects(figures / (l + ".h5")), 0);  // bnosh3 (smoke, fit failed): 3 arrays
  }
  // the plotted arrays: profiles with their transients, the PDFs and n-fits, the Bagnold points
  EXPECT_TRUE(hdf5_has(figures / "gb.h5", "a/profiles/y_vtheta_scaled"));
  EXPECT_TRUE(hdf5_has(figures / "gb.h5", "a/profiles/transient_y_nu"));
  EXPECT_TRUE(hdf5_has(figures / "gb.h5", "c/energy/scaled_energy"));
  EXPECT_TRUE(hdf5_has(figures / "forces_1.h5", "a/top/normal/density"));
  EXPECT_TRUE(hdf5_has(figures / "forces_1.h5", "d/bottom/fit_lsq/density"));
  EXPECT_TRUE(hdf5_has(figures / "cv.h5", "a/nu0.4/sigma"));
  EXPECT_TRUE(hdf5_has(figures / "fsensors.h5", "a/a0"));
  EXPECT_TRUE(hdf5_has(figures / "wide_01.h5", "a/shells/shell2_vtheta_scaled"));
  EXPECT_TRUE(hdf5_has(figures / "bnosh3.h5", "t_e"));
  EXPECT_TRUE(hdf5_has(figures / "bnosh4.h5", "a/profiles-meta/y_vtheta_scaled"));
  EXPECT_TRUE(hdf5_has(figures / "nosh.h5", "table/regimes"));
  EXPECT_TRUE(hdf5_has(figures / "bsh.h5", "b/t_e"));
  EXPECT_TRUE(hdf5_has(figures / "bsw.h5", "d/profiles/y_vtheta_scaled"));
  EXPECT_TRUE(hdf5_has(figures / "forces_2.h5", "a/top/tangential/density"));
  EXPECT_TRUE(hdf5_has(figures / "rms1.h5", "collapse/width"));
  EXPECT_TRUE(hdf5_has(figures / "time_sig.h5", "a/corr/nn"));
  EXPECT_TRUE(hdf5_has(figures / "time_sig.h5", "b/corr_long/nn"));  // the inset of (b)
  EXPECT_TRUE(hdf5_has(figures / "f_base_02.h5", "b/vb"));
  EXPECT_TRUE(hdf5_has(figures / "f_base_02.h5", "c/up/density"));  // the CP stresses by wall phase
  EXPECT_TRUE(hdf5_has(figures / "f_03.h5", "a/fit_lsq/density"));
  EXPECT_TRUE(hdf5_has(figures / "bagnold01.h5", "a/nu"));
  EXPECT_TRUE(hdf5_has(figures / "gb_conf.h5", "a/area_fraction"));

  // The plotted profiles: a mean over no particle is a gap, never a 0 drawn as a value.
  {
    const auto check = run_command("MPLBACKEND=Agg /usr/bin/python3 " + quote(source_dir() + "/tests/python/check_figures.py") +
                                   " data " + quote(figures.string()));
    EXPECT_EQ(check.status, 0) << check.output;
    EXPECT_NE(check.output.find("ok:"), std::string::npos) << check.output;
  }

  // The validation table (recipes/validate.py): one row per claim of the paper, each with a
  // verdict. Smoke runs are too short for the verdicts to mean anything, but every value the smoke
  // figures hold must be found: a row may be "n/a" only for a failed fit, a non-finite value
  // (no transition in a 0.2 s run) or an averaging time the scale does not have, never for a file
  // or a dataset the script looked for in the wrong place.
  {
    const std::string table = slurp(dir / "results/smoke/validation.md");
    std::istringstream lines(table);
    int rows = 0, na = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("| ", 0) != 0 || line.rfind("| id ", 0) == 0) continue;
      ++rows;
      const bool verdict = line.ends_with("| agrees |") || line.ends_with("| differs |") ||
                           line.ends_with("| inconclusive |") || line.ends_with("| reported |") ||
                           line.ends_with("| n/a |");
      EXPECT_TRUE(verdict) << line;
      if (line.ends_with("| n/a |")) {
        ++na;
        EXPECT_EQ(line.find("is missing"), std::string::npos) << line;
        EXPECT_EQ(line.find("no entry"), std::string::npos) << line;
        EXPECT_EQ(line.find("not in the results"), std::string::npos) << line;
        EXPECT_EQ(line.find("cannot read"), std::string::npos) << line;
      }
    }
    EXPECT_GE(rows, 25) << table;
    EXPECT_LE(na, rows / 2) << table;
    EXPECT_TRUE(fs::exists(dir / "results/smoke/validation.md.json"));
  }

  // The steady window's blocks (the validation's error bars) partition it: tests/python/check_blocks.py.
  {
    const auto b = run_command("/usr/bin/python3 " + quote(source_dir() + "/tests/python/check_blocks.py") + " " +
                               quote((dir / "results").string()) + " smoke " + quote(SHEARCELL_BIN_DIR));
    EXPECT_EQ(b.status, 0) << b.output;
    EXPECT_NE(b.output.find("check_blocks: ok"), std::string::npos) << b.output;
  }

  // The cost table refreshed from these runs predicts them again, recipe by recipe.
  {
    const auto c = run_command(check_cost(dir / "cost", "--self " + quote((dir / "results/smoke").string())));
    EXPECT_EQ(c.status, 0) << c.output;
    EXPECT_NE(c.output.find("check_cost: ok"), std::string::npos) << c.output;
  }

  // Up to date: nothing to do.
  const auto again = run_command(snakemake(dir, "smoke", "-n" + targets));
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("Nothing to be done"), std::string::npos) << again.output;

  // A simulation whose job output is gone is resumed from its checkpoint, not run again.
  const fs::path run = dir / "results/smoke/runs/gb-b";
  const auto wall_log_before = fs::file_size(run / "run.h5");
  fs::remove(run / "info.json");
  const auto rerun = run_command(snakemake(dir, "smoke", "-j1 results/smoke/runs/gb-b/info.json"));
  ASSERT_EQ(rerun.status, 0) << rerun.output;
  const std::string log = slurp(run / "simulate.log");
  const auto started = log.find("new run"), resumed = log.find("resuming");
  EXPECT_NE(started, std::string::npos) << log;
  EXPECT_NE(resumed, std::string::npos) << log;
  EXPECT_LT(started, resumed) << log;
  EXPECT_EQ(log.find("new run", started + 1), std::string::npos) << "started twice:\n" << log;
  EXPECT_TRUE(fs::exists(run / "info.json"));
  EXPECT_GE(fs::file_size(run / "run.h5"), wall_log_before);
}

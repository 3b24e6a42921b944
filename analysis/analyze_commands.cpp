#include "analysis/analyze_commands.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>

#include "analysis/cli_options.hpp"
#include "analysis/correlation.hpp"
#include "analysis/energy_analysis.hpp"
#include "analysis/format.hpp"
#include "analysis/n_fit.hpp"
#include "analysis/particle_export.hpp"
#include "analysis/result_writer.hpp"
#include "analysis/run_fits.hpp"
#include "analysis/run_input.hpp"
#include "analysis/snapshot_profiles.hpp"
#include "analysis/stress_binner.hpp"
#include "analysis/stress_statistics.hpp"
#include "analysis/table_export.hpp"
#include "analysis/wall_surfaces.hpp"
#include "analysis/widths_table.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/text.hpp"

namespace shearcell::analysis {

namespace {

const char* const usage_text = R"(shearcell-analyze - offline analysis of shearcell run files (docs/analysis.md)

usage: shearcell-analyze SUBCOMMAND RUN... [options] [--out FILE] [--summary json]
       shearcell-analyze SUBCOMMAND --help     (every option of SUBCOMMAND, its unit and default)
RUN is a run file or a run directory (DIR stands for DIR/run.h5).

subcommands:
  stress    RUN   binned normal/tangential stresses on a sensor layout, their PDFs and statistics
  nfit      RUN   n-fit of the non-zero stress PDF (maximum likelihood and least squares)
  widths    RUN   widths vs sector area and averaging time (sector counts x dt), slopes, collapse
  corr      RUN   auto- and cross-correlation of sigma~_n and sigma~_t (FFT)
  energy    RUN   scaled energy: steady level, t_c and t_e by the tangent method
  profiles  RUN   velocity / volume-fraction / diameter profiles (online or from snapshots)
  fit KIND  RUN...  across runs: bagnold (<sigma> = a V^b), transition (t_c = a/(mu-mu_c)^2),
                  te (t_e = a/V), cp (nu from the settled bottom wall vs V)
  export    FILE  CSV of any dataset or group of a run or result file; the snapshots for OVITO and
                  ParaView (--format extxyz|lammps-dump|xdmf|vtu) and the cell's walls (walls)

common options:
  --wall top|bottom|inner|outer   (bottom)      --glued include|exclude   (include)
  --sensors square:D_S|sector:M|ring:K|wall     (square:1.09)
  --from T, --to T   time range (default: the steady window, the last quarter of the run,
                     for every subcommand)
  --dt T             averaging time (T_w/10)
  times (--from, --to, --dt, --dts, --max-lag, --window): plain seconds (0.5), 0.5s, or a
                     multiple of the run's wall period T_w (0.1Tw)
  --bins N           histogram bins (50)
  --summary json     print one JSON object of scalar results on stdout
  --out FILE         HDF5 result (export: CSV, XYZ, dump, XDMF or VTK), written to FILE.tmp-XXXXXX
                     and renamed when complete; never an input, a file of a run directory or an
                     existing FILE
  --force            replace an existing FILE (never a run file, a checkpoint or a directory)
stress:   --fit none|mle|lsq|both (none)   --no-series (omit the per-window arrays)
nfit:     --component normal|tangential (normal)
widths:   --sectors LIST (2-252)  --dts LIST (0.01Tw,0.1Tw,1Tw,10Tw,20Tw)  --threads N
corr:     --max-lag T (half the range)
energy:   --steady-fraction F (0.25)  --smooth N samples (series length / 50)
profiles: --source online|snapshots  --ybins N --rbins N (snapshots; 10, 4)
          --window T (snapshots: group into windows [kT, (k+1)T) like the online profiles;
          default none: every snapshot one sample)
fit:      --x V|CONFIG.KEY (V = |top_omega - bottom_omega|; transition: top.mu)
          --steady-fraction F (0.25)  --wall, --glued (bagnold)
export:   --dataset PATH (/log/walls)  --format csv|extxyz|lammps-dump|xdmf|vtu|walls (csv)
          --xdmf (= --format xdmf); vtu: --out X.pvd, walls: --out X.vtk.series (frames beside)

exit status: 0 done; 2 bad input (command line, missing/foreign/truncated run file, wrong format
version, empty range, impossible sensors, dt <= 0, --out refused); 4 the result could not be
written; 1 internal.
)";

// ------------------------------------------------------------------------- the options

using cli::Option;

const char* const kWindowHelp = "the default time range of every subcommand is the steady window, the last quarter of the run: "
                                "[t_end - (t_end - t_start)/4, t_end]";

Option opt_from() {
  return {"from", "T", std::string("start of the time range: ") + cli::kTimeSyntax +
                           " (default: t_end - (t_end - t_start)/4, the last quarter)"};
}
Option opt_to() { return {"to", "T", "end of the time range, as --from (default: t_end, the run's end)"}; }
Option opt_wall() { return {"wall", "WALL", "top, bottom, inner or outer (default bottom)"}; }
Option opt_glued() { return {"glued", "MODE", "include or exclude the glued particles' contacts (default include)"}; }
Option opt_summary() { return {"summary", "json", "print one JSON object of the scalar results on stdout"}; }
Option opt_out() {
  return {"out", "FILE",
          "the result (HDF5; export: CSV or XDMF), written to FILE.tmp-XXXXXX and renamed when complete; never an "
          "input, a file of a run directory or an existing FILE (required unless --summary json)"};
}
Option opt_force() { return {"force", "", "replace an existing --out FILE (never a run file, a checkpoint or a directory)"}; }
Option opt_steady_fraction() { return {"steady-fraction", "F", "the steady window: the last F of the run (default 0.25)"}; }
Option opt_smooth() { return {"smooth", "N", "moving-average width in samples (default 0 = series length/50, made odd)"}; }

std::vector<Option> binning_options() {
  return {opt_wall(),
          opt_glued(),
          {"sensors", "LAYOUT", "square:D_S (D_S in <d>), sector:M, ring:K or wall (default square:1.09)"},
          opt_from(),
          opt_to(),
          {"dt", "T",
           std::string("averaging time: ") + cli::kTimeSyntax +
               " (default 0.1Tw: T_w/10, T_w = 2 pi/bottom.angular_frequency from the run file, also with a fixed "
               "bottom; refused when it is 0)"},
          {"bins", "N", "histogram bins (default 50, at most 1000000)"},
          opt_summary(),
          opt_out(),
          opt_force()};
}

std::vector<Option> plus(std::vector<Option> a, const std::vector<Option>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The command line of every subcommand: its options, units and defaults (`SUB --help`).
std::optional<cli::Command> subcommand(const std::string& sub) {
  const std::string p = "  shearcell-analyze " + sub;
  if (sub == "stress")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "binned normal/tangential stresses on a sensor layout, their PDFs and statistics; RUN is a run "
                        "file or its directory.\n" + std::string(kWindowHelp),
                        plus(binning_options(), {{"fit", "KIND", "n-fit of the non-zero PDF: none, mle, lsq or both (default none)"},
                                                 {"component", "C", "the fitted component: normal or tangential (default normal)"},
                                                 {"no-series", "", "omit the per-window arrays /stress/{sigma_n,sigma_t,count,t}"}}),
                        -1);
  if (sub == "nfit")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "both n-fits (MLE, LSQ) of the non-zero stress PDF, binned as stress.\n" + std::string(kWindowHelp),
                        plus(binning_options(), {{"component", "C", "normal or tangential (default normal)"},
                                                 {"no-series", "", "accepted for symmetry with stress (nfit writes no series)"}}));
  if (sub == "widths")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "widths against sector area and averaging time, slopes and collapse.\n" + std::string(kWindowHelp),
                        {opt_wall(), opt_glued(), opt_from(), opt_to(),
                         {"sectors", "LIST", "sector counts, ranges and comma lists, strictly increasing (default 2-252)"},
                         {"dts", "LIST",
                          std::string("averaging times, comma list, strictly increasing; each ") + cli::kTimeSyntax +
                              " (default 0.01Tw,0.1Tw,1Tw,10Tw,20Tw)"},
                         {"threads", "N", "threads, 0 = all cores (default 0, at most 1024)"},
                         {"sensors", "-", "refused: widths uses sector sensors, --sectors"},
                         {"dt", "-", "refused: widths takes its averaging times as --dts"},
                         opt_summary(), opt_out(), opt_force()});
  if (sub == "corr")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "auto- and cross-correlation of sigma~_n and sigma~_t (FFT), binned as stress.\n" +
                            std::string(kWindowHelp),
                        plus(binning_options(),
                             {{"max-lag", "T", std::string("the longest lag: ") + cli::kTimeSyntax + " (default half the range)"}}));
  if (sub == "energy")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "scaled energy: steady level over the steady window (the last quarter by default), t_c and t_e "
                        "by the tangent method",
                        {opt_steady_fraction(), opt_smooth(), opt_summary(), opt_out(), opt_force()});
  if (sub == "profiles")
    return cli::Command(sub, p + " RUN [options] (--out FILE | --summary json)",
                        "velocity, volume-fraction and diameter profiles, online or re-binned from snapshots.\n" +
                            std::string(kWindowHelp),
                        {opt_from(), opt_to(),
                         {"source", "S", "online or snapshots (default online when /profiles has windows)"},
                         {"ybins", "N", "snapshots: y bins (default 10)"},
                         {"rbins", "N", "snapshots: radial shells (default 4)"},
                         {"window", "T",
                          std::string("snapshots: group into windows [kT, (k+1)T) like the online profiles; ") +
                              cli::kTimeSyntax + " (default none: every snapshot one sample)"},
                         {"binning", "B",
                          "snapshots: exact (a sphere's volume in each bin it reaches, as online) or centre (all of it "
                          "in its centre's bin, the paper's \"all particles are binned\") (default exact)"},
                         opt_summary(), opt_out(), opt_force()});
  if (sub == "fit")
    return cli::Command(sub, p + " KIND RUN... [options] (--out FILE | --summary json)",
                        "a fit across runs, KIND = bagnold (<sigma> = a V^b), transition (t_c = a/(mu-mu_c)^2), te (t_e = "
                        "a/V) or cp (nu vs V); the steady window of each run: the last F (bagnold: --from/--to)",
                        {{"x", "X", "the abscissa: V (= |top_omega - bottom_omega|) or a configuration key SECTION.KEY "
                                    "(default V; transition: top.mu)"},
                         opt_steady_fraction(), opt_smooth(), opt_wall(), opt_glued(),
                         {"from", "T", std::string("bagnold: start of the range: ") + cli::kTimeSyntax +
                                           " (default: the last F of each run)"},
                         {"to", "T", "bagnold: end of the range (default: each run's end)"},
                         opt_summary(), opt_out(), opt_force()});
  if (sub == "export")
    return cli::Command(sub, p + " FILE --out OUT [options]",
                        "CSV of any dataset or group of a run or result file (FILE may be a run directory); the "
                        "snapshots for OVITO and ParaView (--format extxyz|lammps-dump|xdmf|vtu) and the cell's walls "
                        "(--format walls); docs/visualisation.md",
                        {{"dataset", "PATH", "csv: the dataset or group to export (default /log/walls)"},
                         {"format", "F",
                          "csv, extxyz, lammps-dump, xdmf, vtu (--out X.pvd, frames beside it) or walls (--out "
                          "X.vtk.series, frames beside it) (default csv)"},
                         {"xdmf", "", "the same as --format xdmf"},
                         opt_summary(), opt_out(), opt_force()});
  return std::nullopt;
}

// A run directory stands for its run file: DIR -> DIR/run.h5 (as `shearcell info DIR`).
std::string run_file_of(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return (std::filesystem::path(path) / "run.h5").string();
  return path;
}

// The time range of every subcommand: --from/--to, by default the steady window, the last quarter.
std::pair<double, double> time_range(const CliOptions& o, const RunInput& run) {
  const double t0 = run.header().t_start, t1 = run.header().t_end, t_w = run.header().wall_period;
  const double from = o.time("from", t1 - 0.25 * (t1 - t0), t_w), to = o.time("to", t1, t_w);
  run.check_range(from, to);
  return {from, to};
}

// Before any work: --out names a file that can be created (a clear message instead of the HDF5
// library's, and no long computation that then fails at the end).
// Then check_output: never an input, a run's file or (without --force) an existing file.
void check_out(const std::string& subcommand, const std::string& out, const std::vector<std::filesystem::path>& inputs,
               bool force) {
  namespace fs = std::filesystem;
  if (out.empty()) throw InputError(subcommand + ": --out needs a file name");
  std::error_code ec;
  if (fs::is_directory(out, ec)) throw FileError(shown(out) + ": cannot write the result: --out is a directory");
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw FileError(shown(out) + ": cannot write the result: " + shown(parent.string()) +
                    (fs::exists(parent, ec) ? " is not a directory" : " does not exist"));
  check_output(out, inputs, force);
}

// A list of sector counts or averaging times: strictly increasing, as the rows of the table.
template <class T>
void check_increasing(const std::string& option, const std::string& text, const std::vector<T>& v) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (!(v[i] > v[i - 1]))
      throw InputError("--" + option + " = " + shown_quoted(text) + ": must be strictly increasing (" + fmt(v[i]) +
                       " after " + fmt(v[i - 1]) + ")");
}

// What every subcommand shares: the resolved options, the summary and the output.
struct Context {
  std::string subcommand;
  std::string command_line;
  const CliOptions* opts = nullptr;
  std::vector<std::filesystem::path> inputs;  // what --out must not be
  std::ostream* out = nullptr;
  Json summary = Json::object();

  bool json() const { return opts->get("summary", "") == "json"; }
  void check_outputs() const {
    const auto s = opts->get("summary");
    if (s && *s != "json") throw InputError("--summary = " + shown_quoted(*s) + ": the only summary format is json");
    if (!opts->has("out") && !json()) throw InputError(subcommand + ": --out FILE is required (or --summary json)");
    if (opts->has("out")) check_out(subcommand, opts->get("out", ""), inputs, opts->flag("force"));
  }
  std::unique_ptr<ResultWriter> writer() const {
    std::unique_ptr<ResultWriter> w;
    if (opts->has("out")) {
      w = std::make_unique<ResultWriter>(opts->get("out", ""), subcommand, command_line, opts->flag("force"));
      for (const auto& [k, v] : opts->all()) w->parameters().set_attr("--" + k, v);
    }
    return w;
  }
  void finish(std::unique_ptr<ResultWriter>& w) {
    if (w) w->commit();
    if (json()) *out << json_text(summary) << "\n";
  }
};

const RunInput& single_run(const std::vector<std::unique_ptr<RunInput>>& runs, const std::string& sub) {
  if (runs.size() != 1)
    throw InputError(sub + ": takes exactly one run file (" + std::to_string(runs.size()) + " given)");
  return *runs.front();
}

// The resolved stress options of a run.
struct StressOptions {
  WallSelection wall;
  std::string sensors;
  double t_from, t_to, dt;
  int bins;
  std::string dt_rule;  // where dt came from: "--dt" or the default's rule, stored in /parameters
};

StressOptions stress_options(const CliOptions& o, const RunInput& run) {
  StressOptions s;
  s.wall.wall = parse_wall(o.get("wall", "bottom"));
  s.wall.include_glued = parse_glued(o.get("glued", "include"));
  s.sensors = o.get("sensors", "square:1.09");
  std::tie(s.t_from, s.t_to) = time_range(o, run);
  const double t_w = run.header().wall_period;
  const auto dt = o.time("dt", t_w);
  if (!dt && !(t_w > 0.0)) throw InputError("--dt: no default (the run's wall_period is 0); give --dt in s");
  s.dt = dt.value_or(t_w / 10.0);
  // The default is T_w/10 whatever the bottom's mode: said in the result, not only in --help.
  s.dt_rule = dt ? "--dt" : "default T_w/10, T_w = wall_period = 2 pi/bottom.angular_frequency (bottom.mode = " +
                                (run.config_value("bottom.mode").empty() ? std::string("fixed")
                                                                          : run.config_value("bottom.mode")) +
                                ")";
  s.bins = o.integer("bins", 50);
  if (s.bins < 1 || s.bins > 1000000) throw InputError("--bins = " + std::to_string(s.bins) + ": must be in [1, 1000000]");
  return s;
}

void put_stress_parameters(h5::Group& p, const StressOptions& s, const SensorLayout& layout, const StressSeries& series) {
  p.set_attr("wall", to_string(s.wall.wall));
  p.set_attr("glued", s.wall.include_glued ? "include" : "exclude");
  p.set_attr("sensors", layout.spec());
  p.set_attr("t_from", s.t_from);
  p.set_attr("t_to", s.t_to);
  p.set_attr("dt", s.dt);
  p.set_attr("dt_rule", s.dt_rule);
  p.set_attr("bins", s.bins);
  p.set_attr("n_windows", static_cast<std::int64_t>(series.n_windows));
}

StressSeries bin_stresses(const RunInput& run, const SensorLayout& layout, const StressOptions& s) {
  const CellGeometry cell = run.cell();
  StressBinner b(layout, cell, {s.wall, s.t_from, s.t_to, s.dt});
  run.for_each_wall(s.t_from, b.grid().end(), [&](const WallRecord& r) { b.add(r); });
  if (b.series().total_records == 0)
    throw InputError(shown(run.path()) + ": no collisions with the " + to_string(s.wall.wall) + " wall" +
                     (s.wall.include_glued ? "" : " (glued excluded)") + " in [" + fmt(s.t_from) + ", " +
                     fmt(b.grid().end()) + ") s");
  return b.take();
}

void write_sensors(ResultWriter& w, const SensorLayout& layout) {
  h5::Group g = w.group("sensors");
  std::vector<double> a0, a1, b0, b1, area;
  for (const auto& s : layout.shapes()) {
    a0.push_back(s.a0);
    a1.push_back(s.a1);
    b0.push_back(s.b0);
    b1.push_back(s.b1);
    area.push_back(s.area);
  }
  g.set_attr("layout", layout.spec());
  g.set_attr("bounds", "square: x in [a0,a1), z in [b0,b1); sector: theta in [a0,a1), rho or y in [b0,b1]; "
                       "ring: rho (or y on a side wall) in [a0,a1); wall: [a0,a1]");
  // square: x and z; sector: theta and rho; ring and wall: rho or y (b unused).
  const bool angle = layout.kind() == SensorKind::sector;
  g.write_dataset<double>("a0", a0).set_attr("units", angle ? "rad" : "<d>");
  g.write_dataset<double>("a1", a1).set_attr("units", angle ? "rad" : "<d>");
  g.write_dataset<double>("b0", b0).set_attr("units", "<d>");
  g.write_dataset<double>("b1", b1).set_attr("units", "<d>");
  g.write_dataset<double>("area", area);
}

void write_histogram(h5::Group g, const Histogram& h) {
  g.write_dataset<double>("edges", h.edges);
  g.write_dataset<double>("counts", h.counts);
  g.write_dataset<double>("density", h.density);
  g.set_attr("total", static_cast<std::uint64_t>(h.total));
  g.set_attr("outside", static_cast<std::uint64_t>(h.outside));
}

void write_nfit(h5::Group g, const NFit& f, const Histogram& h) {
  g.set_attr("n", f.n);
  g.set_attr("n_error", f.n_error);
  g.set_attr("sigma0", f.sigma0);
  g.set_attr("c", f.c);
  g.set_attr("mean_nz", f.mean_nz);
  g.set_attr("predicted_width", f.predicted_width);
  g.set_attr("objective", f.objective);
  g.set_attr("n_samples", static_cast<std::uint64_t>(f.n_samples));
  std::vector<double> x, p;
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    x.push_back(h.centre(b));
    p.push_back(nfit_density(h.centre(b), f.n, f.mean_nz));
  }
  g.write_dataset<double>("model_x", x);
  g.write_dataset<double>("model_density", p);
}

void add_stress_summary(Json& j, const SensorLayout& layout, const StressOptions& s, const StressSeries& series,
                        const StressStatistics& st) {
  j["n_sensors"] = layout.size();
  j["sensor_area"] = layout.area(0);
  j["t_from"] = s.t_from;
  j["t_to"] = series.t_from + series.span();
  j["dt"] = s.dt;
  j["n_windows"] = series.n_windows;
  j["mean_sigma_n"] = st.mean_sigma_n;
  j["mean_sigma_t"] = st.mean_sigma_t;
  j["mean_nz"] = st.mean_nz_n;
  j["width"] = st.width_n;
  j["zero_fraction"] = st.zero_fraction;
  j["mean_contacts"] = st.mean_contacts;
  j["mean_nz_t"] = st.mean_nz_t;
  j["width_t"] = st.width_t;
  j["records"] = series.total_records;
}

void write_stress_summary(h5::Group g, const StressStatistics& st) {
  g.set_attr("mean_sigma_n", st.mean_sigma_n);
  g.set_attr("mean_sigma_t", st.mean_sigma_t);
  g.set_attr("mean_nz", st.mean_nz_n);
  g.set_attr("width", st.width_n);
  g.set_attr("mean_nz_t", st.mean_nz_t);
  g.set_attr("width_t", st.width_t);
  g.set_attr("zero_fraction", st.zero_fraction);
  g.set_attr("mean_contacts", st.mean_contacts);
  g.set_attr("n_values", static_cast<std::uint64_t>(st.n_values));
  g.set_attr("n_nonzero", static_cast<std::uint64_t>(st.n_nonzero));
}

// ------------------------------------------------------------------------------ stress, nfit

int cmd_stress(Context& c, const std::vector<std::unique_ptr<RunInput>>& runs, bool nfit_only) {
  const CliOptions& o = *c.opts;
  const RunInput& run = single_run(runs, c.subcommand);
  const StressOptions s = stress_options(o, run);
  const SensorLayout layout = SensorLayout::parse(s.sensors, run.cell(), s.wall.wall);
  const std::string fit = nfit_only ? "both" : o.get("fit", "none");
  if (fit != "none" && fit != "mle" && fit != "lsq" && fit != "both")
    throw InputError("--fit = " + shown_quoted(fit) + ": must be none, mle, lsq or both");
  const std::string comp = o.get("component", "normal");
  if (comp != "normal" && comp != "tangential")
    throw InputError("--component = " + shown_quoted(comp) + ": must be normal or tangential");
  const Component component = comp == "normal" ? Component::normal : Component::tangential;
  c.check_outputs();

  const StressSeries series = bin_stresses(run, layout, s);
  const StressStatistics st = compute_statistics(series);
  const std::vector<double> nz_n = nonzero_scaled_values(series, Component::normal);
  const std::vector<double> nz_t = nonzero_scaled_values(series, Component::tangential);
  const Histogram h_n = make_histogram(nz_n, s.bins), h_t = make_histogram(nz_t, s.bins);
  add_stress_summary(c.summary, layout, s, series, st);

  std::optional<NFit> mle, lsq;
  if (fit != "none") {
    const std::vector<double>& v = component == Component::normal ? nz_n : nz_t;
    const Histogram& h = component == Component::normal ? h_n : h_t;
    if (fit == "mle" || fit == "both") mle = fit_n_mle(v);
    if (fit == "lsq" || fit == "both") {
      double sum = 0.0;
      std::uint64_t n = 0;
      for (double x : v)
        if (x > 0.0) {
          sum += x;
          ++n;
        }
      if (n == 0) throw InputError("n-fit: no positive stress values");
      lsq = fit_n_lsq(h, sum / static_cast<double>(n), n);
    }
    const NFit& main = mle ? *mle : *lsq;
    c.summary["n"] = main.n;
    c.summary["n_error"] = main.n_error;
    c.summary["sigma0"] = main.sigma0;
    c.summary["c"] = main.c;
    c.summary["predicted_width"] = main.predicted_width;
    c.summary["fit_method"] = main.method;
    if (mle && lsq) {
      c.summary["n_lsq"] = lsq->n;
      c.summary["n_lsq_error"] = lsq->n_error;
    }
  }

  auto w = c.writer();
  if (w) {
    w->provenance({&run});
    put_stress_parameters(w->parameters(), s, layout, series);
    write_sensors(*w, layout);
    h5::Group g = w->group("stress");
    g.set_attr("mean_sigma_n", st.mean_sigma_n);
    g.set_attr("mean_sigma_t", st.mean_sigma_t);
    if (!o.flag("no-series") && !nfit_only) {
      std::vector<double> sn(series.jn.size()), stt(series.jn.size());
      std::vector<std::int32_t> cnt(series.jn.size());
      for (int k = 0; k < series.n_sensors; ++k)
        for (std::int64_t t = 0; t < series.n_windows; ++t) {
          const std::size_t i = static_cast<std::size_t>(k) * static_cast<std::size_t>(series.n_windows) + t;
          sn[i] = series.sigma_n(k, t);
          stt[i] = series.sigma_t(k, t);
          cnt[i] = static_cast<std::int32_t>(series.count[series.at(k, t)]);
        }
      const std::vector<hsize_t> dims{static_cast<hsize_t>(series.n_sensors), static_cast<hsize_t>(series.n_windows)};
      g.write_dataset<double>("sigma_n", sn, dims);
      g.write_dataset<double>("sigma_t", stt, dims);
      g.write_dataset<std::int32_t>("count", cnt, dims);
      std::vector<double> t0;
      for (std::int64_t t = 0; t < series.n_windows; ++t) t0.push_back(series.t_from + static_cast<double>(t) * series.dt);
      g.write_dataset<double>("t", t0);
    }
    write_histogram(w->group("pdf").require_group("normal"), h_n);
    write_histogram(w->group("pdf").require_group("tangential"), h_t);
    write_stress_summary(w->group("summary"), st);
    if (mle) write_nfit(w->group("nfit").require_group("mle"), *mle, component == Component::normal ? h_n : h_t);
    if (lsq) write_nfit(w->group("nfit").require_group("lsq"), *lsq, component == Component::normal ? h_n : h_t);
    if (mle || lsq) w->group("nfit").set_attr("component", comp);
  }
  c.finish(w);
  return 0;
}

// ------------------------------------------------------------------------------------ widths

int cmd_widths(Context& c, const std::vector<std::unique_ptr<RunInput>>& runs) {
  const CliOptions& o = *c.opts;
  const RunInput& run = single_run(runs, c.subcommand);
  if (o.has("sensors")) throw InputError("widths: uses sector sensors; give --sectors LIST instead of --sensors");
  if (o.has("dt")) throw InputError("widths: give the averaging times as --dts LIST instead of --dt");
  WidthsSpec spec;
  spec.wall.wall = parse_wall(o.get("wall", "bottom"));
  spec.wall.include_glued = parse_glued(o.get("glued", "include"));
  std::tie(spec.t_from, spec.t_to) = time_range(o, run);
  spec.sectors = o.integer_list("sectors", "2-252");
  check_increasing("sectors", o.get("sectors", "2-252"), spec.sectors);
  spec.dts = o.time_list("dts", "0.01Tw,0.1Tw,1Tw,10Tw,20Tw", run.header().wall_period);
  check_increasing("dts", o.get("dts", "0.01Tw,0.1Tw,1Tw,10Tw,20Tw"), spec.dts);
  spec.threads = o.integer("threads", 0);
  if (spec.threads < 0 || spec.threads > 1024)
    throw InputError("--threads = " + std::to_string(spec.threads) + ": must be in [0, 1024] (0 = all cores)");
  c.check_outputs();

  WidthsTableBuilder builder(run.cell(), spec);
  std::vector<WallRecord> chunk;
  chunk.reserve(1 << 16);
  run.for_each_wall(spec.t_from, spec.t_to, [&](const WallRecord& r) {
    chunk.push_back(r);
    if (chunk.size() == chunk.capacity()) {
      builder.add(std::span<const WallRecord>(chunk));
      chunk.clear();
    }
  });
  builder.add(std::span<const WallRecord>(chunk));
  const WidthsTable t = builder.finish();
  if (t.records == 0)
    throw InputError(shown(run.path()) + ": no collisions with the " + to_string(spec.wall.wall) + " wall in [" +
                     fmt(spec.t_from) + ", " + fmt(spec.t_to) + ") s");
  const Collapse col = t.collapse();
  c.summary["n_dts"] = static_cast<int>(t.dts.size());
  c.summary["n_sectors"] = static_cast<int>(t.sectors.size());
  c.summary["rows"] = static_cast<int>(t.rows.size());
  c.summary["records"] = t.records;
  c.summary["t_from"] = spec.t_from;
  c.summary["t_to"] = spec.t_to;
  double wmin = std::numeric_limits<double>::infinity(), wmax = -wmin;
  for (const auto& r : t.rows)
    if (std::isfinite(r.width_n)) {
      wmin = std::min(wmin, r.width_n);
      wmax = std::max(wmax, r.width_n);
    }
  c.summary["min_width"] = wmin;
  c.summary["max_width"] = wmax;

  auto w = c.writer();
  if (w) {
    w->provenance({&run});
    auto& p = w->parameters();
    p.set_attr("wall", to_string(spec.wall.wall));
    p.set_attr("glued", spec.wall.include_glued ? "include" : "exclude");
    p.set_attr("t_from", spec.t_from);
    p.set_attr("t_to", spec.t_to);
    p.set_attr("dts", std::span<const double>(t.dts));
    std::vector<double> ms(t.sectors.begin(), t.sectors.end());
    p.set_attr("sectors", std::span<const double>(ms));
    h5::Group g = w->group("widths");
    g.set_attr("rows", "dt-major, then m ascending; see docs/analysis.md");
    std::vector<double> dt, m, area, width_n, mean_nz_n, width_t, mean_nz_t, zf, mc, slope, dta, msn, mst;
    std::vector<std::int64_t> nw;
    std::vector<std::uint8_t> agg;
    for (const auto& r : t.rows) {
      dt.push_back(r.dt);
      m.push_back(r.m);
      area.push_back(r.area);
      width_n.push_back(r.width_n);
      mean_nz_n.push_back(r.mean_nz_n);
      width_t.push_back(r.width_t);
      mean_nz_t.push_back(r.mean_nz_t);
      zf.push_back(r.zero_fraction);
      mc.push_back(r.mean_contacts);
      slope.push_back(r.slope);
      dta.push_back(r.dt_area());
      msn.push_back(r.mean_sigma_n);
      mst.push_back(r.mean_sigma_t);
      nw.push_back(r.n_windows);
      agg.push_back(r.aggregated ? 1 : 0);
    }
    g.write_dataset<double>("dt", dt);
    g.write_dataset<double>("m", m);
    g.write_dataset<double>("area", area);
    g.write_dataset<std::int64_t>("n_windows", nw);
    g.write_dataset<std::uint8_t>("aggregated", agg);
    g.write_dataset<double>("width", width_n);
    g.write_dataset<double>("mean_nz", mean_nz_n);
    g.write_dataset<double>("width_t", width_t);
    g.write_dataset<double>("mean_nz_t", mean_nz_t);
    g.write_dataset<double>("zero_fraction", zf);
    g.write_dataset<double>("mean_contacts", mc);
    g.write_dataset<double>("slope", slope);
    g.write_dataset<double>("dt_area", dta);
    g.write_dataset<double>("mean_sigma_n", msn);
    g.write_dataset<double>("mean_sigma_t", mst);
    h5::Group k = w->group("collapse");
    k.write_dataset<double>("x", col.x);
    k.write_dataset<double>("width", col.width);
    k.write_dataset<double>("bin_x", col.bin_x);
    k.write_dataset<double>("bin_width", col.bin_width);
    k.write_dataset<double>("bin_slope", col.bin_slope);
  }
  c.finish(w);
  return 0;
}

// -------------------------------------------------------------------------------------- corr

int cmd_corr(Context& c, const std::vector<std::unique_ptr<RunInput>>& runs) {
  const CliOptions& o = *c.opts;
  const RunInput& run = single_run(runs, c.subcommand);
  const StressOptions s = stress_options(o, run);
  const SensorLayout layout = SensorLayout::parse(s.sensors, run.cell(), s.wall.wall);
  c.check_outputs();
  const StressSeries series = bin_stresses(run, layout, s);
  std::int64_t max_lag = series.n_windows / 2;
  if (const auto ml = o.time("max-lag", run.header().wall_period)) {
    if (!(*ml >= 0.0)) throw InputError("--max-lag = " + fmt(*ml) + ": must be >= 0 (in s)");
    max_lag = static_cast<std::int64_t>(std::floor(*ml / s.dt * (1.0 + 1e-9)));
    if (max_lag >= series.n_windows)
      throw InputError("--max-lag = " + fmt(*ml) + " s: must be shorter than the range (" + std::to_string(series.n_windows) +
                       " windows of " + fmt(s.dt) + " s)");
  }
  if (!(series.mean_sigma_t() != 0.0)) throw InputError("corr: <sigma_t> = 0 on this wall; sigma~_t is undefined");
  const Correlation corr = stress_correlations(series, max_lag);
  // Decay time: first lag where C_nn - 1 falls below (C_nn(0) - 1)/e.
  double decay = std::nan("");
  for (std::size_t i = 0; i < corr.nn.size(); ++i)
    if (corr.nn[i] - 1.0 < (corr.nn[0] - 1.0) / std::exp(1.0)) {
      decay = corr.lag[i];
      break;
    }
  c.summary["n_sensors"] = layout.size();
  c.summary["t_from"] = s.t_from;
  c.summary["t_to"] = series.t_from + series.span();
  c.summary["dt"] = s.dt;
  c.summary["n_windows"] = series.n_windows;
  c.summary["max_lag"] = corr.lag.back();
  c.summary["nn0"] = corr.nn.front();
  c.summary["nt0"] = corr.nt.front();
  c.summary["nn_end"] = corr.nn.back();
  c.summary["nt_end"] = corr.nt.back();
  c.summary["decay_time"] = decay;
  auto w = c.writer();
  if (w) {
    w->provenance({&run});
    put_stress_parameters(w->parameters(), s, layout, series);
    write_sensors(*w, layout);
    h5::Group g = w->group("corr");
    g.write_dataset<double>("lag", corr.lag);
    g.write_dataset<double>("nn", corr.nn);
    g.write_dataset<double>("nt", corr.nt);
    g.write_dataset<std::uint64_t>("pairs", corr.pairs);
    g.set_attr("decay_time", decay);
    g.set_attr("definition", "<s~_n(t0) s~_x(t0+lag)> over t0 and sensors, / overlapping pairs; uncorrelated = 1");
  }
  c.finish(w);
  return 0;
}

// ------------------------------------------------------------------------------------ energy

struct EnergySeries {
  std::vector<double> t, e;
};

EnergySeries energy_series(const RunInput& run) {
  EnergySeries s;
  try {
    for (const SeriesRow& r : run.reader().series()) {
      s.t.push_back(r.t);
      s.e.push_back(r.scaled_energy);
    }
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
  if (s.t.size() < 3)
    throw InputError(shown(run.path()) + ": /series has " + std::to_string(s.t.size()) + " samples; need at least 3");
  return s;
}

TangentSpec tangent_spec(const CliOptions& o) {
  TangentSpec t;
  t.steady_fraction = o.number("steady-fraction", 0.25);
  t.smooth = o.integer("smooth", 0);
  if (t.smooth < 0) throw InputError("--smooth = " + std::to_string(t.smooth) + ": must be >= 0 samples");
  return t;
}

// The tangent method, or only the steady level when the energy never rises.
TangentResult tangent_or_steady(const EnergySeries& s, const TangentSpec& spec, bool* has_tangent) {
  try {
    *has_tangent = true;
    return tangent_method(s.t, s.e, spec);
  } catch (const InputError&) {
    *has_tangent = false;
    TangentResult r;
    r.steady = steady_level(s.t, s.e, spec.steady_fraction);
    r.t_c = r.t_e = r.slope = r.t_max_slope = r.e_max_slope = r.tangent_zero = r.tangent_steady = std::nan("");
    return r;
  }
}

int cmd_energy(Context& c, const std::vector<std::unique_ptr<RunInput>>& runs) {
  const RunInput& run = single_run(runs, c.subcommand);
  const TangentSpec spec = tangent_spec(*c.opts);
  c.check_outputs();
  const EnergySeries s = energy_series(run);
  bool has = false;
  const TangentResult r = tangent_or_steady(s, spec, &has);
  for (const auto& [name, why] : {std::pair{"t_c", &r.t_c_none}, std::pair{"t_e", &r.t_e_none}})
    if (!why->empty()) std::cerr << one_line("shearcell-analyze: energy: " + std::string(name) + " none: " + *why) << "\n";
  c.summary["steady"] = r.steady.mean;
  c.summary["steady_error"] = r.steady.error;
  c.summary["steady_from"] = r.steady.t_from;
  c.summary["t_c"] = r.t_c;
  if (!r.t_c_none.empty()) c.summary["t_c_none"] = r.t_c_none;
  c.summary["t_e"] = r.t_e;
  if (!r.t_e_none.empty()) c.summary["t_e_none"] = r.t_e_none;
  c.summary["tangent_zero"] = r.tangent_zero;
  c.summary["t_max_slope"] = r.t_max_slope;
  c.summary["max_slope"] = r.slope;
  c.summary["smooth"] = r.smooth;
  c.summary["samples"] = static_cast<int>(s.t.size());
  auto w = c.writer();
  if (w) {
    w->provenance({&run});
    w->parameters().set_attr("steady_fraction", spec.steady_fraction);
    w->parameters().set_attr("smooth", r.smooth);
    h5::Group g = w->group("energy");
    g.write_dataset<double>("t", s.t);
    g.write_dataset<double>("scaled_energy", s.e);
    g.write_dataset<double>("smoothed", moving_average(s.e, r.smooth));
    std::vector<double> line;
    for (double t : s.t) line.push_back(has ? r.e_max_slope + r.slope * (t - r.t_max_slope) : std::nan(""));
    g.write_dataset<double>("tangent", line);
    g.set_attr("steady", r.steady.mean);
    g.set_attr("steady_error", r.steady.error);
    g.set_attr("steady_from", r.steady.t_from);
    g.set_attr("t_c", r.t_c);
    g.set_attr("t_e", r.t_e);
    g.set_attr("t_c_none", r.t_c_none);
    g.set_attr("t_e_none", r.t_e_none);
    g.set_attr("tangent_zero", r.tangent_zero);
    g.set_attr("tangent_steady", r.tangent_steady);
    g.set_attr("t_max_slope", r.t_max_slope);
    g.set_attr("e_max_slope", r.e_max_slope);
    g.set_attr("max_slope", r.slope);
    g.set_attr("tangent", has ? "found" : "none (the energy never rises before the steady window)");
  }
  c.finish(w);
  return 0;
}

// ---------------------------------------------------------------------------------- profiles

int cmd_profiles(Context& c, const std::vector<std::unique_ptr<RunInput>>& runs) {
  const CliOptions& o = *c.opts;
  const RunInput& run = single_run(runs, c.subcommand);
  ProfileSpec spec;
  std::tie(spec.t_from, spec.t_to) = time_range(o, run);
  spec.ybins = o.integer("ybins", 10);
  spec.rbins = o.integer("rbins", 4);
  if (o.has("window")) {
    const double w = *o.time("window", run.header().wall_period);
    if (!(w > 0.0)) throw InputError("--window = " + shown_quoted(o.get("window", "")) + ": must be a time > 0");
    spec.window = w;
  }
  const std::string binning = o.get("binning", "exact");
  if (binning == "centre") spec.binning = ProfileBinning::centre;
  else if (binning != "exact")
    throw InputError("--binning = " + shown_quoted(binning) + ": must be exact or centre");
  std::string source = o.get("source", "");
  c.check_outputs();
  ProfileResult p;
  try {
    if (source.empty()) source = run.lengths().profiles > 0 ? "online" : "snapshots";
    if (source == "online") {
      if (o.has("ybins") || o.has("rbins") || o.has("window") || o.has("binning"))
        throw InputError("profiles: --ybins/--rbins/--window/--binning apply to --source snapshots only");
      p = online_profiles(run, spec);
    } else if (source == "snapshots") {
      p = snapshot_profiles(run, spec);
    } else {
      throw InputError("--source = " + shown_quoted(source) + ": must be online or snapshots");
    }
  } catch (const FileError& e) {
    throw InputError(e.what());
  }
  c.summary["source"] = source;
  c.summary["binning"] = binning;
  c.summary["ybins"] = static_cast<int>(p.y_edges.size()) - 1;
  c.summary["rbins"] = static_cast<int>(p.r_edges.size()) - 1;
  c.summary["samples"] = p.steady_samples;
  c.summary["t_from"] = spec.t_from;
  c.summary["t_to"] = spec.t_to;
  if (spec.window > 0.0 && source == "snapshots") {
    c.summary["window"] = spec.window;
    c.summary["n_windows"] = p.windows.size();
  }
  double nu = 0.0;
  for (double v : p.steady.y.nu) nu += v;
  c.summary["mean_y_nu"] = p.steady.y.nu.empty() ? std::nan("") : nu / static_cast<double>(p.steady.y.nu.size());
  // The bins (docs/analysis.md, "profiles RUN"): edges and the steady profile, bin by bin (null where undefined).
  c.summary["y_edges"] = p.y_edges;
  c.summary["r_edges"] = p.r_edges;
  Json steady = Json::object();
  for (const auto& [prefix, bins] : {std::pair{"y_", &p.steady.y}, std::pair{"r_", &p.steady.r}}) {
    steady[std::string(prefix) + "nu"] = bins->nu;
    steady[std::string(prefix) + "vtheta"] = bins->vtheta;
    steady[std::string(prefix) + "vtheta_scaled"] = bins->vtheta_scaled;
    steady[std::string(prefix) + "d"] = bins->d;
    steady[std::string(prefix) + "count"] = bins->count;
  }
  c.summary["steady"] = steady;
  auto w = c.writer();
  if (w) {
    w->provenance({&run});
    w->parameters().set_attr("source", source);
    w->parameters().set_attr("binning", binning);
    w->parameters().set_attr("t_from", spec.t_from);
    w->parameters().set_attr("t_to", spec.t_to);
    if (source == "snapshots") {
      w->parameters().set_attr("ybins", spec.ybins);
      w->parameters().set_attr("rbins", spec.rbins);
      w->parameters().set_attr("window", spec.window);
    }
    write_profiles(w->group("profiles"), p);
  }
  c.finish(w);
  return 0;
}

// --------------------------------------------------------------------------------------- fit

double shear_rate(const RunInput& run) { return std::abs(run.header().top_omega - run.header().bottom_omega); }

double abscissa(const RunInput& run, const std::string& key) {
  if (key == "V") return shear_rate(run);
  const std::string v = run.config_value(key);
  if (v.empty()) throw InputError(shown(run.path()) + ": configuration has no key " + shown_quoted(key) + " for --x");
  std::size_t used = 0;
  double x = 0.0;
  try {
    x = std::stod(v, &used);
  } catch (...) {
    used = 0;
  }
  if (used != v.size())
    throw InputError(shown(run.path()) + ": configuration key " + shown(key) + " = " + shown_quoted(v) +
                     " is not a number");
  return x;
}

int cmd_fit(Context& c, const std::vector<std::string>& positional, const std::vector<std::unique_ptr<RunInput>>& runs) {
  const CliOptions& o = *c.opts;
  const std::string kind = positional.empty() ? "" : positional.front();
  if (kind != "bagnold" && kind != "transition" && kind != "te" && kind != "cp")
    throw InputError("fit: kind " + shown_quoted(kind) +
                     ": must be bagnold, transition, te or cp (shearcell-analyze fit KIND RUN...)");
  if (runs.empty()) throw InputError("fit " + kind + ": no run files");
  const std::string xkey = o.get("x", kind == "transition" ? "top.mu" : "V");
  const double frac = o.number("steady-fraction", 0.25);
  if (!(frac > 0.0 && frac <= 1.0)) throw InputError("--steady-fraction = " + fmt(frac) + ": must be in (0, 1]");
  c.check_outputs();
  std::vector<double> x, y, y_err;
  // transition, te: runs without a transition (NoTransition; for t_c also t_c <= 0, a rise from the
  // start) are left out of the fit and reported: the paper's sweeps cross mu_c and reach t_c ~ 0.
  std::vector<std::pair<std::string, std::string>> excluded;
  for (const auto& run : runs) {
    x.push_back(abscissa(*run, xkey));
    const double t0 = run->header().t_start, t1 = run->header().t_end;
    if (kind == "bagnold") {
      WallSelection wall{parse_wall(o.get("wall", "bottom")), parse_glued(o.get("glued", "include"))};
      const double from = o.time("from", t1 - frac * (t1 - t0), run->header().wall_period),
                   to = o.time("to", t1, run->header().wall_period);
      run->check_range(from, to);
      const CellGeometry cell = run->cell();
      const bool horizontal = wall.horizontal();
      double jn = 0.0;
      std::uint64_t n = 0;
      run->for_each_wall(from, to, [&](const WallRecord& r) {
        if (!wall.accepts(r)) return;
        jn += impulse_parts(horizontal, cell.tangent_sign(), r.x, r.z, r.jx, r.jy, r.jz).n;
        ++n;
      });
      if (n == 0)
        throw InputError(shown(run->path()) + ": no collisions with the " + to_string(wall.wall) + " wall in [" +
                         fmt(from) + ", " + fmt(to) + ")");
      y.push_back(jn / (wall.surface_area(cell) * (to - from)));
      y_err.push_back(y.back() / std::sqrt(static_cast<double>(n)));
    } else if (kind == "transition" || kind == "te") {
      TangentSpec spec = tangent_spec(o);
      spec.steady_fraction = frac;
      const EnergySeries s = energy_series(*run);
      TangentResult r;
      std::string why;
      try {
        r = tangent_method(s.t, s.e, spec);
        if (kind == "transition" && !r.t_c_none.empty()) why = "t_c none: " + r.t_c_none;
        else if (kind == "te" && !r.t_e_none.empty()) why = "t_e none: " + r.t_e_none;
        else if (kind == "transition" && !(r.t_c > 0.0)) why = "t_c = " + fmt(r.t_c) + " s <= 0: the energy rises from the start";
      } catch (const NoTransition& e) {
        why = e.what();
      }
      if (!why.empty()) {
        const std::string note = "fit " + kind + ": leaving out " + shown(run->path()) + " (" + why + ")";
        std::cerr << one_line("shearcell-analyze: " + note) << "\n";
        excluded.emplace_back(run->path(), why);
        x.pop_back();
        continue;
      }
      y.push_back(kind == "transition" ? r.t_c : r.t_e);
      y_err.push_back(std::nan(""));
    } else {
      std::vector<double> t, yb;
      try {
        if (run->lengths().controller > 0) {
          for (const ControllerRow& r : run->reader().controller()) {
            t.push_back(r.t);
            yb.push_back(r.yb);
          }
        } else {
          for (const SeriesRow& r : run->reader().series()) {
            t.push_back(r.t);
            yb.push_back(r.yb);
          }
        }
      } catch (const FileError& e) {
        throw InputError(e.what());
      }
      if (t.size() < 2)
        throw InputError(shown(run->path()) + ": no bottom-wall positions (/controller and /series are empty)");
      const SteadyLevel settled = steady_level(t, yb, frac);
      std::vector<double> d;
      try {
        d = run->reader().snapshot_diameters();
      } catch (const FileError& e) {
        throw InputError(e.what());
      }
      if (d.empty()) throw InputError(shown(run->path()) + ": no particle diameters (/snapshots/d) to compute V_free");
      double v_free = 0.0;
      for (double di : d) v_free += units::sphere_volume(di);
      const CellGeometry cell = run->cell();
      const double nu = volume_fraction(v_free, cell.r_inner, cell.r_outer, run->header().y_top, settled.mean);
      y.push_back(nu);
      // d nu / d y_b = nu / (y_top - y_b).
      y_err.push_back(nu / (run->header().y_top - settled.mean) * settled.error);
    }
  }
  auto w = c.writer();
  c.summary["kind"] = kind;
  c.summary["runs"] = static_cast<int>(runs.size());
  if (kind == "transition" || kind == "te") c.summary["excluded"] = excluded.size();
  std::optional<PowerLawFit> pl;
  std::optional<TransitionFit> tf;
  std::optional<InverseFit> inv;
  if (kind == "bagnold") pl = fit_power_law(x, y);
  try {
    if (kind == "transition") tf = fit_transition(x, y);
    if (kind == "te") {
      inv = fit_inverse(x, y);
      if (x.size() >= 3) pl = fit_power_law(x, y);
    }
  } catch (const InputError& e) {
    if (excluded.empty()) throw;
    throw InputError(std::string(e.what()) + " (" + std::to_string(excluded.size()) + " of " +
                     std::to_string(runs.size()) + " runs left out without a transition)");
  }
  if (kind == "cp" && x.size() >= 3) pl = fit_power_law(x, y);
  if (pl) {
    c.summary[kind == "bagnold" ? "a" : "power_a"] = pl->a;
    c.summary[kind == "bagnold" ? "a_error" : "power_a_error"] = pl->a_error;
    c.summary[kind == "bagnold" ? "b" : "power_b"] = pl->b;
    c.summary[kind == "bagnold" ? "b_error" : "power_b_error"] = pl->b_error;
  }
  if (tf) {
    c.summary["a"] = tf->a;
    c.summary["a_error"] = tf->a_error;
    c.summary["mu_c"] = tf->mu_c;
    c.summary["mu_c_error"] = tf->mu_c_error;
  }
  if (inv) {
    c.summary["a"] = inv->a;
    c.summary["a_error"] = inv->a_error;
  }
  if (w) {
    w->provenance([&] {
      std::vector<const RunInput*> v;
      for (const auto& r : runs) v.push_back(r.get());
      return v;
    }());
    w->parameters().set_attr("kind", kind);
    w->parameters().set_attr("x", xkey);
    w->parameters().set_attr("steady_fraction", frac);
    h5::Group g = w->group("fit");
    // x: V, or a configuration key's value (its units: `shearcell keys`); y per kind.
    const std::string x_units = xkey == "V" ? "rad/s"
                                : xkey.ends_with(".mu") ? "1"
                                                        : "the units of " + xkey + " (shearcell keys)";
    const std::string y_units = kind == "bagnold" ? "rho_s <d>^2/s^2" : kind == "cp" ? "1" : "s";
    g.write_dataset<double>("x", x).set_attr("units", x_units);
    g.write_dataset<double>("y", y).set_attr("units", y_units);
    g.write_dataset<double>("y_error", y_err).set_attr("units", y_units);
    if (kind == "transition" || kind == "te") {
      // The runs left out and why (one line each: "path: reason"; empty when none was).
      std::string list;
      for (const auto& [path, why] : excluded) list += (list.empty() ? "" : "\n") + path + ": " + why;
      g.set_attr("excluded", list);
    }
    g.set_attr("y", kind == "bagnold" ? "mean normal stress (eq. avs), rho_s <d>^2/s^2"
                    : kind == "transition" ? "t_c, s" : kind == "te" ? "t_e, s" : "volume fraction nu");
    if (pl) {
      h5::Group f = g.require_group("power_law");
      // y = a x^b
      for (const char* n : {"a", "a_error"}) w->attribute_units(f.path(), n, y_units + " (" + x_units + ")^-b");
      for (const char* n : {"b", "b_error", "cov_lna_b"}) w->attribute_units(f.path(), n, "1");
      f.set_attr("a", pl->a);
      f.set_attr("a_error", pl->a_error);
      f.set_attr("b", pl->b);
      f.set_attr("b_error", pl->b_error);
      f.set_attr("cov_lna_b", pl->cov_lna_b);
    }
    if (tf) {
      h5::Group f = g.require_group("transition");
      // t_c = a / (x - mu_c)^2; cov: the covariance matrix of (a, mu_c), row-major
      for (const char* n : {"a", "a_error"}) w->attribute_units(f.path(), n, x_units == "1" ? "s" : "s (" + x_units + ")^2");
      for (const char* n : {"mu_c", "mu_c_error"}) w->attribute_units(f.path(), n, x_units);
      w->attribute_units(f.path(), "cov", "[a a, a mu_c; mu_c a, mu_c mu_c] in the units of a and mu_c");
      f.set_attr("a", tf->a);
      f.set_attr("a_error", tf->a_error);
      f.set_attr("mu_c", tf->mu_c);
      f.set_attr("mu_c_error", tf->mu_c_error);
      f.set_attr("cov", tf->cov);
    }
    if (inv) {
      h5::Group f = g.require_group("inverse");
      // t_e = a / x
      for (const char* n : {"a", "a_error"}) w->attribute_units(f.path(), n, x_units == "1" ? "s" : "s " + x_units);
      f.set_attr("a", inv->a);
      f.set_attr("a_error", inv->a_error);
    }
  }
  c.finish(w);
  return 0;
}

// ------------------------------------------------------------------------------------ export

int cmd_export(Context& c, const std::vector<std::string>& files) {
  const CliOptions& o = *c.opts;
  if (files.size() != 1) throw InputError("export: takes exactly one file (" + std::to_string(files.size()) + " given)");
  if (!o.has("out")) throw InputError("export: --out FILE is required");
  const std::string out = o.get("out", "");
  const bool force = o.flag("force");
  check_out("export", out, {files.front()}, force);
  std::string format = o.get("format", o.flag("xdmf") ? "xdmf" : "csv");
  if (o.flag("xdmf") && format != "xdmf")
    throw InputError("export: --xdmf is --format xdmf; --format " + shown_quoted(format) + " contradicts it");
  if (format != "csv" && o.has("dataset"))
    throw InputError("export: " + (o.flag("xdmf") ? std::string("--xdmf") : "--format " + format) + " writes the " +
                     (format == "walls" ? "walls" : "snapshots") + "; --dataset does not apply");
  if (format == "csv") {
    const ExportInfo info = export_csv(files.front(), o.get("dataset", "/log/walls"), out, force);
    c.summary["rows"] = info.rows;
    c.summary["columns"] = static_cast<int>(info.columns);
  } else if (format == "walls") {
    const WallExportInfo info = export_walls(files.front(), out, force);
    c.summary["frames"] = info.frames;
    c.summary["files"] = info.files.size();
  } else {
    const ParticleExportInfo info = export_particles(files.front(), parse_particle_format(format), out, force);
    c.summary["frames"] = info.frames;
    c.summary["particles"] = info.particles;
    c.summary["files"] = info.files.size();
  }
  c.summary["format"] = format;
  c.summary["out"] = out;
  if (c.json()) *c.out << json_text(c.summary) << "\n";
  return 0;
}

}  // namespace

const char* analyze_usage() { return usage_text; }

int analyze_main(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  const auto fail = [&](const std::string& msg, int code) {
    err << one_line("shearcell-analyze: " + msg) << "\n";
    return code;
  };
  try {
    if (args.empty()) return fail("missing subcommand (see shearcell-analyze --help)", 2);
    const std::string sub = args.front();
    if (sub == "--help" || sub == "-h" || sub == "help") {
      out << usage_text;
      return 0;
    }
    if (sub == "--version") {
      out << "shearcell-analyze " << SHEARCELL_VERSION << "\n";
      return 0;
    }
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    const std::optional<cli::Command> command = subcommand(sub);
    if (!command) {
      const std::string valid = "stress, nfit, widths, corr, energy, profiles, fit, export";
      return fail("unknown subcommand " + shown_quoted(sub) + " (valid: " + valid + ")", 2);
    }
    if (cli::Command::wants_help(rest)) {
      out << command->help();
      return 0;
    }
    const CliOptions opts(*command, rest);
    Context c;
    c.subcommand = sub;
    c.opts = &opts;
    c.out = &out;
    for (const auto& a : args) c.command_line += (c.command_line.empty() ? "" : " ") + a;
    if (sub == "export") {
      std::vector<std::string> files = opts.positional();
      for (auto& f : files) f = run_file_of(f);
      return cmd_export(c, files);
    }

    std::vector<std::string> files = opts.positional();
    std::vector<std::string> kind;
    if (sub == "fit" && !files.empty()) {
      kind.push_back(files.front());
      files.erase(files.begin());
      if (kind.front() != "bagnold" && kind.front() != "transition" && kind.front() != "te" && kind.front() != "cp")
        throw InputError("fit: kind " + shown_quoted(kind.front()) +
                         ": must be bagnold, transition, te or cp (shearcell-analyze fit KIND RUN...)");
    }
    if (files.empty()) throw InputError(sub + ": no run file given");
    std::vector<std::unique_ptr<RunInput>> runs;
    for (const auto& f : files) {
      runs.push_back(std::make_unique<RunInput>(run_file_of(f)));
      c.inputs.emplace_back(run_file_of(f));
    }
    if (sub == "stress") return cmd_stress(c, runs, false);
    if (sub == "nfit") return cmd_stress(c, runs, true);
    if (sub == "widths") return cmd_widths(c, runs);
    if (sub == "corr") return cmd_corr(c, runs);
    if (sub == "energy") return cmd_energy(c, runs);
    if (sub == "profiles") return cmd_profiles(c, runs);
    return cmd_fit(c, kind, runs);
  } catch (const InputError& e) {
    return fail(e.what(), 2);
  } catch (const FileError& e) {
    return fail(e.what(), 4);
  } catch (const std::bad_alloc&) {
    return fail("out of memory (use a larger --dt or a shorter range)", 1);
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), 1);
  }
}

}  // namespace shearcell::analysis

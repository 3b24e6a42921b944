#include "analysis/snapshot_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <utility>

#include "analysis/format.hpp"
#include "analysis/particle_export.hpp"
#include "analysis/run_input.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "physics/profile_accumulator.hpp"
#include "physics/bottom_motion.hpp"

namespace shearcell::analysis {

namespace {

constexpr int twelfths = 12;

// A window's means as a result gives them: the run file's 0 for a mean over nothing
// (docs/run-file.md: v_theta in a bin without particle volume, d in a bin without a centre) is
// undefined, NaN, so that an average of windows skips it and a plot leaves a gap; the count
// (0) and nu (0, or NaN when the bin was never inside the cell) stay. A bin had particle volume
// in the window exactly when nu > 0 (a sphere's volume lies inside the cell), a centre exactly
// when count > 0.
ProfileBins undefined_as_nan(ProfileBins b) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < b.nu.size(); ++i)
    if (!(b.nu[i] > 0.0)) {
      if (i < b.vtheta.size()) b.vtheta[i] = nan;
      if (i < b.vtheta_scaled.size()) b.vtheta_scaled[i] = nan;
    }
  for (std::size_t i = 0; i < b.count.size() && i < b.d.size(); ++i)
    if (!(b.count[i] > 0.0)) b.d[i] = nan;
  return b;
}

ProfileWindow undefined_as_nan(ProfileWindow w) {
  w.y = undefined_as_nan(std::move(w.y));
  w.r = undefined_as_nan(std::move(w.r));
  return w;
}

// Weighted bin-by-bin mean of profile bins, skipping non-finite values.
struct BinsMean {
  std::vector<double> sum[5], weight[5];
  void add(const ProfileBins& b, double w) {
    const std::vector<double>* f[5] = {&b.nu, &b.vtheta, &b.vtheta_scaled, &b.d, &b.count};
    for (int k = 0; k < 5; ++k) {
      if (sum[k].size() < f[k]->size()) {
        sum[k].resize(f[k]->size(), 0.0);
        weight[k].resize(f[k]->size(), 0.0);
      }
      for (std::size_t i = 0; i < f[k]->size(); ++i)
        if (std::isfinite((*f[k])[i])) {
          sum[k][i] += w * (*f[k])[i];
          weight[k][i] += w;
        }
    }
  }
  ProfileBins mean() const {
    ProfileBins b;
    std::vector<double>* f[5] = {&b.nu, &b.vtheta, &b.vtheta_scaled, &b.d, &b.count};
    for (int k = 0; k < 5; ++k)
      for (std::size_t i = 0; i < sum[k].size(); ++i)
        f[k]->push_back(weight[k][i] > 0.0 ? sum[k][i] / weight[k][i] : std::nan(""));
    return b;
  }
};

struct WindowMean {
  BinsMean y, r;
  std::int64_t samples = 0;
  double t_from = std::numeric_limits<double>::infinity(), t_to = -std::numeric_limits<double>::infinity();
  ProfileWindow result() const {
    ProfileWindow w;
    w.t_from = samples ? t_from : std::nan("");
    w.t_to = samples ? t_to : std::nan("");
    w.n_samples = samples;
    w.y = y.mean();
    w.r = r.mean();
    return w;
  }
};

int twelfth_of(double t, double t0, double t1) {
  const int k = static_cast<int>(std::floor((t - t0) / (t1 - t0) * twelfths));
  return std::clamp(k, 0, twelfths - 1);
}

// One snapshot's joint (y bin, shell) sums: weight, weight x v_theta, weight x v_theta/(Omega rho),
// centres.
struct SampleJoint {
  std::vector<double> w, vt, vs, count;
  explicit SampleJoint(std::size_t n) : w(n), vt(n), vs(n), count(n) {}
};

// The steady range's joint sums over its snapshots.
struct JointSums {
  std::vector<double> w, vt, vs, count;
  std::int64_t samples = 0;
  explicit JointSums(std::size_t n) : w(n), vt(n), vs(n), count(n) {}
  void add(const SampleJoint& s) {
    for (std::size_t i = 0; i < w.size(); ++i) {
      w[i] += s.w[i];
      vt[i] += s.vt[i];
      vs[i] += s.vs[i];
      count[i] += s.count[i];
    }
    ++samples;
  }
  ProfileResult::Joint result() const {
    ProfileResult::Joint j;
    const double nan = std::nan(""), n = static_cast<double>(samples);
    for (std::size_t i = 0; i < w.size(); ++i) {
      j.vtheta.push_back(w[i] > 0.0 ? vt[i] / w[i] : nan);
      j.vtheta_scaled.push_back(w[i] > 0.0 ? vs[i] / w[i] : nan);
      j.weight.push_back(samples > 0 ? w[i] / n : nan);
      j.count.push_back(samples > 0 ? count[i] / n : nan);
    }
    return j;
  }
};

// One snapshot's joint sums, with the accumulator's bins and motion: a sphere's weight in bin
// (iy, ir) is its volume in slab iy times its share of its volume in shell ir (ProfileBinning::centre:
// its whole volume in its centre's bin).
void bin_joint(const ProfileAccumulator& acc, std::span<const Particle> ps, double t, SampleJoint& out) {
  const ProfileGrid& grid = *acc.grid();
  const std::size_t ny = acc.y_edges().size() - 1, nr = acc.r_edges().size() - 1;
  for (auto* v : {&out.w, &out.vt, &out.vs, &out.count}) std::fill(v->begin(), v->end(), 0.0);
  std::vector<BinVolume> in_y, in_r;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const ProfileAccumulator::Motion m = acc.motion(ps[i].position_at(t), ps[i].v);
    const int iy = grid.y_bin(m.y), ir = grid.r_bin(m.rho);
    const bool centre_in = iy >= 0 && static_cast<std::size_t>(iy) < ny && ir >= 0 && static_cast<std::size_t>(ir) < nr;
    if (acc.binning() == ProfileBinning::centre) {
      // The whole sphere in its centre's bin, as the y and radial profiles bin it.
      if (centre_in) {
        const std::size_t j = static_cast<std::size_t>(iy) * nr + static_cast<std::size_t>(ir);
        const double w = units::sphere_volume(2.0 * ps[i].radius);
        out.w[j] += w;
        out.vt[j] += w * m.vtheta;
        out.vs[j] += w * m.scaled;
        out.count[j] += 1.0;
      }
      continue;
    }
    grid.volumes(i, m.y, m.rho, in_y, in_r);
    double in_shells = 0.0;
    for (const BinVolume& b : in_r) in_shells += b.volume;
    if (in_shells > 0.0)
      for (const BinVolume& by : in_y)
        for (const BinVolume& br : in_r) {
          const double w = by.volume * (br.volume / in_shells);
          const std::size_t j = static_cast<std::size_t>(by.iy) * nr + static_cast<std::size_t>(br.ir);
          out.w[j] += w;
          out.vt[j] += w * m.vtheta;
          out.vs[j] += w * m.scaled;
        }
    if (centre_in)
      out.count[static_cast<std::size_t>(iy) * nr + static_cast<std::size_t>(ir)] += 1.0;
  }
}

// A pool of snapshots (the steady range, a twelfth): the accumulator's sums over its samples and
// the times they span.
struct Pool {
  ProfileAccumulator acc;
  double t_from = std::numeric_limits<double>::infinity(), t_to = -std::numeric_limits<double>::infinity();
  void add(double t, double yb, std::span<const Particle> ps) {
    acc.add(t, yb, ps);
    t_from = std::min(t_from, t);
    t_to = std::max(t_to, t);
  }
  ProfileWindow result() const {
    ProfileWindow w = undefined_as_nan(profile_window(acc.means()));
    w.t_from = acc.samples() ? t_from : std::nan("");
    w.t_to = acc.samples() ? t_to : std::nan("");
    return w;
  }
};

// The steady and transient averages of whole windows (online, or snapshots grouped in windows):
// steady = the windows inside [spec.t_from, spec.t_to); twelfth k = the windows whose centre lies
// in it; weighted by n_samples, bin by bin, skipping undefined values (a mean over nothing
// included: undefined_as_nan).
void average_windows(const std::vector<ProfileWindow>& windows, const ProfileSpec& spec, double t0, double t1,
                     const std::string& what, ProfileResult& r) {
  const double eps = 1e-9 * std::max(1.0, std::abs(t1));
  WindowMean steady, tr[twelfths];
  for (const ProfileWindow& file_window : windows) {
    const ProfileWindow w = undefined_as_nan(file_window);
    const double weight = static_cast<double>(std::max<std::int64_t>(w.n_samples, 1));
    if (w.t_from >= spec.t_from - eps && w.t_to <= spec.t_to + eps) {
      steady.y.add(w.y, weight);
      steady.r.add(w.r, weight);
      steady.samples += w.n_samples;
      steady.t_from = std::min(steady.t_from, w.t_from);
      steady.t_to = std::max(steady.t_to, w.t_to);
    }
    WindowMean& t = tr[twelfth_of(0.5 * (w.t_from + w.t_to), t0, t1)];
    t.y.add(w.y, weight);
    t.r.add(w.r, weight);
    t.samples += w.n_samples;
    t.t_from = std::min(t.t_from, w.t_from);
    t.t_to = std::max(t.t_to, w.t_to);
  }
  if (steady.samples == 0)
    throw InputError(what + ": no whole profile window inside [" + fmt(spec.t_from) + ", " + fmt(spec.t_to) +
                     ") s (windows are " + (windows.empty() ? std::string("none") : fmt(windows.front().t_to - windows.front().t_from) + " s long") + ")");
  r.steady = steady.result();
  r.steady_samples = steady.samples;
  r.transient.clear();
  for (const auto& t : tr) r.transient.push_back(t.result());
}

}  // namespace

ProfileResult online_profiles(const RunInput& run, const ProfileSpec& spec) {
  const Profiles p = run.reader().profiles();
  if (p.windows.empty()) throw InputError(shown(run.path()) + ": /profiles holds no window; use --source snapshots");
  ProfileResult r;
  r.y_edges = p.y_edges;
  r.r_edges = p.r_edges;
  average_windows(p.windows, spec, run.header().t_start, run.header().t_end, run.path(), r);
  return r;
}

ProfileResult snapshot_profiles(const RunInput& run, const ProfileSpec& spec) {
  if (spec.ybins < 1 || spec.ybins > 10000) throw InputError("--ybins = " + std::to_string(spec.ybins) + ": must be in [1, 10000]");
  if (spec.rbins < 1 || spec.rbins > 10000) throw InputError("--rbins = " + std::to_string(spec.rbins) + ": must be in [1, 10000]");
  if (!(spec.window >= 0.0) || !std::isfinite(spec.window))
    throw InputError("--window = " + fmt(spec.window) + ": must be a time > 0 in s");
  const RunHeader& h = run.header();
  const RunFileReader& rd = run.reader();
  const std::vector<double> times = rd.snapshot_times();
  if (times.empty()) throw InputError(no_snapshots_message(run.path(), "no profile to re-bin"));
  const std::vector<double> diam = rd.snapshot_diameters();
  ProfileResult res;
  res.y_edges = profile_edges(0.0, h.y_top, spec.ybins);
  res.r_edges = profile_edges(h.r_inner, h.r_outer, spec.rbins);
  // The bottom wall where the observers have it: the run's law, or the controller's log.
  BottomMotion wall;
  wall.mode = h.bottom_mode == "oscillating" ? BottomMode::oscillating
              : h.bottom_mode == "stress"    ? BottomMode::stress
                                             : BottomMode::fixed;
  wall.oscillation = {h.bottom_amplitude, h.bottom_angular_frequency, h.bottom_phase};
  std::vector<ControllerRow> ctl;
  if (wall.mode == BottomMode::stress) ctl = rd.controller();
  wall.steps = ctl;
  const auto bottom = [&](double t) { return wall.position(t); };
  const double t0 = h.t_start, t1 = h.t_end;
  const double eps = 1e-9 * std::max(1.0, std::abs(t1));
  const std::size_t ny = spec.ybins, nr = spec.rbins;

  // The online profiles' rule; the grid built once, shared by every pool's copy.
  ProfileAccumulator binning(res.y_edges, res.r_edges, {h.r_inner, h.r_outer, h.y_top, h.top_omega},
                             spec.window > 0.0 ? spec.window : 1.0, spec.binning);
  std::vector<double> radii(diam.size());
  std::transform(diam.begin(), diam.end(), radii.begin(), [](double d) { return 0.5 * d; });
  binning.use_radii(radii);
  // Snapshot k as stored particles at its time (each at p.r).
  std::vector<Particle> ps;
  const auto load = [&](std::size_t k) {
    const Snapshot s = rd.snapshot(k);
    ps.resize(std::min(diam.size(), s.r.size() / 3));
    for (std::size_t i = 0; i < ps.size(); ++i) {
      ps[i].r = Vec3(s.r[3 * i], s.r[3 * i + 1], s.r[3 * i + 2]);
      ps[i].v = Vec3(s.v[3 * i], s.v[3 * i + 1], s.v[3 * i + 2]);
      ps[i].t = times[k];
      ps[i].radius = radii[i];
    }
  };
  const auto steady_range = [&](double t) { return t >= spec.t_from - eps && t < spec.t_to - eps; };
  SampleJoint sample_joint(ny * nr);
  JointSums joint(ny * nr);

  if (spec.window > 0.0) {
    // Windows as the online profiles; only whole windows inside the run count.
    ProfileAccumulator acc = binning;
    const auto whole = [&](std::int64_t w) { return acc.window_from(w) >= t0 - eps && acc.window_to(w) <= t1 + eps; };
    const auto keep = [&](const std::optional<ProfileWindowMeans>& m) {
      if (m && whole(m->window)) res.windows.push_back(profile_window(*m));
    };
    for (std::size_t k = 0; k < times.size(); ++k) {
      keep(acc.enter(times[k]));
      if (!whole(acc.window())) continue;  // a partial window: not binned
      load(k);
      acc.add(times[k], bottom(times[k]), ps);
      if (steady_range(times[k])) {
        bin_joint(acc, ps, times[k], sample_joint);
        joint.add(sample_joint);
      }
    }
    keep(acc.close());
    if (res.windows.empty())
      throw InputError(shown(run.path()) + ": no whole window of --window " + fmt(spec.window) +
                       " s with a snapshot in the run [" + fmt(t0) + ", " + fmt(t1) + "] s");
    average_windows(res.windows, spec, t0, t1, run.path(), res);
    res.joint = joint.result();
    return res;
  }

  Pool steady{binning};
  std::vector<Pool> tr(twelfths, Pool{binning});
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k], yb = bottom(t);
    load(k);
    if (steady_range(t)) {
      steady.add(t, yb, ps);
      bin_joint(binning, ps, t, sample_joint);
      joint.add(sample_joint);
    }
    tr[twelfth_of(t, t0, t1)].add(t, yb, ps);
  }
  if (steady.acc.samples() == 0)
    throw InputError(shown(run.path()) + ": no snapshot in [" + fmt(spec.t_from) + ", " + fmt(spec.t_to) + ") s");
  res.steady = steady.result();
  res.steady_samples = steady.acc.samples();
  for (const auto& t : tr) res.transient.push_back(t.result());
  res.joint = joint.result();
  return res;
}

void write_profiles(h5::Group g, const ProfileResult& p) {
  g.write_dataset<double>("y_edges", p.y_edges);
  g.write_dataset<double>("r_edges", p.r_edges);
  const auto write_bins = [](h5::Group grp, const std::string& prefix, const ProfileBins& b) {
    grp.write_dataset<double>(prefix + "nu", b.nu);
    grp.write_dataset<double>(prefix + "vtheta", b.vtheta);
    grp.write_dataset<double>(prefix + "vtheta_scaled", b.vtheta_scaled);
    grp.write_dataset<double>(prefix + "d", b.d);
    grp.write_dataset<double>(prefix + "count", b.count);
  };
  h5::Group s = g.require_group("steady");
  s.set_attr("t_from", p.steady.t_from);
  s.set_attr("t_to", p.steady.t_to);
  s.set_attr("n_samples", static_cast<std::int64_t>(p.steady.n_samples));
  write_bins(g.require_group("steady"), "y_", p.steady.y);
  write_bins(g.require_group("steady"), "r_", p.steady.r);
  const std::size_t ny_j = p.y_edges.size() > 1 ? p.y_edges.size() - 1 : 0, nr_j = p.r_edges.size() > 1 ? p.r_edges.size() - 1 : 0;
  if (!p.joint.weight.empty() && p.joint.weight.size() == ny_j * nr_j) {
    const std::vector<hsize_t> dims{ny_j, nr_j};
    s.write_dataset<double>("yr_vtheta", p.joint.vtheta, dims);
    s.write_dataset<double>("yr_vtheta_scaled", p.joint.vtheta_scaled, dims);
    s.write_dataset<double>("yr_weight", p.joint.weight, dims);
    s.write_dataset<double>("yr_count", p.joint.count, dims);
  }
  // Transients as [12, bins] arrays; snapshot windows as [windows, bins] arrays.
  const std::size_t ny = p.y_edges.size() > 0 ? p.y_edges.size() - 1 : 0, nr = p.r_edges.size() > 0 ? p.r_edges.size() - 1 : 0;
  const auto write_table = [&](h5::Group t, const std::vector<ProfileWindow>& rows) {
    std::vector<double> tf, tt;
    std::vector<std::int64_t> ns;
    for (const auto& w : rows) {
      tf.push_back(w.t_from);
      tt.push_back(w.t_to);
      ns.push_back(w.n_samples);
    }
    t.write_dataset<double>("t_from", tf);
    t.write_dataset<double>("t_to", tt);
    t.write_dataset<std::int64_t>("n_samples", ns);
    const hsize_t k = rows.size();
    using Member = const std::vector<double>& (*)(const ProfileBins&);
    const std::pair<const char*, Member> fields[] = {
        {"nu", [](const ProfileBins& b) -> const std::vector<double>& { return b.nu; }},
        {"vtheta", [](const ProfileBins& b) -> const std::vector<double>& { return b.vtheta; }},
        {"vtheta_scaled", [](const ProfileBins& b) -> const std::vector<double>& { return b.vtheta_scaled; }},
        {"d", [](const ProfileBins& b) -> const std::vector<double>& { return b.d; }},
        {"count", [](const ProfileBins& b) -> const std::vector<double>& { return b.count; }}};
    for (const auto& [name, member] : fields)
      for (const bool y : {true, false}) {
        const std::size_t bins = y ? ny : nr;
        if (bins == 0 || k == 0) continue;
        std::vector<double> v;
        for (const auto& w : rows) {
          const std::vector<double>& b = member(y ? w.y : w.r);
          for (std::size_t i = 0; i < bins; ++i) v.push_back(i < b.size() ? b[i] : std::nan(""));
        }
        t.write_dataset<double>(std::string(y ? "y_" : "r_") + name, v, {k, static_cast<hsize_t>(bins)});
      }
  };
  write_table(g.require_group("transient"), p.transient);
  if (!p.windows.empty()) {
    std::vector<ProfileWindow> windows;
    for (const ProfileWindow& w : p.windows) windows.push_back(undefined_as_nan(w));
    write_table(g.require_group("windows"), windows);
  }
}

}  // namespace shearcell::analysis

#include "analysis/snapshot_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "analysis/format.hpp"
#include "analysis/run_input.hpp"
#include "engine/core/error.hpp"
#include "engine/core/text.hpp"
#include "engine/core/units.hpp"
#include "engine/dynamics/contact_functions.hpp"
#include "engine/geometry/profile_grid.hpp"

namespace shearcell::analysis {

namespace {

constexpr int twelfths = 12;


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

// Sums over the samples of one pool (a window, or the snapshots of the steady range or of a
// twelfth) for one family of bins, with the online observer's conventions: nu is the mean of
// the per-sample volume fraction, v_theta and v_theta/(Omega rho) are weighted by the solid
// volume, d is the mean over the centres in the bin, count the centres per sample.
struct FamilySums {
  std::vector<double> nu, nu_n, vt, vs, vol, dsum, count;
  explicit FamilySums(std::size_t n) : nu(n), nu_n(n), vt(n), vs(n), vol(n), dsum(n), count(n) {}
  ProfileBins mean(std::int64_t samples) const {
    ProfileBins b;
    const double nan = std::nan("");
    for (std::size_t i = 0; i < nu.size(); ++i) {
      b.nu.push_back(nu_n[i] > 0.0 ? nu[i] / nu_n[i] : nan);
      b.vtheta.push_back(vol[i] > 0.0 ? vt[i] / vol[i] : nan);
      b.vtheta_scaled.push_back(vol[i] > 0.0 ? vs[i] / vol[i] : nan);
      b.d.push_back(count[i] > 0.0 ? dsum[i] / count[i] : nan);
      b.count.push_back(samples > 0 ? count[i] / static_cast<double>(samples) : nan);
    }
    return b;
  }
};

// One snapshot binned: per bin the solid volume, volume x v_theta, volume x v_theta/(Omega rho),
// the diameters and number of the centres in it, and the bin's volume inside the cell.
struct SampleFamily {
  std::vector<double> vol, vt, vs, dsum, count, cell;
  explicit SampleFamily(std::size_t n) : vol(n), vt(n), vs(n), dsum(n), count(n), cell(n) {}
  void add_to(FamilySums& f) const {
    for (std::size_t i = 0; i < vol.size(); ++i) {
      if (cell[i] > 0.0) {
        f.nu[i] += vol[i] / cell[i];
        f.nu_n[i] += 1.0;
      }
      f.vt[i] += vt[i];
      f.vs[i] += vs[i];
      f.vol[i] += vol[i];
      f.dsum[i] += dsum[i];
      f.count[i] += count[i];
    }
  }
};

// One snapshot's joint (y bin, shell) sums: weight, weight x v_theta, weight x v_theta/(Omega rho),
// centres.
struct SampleJoint {
  std::vector<double> w, vt, vs, count;
  explicit SampleJoint(std::size_t n) : w(n), vt(n), vs(n), count(n) {}
};

struct SampleBins {
  SampleFamily y, r;
  SampleJoint yr;
  SampleBins(std::size_t ny, std::size_t nr) : y(ny), r(nr), yr(ny * nr) {}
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

struct PoolSums {
  FamilySums y, r;
  std::int64_t samples = 0;
  double t_from = std::numeric_limits<double>::infinity(), t_to = -std::numeric_limits<double>::infinity();
  PoolSums(std::size_t ny, std::size_t nr) : y(ny), r(nr) {}
  void add(const SampleBins& b, double t) {
    b.y.add_to(y);
    b.r.add_to(r);
    ++samples;
    t_from = std::min(t_from, t);
    t_to = std::max(t_to, t);
  }
  ProfileWindow result() const {
    ProfileWindow w;
    w.t_from = samples ? t_from : std::nan("");
    w.t_to = samples ? t_to : std::nan("");
    w.n_samples = samples;
    w.y = y.mean(samples);
    w.r = r.mean(samples);
    return w;
  }
};

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> e(n + 1);
  for (int i = 0; i <= n; ++i) e[i] = a + (b - a) * i / n;
  e[n] = b;
  return e;
}

// The steady and transient averages of whole windows (online, or snapshots grouped in windows):
// steady = the windows inside [spec.t_from, spec.t_to); twelfth k = the windows whose centre lies
// in it; weighted by n_samples, bin by bin, skipping undefined values.
void average_windows(const std::vector<ProfileWindow>& windows, const ProfileSpec& spec, double t0, double t1,
                     const std::string& what, ProfileResult& r) {
  const double eps = 1e-9 * std::max(1.0, std::abs(t1));
  WindowMean steady, tr[twelfths];
  for (const ProfileWindow& w : windows) {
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
  if (times.empty()) throw InputError(shown(run.path()) + ": /snapshots is empty; no profile to re-bin");
  const std::vector<double> diam = rd.snapshot_diameters();
  const double H = h.y_top, ri = h.r_inner, ro = h.r_outer, omega = h.top_omega;
  const double base = units::pi * (ro * ro - ri * ri);
  ProfileResult res;
  res.y_edges = linspace(0.0, H, spec.ybins);
  res.r_edges = linspace(ri, ro, spec.rbins);
  std::vector<ControllerRow> ctl;
  if (h.bottom_mode == "stress") ctl = rd.controller();
  const auto bottom = [&](double t) {
    // The engine's oscillation law (its reduced phase), or the controller's log.
    if (h.bottom_mode == "oscillating")
      return h.bottom_amplitude * std::sin(reduced_phase(h.bottom_angular_frequency, t, h.bottom_phase));
    return controller_bottom_at(ctl, t);
  };
  const double t0 = h.t_start, t1 = h.t_end;
  const double eps = 1e-9 * std::max(1.0, std::abs(t1));
  const std::size_t ny = spec.ybins, nr = spec.rbins;

  std::vector<double> radii(diam.size());
  std::transform(diam.begin(), diam.end(), radii.begin(), [](double d) { return 0.5 * d; });
  const ProfileGrid grid(res.y_edges, res.r_edges, radii);  // the online profiles' binning
  std::vector<BinVolume> in_y, in_r;
  SampleBins sb(ny, nr);
  const auto bin_snapshot = [&](std::size_t k) {
    for (SampleFamily* f : {&sb.y, &sb.r})
      for (auto* v : {&f->vol, &f->vt, &f->vs, &f->dsum, &f->count}) std::fill(v->begin(), v->end(), 0.0);
    for (auto* v : {&sb.yr.w, &sb.yr.vt, &sb.yr.vs, &sb.yr.count}) std::fill(v->begin(), v->end(), 0.0);
    const Snapshot s = rd.snapshot(k);
    const std::size_t n = std::min(diam.size(), s.r.size() / 3);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 c(s.r[3 * i], s.r[3 * i + 1], s.r[3 * i + 2]);
      const double rho = axis_distance(c);
      const double vt = rho > 0.0 ? (s.v[3 * i] * c.z() - s.v[3 * i + 2] * c.x()) / rho : 0.0;
      const double vs = omega == 0.0 ? std::nan("") : rho > 0.0 ? vt / (omega * rho) : 0.0;
      grid.volumes(i, c, rho, in_y, in_r);
      for (const BinVolume& b : in_y) {
        sb.y.vol[b.iy] += b.volume;
        sb.y.vt[b.iy] += b.volume * vt;
        sb.y.vs[b.iy] += b.volume * vs;
      }
      for (const BinVolume& b : in_r) {
        sb.r.vol[b.ir] += b.volume;
        sb.r.vt[b.ir] += b.volume * vt;
        sb.r.vs[b.ir] += b.volume * vs;
      }
      // Joint weights: slab share x shell share of the sphere's volume (in the shells).
      double in_shells = 0.0;
      for (const BinVolume& b : in_r) in_shells += b.volume;
      if (in_shells > 0.0)
        for (const BinVolume& by : in_y)
          for (const BinVolume& br : in_r) {
            const double w = by.volume * (br.volume / in_shells);
            const std::size_t j = static_cast<std::size_t>(by.iy) * nr + static_cast<std::size_t>(br.ir);
            sb.yr.w[j] += w;
            sb.yr.vt[j] += w * vt;
            sb.yr.vs[j] += w * vs;
          }
      const int iy = grid.y_bin(c.y());
      if (iy >= 0 && static_cast<std::size_t>(iy) < ny) {
        sb.y.dsum[iy] += diam[i];
        sb.y.count[iy] += 1.0;
      }
      const int ir = grid.r_bin(rho);
      if (ir >= 0 && static_cast<std::size_t>(ir) < nr) {
        sb.r.dsum[ir] += diam[i];
        sb.r.count[ir] += 1.0;
      }
      if (iy >= 0 && static_cast<std::size_t>(iy) < ny && ir >= 0 && static_cast<std::size_t>(ir) < nr)
        sb.yr.count[static_cast<std::size_t>(iy) * nr + static_cast<std::size_t>(ir)] += 1.0;
    }
    const double yb = bottom(times[k]);
    for (std::size_t i = 0; i < ny; ++i) {
      const double lo = std::max(res.y_edges[i], yb), hi = std::min(res.y_edges[i + 1], H);
      sb.y.cell[i] = hi > lo ? base * (hi - lo) : 0.0;
    }
    for (std::size_t i = 0; i < nr; ++i)
      sb.r.cell[i] = units::pi * (res.r_edges[i + 1] * res.r_edges[i + 1] - res.r_edges[i] * res.r_edges[i]) *
                     std::max(0.0, H - yb);
  };

  JointSums joint(ny * nr);
  if (spec.window > 0.0) {
    // Windows as the online profiles: sample t belongs to window floor(t / T).
    const double T = spec.window;
    std::int64_t cur = std::numeric_limits<std::int64_t>::min();
    PoolSums pool(ny, nr);
    const auto close = [&] {
      if (pool.samples == 0) return;
      const double from = static_cast<double>(cur) * T, to = static_cast<double>(cur + 1) * T;
      if (from >= t0 - eps && to <= t1 + eps) {
        ProfileWindow w = pool.result();
        w.t_from = from;
        w.t_to = to;
        res.windows.push_back(std::move(w));
      }
      pool = PoolSums(ny, nr);
    };
    for (std::size_t k = 0; k < times.size(); ++k) {
      const auto w = static_cast<std::int64_t>(std::floor(times[k] / T + 1e-9));
      if (w != cur) {
        close();
        cur = w;
      }
      const double from = static_cast<double>(w) * T, to = static_cast<double>(w + 1) * T;
      if (!(from >= t0 - eps && to <= t1 + eps)) continue;  // a partial window: not binned
      bin_snapshot(k);
      pool.add(sb, times[k]);
      if (times[k] >= spec.t_from - eps && times[k] < spec.t_to - eps) joint.add(sb.yr);
    }
    close();
    if (res.windows.empty())
      throw InputError(shown(run.path()) + ": no whole window of --window " + fmt(T) +
                       " s with a snapshot in the run [" + fmt(t0) + ", " + fmt(t1) + "] s");
    average_windows(res.windows, spec, t0, t1, run.path(), res);
    res.joint = joint.result();
    return res;
  }

  PoolSums steady(ny, nr);
  std::vector<PoolSums> tr(twelfths, PoolSums(ny, nr));
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    bin_snapshot(k);
    if (t >= spec.t_from - eps && t < spec.t_to - eps) {
      steady.add(sb, t);
      joint.add(sb.yr);
    }
    tr[twelfth_of(t, t0, t1)].add(sb, t);
  }
  if (steady.samples == 0)
    throw InputError(shown(run.path()) + ": no snapshot in [" + fmt(spec.t_from) + ", " + fmt(spec.t_to) + ") s");
  res.steady = steady.result();
  res.steady_samples = steady.samples;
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
  if (!p.windows.empty()) write_table(g.require_group("windows"), p.windows);
}

}  // namespace shearcell::analysis

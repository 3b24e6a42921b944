#include "analysis/snapshot_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "analysis/run_input.hpp"
#include "engine/core/error.hpp"
#include "engine/core/units.hpp"
#include "engine/geometry/sphere_volume.hpp"

namespace shearcell::analysis {

namespace {

constexpr int twelfths = 12;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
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

// Sums over snapshots for one family of bins: nu is the mean over snapshots of the per-snapshot
// volume fraction; v_theta, v_theta/(Omega rho) and d are weighted by the solid volume.
struct FamilySums {
  std::vector<double> nu, nu_n, vt, vs, d, vol, count;
  explicit FamilySums(std::size_t n) : nu(n), nu_n(n), vt(n), vs(n), d(n), vol(n), count(n) {}
  void add(const std::vector<double>& v, const std::vector<double>& vtv, const std::vector<double>& vsv,
           const std::vector<double>& dv, const std::vector<double>& cnt, const std::vector<double>& cell) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (cell[i] > 0.0) {
        nu[i] += v[i] / cell[i];
        nu_n[i] += 1.0;
      }
      vt[i] += vtv[i];
      vs[i] += vsv[i];
      d[i] += dv[i];
      vol[i] += v[i];
      count[i] += cnt[i];
    }
  }
  ProfileBins mean(std::int64_t samples) const {
    ProfileBins b;
    const double nan = std::nan("");
    for (std::size_t i = 0; i < nu.size(); ++i) {
      b.nu.push_back(nu_n[i] > 0.0 ? nu[i] / nu_n[i] : nan);
      b.vtheta.push_back(vol[i] > 0.0 ? vt[i] / vol[i] : nan);
      b.vtheta_scaled.push_back(vol[i] > 0.0 ? vs[i] / vol[i] : nan);
      b.d.push_back(vol[i] > 0.0 ? d[i] / vol[i] : nan);
      b.count.push_back(samples > 0 ? count[i] / static_cast<double>(samples) : nan);
    }
    return b;
  }
};

struct SnapshotSums {
  FamilySums y, r;
  std::int64_t samples = 0;
  double t_from = std::numeric_limits<double>::infinity(), t_to = -std::numeric_limits<double>::infinity();
  SnapshotSums(std::size_t ny, std::size_t nr) : y(ny), r(nr) {}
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

}  // namespace

ProfileResult online_profiles(const RunInput& run, const ProfileSpec& spec) {
  const Profiles p = run.reader().profiles();
  if (p.windows.empty()) throw InputError(run.path() + ": /profiles holds no window; use --source snapshots");
  const double t0 = run.header().t_start, t1 = run.header().t_end;
  const double eps = 1e-9 * std::max(1.0, std::abs(t1));
  WindowMean steady, tr[twelfths];
  for (const ProfileWindow& w : p.windows) {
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
    throw InputError(run.path() + ": no whole profile window inside [" + fmt(spec.t_from) + ", " + fmt(spec.t_to) +
                     ") s (windows are " + fmt(p.windows.front().t_to - p.windows.front().t_from) + " s long)");
  ProfileResult r;
  r.y_edges = p.y_edges;
  r.r_edges = p.r_edges;
  r.steady = steady.result();
  r.steady_samples = steady.samples;
  for (const auto& t : tr) r.transient.push_back(t.result());
  return r;
}

ProfileResult snapshot_profiles(const RunInput& run, const ProfileSpec& spec) {
  if (spec.ybins < 1 || spec.ybins > 10000) throw InputError("--ybins = " + std::to_string(spec.ybins) + ": must be in [1, 10000]");
  if (spec.rbins < 1 || spec.rbins > 10000) throw InputError("--rbins = " + std::to_string(spec.rbins) + ": must be in [1, 10000]");
  const RunHeader& h = run.header();
  const RunFileReader& rd = run.reader();
  const std::vector<double> times = rd.snapshot_times();
  if (times.empty()) throw InputError(run.path() + ": /snapshots is empty; no profile to re-bin");
  const std::vector<double> diam = rd.snapshot_diameters();
  const double H = h.y_top, ri = h.r_inner, ro = h.r_outer, omega = h.top_omega;
  const double base = units::pi * (ro * ro - ri * ri);
  ProfileResult res;
  res.y_edges = linspace(0.0, H, spec.ybins);
  res.r_edges = linspace(ri, ro, spec.rbins);
  const std::vector<double> wide_y{-H - 10.0, 2.0 * H + 10.0};
  std::vector<ControllerRow> ctl;
  if (h.bottom_mode == "stress") ctl = rd.controller();
  const auto bottom = [&](double t) {
    if (h.bottom_mode == "oscillating") return h.bottom_amplitude * std::sin(h.bottom_angular_frequency * t + h.bottom_phase);
    if (h.bottom_mode == "stress" && !ctl.empty()) {
      auto it = std::upper_bound(ctl.begin(), ctl.end(), t, [](double v, const ControllerRow& r) { return v < r.t; });
      if (it == ctl.begin()) return ctl.front().yb;
      --it;
      return it->yb + it->vb * (t - it->t);
    }
    return 0.0;
  };
  const double t0 = h.t_start, t1 = h.t_end;
  const std::size_t ny = spec.ybins, nr = spec.rbins;
  SnapshotSums steady(ny, nr), tr[twelfths] = {
      {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}, {ny, nr}};
  std::vector<BinVolume> bins;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    const bool in_steady = t >= spec.t_from && t < spec.t_to;
    const Snapshot s = rd.snapshot(k);
    const std::size_t n = std::min(diam.size(), s.r.size() / 3);
    // Per-snapshot sums: solid volume, volume x v_theta, x v_theta/(Omega rho), x d; centres.
    std::vector<double> yv(ny, 0.0), yvt(ny, 0.0), yvs(ny, 0.0), yd(ny, 0.0), yc(ny, 0.0);
    std::vector<double> rv(nr, 0.0), rvt(nr, 0.0), rvs(nr, 0.0), rdd(nr, 0.0), rc(nr, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 c(s.r[3 * i], s.r[3 * i + 1], s.r[3 * i + 2]);
      const double a = 0.5 * diam[i];
      const double rho = std::hypot(c.x(), c.z());
      const double vt = rho > 0.0 ? (s.v[3 * i] * c.z() - s.v[3 * i + 2] * c.x()) / rho : 0.0;
      const double vs = omega != 0.0 && rho > 0.0 ? vt / (omega * rho) : std::nan("");
      sphere_slab_bin_volumes(c, a, res.y_edges, bins);
      for (const BinVolume& b : bins) {
        yv[b.iy] += b.volume;
        yvt[b.iy] += b.volume * vt;
        yvs[b.iy] += b.volume * vs;
        yd[b.iy] += b.volume * diam[i];
      }
      sphere_bin_volumes(c, a, wide_y, res.r_edges, bins);
      for (const BinVolume& b : bins) {
        rv[b.ir] += b.volume;
        rvt[b.ir] += b.volume * vt;
        rvs[b.ir] += b.volume * vs;
        rdd[b.ir] += b.volume * diam[i];
      }
      const auto iy = std::upper_bound(res.y_edges.begin(), res.y_edges.end(), c.y()) - res.y_edges.begin() - 1;
      if (iy >= 0 && static_cast<std::size_t>(iy) < ny) yc[iy] += 1.0;
      const auto ir = std::upper_bound(res.r_edges.begin(), res.r_edges.end(), rho) - res.r_edges.begin() - 1;
      if (ir >= 0 && static_cast<std::size_t>(ir) < nr) rc[ir] += 1.0;
    }
    const double yb = bottom(t);
    std::vector<double> ycell(ny), rcell(nr);
    for (std::size_t i = 0; i < ny; ++i)
      ycell[i] = base * std::max(0.0, res.y_edges[i + 1] - std::max(res.y_edges[i], yb));
    for (std::size_t i = 0; i < nr; ++i)
      rcell[i] = units::pi * (res.r_edges[i + 1] * res.r_edges[i + 1] - res.r_edges[i] * res.r_edges[i]) * (H - yb);
    const auto add = [&](SnapshotSums& m) {
      m.y.add(yv, yvt, yvs, yd, yc, ycell);
      m.r.add(rv, rvt, rvs, rdd, rc, rcell);
      ++m.samples;
      m.t_from = std::min(m.t_from, t);
      m.t_to = std::max(m.t_to, t);
    };
    if (in_steady) add(steady);
    add(tr[twelfth_of(t, t0, t1)]);
  }
  if (steady.samples == 0)
    throw InputError(run.path() + ": no snapshot in [" + fmt(spec.t_from) + ", " + fmt(spec.t_to) + ") s");
  res.steady = steady.result();
  res.steady_samples = steady.samples;
  for (const auto& t : tr) res.transient.push_back(t.result());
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
  // Transients as [12, bins] arrays.
  h5::Group t = g.require_group("transient");
  std::vector<double> tf, tt;
  std::vector<std::int64_t> ns;
  for (const auto& w : p.transient) {
    tf.push_back(w.t_from);
    tt.push_back(w.t_to);
    ns.push_back(w.n_samples);
  }
  t.write_dataset<double>("t_from", tf);
  t.write_dataset<double>("t_to", tt);
  t.write_dataset<std::int64_t>("n_samples", ns);
  const auto flat = [&](auto member, std::size_t bins) {
    std::vector<double> v;
    for (const auto& w : p.transient) {
      const std::vector<double>& b = member(w);
      for (std::size_t i = 0; i < bins; ++i) v.push_back(i < b.size() ? b[i] : std::nan(""));
    }
    return v;
  };
  const std::size_t ny = p.y_edges.size() > 0 ? p.y_edges.size() - 1 : 0, nr = p.r_edges.size() > 0 ? p.r_edges.size() - 1 : 0;
  const hsize_t k = p.transient.size();
  const auto put = [&](const std::string& name, const std::vector<double>& v, std::size_t bins) {
    if (bins > 0) t.write_dataset<double>(name, v, {k, static_cast<hsize_t>(bins)});
  };
  put("y_nu", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.y.nu; }, ny), ny);
  put("y_vtheta", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.y.vtheta; }, ny), ny);
  put("y_vtheta_scaled", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.y.vtheta_scaled; }, ny), ny);
  put("y_d", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.y.d; }, ny), ny);
  put("y_count", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.y.count; }, ny), ny);
  put("r_nu", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.r.nu; }, nr), nr);
  put("r_vtheta", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.r.vtheta; }, nr), nr);
  put("r_vtheta_scaled", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.r.vtheta_scaled; }, nr), nr);
  put("r_d", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.r.d; }, nr), nr);
  put("r_count", flat([](const ProfileWindow& w) -> const std::vector<double>& { return w.r.count; }, nr), nr);
}

}  // namespace shearcell::analysis

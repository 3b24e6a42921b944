#include "engine/observers/run_observers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/error.hpp"
#include "engine/core/units.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

void WallLogObserver::on_wall_contact(const WallContact& c) {
  out_.append_wall(WallRecord{c.t, static_cast<std::uint8_t>(c.wall), static_cast<std::uint8_t>(c.glued ? 1 : 0),
                              c.pid, c.d, c.point.x(), c.point.y(), c.point.z(), c.impulse.x(), c.impulse.y(),
                              c.impulse.z(), c.vb});
}

void SeriesObserver::sample(double t, const SampleView& ps) {
  SeriesRow row;
  row.t = t;
  // Free flight changes neither velocities nor spins: the energies read the stored states.
  row.ke_trans = translational_energy(ps.stored());
  row.ke_rot = rotational_energy(ps.stored());
  const double v = scene_.characteristic_speed();
  const double unit = 0.5 * units::sphere_mass(units::mean_diameter) * v * v;
  row.scaled_energy = unit > 0.0 ? (row.ke_trans + row.ke_rot) / static_cast<double>(ps.size()) / unit : 0.0;
  row.Ly = angular_momentum_y(ps);
  row.work_top = totals_.work[0];
  row.work_bottom = totals_.work[1];
  row.work_inner = totals_.work[2];
  row.work_outer = totals_.work[3];
  row.work_glued = totals_.work_glued;
  row.dissipated_pp = totals_.dissipated_pp;
  row.torque_top = totals_.torque[0];
  row.torque_bottom = totals_.torque[1];
  row.torque_inner = totals_.torque[2];
  row.torque_outer = totals_.torque[3];
  row.torque_glued = totals_.torque_glued;
  row.events = static_cast<std::int64_t>(totals_.events);
  row.collisions_pp = static_cast<std::int64_t>(totals_.pair_collisions);
  row.collisions_wall = static_cast<std::int64_t>(totals_.surface_collisions());
  row.yb = bottom_(t);
  out_.append_series(row);
}

std::vector<double> profile_y_edges(const Scene& s, int bins) {
  std::vector<double> e(static_cast<std::size_t>(bins) + 1);
  for (int k = 0; k <= bins; ++k) e[k] = s.height * k / bins;
  return e;
}
std::vector<double> profile_r_edges(const Scene& s, int bins) {
  std::vector<double> e(static_cast<std::size_t>(bins) + 1);
  for (int k = 0; k <= bins; ++k) e[k] = s.r_inner + (s.r_outer - s.r_inner) * k / bins;
  return e;
}

void ProfileObserver::Family::resize(std::size_t n) {
  for (auto* v : {&nu, &vol, &vtheta, &vscaled, &dsum, &count, &inside}) v->assign(n, 0.0);
}
void ProfileObserver::Family::clear() { resize(nu.size()); }

ProfileObserver::ProfileObserver(RunFileWriter& out, const Scene& scene, std::vector<double> y_edges,
                                 std::vector<double> r_edges, double window, double dt,
                                 std::function<double(double)> bottom)
    : out_(out), scene_(scene), y_edges_(std::move(y_edges)), r_edges_(std::move(r_edges)), window_(window),
      dt_(dt), bottom_(std::move(bottom)) {
  y_.resize(y_edges_.size() - 1);
  r_.resize(r_edges_.size() - 1);
}

void ProfileObserver::sample(double t, const SampleView& ps) {
  // Sample k belongs to window floor(t / window); a sample in a new window closes the previous.
  const auto w = static_cast<std::int64_t>(std::floor(t / window_ * (1.0 + 1e-12)));
  if (w != window_index_) {
    if (window_index_ >= 0 && samples_ > 0) emit();
    window_index_ = w;
    samples_ = 0;
    y_.clear();
    r_.clear();
  }
  const double yb = bottom_(t);
  const std::size_t ny = y_.nu.size(), nr = r_.nu.size();
  vy_.assign(ny, 0.0);
  vr_.assign(nr, 0.0);
  auto& vy = vy_;
  auto& vr = vr_;
  if (!grid_ || grid_->spheres() != ps.size()) {
    std::vector<double> radii;
    for (const Particle& p : ps.stored()) radii.push_back(p.radius);
    grid_ = std::make_unique<ProfileGrid>(y_edges_, r_edges_, radii);
  }
  // In blocks of particles, three passes each: what every particle's bins need of its motion
  // (a square root and two divisions), its volumes in at most two bins per family, the sums in
  // particle order. Short loops of independent iterations let the processor overlap particles,
  // where one long iteration per particle waited on each particle's chain in turn.
  const std::span<const Particle> stored = ps.stored();
  for (std::size_t base = 0; base < stored.size(); base += kBlock) {
    const std::size_t m = std::min(kBlock, stored.size() - base);
    for (std::size_t k = 0; k < m; ++k) {
      const Particle& p = stored[base + k];
      const Vec3 c = p.position_at(ps.time());  // the particle streamed to the view's time
      const double rho = axis_distance(c);
      const double vtheta = rho > 0.0 ? (p.v.x() * c.z() - p.v.z() * c.x()) / rho : 0.0;
      block_[k] = {c.y(), rho, vtheta,
                   rho > 0.0 && scene_.top_omega != 0.0 ? vtheta / (scene_.top_omega * rho) : 0.0};
    }
    for (std::size_t k = 0; k < m; ++k)
      two_[k] = grid_->two_bins(base + k, block_[k].y, block_[k].rho, ty_[k], tr_[k]);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = base + k;
      const double vtheta = block_[k].vtheta, scaled = block_[k].scaled;
      const double d = 2.0 * stored[i].radius;
      const auto add = [&](Family& f, std::vector<double>& v, int bin, double volume) {
        const auto b = static_cast<std::size_t>(bin);
        v[b] += volume;
        f.vtheta[b] += volume * vtheta;
        f.vscaled[b] += volume * scaled;
      };
      const auto count = [&](Family& f, int bin, std::size_t bins) {
        if (bin < 0 || static_cast<std::size_t>(bin) >= bins) return;
        f.dsum[static_cast<std::size_t>(bin)] += d;
        f.count[static_cast<std::size_t>(bin)] += 1.0;
      };
      if (two_[k]) {
        // Without the lists: the same sums (a bin of zero volume adds +0).
        for (int j = 0; j < 2; ++j) add(y_, vy, ty_[k].bin[j], ty_[k].volume[j]);
        for (int j = 0; j < 2; ++j) add(r_, vr, tr_[k].bin[j], tr_[k].volume[j]);
        count(y_, ty_[k].centre, ny);
        count(r_, tr_[k].centre, nr);
        continue;
      }
      grid_->volumes(i, block_[k].y, block_[k].rho, in_y_, in_r_);
      for (const BinVolume& b : in_y_) add(y_, vy, b.iy, b.volume);
      for (const BinVolume& b : in_r_) add(r_, vr, b.ir, b.volume);
      count(y_, grid_->y_bin(block_[k].y), ny);
      count(r_, grid_->r_bin(block_[k].rho), nr);
    }
  }
  // Bin volumes inside the cell at this instant.
  const double area = scene_.annulus_area();
  for (std::size_t k = 0; k < ny; ++k) {
    const double lo = std::max(y_edges_[k], yb), hi = std::min(y_edges_[k + 1], scene_.y_top);
    const double v = hi > lo ? area * (hi - lo) : 0.0;
    // A bin wholly outside the cell at this instant has no volume fraction: the sample is skipped.
    if (v > 0.0) {
      y_.nu[k] += vy[k] / v;
      y_.inside[k] += 1.0;
    }
    y_.vol[k] += vy[k];
  }
  const double height = scene_.y_top - yb;
  for (std::size_t k = 0; k < nr; ++k) {
    const double v = units::pi * (r_edges_[k + 1] * r_edges_[k + 1] - r_edges_[k] * r_edges_[k]) * height;
    if (v > 0.0) {
      r_.nu[k] += vr[k] / v;
      r_.inside[k] += 1.0;
    }
    r_.vol[k] += vr[k];
  }
  ++samples_;
}

void ProfileObserver::close_complete_window(double t) {
  if (window_index_ < 0 || samples_ == 0) return;
  // The window's last sample is the last multiple of dt before its end.
  const double end = static_cast<double>(window_index_ + 1) * window_;
  if (t + dt_ < end * (1.0 - 1e-12)) return;
  emit();
  ++window_index_;
  samples_ = 0;
  y_.clear();
  r_.clear();
}

void ProfileObserver::emit() {
  ProfileWindow w;
  w.t_from = static_cast<double>(window_index_) * window_;
  w.t_to = w.t_from + window_;
  w.n_samples = samples_;
  auto fill = [&](const Family& f, ProfileBins& out) {
    const std::size_t n = f.nu.size();
    for (auto* v : {&out.nu, &out.vtheta, &out.vtheta_scaled, &out.d, &out.count}) v->assign(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      out.nu[k] = f.inside[k] > 0.0 ? f.nu[k] / f.inside[k] : std::numeric_limits<double>::quiet_NaN();
      out.vtheta[k] = f.vol[k] > 0.0 ? f.vtheta[k] / f.vol[k] : 0.0;
      out.vtheta_scaled[k] = f.vol[k] > 0.0 ? f.vscaled[k] / f.vol[k] : 0.0;
      out.d[k] = f.count[k] > 0.0 ? f.dsum[k] / f.count[k] : 0.0;
      out.count[k] = f.count[k] / static_cast<double>(samples_);
    }
  };
  fill(y_, w.y);
  fill(r_, w.r);
  out_.append_profile(w);
}

void ProfileObserver::save(CheckpointData& data) const {
  data.i64["profile.window_index"] = {window_index_};
  data.i64["profile.samples"] = {samples_};
  for (const auto& [name, f] : {std::pair{"y", &y_}, std::pair{"r", &r_}}) {
    const std::string p = std::string("profile.") + name + ".";
    data.f64[p + "nu"] = f->nu;
    data.f64[p + "vol"] = f->vol;
    data.f64[p + "vtheta"] = f->vtheta;
    data.f64[p + "vscaled"] = f->vscaled;
    data.f64[p + "dsum"] = f->dsum;
    data.f64[p + "count"] = f->count;
    data.f64[p + "inside"] = f->inside;
  }
}

void ProfileObserver::load(const CheckpointData& data) {
  auto f64 = [&](const std::string& name) -> const std::vector<double>& {
    const auto it = data.f64.find(name);
    if (it == data.f64.end()) throw FileError("checkpoint: missing profile field '" + name + "'");
    return it->second;
  };
  auto i64 = [&](const std::string& name) {
    const auto it = data.i64.find(name);
    if (it == data.i64.end() || it->second.empty()) throw FileError("checkpoint: missing profile field '" + name + "'");
    return it->second[0];
  };
  window_index_ = i64("profile.window_index");
  samples_ = i64("profile.samples");
  for (const auto& [name, f] : {std::pair{"y", &y_}, std::pair{"r", &r_}}) {
    const std::string p = std::string("profile.") + name + ".";
    const std::size_t n = f->nu.size();
    for (auto [field, v] : {std::pair{"nu", &f->nu}, std::pair{"vol", &f->vol}, std::pair{"vtheta", &f->vtheta},
                            std::pair{"vscaled", &f->vscaled}, std::pair{"dsum", &f->dsum}, std::pair{"count", &f->count}}) {
      *v = f64(p + field);
      if (v->size() != n)
        throw FileError("checkpoint: profile field '" + p + field + "' has " + std::to_string(v->size()) +
                        " bins, the configuration " + std::to_string(n));
    }
    // Checkpoints of version 0.1.0 before the per-bin sample counts: every sample counted.
    const auto it = data.f64.find(p + "inside");
    f->inside = it != data.f64.end() ? it->second : std::vector<double>(n, static_cast<double>(samples_));
  }
}

void SnapshotObserver::sample(double t, const SampleView& ps) {
  std::vector<double> r(3 * ps.size()), v(3 * ps.size()), w(3 * ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Particle& p = ps.stored()[i];
    const Vec3 ri = ps.position(i);
    for (int k = 0; k < 3; ++k) {
      r[3 * i + k] = ri[k];
      v[3 * i + k] = p.v[k];
      w[3 * i + k] = p.w[k];
    }
  }
  out_.append_snapshot(t, r, v, w);
}

}  // namespace shearcell

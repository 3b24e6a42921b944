#include "physics/profile_accumulator.hpp"

#include <algorithm>
#include <utility>

#include "core/units.hpp"

namespace shearcell {

std::vector<double> profile_edges(double lo, double hi, int bins) {
  std::vector<double> e(static_cast<std::size_t>(bins) + 1);
  for (int k = 0; k <= bins; ++k) e[k] = lo + (hi - lo) * k / bins;
  return e;
}

ProfileAccumulator::ProfileAccumulator(std::vector<double> y_edges, std::vector<double> r_edges,
                                       const ProfileCell& cell, double window, ProfileBinning binning)
    : y_edges_(std::move(y_edges)),
      r_edges_(std::move(r_edges)),
      area_(units::annulus_area(cell.r_inner, cell.r_outer)),
      y_top_(cell.y_top),
      omega_(cell.top_omega),
      window_(window),
      binning_(binning) {
  clear(y_, y_edges_.size() > 1 ? y_edges_.size() - 1 : 0);
  clear(r_, r_edges_.size() > 1 ? r_edges_.size() - 1 : 0);
}

void ProfileAccumulator::clear(Sums& s, std::size_t bins) {
  for (auto* v : {&s.nu, &s.vol, &s.vtheta, &s.vscaled, &s.dsum, &s.count, &s.inside}) v->assign(bins, 0.0);
}

void ProfileAccumulator::start(std::int64_t window) {
  window_index_ = window;
  samples_ = 0;
  clear(y_, y_.nu.size());
  clear(r_, r_.nu.size());
}

std::optional<ProfileWindowMeans> ProfileAccumulator::enter(double t) {
  const std::int64_t w = window_of(t);
  if (w == window_index_) return std::nullopt;
  std::optional<ProfileWindowMeans> left;
  if (samples_ > 0) left = means();
  start(w);
  return left;
}

std::optional<ProfileWindowMeans> ProfileAccumulator::close() {
  std::optional<ProfileWindowMeans> done;
  if (samples_ > 0) done = means();
  start(window_index_ + 1);
  return done;
}

void ProfileAccumulator::use_radii(std::span<const double> radii) {
  grid_ = std::make_shared<const ProfileGrid>(y_edges_, r_edges_, radii);
}

void ProfileAccumulator::add(double t, double yb, std::span<const Particle> stored) {
  const std::size_t ny = y_.nu.size(), nr = r_.nu.size();
  vy_.assign(ny, 0.0);
  vr_.assign(nr, 0.0);
  auto& vy = vy_;
  auto& vr = vr_;
  if (!grid_ || grid_->spheres() != stored.size()) {
    std::vector<double> radii;
    for (const Particle& p : stored) radii.push_back(p.radius);
    use_radii(radii);
  }
  const ProfileGrid& grid = *grid_;
  // In blocks of particles, three passes each: what every particle's bins need of its motion
  // (a square root and two divisions), its volumes in at most two bins per family, the sums in
  // particle order. Short loops of independent iterations let the processor overlap particles,
  // where one long iteration per particle waited on each particle's chain in turn.
  for (std::size_t base = 0; base < stored.size(); base += kBlock) {
    const std::size_t m = std::min(kBlock, stored.size() - base);
    for (std::size_t k = 0; k < m; ++k) {
      const Particle& p = stored[base + k];
      block_[k] = motion(p.position_at(t), p.v);
    }
    for (std::size_t k = 0; k < m; ++k) two_[k] = grid.two_bins(base + k, block_[k].y, block_[k].rho, ty_[k], tr_[k]);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = base + k;
      const double vtheta = block_[k].vtheta, scaled = block_[k].scaled;
      const double d = 2.0 * stored[i].radius;
      const auto add_volume = [&](Sums& f, std::vector<double>& v, int bin, double volume) {
        const auto b = static_cast<std::size_t>(bin);
        v[b] += volume;
        f.vtheta[b] += volume * vtheta;
        f.vscaled[b] += volume * scaled;
      };
      const auto count = [&](Sums& f, int bin, std::size_t bins) {
        if (bin < 0 || static_cast<std::size_t>(bin) >= bins) return;
        f.dsum[static_cast<std::size_t>(bin)] += d;
        f.count[static_cast<std::size_t>(bin)] += 1.0;
      };
      if (binning_ == ProfileBinning::centre) {
        // The whole sphere in its centre's bin (none outside the bins).
        const double volume = units::sphere_volume(d);
        const int iy = grid.y_bin(block_[k].y), ir = grid.r_bin(block_[k].rho);
        if (iy >= 0 && static_cast<std::size_t>(iy) < ny) add_volume(y_, vy, iy, volume);
        if (ir >= 0 && static_cast<std::size_t>(ir) < nr) add_volume(r_, vr, ir, volume);
        count(y_, iy, ny);
        count(r_, ir, nr);
        continue;
      }
      if (two_[k]) {
        // Without the lists: the same sums (a bin of zero volume adds +0).
        for (int j = 0; j < 2; ++j) add_volume(y_, vy, ty_[k].bin[j], ty_[k].volume[j]);
        for (int j = 0; j < 2; ++j) add_volume(r_, vr, tr_[k].bin[j], tr_[k].volume[j]);
        count(y_, ty_[k].centre, ny);
        count(r_, tr_[k].centre, nr);
        continue;
      }
      grid.volumes(i, block_[k].y, block_[k].rho, in_y_, in_r_);
      for (const BinVolume& b : in_y_) add_volume(y_, vy, b.iy, b.volume);
      for (const BinVolume& b : in_r_) add_volume(r_, vr, b.ir, b.volume);
      count(y_, grid.y_bin(block_[k].y), ny);
      count(r_, grid.r_bin(block_[k].rho), nr);
    }
  }
  // Bin volumes inside the cell at this instant.
  for (std::size_t k = 0; k < ny; ++k) {
    const double lo = std::max(y_edges_[k], yb), hi = std::min(y_edges_[k + 1], y_top_);
    const double v = hi > lo ? area_ * (hi - lo) : 0.0;
    // A bin wholly outside the cell at this instant has no volume fraction: the sample is skipped.
    if (v > 0.0) {
      y_.nu[k] += vy[k] / v;
      y_.inside[k] += 1.0;
    }
    y_.vol[k] += vy[k];
  }
  const double height = y_top_ - yb;
  for (std::size_t k = 0; k < nr; ++k) {
    const double v = units::annulus_area(r_edges_[k], r_edges_[k + 1]) * height;
    if (v > 0.0) {
      r_.nu[k] += vr[k] / v;
      r_.inside[k] += 1.0;
    }
    r_.vol[k] += vr[k];
  }
  ++samples_;
}

ProfileMeans ProfileAccumulator::means_of(const Sums& f) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = f.nu.size();
  ProfileMeans out;
  for (auto* v : {&out.nu, &out.vtheta, &out.vtheta_scaled, &out.d, &out.count}) v->assign(n, nan);
  if (samples_ == 0) return out;  // a pool without samples has no means
  for (std::size_t k = 0; k < n; ++k) {
    out.nu[k] = f.inside[k] > 0.0 ? f.nu[k] / f.inside[k] : nan;
    out.vtheta[k] = f.vol[k] > 0.0 ? f.vtheta[k] / f.vol[k] : 0.0;
    out.vtheta_scaled[k] = omega_ == 0.0 ? nan : f.vol[k] > 0.0 ? f.vscaled[k] / f.vol[k] : 0.0;
    out.d[k] = f.count[k] > 0.0 ? f.dsum[k] / f.count[k] : 0.0;
    out.count[k] = f.count[k] / static_cast<double>(samples_);
  }
  return out;
}

ProfileWindowMeans ProfileAccumulator::means() const {
  ProfileWindowMeans w;
  w.window = window_index_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  w.t_from = window_index_ >= 0 ? window_from(window_index_) : nan;
  w.t_to = window_index_ >= 0 ? window_to(window_index_) : nan;
  w.samples = samples_;
  w.y = means_of(y_);
  w.r = means_of(r_);
  return w;
}

void ProfileAccumulator::restore(std::int64_t window, std::int64_t samples, Sums y, Sums r) {
  window_index_ = window;
  samples_ = samples;
  y_ = std::move(y);
  r_ = std::move(r);
}

}  // namespace shearcell

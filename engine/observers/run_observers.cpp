#include "engine/observers/run_observers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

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

std::vector<double> profile_y_edges(const Scene& s, int bins) { return profile_edges(0.0, s.height, bins); }
std::vector<double> profile_r_edges(const Scene& s, int bins) { return profile_edges(s.r_inner, s.r_outer, bins); }

ProfileCell profile_cell(const Scene& s) { return {s.r_inner, s.r_outer, s.y_top, s.top_omega}; }

ProfileObserver::ProfileObserver(RunFileWriter& out, const Scene& scene, std::vector<double> y_edges,
                                 std::vector<double> r_edges, double window, double dt,
                                 std::function<double(double)> bottom)
    : out_(out),
      dt_(dt),
      bottom_(std::move(bottom)),
      acc_(std::move(y_edges), std::move(r_edges), profile_cell(scene), window) {}

void ProfileObserver::sample(double t, const SampleView& ps) {
  // A sample in a new window closes the previous one. The particles are streamed to the view's
  // time (the engine's sample time t).
  if (const auto left = acc_.enter(t)) out_.append_profile(profile_window(*left));
  acc_.add(ps.time(), bottom_(t), ps.stored());
}

void ProfileObserver::close_complete_window(double t) {
  if (acc_.window() < 0 || acc_.samples() == 0 || !acc_.sampled_to_end(t, dt_)) return;
  if (const auto done = acc_.close()) out_.append_profile(profile_window(*done));
}

void ProfileObserver::save(CheckpointData& data) const {
  data.i64["profile.window_index"] = {acc_.window()};
  data.i64["profile.samples"] = {acc_.samples()};
  for (const auto& [name, f] : {std::pair{"y", &acc_.y_sums()}, std::pair{"r", &acc_.r_sums()}}) {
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
  const std::int64_t window = i64("profile.window_index"), samples = i64("profile.samples");
  ProfileAccumulator::Sums y, r;
  for (const auto& [name, f, bins] :
       {std::tuple{"y", &y, acc_.y_sums().nu.size()}, std::tuple{"r", &r, acc_.r_sums().nu.size()}}) {
    const std::string p = std::string("profile.") + name + ".";
    for (auto [field, v] : {std::pair{"nu", &f->nu}, std::pair{"vol", &f->vol}, std::pair{"vtheta", &f->vtheta},
                            std::pair{"vscaled", &f->vscaled}, std::pair{"dsum", &f->dsum}, std::pair{"count", &f->count}}) {
      *v = f64(p + field);
      if (v->size() != bins)
        throw FileError("checkpoint: profile field '" + p + field + "' has " + std::to_string(v->size()) +
                        " bins, the configuration " + std::to_string(bins));
    }
    // Checkpoints of version 0.1.0 before the per-bin sample counts: every sample counted.
    const auto it = data.f64.find(p + "inside");
    f->inside = it != data.f64.end() ? it->second : std::vector<double>(bins, static_cast<double>(samples));
  }
  acc_.restore(window, samples, std::move(y), std::move(r));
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

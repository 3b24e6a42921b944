#include "engine/observers/run_observers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "core/error.hpp"
#include "core/units.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

void WallLogObserver::on_wall_contact(const WallContact& c) {
  if (c.wall == WallId::top) normal_impulse_[0] -= c.impulse.y();
  if (c.wall == WallId::bottom) normal_impulse_[1] += c.impulse.y();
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

namespace {

// What a checkpoint holds of the profiles: the accumulator's window, its samples and its sums.
struct ProfileState {
  std::int64_t window = -1;
  std::int64_t samples = 0;
  ProfileAccumulator::Sums y, r;
};

// The profiles' section, for y and r sums of `ybins` and `rbins` bins (the configuration's; a
// checkpoint with other numbers of bins is refused, naming the field).
CheckpointSection<ProfileState> profile_section(std::size_t ybins, std::size_t rbins) {
  using Sums = ProfileAccumulator::Sums;
  CheckpointSection<ProfileState> s(
      "profiles", 1, "the online profiles' open window (Couette runs); sums of n values, one per bin: "
      "n = output.ybins (y) or output.rbins (r)");
  s.scalar("window_index", &ProfileState::window, any_value,
           "index k of the window being accumulated, [k T, (k + 1) T) with T = output.profile_window (-1: none yet)");
  s.scalar("samples", &ProfileState::samples, any_value, "samples taken in that window so far");
  const std::pair<const char*, std::vector<double> Sums::*> sums[] = {
      {"nu", &Sums::nu},           {"vol", &Sums::vol},     {"vtheta", &Sums::vtheta}, {"vscaled", &Sums::vscaled},
      {"dsum", &Sums::dsum},       {"count", &Sums::count}, {"inside", &Sums::inside}};
  const char* meaning[] = {"sum over the samples of each bin's volume fraction",
                           "<d>^3, sum of the solid volume in the bin",
                           "<d>^4/s, sum of volume x v_theta",
                           "<d>^3, sum of volume x v_theta / (Omega_top rho) (NaN at Omega_top = 0)",
                           "<d>, sum of the diameters of the centres in the bin",
                           "centres in the bin, summed over the samples",
                           "samples at which the bin had volume inside the cell"};
  for (std::size_t k = 0; k < std::size(sums); ++k) {
    for (const auto& [axis, member, bins] :
         {std::tuple{"y", &ProfileState::y, ybins}, std::tuple{"r", &ProfileState::r, rbins}}) {
      const auto field = sums[k].second;
      s.field<double>(
          std::string(axis) + "." + sums[k].first, bins, any_value, meaning[k],
          [member, field](const ProfileState& p) -> const std::vector<double>& { return p.*member.*field; },
          [member, field](ProfileState& p, const std::vector<double>& v) { p.*member.*field = v; });
    }
  }
  return s;
}

}  // namespace

const SectionDeclaration& ProfileObserver::checkpoint_section() {
  static const CheckpointSection<ProfileState> s = profile_section(FieldInfo::any_size, FieldInfo::any_size);
  return s;
}

void ProfileObserver::save(CheckpointData& data) const {
  profile_section(acc_.y_sums().nu.size(), acc_.r_sums().nu.size())
      .write({acc_.window(), acc_.samples(), acc_.y_sums(), acc_.r_sums()}, data);
}

void ProfileObserver::load(const CheckpointData& data) {
  ProfileState p;
  profile_section(acc_.y_sums().nu.size(), acc_.r_sums().nu.size()).read(data, p);
  acc_.restore(p.window, p.samples, std::move(p.y), std::move(p.r));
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

#include "engine/app/state_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>

#include "engine/core/error.hpp"

namespace shearcell {

namespace {

template <class Map>
const auto& field(const Map& m, const std::string& name, std::size_t size) {
  const auto it = m.find(name);
  if (it == m.end()) throw FileError("checkpoint: missing field '" + name + "'");
  if (size != static_cast<std::size_t>(-1) && it->second.size() != size)
    throw FileError("checkpoint: field '" + name + "' has " + std::to_string(it->second.size()) +
                    " values, expected " + std::to_string(size));
  return it->second;
}
constexpr std::size_t any = static_cast<std::size_t>(-1);

// A checkpoint's checksum only proves the file is what was written; these checks keep a state
// that no run could have produced (NaN, a non-positive radius) from reaching the engine, whose
// predictions assume finite values.
const std::vector<double>& finite(const std::vector<double>& v, const std::string& name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw FileError("checkpoint: field '" + name + "' value " + std::to_string(i) + " is not finite");
  return v;
}
const std::vector<double>& positive(const std::vector<double>& v, const std::string& name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw FileError("checkpoint: field '" + name + "' value " + std::to_string(i) + " is not a positive number");
  return v;
}
template <class Map> const auto& finite_field(const Map& m, const std::string& name, std::size_t size) {
  return finite(field(m, name, size), name);
}
template <class Map> const auto& positive_field(const Map& m, const std::string& name, std::size_t size) {
  return positive(field(m, name, size), name);
}

}  // namespace

namespace {

// `s` apart from its particles, which are `particles`. The arrays are filled where they are stored.
void store_state(const EngineState& s, std::span<const Particle> particles, CheckpointData& d) {
  const std::size_t n = particles.size();
  auto f64 = [&](const char* name, std::size_t size) -> std::vector<double>& {
    std::vector<double>& a = d.f64[name];
    a.assign(size, 0.0);
    return a;
  };
  std::vector<double>& r = f64("particles.r", 3 * n);
  std::vector<double>& v = f64("particles.v", 3 * n);
  std::vector<double>& w = f64("particles.w", 3 * n);
  std::vector<double>& t = f64("particles.t", n);
  std::vector<double>& radius = f64("particles.radius", n);
  std::vector<double>& mass = f64("particles.mass", n);
  std::vector<double>& inertia = f64("particles.inertia", n);
  std::vector<double>& tc = f64("particles.t_collision", n);
  std::vector<std::uint64_t>& counter = d.u64["particles.counter"];
  counter.assign(n, 0);
  std::vector<std::int64_t>& cell = d.i64["particles.cell"];
  cell.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Particle& p = particles[i];
    for (int k = 0; k < 3; ++k) {
      r[3 * i + k] = p.r[k];
      v[3 * i + k] = p.v[k];
      w[3 * i + k] = p.w[k];
    }
    t[i] = p.t;
    radius[i] = p.radius;
    mass[i] = p.mass;
    inertia[i] = p.inertia;
    tc[i] = p.t_collision;
    counter[i] = p.counter;
    cell[i] = p.cell;
  }
  d.f64["engine.time"] = {s.time};
  d.i64["engine.next_sample"] = s.next_sample;
  d.u64["engine.rng_state"] = {s.rng_state.begin(), s.rng_state.end()};
  const Totals& tt = s.totals;
  d.u64["totals.counts"] = {tt.events, tt.pair_collisions, tt.wall_collisions[0], tt.wall_collisions[1],
                            tt.wall_collisions[2], tt.wall_collisions[3], tt.glued_collisions, tt.cell_crossings,
                            tt.stale_events};
  d.f64["totals.work"] = {tt.work.begin(), tt.work.end()};
  d.f64["totals.dissipated_wall"] = {tt.dissipated_wall.begin(), tt.dissipated_wall.end()};
  d.f64["totals.torque"] = {tt.torque.begin(), tt.torque.end()};
  std::vector<double> glued;
  for (const GluedParticle& g : s.glued) glued.insert(glued.end(), {g.c0.x(), g.c0.y(), g.c0.z(), g.radius});
  d.f64["glued"] = glued;
  d.i64["controller.steps"] = {s.controller.steps};
  d.f64["controller.state"] = {s.controller.origin, s.controller.y, s.controller.v, s.controller.impulse};
  d.f64["totals.scalars"] = {tt.work_glued, tt.dissipated_glued, tt.dissipated_pp, tt.torque_glued,
                             tt.virial, tt.ke_integral, tt.measure_from};
  d.f64["engine.kinetic"] = {s.kinetic.begin(), s.kinetic.end()};
}

}  // namespace

void store_engine_state(const EngineState& s, CheckpointData& d) { store_state(s, s.particles, d); }

void store_engine_state(const Simulation& sim, CheckpointData& d) {
  store_state(sim.state_except_particles(), sim.particles(), d);
}

EngineState load_engine_state(const CheckpointData& d) {
  EngineState s;
  s.time = finite_field(d.f64, "engine.time", 1)[0];
  const std::size_t n = field(d.f64, "particles.t", any).size();
  const auto& r = finite_field(d.f64, "particles.r", 3 * n);
  const auto& v = finite_field(d.f64, "particles.v", 3 * n);
  const auto& w = finite_field(d.f64, "particles.w", 3 * n);
  const auto& t = finite_field(d.f64, "particles.t", n);
  const auto& radius = positive_field(d.f64, "particles.radius", n);
  const auto& mass = positive_field(d.f64, "particles.mass", n);
  const auto& inertia = positive_field(d.f64, "particles.inertia", n);
  const auto& tc = finite_field(d.f64, "particles.t_collision", n);
  const auto& counter = field(d.u64, "particles.counter", n);
  const auto& cell = field(d.i64, "particles.cell", n);
  for (std::size_t i = 0; i < n; ++i)
    if (cell[i] < -1 || cell[i] > std::numeric_limits<std::int32_t>::max())
      throw FileError("checkpoint: field 'particles.cell' value " + std::to_string(i) + " = " +
                      std::to_string(cell[i]) + " is not a cell index");
  s.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Particle& p = s.particles[i];
    p.r = Vec3(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
    p.v = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    p.w = Vec3(w[3 * i], w[3 * i + 1], w[3 * i + 2]);
    p.t = t[i];
    p.radius = radius[i];
    p.mass = mass[i];
    p.inertia = inertia[i];
    p.t_collision = tc[i];
    p.counter = counter[i];
    p.cell = static_cast<std::int32_t>(cell[i]);
  }
  s.next_sample = field(d.i64, "engine.next_sample", any);
  const auto& rng = field(d.u64, "engine.rng_state", 4);
  for (int k = 0; k < 4; ++k) s.rng_state[k] = rng[k];
  const auto& c = field(d.u64, "totals.counts", 9);
  Totals& tt = s.totals;
  tt.events = c[0];
  tt.pair_collisions = c[1];
  for (int k = 0; k < 4; ++k) tt.wall_collisions[k] = c[2 + k];
  tt.glued_collisions = c[6];
  tt.cell_crossings = c[7];
  tt.stale_events = c[8];
  const auto& work = finite_field(d.f64, "totals.work", 4);
  const auto& dw = finite_field(d.f64, "totals.dissipated_wall", 4);
  const auto& tq = finite_field(d.f64, "totals.torque", 4);
  for (int k = 0; k < 4; ++k) {
    tt.work[k] = work[k];
    tt.dissipated_wall[k] = dw[k];
    tt.torque[k] = tq[k];
  }
  const auto& sc = finite_field(d.f64, "totals.scalars", 7);
  tt.work_glued = sc[0];
  tt.dissipated_glued = sc[1];
  tt.dissipated_pp = sc[2];
  tt.torque_glued = sc[3];
  tt.virial = sc[4];
  tt.ke_integral = sc[5];
  tt.measure_from = sc[6];
  // Absent in checkpoints written before it existed: the engine then recomputes the level.
  if (d.f64.count("engine.kinetic")) {
    const auto& k = finite_field(d.f64, "engine.kinetic", 3);
    std::copy(k.begin(), k.end(), s.kinetic.begin());
  }
  const auto& glued = finite_field(d.f64, "glued", any);
  if (glued.size() % 4 != 0) throw FileError("checkpoint: field 'glued' is not a list of (x, y, z, radius)");
  for (std::size_t k = 0; k < glued.size(); k += 4) {
    if (!(glued[k + 3] > 0.0)) throw FileError("checkpoint: field 'glued': radius " + std::to_string(k / 4) + " is not positive");
    s.glued.push_back(GluedParticle{Vec3(glued[k], glued[k + 1], glued[k + 2]), glued[k + 3]});
  }
  s.controller.steps = field(d.i64, "controller.steps", 1)[0];
  const auto& cs = finite_field(d.f64, "controller.state", 4);
  s.controller.origin = cs[0];
  s.controller.y = cs[1];
  s.controller.v = cs[2];
  s.controller.impulse = cs[3];
  return s;
}

}  // namespace shearcell

#include "engine/app/state_io.hpp"

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace shearcell {

namespace {

constexpr std::size_t any_size = FieldInfo::any_size;

// A Vec3 member as a column of three values per row (x, y, z).
template <class Row>
void vec3_column(CheckpointRows<Row>& s, const char* name, Vec3 Row::*m, FieldCheck check, const char* meaning) {
  s.template column<double, 3>(
      name, check, meaning,
      [m](const Row& row, double* out) {
        const Vec3& x = row.*m;
        out[0] = x[0];
        out[1] = x[1];
        out[2] = x[2];
      },
      [m](Row& row, const double* in) { row.*m = Vec3(in[0], in[1], in[2]); });
}

// Element k of an array member as a field of one value.
template <class Object, class T, std::size_t K>
void element_field(CheckpointSection<Object>& s, const char* name, std::array<T, K> Object::*m, std::size_t k,
                   FieldCheck check, const char* meaning) {
  s.template field<T>(
      name, 1, check, meaning, [m, k](const Object& o) { return std::array<T, 1>{(o.*m)[k]}; },
      [m, k](Object& o, const std::vector<T>& v) { (o.*m)[k] = v[0]; });
}

// The free particles, one row each in id order.
const CheckpointRows<Particle>& particles_section() {
  static const CheckpointRows<Particle> s = [] {
    CheckpointRows<Particle> s("particles", 1, "the free particles, one row each in id order");
    vec3_column(s, "r", &Particle::r, finite_value, "<d>, position at the particle's local time t");
    vec3_column(s, "v", &Particle::v, finite_value, "<d>/s, velocity");
    vec3_column(s, "w", &Particle::w, finite_value, "rad/s, angular velocity");
    s.member<double>("t", &Particle::t, finite_value, "s, local time of the stored state");
    s.member<double>("radius", &Particle::radius, positive_value, "<d>");
    s.member<double>("mass", &Particle::mass, positive_value, "rho_s <d>^3");
    s.member<double>("inertia", &Particle::inertia, positive_value, "rho_s <d>^5, moment of inertia");
    s.member<double>("t_collision", &Particle::t_collision, finite_value,
                     "s, time of the last collision (TC model; -1e300: none yet)");
    s.member<std::uint64_t>("counter", &Particle::counter, any_value,
                            "state changes so far (a prediction remembers its partner's)");
    s.member<std::int64_t>("cell", &Particle::cell,
                           FieldCheck::in(-1, std::numeric_limits<std::int32_t>::max(), "a cell index"),
                           "index of the particle's cell (-1: none)");
    return s;
  }();
  return s;
}

// Time, random generator and the kinetic-energy integral.
const CheckpointSection<EngineState>& engine_section() {
  static const CheckpointSection<EngineState> s = [] {
    CheckpointSection<EngineState> s("engine", 1,
                                     "the simulated time, the random generator and the kinetic-energy integral");
    s.scalar("time", &EngineState::time, finite_value, "s, simulated time");
    s.array("rng_state", &EngineState::rng_state, any_value, "the random generator's state (xoshiro256** words)");
    element_field(s, "kinetic_integral", &EngineState::kinetic, 0, finite_value,
                  "rho_s <d>^5/s, translational kinetic-energy integral up to kinetic_since");
    element_field(s, "kinetic_level", &EngineState::kinetic, 1, finite_or_nan_value,
                  "rho_s <d>^5/s^2, translational kinetic energy since kinetic_since (NaN: recompute it from "
                  "the particles and take totals.ke_integral as the integral up to time)");
    element_field(s, "kinetic_since", &EngineState::kinetic, 2, finite_value, "s, time of the last change of level");
    return s;
  }();
  return s;
}

// Where each sampling observer is on its grid of sample times. The engine keeps these, but they
// are the observers' (one per observer, in the fixed order Run adds them), and a change of the
// observers is a change of this section, not of the engine's.
const CheckpointSection<EngineState>& observers_section() {
  static const CheckpointSection<EngineState> s = [] {
    CheckpointSection<EngineState> s("observers", 1, "where each observer is on its grid of sample times");
    s.field<std::int64_t>(
        "next_sample", any_size, any_value,
        "n = the run's observers, in the order it adds them (wall log, series, profiles, snapshots, controller: "
        "those the run has): index k of each one's next sample, at t = k dt (0: one that does not sample)",
        [](const EngineState& e) -> const std::vector<std::int64_t>& { return e.next_sample; },
        [](EngineState& e, const std::vector<std::int64_t>& v) { e.next_sample = v; });
    return s;
  }();
  return s;
}

const CheckpointSection<Totals>& totals_section() {
  static const CheckpointSection<Totals> s = [] {
    CheckpointSection<Totals> s(
        "totals", 1, "the run's event counts and its energy, torque and virial sums (the series' and the pressure's)");
    s.scalar("events", &Totals::events, any_value, "executed events of every kind");
    s.scalar("pair_collisions", &Totals::pair_collisions, any_value, "particle-particle collisions");
    s.array("wall_collisions", &Totals::wall_collisions, any_value,
            "collisions with each wall, indexed by wall: top, bottom, inner, outer (glued contacts not included)");
    s.scalar("glued_collisions", &Totals::glued_collisions, any_value, "collisions with the glued particles");
    s.scalar("cell_crossings", &Totals::cell_crossings, any_value, "cell crossings and periodic wraps");
    s.scalar("stale_events", &Totals::stale_events, any_value,
             "popped predictions found stale (a queue artefact: a resumed queue is built afresh)");
    s.array("work", &Totals::work, finite_value, "rho_s <d>^5/s^2, energy given to the particles by each wall");
    s.scalar("work_glued", &Totals::work_glued, finite_value, "rho_s <d>^5/s^2, the same by the glued particles");
    s.array("dissipated_wall", &Totals::dissipated_wall, finite_value,
            "rho_s <d>^5/s^2, energy dissipated in each wall's collisions");
    s.scalar("dissipated_glued", &Totals::dissipated_glued, finite_value,
             "rho_s <d>^5/s^2, the same in the glued particles' collisions");
    s.scalar("dissipated_pp", &Totals::dissipated_pp, finite_value,
             "rho_s <d>^5/s^2, the same in particle-particle collisions");
    s.array("torque", &Totals::torque, finite_value,
            "rho_s <d>^5/s, y angular impulse given to the particles by each wall, about the cell axis");
    s.scalar("torque_glued", &Totals::torque_glued, finite_value, "rho_s <d>^5/s, the same by the glued particles");
    s.scalar("virial", &Totals::virial, finite_value, "rho_s <d>^5/s, collision virial sum (r1 - r2) . J1");
    s.scalar("ke_integral", &Totals::ke_integral, finite_value,
             "rho_s <d>^5/s, translational kinetic-energy integral since measure_from");
    s.scalar("measure_from", &Totals::measure_from, finite_value, "s, start of the pressure measurement");
    return s;
  }();
  return s;
}

// The stress-controlled bottom wall (its fields are zero under any other bottom).
const CheckpointSection<ControllerState>& controller_section() {
  static const CheckpointSection<ControllerState> s = [] {
    CheckpointSection<ControllerState> s(
        "controller", 1, "the stress-controlled bottom wall (bottom.mode = stress; zeros under any other bottom)");
    s.scalar("steps", &ControllerState::steps, any_value, "controller steps taken (0: it starts at the state's time)");
    s.scalar("origin", &ControllerState::origin, finite_value, "s, t0; the next step is at origin + steps dtau");
    s.scalar("y", &ControllerState::y, finite_value, "<d>, wall position at the last step");
    s.scalar("v", &ControllerState::v, finite_value, "<d>/s, wall velocity since the last step");
    s.scalar("impulse", &ControllerState::impulse, finite_value,
             "rho_s <d>^4/s, normal impulse on the wall since the last step");
    return s;
  }();
  return s;
}

// The top wall's glued particles, one row each (index = the partner of their events).
const CheckpointRows<GluedParticle>& glued_section() {
  static const CheckpointRows<GluedParticle> s = [] {
    CheckpointRows<GluedParticle> s(
        "glued", 1, "the top wall's glued particles, one row each (its index is the partner of its events)");
    vec3_column(s, "c0", &GluedParticle::c0, finite_value, "<d>, centre at t = 0");
    s.member<double>("radius", &GluedParticle::radius, positive_value, "<d>");
    return s;
  }();
  return s;
}

// `s` apart from its particles, which are `particles`. The arrays are filled where they are stored.
void store_state(const EngineState& s, std::span<const Particle> particles, CheckpointData& d) {
  particles_section().write(particles, d);
  engine_section().write(s, d);
  observers_section().write(s, d);
  totals_section().write(s.totals, d);
  controller_section().write(s.controller, d);
  glued_section().write(s.glued, d);
}

// ----------------------------------------------------------------------------- format 1

// The field `name` of a format-1 checkpoint, moved out of it (with `size` values unless any_size).
template <class T>
std::vector<T> take(std::map<std::string, std::vector<T>>& m, const std::string& name, std::size_t size = any_size) {
  const auto it = m.find(name);
  if (it == m.end()) throw FileError("checkpoint (format 1): missing field '" + name + "'");
  if (size != any_size && it->second.size() != size)
    throw FileError("checkpoint (format 1): field '" + name + "' has " + std::to_string(it->second.size()) +
                    " values, expected " + std::to_string(size));
  std::vector<T> v = std::move(it->second);
  m.erase(it);
  return v;
}

// Format 1 to the first version of every section. Positional arrays are split into named fields,
// the rest renamed; values are moved, never recomputed. Two fields of early 0.1.0 builds may be
// missing, and are filled as their loader did: engine.kinetic (the level NaN: recomputed) and the
// profiles' per-bin sample counts (every sample counted in every bin).
CheckpointData from_format_1(CheckpointData v1) {
  CheckpointData d;
  d.t = v1.t;
  d.config = std::move(v1.config);
  d.run_lengths = v1.run_lengths;

  for (const char* f : {"r", "v", "w", "t", "radius", "mass", "inertia", "t_collision"})
    d.f64[std::string("particles.") + f] = take(v1.f64, std::string("particles.") + f);
  d.u64["particles.counter"] = take(v1.u64, "particles.counter");
  d.i64["particles.cell"] = take(v1.i64, "particles.cell");
  d.sections["particles"] = 1;

  d.f64["engine.time"] = take(v1.f64, "engine.time", 1);
  d.u64["engine.rng_state"] = take(v1.u64, "engine.rng_state");
  const std::vector<double> scalars = take(v1.f64, "totals.scalars", 7);
  // engine.kinetic = {integral up to since, level, since}; without it the engine takes
  // totals.ke_integral as the integral up to the state's time and recomputes the level.
  const std::vector<double> kinetic = v1.f64.count("engine.kinetic")
                                          ? take(v1.f64, "engine.kinetic", 3)
                                          : std::vector<double>{scalars[5], std::numeric_limits<double>::quiet_NaN(),
                                                                d.f64["engine.time"][0]};
  d.f64["engine.kinetic_integral"] = {kinetic[0]};
  d.f64["engine.kinetic_level"] = {kinetic[1]};
  d.f64["engine.kinetic_since"] = {kinetic[2]};
  d.sections["engine"] = 1;

  d.i64["observers.next_sample"] = take(v1.i64, "engine.next_sample");
  d.sections["observers"] = 1;

  // totals.counts = {events, pair, wall x 4 (top, bottom, inner, outer), glued, cell, stale};
  // totals.scalars = {work_glued, dissipated_glued, dissipated_pp, torque_glued, virial,
  // ke_integral, measure_from}.
  const std::vector<std::uint64_t> counts = take(v1.u64, "totals.counts", 9);
  d.u64["totals.events"] = {counts[0]};
  d.u64["totals.pair_collisions"] = {counts[1]};
  d.u64["totals.wall_collisions"] = {counts[2], counts[3], counts[4], counts[5]};
  d.u64["totals.glued_collisions"] = {counts[6]};
  d.u64["totals.cell_crossings"] = {counts[7]};
  d.u64["totals.stale_events"] = {counts[8]};
  for (const char* f : {"work", "dissipated_wall", "torque"})
    d.f64[std::string("totals.") + f] = take(v1.f64, std::string("totals.") + f);
  const char* scalar_names[] = {"work_glued", "dissipated_glued", "dissipated_pp", "torque_glued",
                                "virial",     "ke_integral",      "measure_from"};
  for (std::size_t k = 0; k < 7; ++k) d.f64[std::string("totals.") + scalar_names[k]] = {scalars[k]};
  d.sections["totals"] = 1;

  // controller.state = {origin, y, v, impulse}.
  d.i64["controller.steps"] = take(v1.i64, "controller.steps");
  const std::vector<double> state = take(v1.f64, "controller.state", 4);
  d.f64["controller.origin"] = {state[0]};
  d.f64["controller.y"] = {state[1]};
  d.f64["controller.v"] = {state[2]};
  d.f64["controller.impulse"] = {state[3]};
  d.sections["controller"] = 1;

  // glued = (x, y, z, radius) per glued particle.
  const std::vector<double> glued = take(v1.f64, "glued");
  if (glued.size() % 4 != 0)
    throw FileError("checkpoint (format 1): field 'glued' has " + std::to_string(glued.size()) +
                    " values, not a list of (x, y, z, radius)");
  std::vector<double>& c0 = d.f64["glued.c0"];
  std::vector<double>& radius = d.f64["glued.radius"];
  for (std::size_t k = 0; k < glued.size(); k += 4) {
    c0.insert(c0.end(), {glued[k], glued[k + 1], glued[k + 2]});
    radius.push_back(glued[k + 3]);
  }
  d.sections["glued"] = 1;

  // profile.<field> (Couette runs) -> profiles.<field>.
  bool profiles = false;
  const auto rename = [&](auto& from, auto& to) {
    for (auto it = from.begin(); it != from.end();)
      if (it->first.starts_with("profile.")) {
        to["profiles." + it->first.substr(8)] = std::move(it->second);
        it = from.erase(it);
        profiles = true;
      } else {
        ++it;
      }
  };
  rename(v1.f64, d.f64);
  rename(v1.i64, d.i64);
  if (profiles) {
    const auto samples = d.i64.find("profiles.samples");
    for (const char* axis : {"y", "r"}) {
      const std::string p = std::string("profiles.") + axis + ".";
      const auto nu = d.f64.find(p + "nu");
      if (!d.f64.count(p + "inside") && nu != d.f64.end() && samples != d.i64.end() && !samples->second.empty())
        d.f64[p + "inside"].assign(nu->second.size(), static_cast<double>(samples->second[0]));
    }
    d.sections["profiles"] = 1;
  }

  // Whatever else it holds is kept under its name.
  d.f64.merge(v1.f64);
  d.i64.merge(v1.i64);
  d.u64.merge(v1.u64);
  d.strings = std::move(v1.strings);
  return d;
}

}  // namespace

void store_engine_state(const EngineState& s, CheckpointData& d) { store_state(s, s.particles, d); }

void store_engine_state(const Simulation& sim, CheckpointData& d) {
  store_state(sim.state_except_particles(), sim.particles(), d);
}

EngineState load_engine_state(const CheckpointData& d) {
  if (d.format_version != checkpoint_format_version) return load_engine_state(checkpoint_in_sections(d));
  EngineState s;
  s.particles = particles_section().read(d);
  engine_section().read(d, s);
  observers_section().read(d, s);
  totals_section().read(d, s.totals);
  controller_section().read(d, s.controller);
  s.glued = glued_section().read(d);
  return s;
}

CheckpointData checkpoint_in_sections(CheckpointData data) {
  if (data.format_version == checkpoint_format_version) return data;
  if (data.format_version == 1) return from_format_1(std::move(data));
  throw FileError("checkpoint format version " + std::to_string(data.format_version) +
                  " is not one this program reads (1 to " + std::to_string(checkpoint_format_version) + ")");
}

std::vector<const SectionDeclaration*> engine_state_sections() {
  return {&particles_section(), &engine_section(),  &observers_section(),
          &totals_section(),    &controller_section(), &glued_section()};
}

}  // namespace shearcell

#include "engine/simulation/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <sstream>
#include <string_view>

#include "core/error.hpp"
#include "core/machine_memory.hpp"
#include "core/numerical_range.hpp"
#include "engine/init/glued_placement.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/simulation/boundary_couette.hpp"
#include "engine/simulation/boundary_periodic.hpp"
#include "engine/simulation/contact_ledger.hpp"
#include "engine/simulation/event_loop.hpp"
#include "engine/simulation/neighbours_cells.hpp"
#include "engine/simulation/neighbours_shells.hpp"
#include "engine/simulation/memory_estimate.hpp"

namespace shearcell {

namespace {

// The Couette engine for the bottom wall's mode, with or without glued particles (docs/architecture.md, Chosen once).
template <class Bottom, bool Glued>
std::unique_ptr<EngineBase> make_couette(const Scene& scene, EngineState state) {
  using Cell = CouetteCell<Bottom, Glued>;
  if (engine_uses_shells(scene))
    return std::make_unique<EventLoop<Cell, NeighbourShells<Cell>, WaltonContacts>>(scene, std::move(state));
  return std::make_unique<EventLoop<Cell, CellLists<Cell>, WaltonContacts>>(scene, std::move(state));
}
template <class Bottom>
std::unique_ptr<EngineBase> make_couette(const Scene& scene, EngineState state) {
  if (!state.glued.empty()) return make_couette<Bottom, true>(scene, std::move(state));
  return make_couette<Bottom, false>(scene, std::move(state));
}

}  // namespace

namespace {
NeighbourScheme initial_neighbours() {
  const char* env = std::getenv("SHEARCELL_NEIGHBOURS");
  if (!env || !*env) return NeighbourScheme::automatic;
  if (std::string_view(env) == "cells") return NeighbourScheme::cells;
  if (std::string_view(env) == "shells") return NeighbourScheme::shells;
  throw InputError(std::string("SHEARCELL_NEIGHBOURS = '") + env + "': must be cells or shells");
}
NeighbourScheme& neighbours_override() {
  static NeighbourScheme choice = initial_neighbours();
  return choice;
}
}  // namespace

void set_neighbour_scheme(NeighbourScheme choice) { neighbours_override() = choice; }

bool engine_uses_shells(const Scene& scene) {
  const NeighbourScheme asked = neighbours_override();
  if (asked == NeighbourScheme::cells) return false;
  if (scene.geometry == Geometry::periodic) return neighbour_shell_width(scene) > 0.0;
  // Where a root search needs the flight window in a cell (an oscillating bottom, glued
  // particles) the shells keep that cell's crossings as events and rebuild on top of them; they
  // ran at 0.83-0.99 x the cell lists there (docs/journal/performance-rounds.md §14.1), so only when asked.
  const bool window = scene.bottom_mode == BottomMode::oscillating || scene.glued > 0;
  return !window || asked == NeighbourScheme::shells;
}

namespace {

// A state from elsewhere (init.from, a checkpoint with a valid checksum) may hold speeds no
// configuration allows: the engine's squares of them would overflow (docs/reliability.md, "Numerical range").
void check_speeds(const std::vector<Particle>& particles) {
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const Particle& p = particles[i];
    const double speed =
        std::max(std::hypot(p.v.x(), p.v.y(), p.v.z()), p.radius * std::hypot(p.w.x(), p.w.y(), p.w.z()));
    if (!(speed <= numerical_range::max_speed)) {
      std::ostringstream msg;
      msg.precision(3);
      msg << "state: particle " << i << " moves at " << speed
          << " <d>/s (its velocity, or its spin times its radius), more than the 1e+100 <d>/s the engine's "
             "arithmetic holds (docs/reliability.md, Numerical range)";
      throw StateError(msg.str());
    }
  }
}

std::unique_ptr<EngineBase> make_engine(const Scene& scene, EngineState state) {
  check_speeds(state.particles);
  const bool smooth = scene.particle_law.elastic_smooth();
  if (scene.geometry == Geometry::periodic) {
    using Box = PeriodicBox;
    if (engine_uses_shells(scene)) {
      if (smooth) return std::make_unique<EventLoop<Box, NeighbourShells<Box>, ElasticContacts>>(scene, std::move(state));
      return std::make_unique<EventLoop<Box, NeighbourShells<Box>, WaltonContacts>>(scene, std::move(state));
    }
    if (smooth) return std::make_unique<EventLoop<Box, CellLists<Box>, ElasticContacts>>(scene, std::move(state));
    return std::make_unique<EventLoop<Box, CellLists<Box>, WaltonContacts>>(scene, std::move(state));
  }
  if (static_cast<int>(state.glued.size()) != scene.glued)
    throw InputError("top.glued = " + std::to_string(scene.glued) + ": the state to continue holds " +
                     std::to_string(state.glued.size()) + " glued particles");
  // Glued spheres are drawn with the free particles' diameters; the engine's glued-contact search
  // assumes none larger (a damaged checkpoint with a valid checksum held a radius of 7e307, which
  // made the contact predictions NaN).
  for (std::size_t g = 0; g < state.glued.size(); ++g) {
    const double a = state.glued[g].radius;
    if (!(a > 0.0 && a <= 0.5 * scene.d_max)) {
      std::ostringstream m;
      m.precision(17);
      m << "state: glued particle " << g << " has radius " << a << ", not in (0, particles.d_max/2 = "
        << 0.5 * scene.d_max << "]";
      throw StateError(m.str());
    }
  }
  // One line per bottom mode: a new mode is a wall class (physics/) and a line here.
  switch (scene.bottom_mode) {
    case BottomMode::fixed: return make_couette<FixedBottomWall>(scene, std::move(state));
    case BottomMode::oscillating: return make_couette<OscillatingBottomWall>(scene, std::move(state));
    case BottomMode::stress: return make_couette<StressBottomWall>(scene, std::move(state));
  }
  throw InputError("bottom.mode: unknown mode " + std::to_string(static_cast<int>(scene.bottom_mode)));
}

}  // namespace

Simulation::Simulation(const Config& config) : config_(config) {
  // What the scene's derived quantities and size allow, before anything is drawn or packed.
  check_memory(config);
  Rng rng(config.run.seed);
  const std::vector<double> d = draw_diameters(config, rng);
  scene_ = make_scene(config, d);
  check_scene(config, scene_);
  check_packing_reach(scene_, solid_volume(d), volume_source(config));
  EngineState state;
  state.time = config.run.start_time;
  // The glued particles are drawn after the free particles; the packing keeps clear of them
  // where they are at the start time.
  auto draw_glued = [&](Rng& r) {
    std::vector<Obstacle> obstacles;
    if (scene_.geometry != Geometry::couette || scene_.glued == 0) return obstacles;
    state.glued = place_glued_particles(config, scene_, r);
    for (const GluedParticle& g : state.glued)
      obstacles.push_back({GluedPath{scene_.top_omega}.centre(g.c0, state.time), g.radius});
    return obstacles;
  };
  try {
    state.particles = initial_particles(scene_, d, config.particles.temperature, rng, draw_glued);
    for (Particle& p : state.particles) p.t = state.time;
    state.totals.measure_from = state.time;
    state.controller.origin = state.time;
    state.rng_state = rng.state();
    engine_ = make_engine(scene_, std::move(state));
  } catch (const std::bad_alloc&) {
    // Beyond what check_memory's estimate foresaw (a limit it cannot see).
    const MemoryEstimate m = estimate_memory(config, scene_);
    throw InputError("particles.n = " + std::to_string(config.particles.n) + ": out of memory while packing and "
                     "building the run (estimated " + format_bytes(m.bytes) + "; " + memory_limit().what + ")");
  }
}

Simulation::Simulation(const Config& config, EngineState state) : config_(config) {
  std::vector<double> d;
  d.reserve(state.particles.size());
  for (const Particle& p : state.particles) d.push_back(2.0 * p.radius);
  scene_ = make_scene(config, d);
  check_scene(config, scene_);
  check_bottom_room(scene_, solid_volume(d), volume_source(config));
  engine_ = make_engine(scene_, std::move(state));
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::add_observer(Observer* observer) { engine_->add_observer(observer); }

StopReason Simulation::run_until(double t_end, const std::atomic<bool>* stop) {
  return engine_->run_until(t_end, stop);
}
void Simulation::run_events(std::uint64_t count) { engine_->run_events(count); }
void Simulation::release_rebuildable() { engine_->release_rebuildable(); }

double Simulation::time() const { return engine_->time; }
std::span<const Particle> Simulation::particles() const { return engine_->particles; }
const Totals& Simulation::totals() const { return engine_->totals; }

EngineState Simulation::state() const {
  EngineState s = state_except_particles();
  s.particles = engine_->particles;
  return s;
}

const std::vector<GluedParticle>& Simulation::glued() const { return engine_->glued; }
const ControllerState& Simulation::controller() const { return engine_->controller; }
std::uint64_t Simulation::shell_rebuilds() const { return engine_->shell_rebuilds(); }

EngineState Simulation::state_except_particles() const {
  EngineState s;
  s.time = engine_->time;
  s.totals = engine_->totals;
  s.totals.ke_integral = engine_->ke_integral();
  s.kinetic = engine_->kinetic_state();
  s.next_sample = engine_->next_sample;
  s.rng_state = engine_->rng_state;
  s.glued = engine_->glued;
  s.controller = engine_->controller;
  return s;
}

std::vector<Particle> Simulation::streamed_particles() const {
  std::vector<Particle> copy = engine_->particles;
  for (Particle& p : copy) p.stream_to(engine_->time);
  return copy;
}

void Simulation::reset_pressure_measurement() { engine_->reset_measurement(); }

double Simulation::compressibility() const {
  const double k = engine_->ke_integral();
  return k > 0.0 ? 1.0 + engine_->totals.virial / (2.0 * k) : std::numeric_limits<double>::quiet_NaN();
}

double Simulation::pressure() const {
  const double elapsed = engine_->time - engine_->totals.measure_from;
  const double volume = scene_.geometry == Geometry::periodic ? scene_.box.prod()
                                                              : scene_.annulus_area() * scene_.height;
  if (!(elapsed > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  // P V = (2/3) <KE> + (1/3) sum (r1 - r2) . J1 / elapsed
  return (2.0 / 3.0 * engine_->ke_integral() + engine_->totals.virial / 3.0) / (elapsed * volume);
}

double translational_energy(std::span<const Particle> ps) {
  double e = 0.0;
  for (const Particle& p : ps) e += 0.5 * p.mass * p.v.squaredNorm();
  return e;
}
double rotational_energy(std::span<const Particle> ps) {
  double e = 0.0;
  for (const Particle& p : ps) e += 0.5 * p.inertia * p.w.squaredNorm();
  return e;
}
double angular_momentum_y(std::span<const Particle> ps) {
  double l = 0.0;
  for (const Particle& p : ps) l += p.mass * (p.r.z() * p.v.x() - p.r.x() * p.v.z()) + p.inertia * p.w.y();
  return l;
}
double angular_momentum_y(const SampleView& ps) {
  double l = 0.0;
  const std::span<const Particle> stored = ps.stored();
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const Particle& p = stored[i];
    const Vec3 r = ps.position(i);
    l += p.mass * (r.z() * p.v.x() - r.x() * p.v.z()) + p.inertia * p.w.y();
  }
  return l;
}

}  // namespace shearcell

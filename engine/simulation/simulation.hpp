#pragma once
// The event-driven engine behind one facade. The scene-specific loop (periodic or Couette, smooth
// elastic or rough inelastic) is chosen once, when the simulation is built (docs/architecture.md, Chosen once).
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "engine/observers/observer.hpp"
#include "physics/particle.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"
#include "engine/simulation/totals.hpp"
#include "physics/glued_particles.hpp"
#include "physics/stress_wall.hpp"

namespace shearcell {

// The engine's neighbour finding (docs/event-loop.md, "Neighbour finding"; measured:
// docs/journal/performance-rounds.md §8.2, §14): neighbour shells in a periodic box with room
// for them and in a Couette cell with a fixed or stress-controlled bottom and no glued
// particles; the cell lists otherwise. Both give the same trajectory bit for bit
// (tests/test_neighbour_shells.cpp); only the counts of non-collision events differ (the
// periodic shells' wraps are their only cell crossings; the Couette cell's shells have none
// unless a root search needs the flight window in a cell, an oscillating bottom or glued
// particles, where the crossings are the cell engine's).
bool engine_uses_shells(const Scene& scene);
// Overrides the choice for the simulations built afterwards in this process (tests and
// benchmarks compare the two; also SHEARCELL_NEIGHBOURS=cells|shells in the environment; "shells"
// also under an oscillating bottom or with glued particles; a periodic box too small for shells
// keeps the cell lists).
enum class NeighbourScheme { automatic, cells, shells };
void set_neighbour_scheme(NeighbourScheme choice);

// Everything needed to continue a run exactly (docs/checkpoints.md), apart from the configuration.
struct EngineState {
  double time = 0.0;
  std::vector<Particle> particles;
  Totals totals;
  std::vector<std::int64_t> next_sample;  // per observer, index k of its next sample t = k dt
  std::array<std::uint64_t, 4> rng_state{};
  // The top wall's glued particles (index = the `partner` of glued events and contacts); their
  // number must equal the configuration's top.glued.
  std::vector<GluedParticle> glued;
  // The stress-controlled bottom wall (bottom.mode = stress); a state with controller.steps = 0
  // starts controlling at its own time.
  ControllerState controller;
  // The engine's running translational kinetic-energy integral, so that a resumed run continues
  // it bit for bit: {integral accumulated up to `since`, the current level, since}. NaN (a state
  // made from scratch, or an older checkpoint) = recompute the level from the particles and take
  // totals.ke_integral as the integral up to `time`.
  std::array<double, 3> kinetic{std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::quiet_NaN()};
};

enum class StopReason { reached_end, stop_requested };

class EngineBase;

class Simulation {
 public:
  // A new run: draws the initial state from the configuration's seed.
  explicit Simulation(const Config& config);
  // Continue from a saved state.
  Simulation(const Config& config, EngineState state);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // Observers are not owned and must outlive the run. They never change the trajectory.
  void add_observer(Observer* observer);

  // Execute events up to simulated time t_end (events at t <= t_end), or until *stop becomes
  // true (checked between events). Returns why it returned.
  StopReason run_until(double t_end, const std::atomic<bool>* stop = nullptr);
  // Execute exactly `count` more events (tests and benchmarks).
  void run_events(std::uint64_t count);
  // EngineBase::release_rebuildable: before a checkpoint is assembled (peak memory at large N).
  void release_rebuildable();

  double time() const;
  const Config& config() const { return config_; }
  const Scene& scene() const { return scene_; }
  std::span<const Particle> particles() const;
  const Totals& totals() const;
  EngineState state() const;
  // state() without its particles (an empty particles list): with particles(), what a checkpoint
  // stores, without a copy of the particle array.
  EngineState state_except_particles() const;
  const std::vector<GluedParticle>& glued() const;
  const ControllerState& controller() const;
  // Shell exits so far (0 with the cell lists; EngineBase::shell_rebuilds).
  std::uint64_t shell_rebuilds() const;
  // Particles streamed to the current time (copies).
  std::vector<Particle> streamed_particles() const;

  // Restart the pressure measurement (periodic scenes) from the current time.
  void reset_pressure_measurement();
  // Compressibility Z = P/(n kT) from the collision virial since the last reset, and P.
  double compressibility() const;
  double pressure() const;

 private:
  Config config_;
  Scene scene_;
  std::unique_ptr<EngineBase> engine_;
};

// Kinetic energies of a set of particles.
double translational_energy(std::span<const Particle> particles);
double rotational_energy(std::span<const Particle> particles);
// Total y angular momentum about the cell axis, orbital + spin.
double angular_momentum_y(std::span<const Particle> particles);
// The same of the particles streamed to the view's time, bit for bit, without copying them.
double angular_momentum_y(const SampleView& particles);

}  // namespace shearcell

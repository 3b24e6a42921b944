#pragma once
// The state every engine variant shares, and the interface the Simulation facade drives.
#include <atomic>
#include <limits>
#include <vector>

#include "engine/observers/observer.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

class EngineBase {
 public:
  // The state to continue from (its particles and lists are moved out; the rest is left).
  explicit EngineBase(EngineState& s)
      : time(s.time), particles(std::move(s.particles)), totals(s.totals), next_sample(std::move(s.next_sample)),
        rng_state(s.rng_state), glued(std::move(s.glued)), controller(s.controller) {}
  virtual ~EngineBase() = default;
  virtual StopReason run_until(double t_end, const std::atomic<bool>* stop) = 0;
  virtual void run_events(std::uint64_t count) = 0;
  // Translational kinetic-energy integral since totals.measure_from, up to `time`.
  virtual double ke_integral() const = 0;
  // The running integral's state, EngineState::kinetic.
  virtual std::array<double, 3> kinetic_state() const = 0;
  virtual void reset_measurement() = 0;
  // Frees what the engine can rebuild from the particles alone (the engine's neighbour
  // shells), until the next run call rebuilds it: a checkpoint's buffers then take its place in
  // memory. Changes no trajectory (the shells never do).
  virtual void release_rebuildable() {}
  // Shell exits handled since the engine was built (0 with the cell lists): a diagnostic, not
  // part of the state (a resumed run builds its shells afresh and exits them at other times).
  virtual std::uint64_t shell_rebuilds() const { return 0; }

  void add_observer(Observer* o);

  double time = 0.0;
  std::vector<Particle> particles;
  Totals totals;
  std::vector<Observer*> observers;
  std::vector<std::int64_t> next_sample;  // per observer
  std::array<std::vector<Observer*>, 4> wall_observers;
  std::array<std::uint64_t, 4> rng_state{};
  std::vector<GluedParticle> glued;  // on the top wall (never change)
  ControllerState controller;        // stress-controlled bottom wall

 protected:
  // Earliest pending sample time, or +inf.
  double next_sample_time() const { return next_sample_time_; }
  void fire_samples(double t);
  void refresh_next_sample_time();
  double next_sample_time_ = std::numeric_limits<double>::infinity();
};

}  // namespace shearcell

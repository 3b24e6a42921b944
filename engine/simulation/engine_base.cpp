// The engine's observers and their sampling instants (engine_base.hpp): in a file of their own,
// apart from the event loops' instantiations in simulation.cpp, whose code layout the loop's rate
// is sensitive to (docs/journal/restructure-2026-12.md).
#include "engine/simulation/engine_base.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/observers/observer.hpp"

namespace shearcell {

void EngineBase::add_observer(Observer* o) {
  observers.push_back(o);
  if (next_sample.size() < observers.size()) {
    const double dt = o->sample_interval();
    // The first sample is the first multiple of dt at or after the current time: a run's first
    // rows are its initial state (t_start on the grid; a resumed run has its next sample from
    // the checkpoint instead). k dt is computed as fire_samples compares it.
    std::int64_t k = dt > 0.0 ? static_cast<std::int64_t>(std::floor(time / dt)) : 0;
    if (dt > 0.0 && static_cast<double>(k) * dt < time) ++k;
    next_sample.push_back(k);
  }
  for (int w = 0; w < 4; ++w)
    if (o->wants_wall(static_cast<WallId>(w))) wall_observers[w].push_back(o);
  refresh_next_sample_time();
}

void EngineBase::refresh_next_sample_time() {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < observers.size(); ++k) {
    const double dt = observers[k]->sample_interval();
    if (dt > 0.0) t = std::min(t, static_cast<double>(next_sample[k]) * dt);
  }
  next_sample_time_ = t;
}

void EngineBase::fire_samples(double t) {
  // The stored states and t: each observer streams what it reads, no copy of the particles.
  const SampleView view(t, particles);
  for (std::size_t k = 0; k < observers.size(); ++k) {
    const double dt = observers[k]->sample_interval();
    if (!(dt > 0.0) || static_cast<double>(next_sample[k]) * dt != t) continue;
    observers[k]->sample(t, view);
    ++next_sample[k];
  }
  refresh_next_sample_time();
}

}  // namespace shearcell

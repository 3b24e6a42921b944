#pragma once
// The event loop, made of three parts chosen once per scene (docs/architecture.md):
//   Boundary    what encloses the particles: PeriodicBox (boundary_periodic.hpp) or
//               CouetteCell<Bottom, Glued> (boundary_couette.hpp): the surfaces' predictions and
//               collisions, and a controlled wall's global events;
//   Neighbours  how a particle's possible partners are found: CellLists (neighbours_cells.hpp) or
//               NeighbourShells (neighbours_shells.hpp): their grids, cell and shell events;
//   Contacts    the contact ledger (contact_ledger.hpp): the collision rule of the scene's law and
//               everything a collision books, with the collapse guards.
// One event per particle in a calendar queue (calendar_queue.hpp). Predictions are canonical
// functions of the stored states (a pair is predicted from both particles streamed to the later of
// their local times, lower id first) and events are totally ordered (event.hpp), so a run executes
// the same events whether it is observed, checkpointed or resumed. Observers are fired between
// events (EngineBase::fire_samples) and at wall contacts; they never change the state.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/scheduler/calendar_queue.hpp"
#include "engine/scheduler/cell_search.hpp"
#include "engine/simulation/engine_base.hpp"
#include "engine/simulation/engine_errors.hpp"

namespace shearcell {

template <class Boundary, class Neighbours, class Contacts>
class EventLoop final : public EngineBase {
 public:
  EventLoop(const Scene& scene, EngineState state)
      : EngineBase(state), scene_(scene), boundary_(build_boundary(scene_, *this)),
        neighbours_(scene_, boundary_, particles, time), contacts_(scene_, particles.size(), time, totals.events) {
    queue_.reset(particles.size());
    if (neighbours_.looks_ahead()) queue_.set_lead(Neighbours::kLead);
    for (std::size_t i = 0; i < particles.size(); ++i) predict(static_cast<std::int32_t>(i));
    if (std::isnan(state.kinetic[1])) {
      contacts_.set_kinetic(ke_trans(), time);
    } else {
      // Continue the integral exactly where the checkpointed run was: a level recomputed from the
      // particles differs from the carried one in the last bits.
      totals.ke_integral = state.kinetic[0];
      contacts_.set_kinetic(state.kinetic[1], state.kinetic[2]);
    }
  }

  // `stop` is looked at every 256 steps of any kind (events, samples, controller steps): a run
  // whose observers sample far more often than events happen still stops when asked. Returning
  // between two steps changes nothing the next call does.
  StopReason run_until(double t_end, const std::atomic<bool>* stop) override {
    neighbours_.rebuild_if_released(*this);
    std::uint64_t n = 0;
    const auto asked = [&] { return stop && (++n & 255) == 0 && stop->load(std::memory_order_relaxed); };
    while (true) {
      const Event& e = queue_.top();
      const double tg = next_sample_time();
      if constexpr (Boundary::controlled) {
        const double tc = boundary_.next_step_time(controller);
        if (tc <= e.t && tc <= tg && tc <= t_end) {
          boundary_.controller_step(*this);
          if (asked()) return StopReason::stop_requested;
          continue;
        }
      }
      if (e.t <= tg && e.t <= t_end) {
        process(e);
        if (asked()) return StopReason::stop_requested;
        continue;
      }
      if (tg <= t_end) {
        time = std::max(time, tg);
        fire_samples(tg);
        if (asked()) return StopReason::stop_requested;
        continue;
      }
      time = std::max(time, t_end);
      return StopReason::reached_end;
    }
  }

  void run_events(std::uint64_t count) override {
    neighbours_.rebuild_if_released(*this);
    for (std::uint64_t k = 0; k < count;) {
      const Event& e = queue_.top();
      const double tg = next_sample_time();
      if constexpr (Boundary::controlled) {
        const double tc = boundary_.next_step_time(controller);
        if (tc <= e.t && tc <= tg) {
          boundary_.controller_step(*this);
          continue;
        }
      }
      if (e.kind == EventKind::none) return;
      if (tg < e.t) {
        time = std::max(time, tg);
        fire_samples(tg);
        continue;
      }
      process(e);
      ++k;
    }
  }

  double ke_integral() const override { return contacts_.ke_integral(totals, time); }
  std::array<double, 3> kinetic_state() const override { return contacts_.kinetic_state(totals); }
  void release_rebuildable() override { neighbours_.release(); }
  std::uint64_t shell_rebuilds() const override { return neighbours_.rebuilds(); }
  void reset_measurement() override {
    totals.virial = 0.0;
    totals.ke_integral = 0.0;
    totals.measure_from = time;
    contacts_.set_kinetic(ke_trans(), time);
  }

  // ---- what the parts use -----------------------------------------------------------------

  // The next event of particle i, from the stored states only (and, for the stress-controlled
  // wall, the current controller interval; for glued particles, the time slab of `time`: see
  // glued_particles.hpp).
  void predict(std::int32_t i) { neighbours_.predict(*this, i); }

  // A prediction found no event for particle i. A particle moving faster than 1e-100 <d>/s always
  // has one (a cell crossing, a wrap, a shell exit, a wall of the closed cell), unless its
  // predictions were not numbers (a contact time of NaN loses every comparison, so it is never
  // chosen) -- except under a controlled bottom, whose contacts are bounded by the controller
  // interval: a particle falling straight down towards it may have none until the next step.
  __attribute__((cold, noinline)) void no_event_found(std::int32_t i) const {
    if constexpr (!Boundary::controlled) {
      const Particle& p = particles[static_cast<std::size_t>(i)];
      if (!(p.v.squaredNorm() <= 1e-200)) engine_errors::no_event(i, p, time, totals.events, scene_);
    }
  }

  const Scene& scene() const { return scene_; }
  Boundary& boundary() { return boundary_; }
  const Boundary& boundary() const { return boundary_; }
  Neighbours& neighbours() { return neighbours_; }
  const Neighbours& neighbours() const { return neighbours_; }
  Contacts& contacts() { return contacts_; }
  CalendarQueue& queue() { return queue_; }
  const CalendarQueue& queue() const { return queue_; }

 private:
  static Boundary build_boundary(const Scene& scene, EngineBase& base) {
    if constexpr (Boundary::periodic) return Boundary(scene, base.particles.size());
    else return Boundary(scene, base.controller, base.time, base.glued);
  }

  double ke_trans() const {
    double e = 0.0;
    for (const Particle& p : particles) e += 0.5 * p.mass * p.v.squaredNorm();
    return e;
  }

  void process(const Event& ev) {
    const Event e = ev;  // the queue slot is overwritten below
    boundary_.executing(e.kind);
    neighbours_.before_event(*this, e);
    // A stale prediction is a queue artefact (a resumed run has none of the old ones), so it is
    // not counted among the events: the count is part of the reproducible trajectory.
    if (e.kind == EventKind::pair && particles[e.partner].counter != e.partner_counter) {
      ++totals.stale_events;
      time = std::max(time, e.t);
      predict(e.owner);
      return;
    }
    // Likewise a shell exit: a resumed run builds its shells afresh, and a new neighbour list
    // changes no state.
    if constexpr (Neighbours::shells) {
      if (e.kind == EventKind::shell) {
        time = std::max(time, e.t);
        neighbours_.rebuild(*this, e.owner, e.t);
        predict(e.owner);
        return;
      }
    }
    ++totals.events;
    contacts_.guard_rate(e, totals);
    switch (e.kind) {
      case EventKind::pair:
        collide_pair(e.lo(), e.hi(), e.t);
        return;
      case EventKind::wall:
        if constexpr (!Boundary::periodic) boundary_.collide_wall(*this, e.owner, static_cast<WallId>(e.partner), e.t);
        return;
      case EventKind::glued:
        if constexpr (!Boundary::periodic) boundary_.collide_glued(*this, e.owner, e.partner, e.t);
        return;
      case EventKind::cell:
        neighbours_.cross(*this, e.owner, e.partner, e.t);
        return;
      case EventKind::horizon:
        time = std::max(time, e.t);
        predict(e.owner);
        return;
      case EventKind::shell:  // handled above
      case EventKind::none:
        return;
    }
  }

  void collide_pair(std::int32_t i, std::int32_t j, double t) {
    Particle& a = particles[i];
    Particle& b = particles[j];
    time = std::max(time, t);
    const double ke_before = contacts_.pair_begin(i, j, a, b, t, totals);
    a.stream_to(t);
    b.stream_to(t);
    Vec3 dr = a.r - b.r;
    boundary_.nearest_image(dr);
    const Vec3 n = dr.normalized();
    const Vec3 j1 = contacts_.pair(i, j, a, b, n, t, ke_before, totals);
    totals.virial += dr.dot(j1);
    a.t_collision = b.t_collision = t;
    ++a.counter;
    ++b.counter;
    ++totals.pair_collisions;
    predict(i);
    predict(j);
  }

  Scene scene_;
  Boundary boundary_;
  Neighbours neighbours_;
  CalendarQueue queue_;
  Contacts contacts_;
};

}  // namespace shearcell

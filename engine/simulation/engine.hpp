#pragma once
// The event loop, specialised at compile time for the scene (STYLE 4): Periodic selects the
// periodic cuboid without walls (minimum-image pairs) or the Couette cell with its walls;
// Smooth selects the lean elastic smooth-sphere pair rule; Bottom is the bottom wall's motion
// (FixedBottomWall, OscillatingBottomWall, StressBottomWall); Glued adds the top wall's glued
// particles. One event per particle in a calendar queue (calendar_queue.hpp); predictions are
// canonical functions of the stored states (SPEC §7): a pair is predicted from both particles
// streamed to the later of their local times, lower id first. The stress-controlled wall adds
// one global event, the controller step at t0 + k dtau, executed before any particle event at
// the same time.
// docs/walls.md explains the walls, the glued particles and the collapse guard.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

#include "engine/collision/collision_rule.hpp"
#include "engine/core/error.hpp"
#include "engine/core/numerical_range.hpp"
#include "engine/core/prefetch.hpp"
#include "engine/dynamics/free_flight.hpp"
#include "engine/dynamics/pair_scan.hpp"
#include "engine/scheduler/cell_grid.hpp"
#include "engine/scheduler/cell_members.hpp"
#include "engine/scheduler/calendar_queue.hpp"
#include "engine/scheduler/neighbour_lists.hpp"
#include "engine/simulation/engine_base.hpp"
#include "engine/simulation/engine_errors.hpp"
#include "engine/walls/cylinder_wall.hpp"
#include "engine/walls/glued_particles.hpp"
#include "engine/walls/oscillating_wall.hpp"
#include "engine/walls/plane_wall.hpp"
#include "engine/walls/stress_wall.hpp"

namespace shearcell {

// The neighbour shells' radius where the grid has room for it, and so always in the Couette cell
// (its grid has no images): a quarter of the largest diameter (neighbour distance 1.5 d_max,
// Smallenburg 2022's alpha = 0.5; docs/performance.md §8 measures 0.1 to 0.35, §14 0.2 to 0.35
// in the Couette cell) in a box whose particles fit the caches, 0.3 d_max in a large one
// (`large`, as large_box() below says), where a shell rebuild's many pages cost more than the
// longer lists' candidates (docs/performance.md §11: N = 10^6 and 32000 1.06-1.2x, N = 2048 0.99
// with 0.3).
inline double couette_shell_width(const Scene& scene, bool large = false) { return (large ? 0.3 : 0.25) * scene.d_max; }
// In the periodic box: that, smaller where the box is too small for three grid cells of
// d_max + 2 w per side; 0 when it would be below 1e-3 d_max (the engine then uses the cell lists;
// whether it is 0 does not depend on `large`).
inline double neighbour_shell_width(const Scene& scene, bool large = false) {
  const double side = std::min(std::min(scene.box[0], scene.box[1]), scene.box[2]);
  const double room = 0.5 * (side / 3.0 - scene.d_max) * (1.0 - 1e-9);
  const double w = std::min(couette_shell_width(scene, large), room);
  return w >= 1e-3 * scene.d_max ? w : 0.0;
}
// A box whose particle array exceeds what the caches hold (N > 8192): the engine prefetches and
// looks ahead through the queue there.
inline bool large_box(std::size_t particles) { return particles * sizeof(Particle) > (std::size_t{1} << 20); }

// Limits of the inelastic-collapse guard (docs/walls.md).
namespace collapse {
// A particle whose successive collisions come ever closer in time this many times in a row.
inline constexpr std::uint32_t max_streak = 100000;
// More than rate_events events within rate_window seconds of simulated time.
inline constexpr std::uint64_t rate_events = std::uint64_t{1} << 20;
inline constexpr double rate_window = 1e-9;
}  // namespace collapse

template <bool Periodic, bool Smooth, class Bottom = FixedBottomWall, bool Glued = false, bool Shells = false>
class Engine final : public EngineBase {
  static constexpr bool kStress = std::is_same_v<Bottom, StressBottomWall>;
  static constexpr bool kOscillating = std::is_same_v<Bottom, OscillatingBottomWall>;
  // Predictions that search a root need the particle's flight window in its cell.
  static constexpr bool kWindow = kOscillating || Glued;
  static_assert(!Periodic || (std::is_same_v<Bottom, FixedBottomWall> && !Glued),
                "a periodic scene has no walls");
  // With neighbour shells in the Couette cell, a root search's flight window is still that of a
  // grid cell of d_max (window_, the cell engine's grid): a shell's would depend on when the shell
  // was built, which a resumed run does not reproduce. The particles cross window_'s cells as
  // they cross the cell engine's, with no members to move.
  static constexpr bool kWindowCells = Shells && !Periodic && kWindow;

 public:
  Engine(const Scene& scene, EngineState state) : scene_(scene) {
    time = state.time;
    particles = std::move(state.particles);
    totals = state.totals;
    next_sample = std::move(state.next_sample);
    rng_state = state.rng_state;
    glued = std::move(state.glued);
    controller = state.controller;
    box_ = scene.box;
    half_box_ = 0.5 * box_;
    gather_ = large_box(particles.size());
    if constexpr (Shells && Periodic) {
      shell_ = shell_width(scene, gather_);
      grid_ = CellGrid(Vec3::Zero(), box_, scene.d_max + 2.0 * shell_, {true, true, true});
      // The upper faces where the cell engine's grid has them (dims * (box / dims), not always
      // box itself): the wraps, and with them the trajectory, are the cell engine's bit for bit.
      const CellGrid cells(Vec3::Zero(), box_, scene.d_max, {true, true, true});
      for (int a = 0; a < 3; ++a) face_[a] = cells.upper(a, cells.dim(a) - 1);
    } else if constexpr (Periodic) {
      grid_ = CellGrid(Vec3::Zero(), box_, scene.d_max, {true, true, true});
    } else {
      const double margin = scene.d_max;
      // Room below the rest position for the lowest wall position: the oscillation's trough, or
      // for the stress-controlled wall an expansion to twice the cell height.
      const double depth = kStress ? scene.height : scene.amplitude;
      const double y_lo = -depth - margin;
      // With neighbour shells the grid holds the shells' centres, in cells of d_max + 2 w.
      const Vec3 lo(-scene.r_outer - margin, y_lo, -scene.r_outer - margin);
      const Vec3 hi(scene.r_outer + margin, scene.y_top + margin, scene.r_outer + margin);
      if constexpr (Shells) shell_ = couette_shell_width(scene, gather_);
      if constexpr (kWindowCells) window_ = CellGrid(lo, hi, scene.d_max, {false, false, false});
      grid_ = CellGrid(lo, hi, scene.d_max + 2.0 * shell_, {false, false, false});
      top_ = TopWall{scene.y_top, scene.top_omega};
      inner_ = InnerCylinder{scene.r_inner};
      outer_ = OuterCylinder{scene.r_outer};
      if constexpr (std::is_same_v<Bottom, FixedBottomWall>) {
        bottom_ = FixedBottomWall{0.0, scene.bottom_omega};
      } else if constexpr (kOscillating) {
        bottom_ = OscillatingBottomWall{scene.amplitude, scene.angular_frequency, scene.phase,
                                        scene.bottom_omega, scene.root_tolerance};
      } else {
        if (controller.steps == 0) controller.origin = time;
        rule_ = StressRule{scene.stress, scene.stress_band, scene.stress_vmax};
        bottom_.omega = scene.bottom_omega;
        sync_stress_wall();
      }
      if constexpr (Glued)
        glued_ = GluedSpheres(glued, scene.top_omega, scene.y_top, scene.r_inner, 0.5 * scene.d_max,
                              scene.root_tolerance);
    }
    // A state from elsewhere (init.from, a checkpoint with a valid checksum) may hold speeds no
    // configuration allows: the engine's squares of them would overflow (docs/reliability.md §5).
    for (std::size_t i = 0; i < particles.size(); ++i) {
      const Particle& p = particles[i];
      const double speed = std::max(std::hypot(p.v.x(), p.v.y(), p.v.z()),
                                    p.radius * std::hypot(p.w.x(), p.w.y(), p.w.z()));
      if (!(speed <= numerical_range::max_speed)) {
        std::ostringstream msg;
        msg.precision(3);
        msg << "state: particle " << i << " moves at " << speed
            << " <d>/s (its velocity, or its spin times its radius), more than the 1e+100 <d>/s the engine's "
               "arithmetic holds (docs/reliability.md, section 5)";
        throw FileError(msg.str());
      }
    }
    if (Periodic && particles.size() >= (std::size_t{1} << (32 - kImageBits)))
      throw InputError("particles.n = " + std::to_string(particles.size()) + ": a periodic box holds at most " +
                       std::to_string((std::size_t{1} << (32 - kImageBits)) - 1) + " particles");
    members_.reset(grid_.count(), particles.size());
    if constexpr (Shells) build_shells();
    for (std::size_t i = 0; (!Shells || kWindowCells) && i < particles.size(); ++i) {
      Particle& p = particles[i];
      const CellGrid& cells = kWindowCells ? window_ : grid_;
      if (p.cell < 0) p.cell = cells.cell_of(p.position_at(time));
      // A state from a damaged checkpoint (with a valid checksum) must not index outside the grid.
      if (static_cast<std::size_t>(p.cell) >= cells.count())
        throw FileError("state: particle " + std::to_string(i) + " is in cell " + std::to_string(p.cell) +
                        ", outside the grid of " + std::to_string(cells.count()) + " cells");
      if constexpr (!Shells) members_.insert(static_cast<std::int32_t>(i), p.cell);
    }
    if constexpr (!Smooth) {
      last_collision_.assign(particles.size(), -std::numeric_limits<double>::infinity());
      last_interval_.assign(particles.size(), std::numeric_limits<double>::infinity());
      streak_.assign(particles.size(), 0);
    }
    rate_time_ = time;
    rate_events_ = totals.events;
    queue_.reset(particles.size());
    if constexpr (Shells)
      if (gather_) queue_.set_lead(kLead);
    for (std::size_t i = 0; i < particles.size(); ++i) predict(static_cast<std::int32_t>(i));
    if (std::isnan(state.kinetic[1])) {
      ke_now_ = ke_trans();
      ke_time_ = time;
    } else {
      // Continue the integral exactly where the checkpointed run was: a level recomputed from the
      // particles differs from the carried one in the last bits.
      totals.ke_integral = state.kinetic[0];
      ke_now_ = state.kinetic[1];
      ke_time_ = state.kinetic[2];
    }
  }

  // `stop` is looked at every 256 steps of any kind (events, samples, controller steps): a run
  // whose observers sample far more often than events happen still stops when asked. Returning
  // between two steps changes nothing the next call does.
  StopReason run_until(double t_end, const std::atomic<bool>* stop) override {
    rebuild_if_released();
    std::uint64_t n = 0;
    const auto asked = [&] { return stop && (++n & 255) == 0 && stop->load(std::memory_order_relaxed); };
    while (true) {
      const Event& e = queue_.top();
      const double tg = next_sample_time();
      if constexpr (kStress) {
        const double tc = next_controller_time();
        if (tc <= e.t && tc <= tg && tc <= t_end) {
          controller_step();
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
    rebuild_if_released();
    for (std::uint64_t k = 0; k < count;) {
      const Event& e = queue_.top();
      const double tg = next_sample_time();
      if constexpr (kStress) {
        const double tc = next_controller_time();
        if (tc <= e.t && tc <= tg) {
          controller_step();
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

  double ke_integral() const override {
    // Smooth elastic: kinetic energy is constant between and across collisions.
    if constexpr (Smooth) return ke_now_ * (time - totals.measure_from);
    else return totals.ke_integral + ke_now_ * (time - ke_time_);
  }
  std::array<double, 3> kinetic_state() const override { return {totals.ke_integral, ke_now_, ke_time_}; }

  void release_rebuildable() override {
    if constexpr (Shells) {
      if (released_) return;
      released_ = true;
      lists_ = NeighbourLists{};
      members_ = CellMembers{};
      found_ = {};
    }
  }
  std::uint64_t shell_rebuilds() const override { return rebuilds_; }
  void reset_measurement() override {
    totals.virial = 0.0;
    totals.ke_integral = 0.0;
    totals.measure_from = time;
    ke_now_ = ke_trans();
    ke_time_ = time;
  }

 private:
  double ke_trans() const {
    double e = 0.0;
    for (const Particle& p : particles) e += 0.5 * p.mass * p.v.squaredNorm();
    return e;
  }

  void minimum_image(Vec3& d) const {
    for (int a = 0; a < 3; ++a) {
      if (d[a] > half_box_[a]) d[a] -= box_[a];
      else if (d[a] < -half_box_[a]) d[a] += box_[a];
    }
  }

  static void consider(Event& best, const Event& candidate) {
    if (earlier(candidate, best)) best = candidate;
  }

  // The crossing of a's current cell of `cells` (particle i), and with a flight window the stretch
  // [t_in, t_out] of its flight inside that cell (t_in from a.t, t_out from +inf).
  void predict_cell_exit(const CellGrid& cells, const Particle& a, std::int32_t i, Event& best, double& t_in,
                         double& t_out) const {
    const auto c = cells.coords(a.cell);
    for (int axis = 0; axis < 3; ++axis) {
      const double v = a.v[axis];
      if (v > 0.0) {
        const double t = a.t + (cells.upper(axis, c[axis]) - a.r[axis]) / v;
        consider(best, Event{t, EventKind::cell, i, 2 * axis + 1, 0});
        if constexpr (kWindow) {
          t_out = std::min(t_out, t);
          t_in = std::max(t_in, a.t + (cells.lower(axis, c[axis]) - a.r[axis]) / v);
        }
      } else if (v < 0.0) {
        const double t = a.t + (cells.lower(axis, c[axis]) - a.r[axis]) / v;
        consider(best, Event{t, EventKind::cell, i, 2 * axis, 0});
        if constexpr (kWindow) {
          t_out = std::min(t_out, t);
          t_in = std::max(t_in, a.t + (cells.upper(axis, c[axis]) - a.r[axis]) / v);
        }
      }
    }
  }
  // The walls' and glued spheres' earliest contact with the stored state a of particle i, whose
  // flight window is [t_in, t_out].
  // A root search that meets numbers it cannot work with stops the run naming the particle.
  void predict_surfaces(const Particle& a, std::int32_t i, double t_in, double t_out, Event& best) const {
    consider(best, Event{top_.predict(a), EventKind::wall, i, static_cast<int>(WallId::top), 0});
    if constexpr (kWindow) {
      try {
        predict_searched(a, i, t_in, t_out, best);
      } catch (const RootSearchError& e) {
        engine_errors::failed_prediction(i, a, time, totals.events, executing_, e.what(), scene_);
      }
    } else {
      consider(best, Event{bottom_.predict(a, t_in, t_out), EventKind::wall, i, static_cast<int>(WallId::bottom), 0});
    }
    consider(best, Event{inner_.predict(a), EventKind::wall, i, static_cast<int>(WallId::inner), 0});
    consider(best, Event{outer_.predict(a), EventKind::wall, i, static_cast<int>(WallId::outer), 0});
  }
  // The contacts found by root searches: an oscillating bottom, glued spheres.
  void predict_searched(const Particle& a, std::int32_t i, double t_in, double t_out, Event& best) const {
    consider(best, Event{bottom_.predict(a, t_in, t_out), EventKind::wall, i, static_cast<int>(WallId::bottom), 0});
    if constexpr (Glued) {
      const GluedPrediction g = glued_.predict(a, t_in, t_out, time);
      if (g.index >= 0) consider(best, Event{g.t, EventKind::glued, i, g.index, 0});
      consider(best, Event{g.horizon, EventKind::horizon, i, 0, 0});
    }
  }

  // The next event of particle i, from the stored states only (and, for the stress-controlled
  // wall, the current controller interval; for glued particles, the time slab of `time`: see
  // glued_particles.hpp).
  void predict(std::int32_t i) {
    if constexpr (Shells) {
      predict_in_shell(i);
      return;
    }
    const Particle& a = particles[i];
    Event best;
    best.owner = i;
    // Cell crossing; the flight inside the current cell is [t_in, t_out].
    double t_in = a.t, t_out = flight::never;
    predict_cell_exit(grid_, a, i, best, t_in, t_out);
    if constexpr (!Periodic) predict_surfaces(a, i, t_in, t_out, best);
    const auto c = grid_.coords(a.cell);
    // Pairs in the neighbouring cells. In the periodic box the image of a neighbour cell comes
    // from the cell coordinates (with >= 3 cells per axis two neighbour cells touch through one
    // image only), not from the minimum image at t_ref, which may be long before the contact.
    // The candidates are gathered from the cell lists first (gather_cells_about; then each
    // one's first cache line requested when the particles exceed the caches), then scanned by the
    // pair kernel (pair_scan.hpp: canonical contact times, the earliest under the total order). The scan
    // order does not matter: the earliest event under the strict total order is the same in any
    // order.
    const Particle* const ps = particles.data();
    const std::size_t need = static_cast<std::size_t>(27 * members_.capacity() + 16);
    if (cand_.size() < need) cand_.resize(need);
    std::uint32_t* const out = cand_.data();
    const int n_cand = gather_cells_about(c, Periodic ? kImageBits : 0, out);
    if (gather_)
      for (int k = 0; k < n_cand; ++k) __builtin_prefetch(ps + (Periodic ? out[k] >> kImageBits : out[k]));
    // The particle itself is among them (its own cell, no image): a pair at zero separation and
    // zero relative velocity is no approach, so the kernel never returns it.
    const PairHit hit = scan_pairs<Periodic>(ps, a, PairCandidates{out, n_cand, {box_[0], box_[1], box_[2]}});
    if (hit.partner >= 0) consider(best, Event{hit.t, EventKind::pair, i, hit.partner, ps[hit.partner].counter});
    if (best.kind == EventKind::none) [[unlikely]]
      check_some_event(i);
    queue_.set(i, best);
  }

  void process(const Event& ev) {
    const Event e = ev;  // the queue slot is overwritten below
    if constexpr (kWindow) executing_ = e.kind;  // for failed_prediction's message
    if constexpr (Shells) {
      // A large box: what the predictions after this event read first, requested together.
      if (gather_) {
        look_ahead();
        prefetch_shell(e.owner);
        if (e.kind == EventKind::pair) prefetch_shell(e.partner);
      }
    }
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
    if constexpr (Shells) {
      if (e.kind == EventKind::shell) {
        time = std::max(time, e.t);
        if (gather_) rebuild_shell<true>(e.owner, e.t);
        else rebuild_shell<false>(e.owner, e.t);
        predict(e.owner);
        return;
      }
    }
    ++totals.events;
    guard_rate(e);
    switch (e.kind) {
      case EventKind::pair: {
        collide(e.lo(), e.hi(), e.t);
        return;
      }
      case EventKind::wall:
        if constexpr (!Periodic) collide_wall(e.owner, static_cast<WallId>(e.partner), e.t);
        return;
      case EventKind::glued:
        if constexpr (Glued) collide_glued(e.owner, e.partner, e.t);
        return;
      case EventKind::cell:
        cross(e.owner, e.partner, e.t);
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

  void collide(std::int32_t i, std::int32_t j, double t) {
    Particle& a = particles[i];
    Particle& b = particles[j];
    time = std::max(time, t);
    guard_collision(i, t, j);
    guard_collision(j, t, i);
    const double ke_before = Smooth ? 0.0 : 0.5 * (a.mass * a.v.squaredNorm() + b.mass * b.v.squaredNorm());
    if constexpr (!Smooth) {
      totals.ke_integral += ke_now_ * (t - ke_time_);
      ke_time_ = t;
    }
    a.stream_to(t);
    b.stream_to(t);
    Vec3 dr = a.r - b.r;
    if constexpr (Periodic) minimum_image(dr);
    const Vec3 n = dr.normalized();
    Vec3 j1;
    if constexpr (Smooth) {
      j1 = collide_pair_elastic_smooth(a, b, n);
      // The velocities change by finite amounts exactly when the impulse is finite.
      if (!finite(j1.sum())) [[unlikely]]
        engine_errors::non_finite_collision(i, a, j, &b, t, totals.events, j1, scene_);
    } else {
      const bool tc = scene_.tc > 0.0 && (t - a.t_collision < scene_.tc || t - b.t_collision < scene_.tc);
      const CollisionResult r = collide_pair(a, b, n, scene_.particle_law, tc);
      j1 = r.impulse;
      const double ke_after = 0.5 * (a.mass * a.v.squaredNorm() + b.mass * b.v.squaredNorm());
      // Velocities (their squares in ke_after; the impulse is finite with them), spins and the
      // dissipated energy finite: nothing non-finite is booked or predicted from.
      if (!finite(ke_after + r.dissipated + (a.w + b.w).sum())) [[unlikely]]
        engine_errors::non_finite_collision(i, a, j, &b, t, totals.events, j1, scene_);
      totals.dissipated_pp += r.dissipated;
      ke_now_ += ke_after - ke_before;
    }
    totals.virial += dr.dot(j1);
    a.t_collision = b.t_collision = t;
    ++a.counter;
    ++b.counter;
    ++totals.pair_collisions;
    predict(i);
    predict(j);
  }

  // Particle i against an infinitely massive surface: the collision rule, the bookkeeping of
  // energy and angular impulse (about the cell axis, at the contact point), the TC model.
  // `i`: p's id; `partner`: what it hits, coded as guard_collision's (for messages).
  CollisionResult hit_surface(std::int32_t i, std::int32_t partner, Particle& p, const SurfaceContact& c,
                              const ContactLaw& law, double t, double* work, double* dissipated, double* torque) {
    const double e_before = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    const double ke_before = 0.5 * p.mass * p.v.squaredNorm();
    const bool tc = scene_.tc > 0.0 && t - p.t_collision < scene_.tc;
    const CollisionResult r = collide_with_surface(p, c.normal, c.velocity, law, tc);
    const double e_after = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    // Velocity and spin (their squares in e_after; the impulse is finite with the velocity) and the
    // dissipated energy finite, before anything is booked or logged.
    if (!finite(e_after + r.dissipated)) [[unlikely]]
      engine_errors::non_finite_collision(i, p, partner, nullptr, t, totals.events, r.impulse, scene_);
    if constexpr (!Smooth) {
      totals.ke_integral += ke_now_ * (t - ke_time_);
      ke_time_ = t;
      ke_now_ += 0.5 * p.mass * p.v.squaredNorm() - ke_before;
    }
    *work += e_after - e_before;
    *dissipated += r.dissipated;
    *torque += c.point.z() * r.impulse.x() - c.point.x() * r.impulse.z();
    p.t_collision = t;
    ++p.counter;
    return r;
  }

  void collide_wall(std::int32_t i, WallId wall, double t) {
    Particle& p = particles[i];
    time = std::max(time, t);
    const int w = static_cast<int>(wall);
    guard_collision(i, t, -1 - w);
    p.stream_to(t);
    if (wall == WallId::outer && outer_.project(p) && !outer_.approaching(p)) {
      // Only put back on the circle (no collision): its flight now runs along a chord.
      ++p.counter;
      predict(i);
      return;
    }
    SurfaceContact c;
    const ContactLaw* law = nullptr;
    switch (wall) {
      case WallId::top: c = top_.contact(p); law = &scene_.top_law; break;
      case WallId::bottom: c = bottom_.contact(p, t); law = &scene_.bottom_law; break;
      case WallId::inner: c = inner_.contact(p); law = &scene_.inner_law; break;
      case WallId::outer: c = outer_.contact(p); law = &scene_.outer_law; break;
    }
    const CollisionResult r =
        hit_surface(i, -1 - w, p, c, *law, t, &totals.work[w], &totals.dissipated_wall[w], &totals.torque[w]);
    ++totals.wall_collisions[w];
    if constexpr (kStress)
      if (wall == WallId::bottom) controller.impulse += r.impulse.y();
    if (!wall_observers[w].empty()) {
      const WallContact wc{t, wall, false, i, 2.0 * p.radius, c.point, r.impulse, bottom_.velocity(t)};
      for (Observer* o : wall_observers[w]) o->on_wall_contact(wc);
    }
    predict(i);
  }

  // Particle i against glued particle g: the glued sphere's centre on its circle at t (from the
  // same expression the root search used), its surface velocity Omega_top y-hat x r_c at the
  // contact point, the particles' material. The impulse is a top-wall impulse.
  void collide_glued(std::int32_t i, std::int32_t g, double t) {
    Particle& p = particles[i];
    time = std::max(time, t);
    guard_collision(i, t, -5 - g);
    const GluedParticle& s = glued_[static_cast<std::size_t>(g)];
    const double omega = glued_.omega();
    const Vec3 c0 = rotate_about_y(s.c0, reduced_phase(omega, p.t, 0.0));
    const Vec3 centre = rotate_about_y(c0, omega * (t - p.t));
    p.stream_to(t);
    const Vec3 n = (p.r - centre).normalized();
    const Vec3 point = centre + s.radius * n;
    const SurfaceContact c{n, point, rotating_surface_velocity(omega, point)};
    const CollisionResult r = hit_surface(i, -5 - g, p, c, scene_.particle_law, t, &totals.work_glued,
                                          &totals.dissipated_glued, &totals.torque_glued);
    ++totals.glued_collisions;
    constexpr int w = static_cast<int>(WallId::top);
    if (!wall_observers[w].empty()) {
      const WallContact wc{t, WallId::top, true, i, 2.0 * p.radius, point, r.impulse, bottom_.velocity(t)};
      for (Observer* o : wall_observers[w]) o->on_wall_contact(wc);
    }
    predict(i);
  }

  void cross(std::int32_t i, int code, double t) {
    if constexpr (Shells && Periodic) {
      wrap(i, code, t);
      return;
    }
    // The cell engine's grid, or with shells in the Couette cell the window cells (no members).
    const CellGrid& cells = Shells ? window_ : grid_;
    Particle& p = particles[i];
    time = std::max(time, t);
    const int axis = code / 2;
    const int dir = (code % 2) ? 1 : -1;
    auto c = cells.coords(p.cell);
    int q = c[axis] + dir;
    if (q < 0 || q >= cells.dim(axis)) {
      if constexpr (Periodic) {
        // Wrap the stored position by one box length: a change of the stored state, so
        // predictions made with the old coordinates are invalidated.
        q = (q + grid_.dim(axis)) % grid_.dim(axis);
        p.r[axis] -= dir * box_[axis];
        ++p.counter;
      } else {
        std::ostringstream msg;
        msg.precision(17);
        const Vec3 r = p.position_at(t);
        msg << "particle " << i << " left the cell at t = " << t << " s (position " << r.x() << ", "
            << r.y() << ", " << r.z() << "; event " << totals.events << ")";
        throw SimulationError(msg.str());
      }
    }
    c[axis] = q;
    if constexpr (!Shells) members_.remove(i, p.cell);
    p.cell = cells.index(c[0], c[1], c[2]);
    if constexpr (!Shells) members_.insert(i, p.cell);
    ++totals.cell_crossings;
    predict(i);
  }

  // Shells built afresh at `time` after release_rebuildable, and every particle predicted again
  // (its shell event has changed; its pair and wrap events are the same).
  void rebuild_if_released() {
    if constexpr (Shells) {
      if (!released_) return;
      released_ = false;
      members_.reset(grid_.count(), particles.size());
      build_shells();
      for (std::size_t i = 0; i < particles.size(); ++i) predict(static_cast<std::int32_t>(i));
    }
  }

  // ---- neighbour shells (docs/architecture.md) ---------------------------------------------
  //
  // Every particle has a shell, a sphere of radius shell_ about its centre (its position when
  // the shell was built), and a list of the particles whose shells overlap its own. Until it
  // leaves its shell (the shell event) a particle stays within shell_ of its centre, so two
  // particles can only touch while both are in their shells if the shells overlap: the list
  // holds every possible partner, and the prediction scans only it (no cells). Shell events and
  // new lists change no particle's state, so the trajectory is that of the all-pairs
  // prediction, and a resumed run, which builds its shells afresh, follows it bit for bit.
  // In the periodic box the stored positions wrap when a particle crosses a face of the box (a
  // cell event), as before; the centres move with them, and the image codes of the lists follow.
  // In the Couette cell there are no images; the walls (and glued spheres) are predicted as the
  // cell engine predicts them.

  static double shell_width(const Scene& scene, bool large) {
    const double w = neighbour_shell_width(scene, large);
    if (!(w > 0.0))
      throw InputError("cell.box = " + std::to_string(scene.box[0]) + "," + std::to_string(scene.box[1]) + "," +
                       std::to_string(scene.box[2]) + ": too small for neighbour shells (each side must exceed 3.006 " +
                       "particles.d_max = " + std::to_string(3.006 * scene.d_max) + " <d>; the cell lists serve smaller boxes)");
    return w;
  }

  // The grid cell along axis a of coordinate x folded into the box, and the image (-1, 0, 1)
  // folded away; a cell outside [0, dim) for a coordinate more than a box outside (a damaged
  // state; never in a run), which must not reach the cast.
  int fold_cell(double x, int a, int& img) const {
    const double kd = std::floor(x / grid_.size(a));
    int k = kd >= -grid_.dim(a) && kd < 2.0 * grid_.dim(a) ? static_cast<int>(kd) : -grid_.dim(a) - 1;
    img = 0;
    if (k < 0) {
      k += grid_.dim(a);
      img = -1;
    } else if (k >= grid_.dim(a)) {
      k -= grid_.dim(a);
      img = 1;
    }
    return k;
  }
  // Places i's shell about the (unwrapped) point c: its grid cell, the centre folded into the
  // box (ĉ, kept with the radius for the neighbour search) and the image between the two,
  // c = ĉ + image * box per axis (centres follow their particles slightly out of the box until
  // the wrap).
  void place_shell(std::int32_t i, const Vec3& c) {
    const std::size_t ui = static_cast<std::size_t>(i);
    int q[3];
    ShellCentre& sc = lists_.centre(i);
    if constexpr (!Periodic) {
      // The Couette cell: no images; the grid reaches d_max beyond every wall.
      for (int a = 0; a < 3; ++a) {
        const double k = std::floor((c[a] - grid_.lower(a, 0)) / grid_.size(a));
        if (!(k >= 0.0 && k < grid_.dim(a))) {
          std::ostringstream msg;
          msg.precision(17);
          msg << "particle " << i << " left the cell at t = " << time << " s (shell centre " << c.x() << ", "
              << c.y() << ", " << c.z() << ")";
          throw SimulationError(msg.str());
        }
        q[a] = static_cast<int>(k);
        sc.c[a] = c[a];
      }
      lists_.image(i) = {0, 0, 0};
      sc.radius = particles[ui].radius;
      lists_.cell(i) = grid_.index(q[0], q[1], q[2]);
      return;
    }
    for (int a = 0; a < 3; ++a) {
      int img = 0;
      const int k = fold_cell(c[a], a, img);
      if (k < 0 || k >= grid_.dim(a)) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "particle " << i << " is outside the periodic box at t = " << time << " (shell centre " << c.x()
            << ", " << c.y() << ", " << c.z() << ")";
        throw SimulationError(msg.str());
      }
      q[a] = k;
      sc.c[a] = img == 0 ? c[a] : c[a] - img * box_[a];
      lists_.image(i)[a] = static_cast<std::int8_t>(img);
    }
    sc.radius = particles[ui].radius;
    lists_.cell(i) = grid_.index(q[0], q[1], q[2]);
  }

  // The particles whose shells overlap i's, from the 27 cells about its centre's cell, each with
  // the image s (box lengths) that brings it next to i in the particles' own coordinates:
  // appended to i's list as (j, s) and to j's as (i, -s). `only_above`: only j > i (building all
  // lists at once). The candidates are gathered from the cells first and tested by
  // find_shells (pair_scan.hpp: scalar, or eight at a time): about one in four is in.
  // Gather: prefetch (a large box; a separate instance keeps the small boxes' code as it was).
  template <bool Gather>
  void collect_neighbours(std::int32_t i, bool only_above) {
    const ShellCentre ci = lists_.centre(i);
    const auto ii = lists_.image(i);
    const auto c = grid_.coords(lists_.cell(i));
    const double reach0 = ci.radius + 2.0 * shell_ + 1e-9;  // a margin of 1e-9 <d> for round-off
    const std::size_t need = static_cast<std::size_t>(27 * members_.capacity() + 16);
    if (found_.size() < need) found_.resize(need);
    if constexpr (Gather) for_cells_about(lists_.cell(i), [this](std::int32_t cell) { members_.prefetch(cell); });
    // The candidates: the 27 cells' members, each entry with its cell's image code.
    std::uint32_t* cand = found_.data();
    const int m = gather_cells_about(c, kImageBits, cand);
    if constexpr (Gather)
      for (int k = 0; k < m; ++k) lists_.prefetch_centre(static_cast<std::int32_t>(cand[k] >> kImageBits));
    const ShellCandidates sc{cand, m, {ci.c[0], ci.c[1], ci.c[2]}, {box_[0], box_[1], box_[2]}, reach0, i, only_above,
                             NeighbourLists::stride()};
    const int n = find_shells(lists_.centres(), sc, cand);
    if constexpr (Gather)
      for (int k = 0; k < n; ++k) {
        const std::int32_t j = static_cast<std::int32_t>(found_[static_cast<std::size_t>(k)] >> kImageBits);
        lists_.prefetch(j);
      }
    for (int k = 0; k < n; ++k) {
      const std::uint32_t e = found_[static_cast<std::size_t>(k)];
      const std::int32_t j = static_cast<std::int32_t>(e >> kImageBits);
      const auto ij = lists_.image(j);
      int s[3];
      for (int a = 0; a < 3; ++a) s[a] = image_shift(e, a) + ii[a] - ij[a];
      if (std::abs(s[0]) > 1 || std::abs(s[1]) > 1 || std::abs(s[2]) > 1)
        throw SimulationError("neighbour shells: particles " + std::to_string(i) + " and " + std::to_string(j) +
                              " overlap through an image beyond the next box");
      lists_.append(i, static_cast<std::uint32_t>(j) << kImageBits | image_code(s[0], s[1], s[2]));
      lists_.append(j, static_cast<std::uint32_t>(i) << kImageBits | image_code(-s[0], -s[1], -s[2]));
    }
  }

  void build_shells() {
    const std::size_t n = particles.size();
    lists_.reset(n);
    for (std::size_t i = 0; i < n; ++i) {
      if constexpr (!kWindowCells) particles[i].cell = -1;  // no cell lists (nor window cells) here
      place_shell(static_cast<std::int32_t>(i), particles[i].position_at(time));
      members_.insert(static_cast<std::int32_t>(i), lists_.cell(static_cast<std::int32_t>(i)));
    }
    for (std::size_t i = 0; i < n; ++i) collect_neighbours<false>(static_cast<std::int32_t>(i), true);
  }

  // A new shell about the particle's position at t, and its new neighbour list.
  template <bool Gather>
  void rebuild_shell(std::int32_t i, double t) {
    const std::size_t ui = static_cast<std::size_t>(i);
    ++rebuilds_;
    const std::uint32_t* old = lists_.row(i);
    if constexpr (Gather)
      for (int k = 0, n = lists_.count(i); k < n; ++k) lists_.prefetch(static_cast<std::int32_t>(old[k] >> kImageBits));
    for (int k = 0, n = lists_.count(i); k < n; ++k) {
      const std::int32_t j = static_cast<std::int32_t>(old[k] >> kImageBits);
      lists_.remove_at(j, lists_.position(j, i));
    }
    lists_.clear(i);
    members_.remove(i, lists_.cell(i));
    place_shell(i, particles[ui].position_at(t));
    members_.insert(i, lists_.cell(i));
    collect_neighbours<Gather>(i, false);
  }

  // The stored position crosses a face of the box: wrap it (a change of the stored state, so
  // predictions made with the old coordinates are invalidated). The shell stays where it is
  // in the box, its image against the particle's coordinates shifts by -dir; so do the images
  // of i's partners seen from i, and i's seen from them by +dir.
  void wrap(std::int32_t i, int code, double t) {
    const std::size_t ui = static_cast<std::size_t>(i);
    Particle& p = particles[ui];
    time = std::max(time, t);
    const int axis = code / 2;
    const int dir = (code % 2) ? 1 : -1;
    p.r[axis] -= dir * box_[axis];
    ++p.counter;
    lists_.image(i)[axis] = static_cast<std::int8_t>(lists_.image(i)[axis] - dir);
    const std::uint32_t step = 1u << (2 * axis);
    std::uint32_t* mine = lists_.row(i);
    for (int k = 0, n = lists_.count(i); k < n; ++k) {
      const std::int32_t j = static_cast<std::int32_t>(mine[k] >> kImageBits);
      mine[k] = dir > 0 ? mine[k] - step : mine[k] + step;
      std::uint32_t& theirs = lists_.row(j)[lists_.position(j, i)];
      theirs = dir > 0 ? theirs + step : theirs - step;
    }
    ++totals.cell_crossings;
    predict(i);
  }

  // Prefetch hints for what a prediction of i reads first (a large box).
  void prefetch_shell(std::int32_t i) const {
    lists_.prefetch(i);
  }
  void prefetch_particle(std::int32_t i) const { prefetch_object(particles.data() + i, sizeof(Particle)); }
  // Look-ahead (a large box; docs/performance.md §10-§12). The queue keeps about kLead events in
  // its heap; when an event enters it, its particle, shell record and queue place are requested;
  // kStage events later (they have arrived, look_ahead_arrived) both lines of each candidate in
  // its list, and for a pair its partner's particle, shell record and queue place, for a shell
  // exit its old neighbours' records, its place in its old grid cell and the rows of the 27
  // cells about the new centre (its position at the exit); kStage events later still
  // (push_arrived) the partner's neighbours in the queue's lists, or the shell centres of those
  // cells' particles. A prediction requests both lines of its candidates again when it starts.
  // Requesting the partner's candidates too (kStage events later) cost more than it saved at
  // N = 32000: an event touches ~40 pages, and a page's translation lasts only ~1000 pages on
  // these machines. Only hints: what is processed, and in which order, is unchanged.
  static constexpr std::size_t kLead = 24, kStage = 8;
  // Holds at most kStage + 1 ids (each push is followed by pops down to kStage).
  struct IdRing {
    std::array<std::int32_t, 16> id{};
    std::uint32_t head = 0, tail = 0;
    std::size_t size() const { return tail - head; }
    void push(std::int32_t i) { id[tail++ & 15u] = i; }
    std::int32_t pop() { return id[head++ & 15u]; }
  };
  static_assert(kStage + 1 <= 16, "IdRing holds 16 ids");
  void look_ahead() {
    queue_.prefetch_bins();
    queue_.take_entered([this](std::int32_t i) {
      prefetch_particle(i);
      prefetch_shell(i);
      queue_.prefetch(i);
      ahead_[0].push(i);
      while (ahead_[0].size() > kStage) look_ahead_arrived(ahead_[0].pop());
    });
  }
  void look_ahead_arrived(std::int32_t i) {
    const std::uint32_t* list = lists_.row(i);
    const int n = lists_.count(i);
    for (int k = 0; k < n; ++k) prefetch_particle(static_cast<std::int32_t>(list[k] >> kImageBits));
    const Event& e = queue_.of(i);
    if (e.kind == EventKind::pair) {
      const std::int32_t j = e.partner;
      prefetch_particle(j);
      prefetch_shell(j);
      queue_.prefetch(j);
      push_arrived(j);
    } else if (e.kind == EventKind::shell) {
      for (int k = 0; k < n; ++k) lists_.prefetch(static_cast<std::int32_t>(list[k] >> kImageBits));
      members_.prefetch_place(i, lists_.cell(i));
      for_cells_about(hint_cell(i, e.t), [this](std::int32_t cell) { members_.prefetch(cell); });
      push_arrived(~i);
    }
  }
  // The third stage: `code` is a partner j (>= 0) or a particle i leaving its shell (~i).
  void push_arrived(std::int32_t code) {
    ahead_[1].push(code);
    while (ahead_[1].size() > kStage) {
      const std::int32_t m = ahead_[1].pop();
      if (m >= 0) {
        queue_.prefetch_links(m);
        continue;
      }
      const std::int32_t i = ~m;
      for_cells_about(hint_cell(i, queue_.of(i).t), [this](std::int32_t cell) {
        const std::int32_t* row = members_.row(cell);
        for (int k = 0, count = members_.count(cell); k < count; ++k) lists_.prefetch_centre(row[k]);
      });
    }
  }
  // The grid cell of i's position at t, as place_shell finds it (a hint: clamped to the grid,
  // never an error).
  std::int32_t hint_cell(std::int32_t i, double t) const {
    const Vec3 c = particles[static_cast<std::size_t>(i)].position_at(t);
    if constexpr (!Periodic) return grid_.cell_of(c);
    int q[3];
    for (int a = 0, img = 0; a < 3; ++a) q[a] = std::clamp(fold_cell(c[a], a, img), 0, grid_.dim(a) - 1);
    return grid_.index(q[0], q[1], q[2]);
  }
  // f(c) for the 27 grid cells c about `cell` (what a shell rebuild there reads first).
  template <class F>
  void for_cells_about(std::int32_t cell, F&& f) const {
    const auto c = grid_.coords(cell);
    int qx[3], qy[3], qz[3], sx[3], sy[3], sz[3];
    const int nx = grid_.neighbour_axis(0, c[0], qx, sx);
    const int ny = grid_.neighbour_axis(1, c[1], qy, sy);
    const int nz = grid_.neighbour_axis(2, c[2], qz, sz);
    for (int kz = 0; kz < nz; ++kz)
      for (int ky = 0; ky < ny; ++ky)
        for (int kx = 0; kx < nx; ++kx) f(grid_.index(qx[kx], qy[ky], qz[kz]));
  }

  // Face crossings (wraps), the shell exit, and the pairs of the neighbour list.
  void predict_in_shell(std::int32_t i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    const Particle& a = particles[ui];
    Event best;
    best.owner = i;
    // The centre in the particle's coordinates.
    const ShellCentre& sc = lists_.centre(i);
    const auto img = lists_.image(i);
    Vec3 centre, d;
    for (int k = 0; k < 3; ++k) {
      centre[k] = img[k] == 0 ? sc.c[k] : sc.c[k] + img[k] * box_[k];
      d[k] = a.r[k] - centre[k];
    }
    if constexpr (Periodic) {
      // Face crossings (wraps): only a face within the shell can be crossed before the shell is
      // left (the shell event comes first otherwise, and the next shell looks again).
      const double near = shell_ + 1e-9;
      for (int axis = 0; axis < 3; ++axis) {
        const double v = a.v[axis];
        if (v > 0.0 && face_[axis] - centre[axis] <= near)
          consider(best, Event{a.t + (face_[axis] - a.r[axis]) / v, EventKind::cell, i, 2 * axis + 1, 0});
        else if (v < 0.0 && centre[axis] <= near)
          consider(best, Event{a.t + (0.0 - a.r[axis]) / v, EventKind::cell, i, 2 * axis, 0});
      }
    } else {
      // The walls and glued spheres as the cell engine predicts them, in the flight window of
      // window_'s cell (whose crossing is an event as there); without a window no cell events.
      double t_in = a.t, t_out = flight::never;
      if constexpr (kWindowCells) predict_cell_exit(window_, a, i, best, t_in, t_out);
      predict_surfaces(a, i, t_in, t_out, best);
    }
    // |r + v s - centre| = shell_: the later root (cancellation-free form for b > 0).
    const double a2 = a.v.squaredNorm();
    if (a2 > 0.0) {
      const double b = d.dot(a.v), c = d.squaredNorm() - shell_ * shell_;
      const double root = std::sqrt(std::max(b * b - a2 * c, 0.0));
      const double s = b > 0.0 ? (c < 0.0 ? -c / (b + root) : 0.0) : (root - b) / a2;
      consider(best, Event{a.t + s, EventKind::shell, i, 0, 0});
    }
    const std::uint32_t* list = lists_.row(i);
    const int n = lists_.count(i);
    const Particle* const ps = particles.data();
    // A large box: both lines of every candidate (the kernel reads the first, the winner's
    // counter is in the second).
    if (gather_)
      for (int k = 0; k < n; ++k) prefetch_particle(static_cast<std::int32_t>(list[k] >> kImageBits));
    // The Couette cell's entries carry image code (0, 0, 0) and its box_ is zero: the kernel
    // subtracts 0 * 0 = +0.0 from each separation, which leaves it as it is, bit for bit.
    const PairHit hit = scan_pairs<true>(ps, a, PairCandidates{list, n, {box_[0], box_[1], box_[2]}});
    if (hit.partner >= 0) consider(best, Event{hit.t, EventKind::pair, i, hit.partner, ps[hit.partner].counter});
    if (best.kind == EventKind::none) [[unlikely]]
      check_some_event(i);
    queue_.set(i, best);
  }

  // ---- stress-controlled bottom wall ------------------------------------------------------

  double next_controller_time() const {
    return controller.origin + static_cast<double>(controller.steps) * scene_.dtau;
  }

  // The wall's current interval from the controller state (the same in a resumed run).
  void sync_stress_wall() {
    bottom_.t_start = controller.origin + static_cast<double>(controller.steps - 1) * scene_.dtau;
    bottom_.t_end = next_controller_time();
    bottom_.y = controller.y;
    bottom_.v = controller.v;
  }

  // One controller step at t_k = t0 + k dtau (SPEC §4).
  void controller_step() {
    const double t = next_controller_time();
    time = std::max(time, t);
    const double sigma = controller.impulse / (scene_.annulus_area() * scene_.dtau);
    const double y = controller.steps == 0 ? controller.y : bottom_.position(t);
    const double v = rule_.velocity(sigma);
    const double y_reach_lo = y + std::min(v, 0.0) * scene_.dtau;
    const double y_reach_hi = y + std::max(v, 0.0) * scene_.dtau;
    if (y_reach_lo < grid_.lower(1, 0) + scene_.d_max || y_reach_hi > scene_.y_top - scene_.d_max) {
      std::ostringstream msg;
      msg.precision(17);
      msg << "stress-controlled bottom wall at y = " << y << " <d> (t = " << t << " s, sigma = " << sigma
          << ") would leave the range [" << grid_.lower(1, 0) + scene_.d_max << ", "
          << scene_.y_top - scene_.d_max << "]: the cell " << (v < 0.0 ? "expanded" : "collapsed")
          << " too far; check bottom.stress = " << scene_.stress;
      throw SimulationError(msg.str());
    }
    controller.y = y;
    controller.v = v;
    controller.impulse = 0.0;
    ++controller.steps;
    sync_stress_wall();
    const ControllerStep row{t, y, v, sigma};
    for (Observer* o : observers) o->on_controller(row);
    repredict_near_bottom();
  }

  // After a controller step every prediction against the bottom wall has expired (they were
  // bounded by the interval's end). Which particles can touch the wall before t_end and before
  // their own next event t_e: until t_e a particle stays in its cell (its crossing is among the
  // candidates of its prediction), so one whose cell layer starts above the highest wall
  // position plus a_max cannot; within the low layers a particle can only if its lowest point
  // over [t_start, min(t_end, t_e)], at one end of the straight flight, comes down to that
  // height. Every other prediction is what a fresh one would be. With neighbour shells the grid
  // holds the shells' centres, and a particle stays within shell_ of its centre until its next
  // event (the shell exit is among its candidates).
  void repredict_near_bottom() {
    const double t0 = bottom_.t_start, t1 = bottom_.t_end;
    const double reach = bottom_.y + std::max(bottom_.v, 0.0) * (t1 - t0) + 1e-9;
    const double a_max = 0.5 * scene_.d_max + shell_;
    int iy = static_cast<int>(std::floor((bottom_.y - scene_.d_max - shell_ - grid_.lower(1, 0)) / grid_.size(1)));
    iy = std::max(iy, 0);
    redo_.clear();
    for (; iy < grid_.dim(1) && grid_.lower(1, iy) - a_max <= reach; ++iy)
      for (int iz = 0; iz < grid_.dim(2); ++iz)
        for (int ix = 0; ix < grid_.dim(0); ++ix) {
          const std::int32_t cell = grid_.index(ix, iy, iz);
          for (int k = 0; k < members_.count(cell); ++k) {
            const std::int32_t j = members_.row(cell)[k];
            const Particle& p = particles[j];
            const double te = std::min(t1, queue_.of(j).t);
            const double y_low = std::min(p.r.y() + p.v.y() * (t0 - p.t), p.r.y() + p.v.y() * (te - p.t));
            if (y_low - p.radius <= reach) redo_.push_back(j);
          }
        }
    for (std::int32_t j : redo_) predict(j);
  }

  // ---- numbers out of the doubles' range (docs/walls.md) ---------------------------------

  // x - x is +0 for a finite x and NaN otherwise (no -ffinite-math-only: never folded). A sum of
  // numbers is finite exactly when each is: the speeds stay below 1e100 <d>/s, so no sum of finite
  // ones overflows.
  static bool finite(double x) { return x - x == 0.0; }

  // A particle moving faster than 1e-100 <d>/s always has an event (a cell crossing, a wrap, a shell
  // exit, a wall of the closed cell), unless its predictions were not numbers (a contact time of NaN
  // loses every comparison, so it is never chosen) -- except under a stress-controlled bottom,
  // whose contacts are bounded by the controller interval: a particle falling straight down
  // towards it may have none until the next step.
  __attribute__((cold, noinline)) void check_some_event(std::int32_t i) const {
    if constexpr (!kStress) {
      const Particle& p = particles[static_cast<std::size_t>(i)];
      if (!(p.v.squaredNorm() <= 1e-200)) engine_errors::no_event(i, p, time, totals.events, scene_);
    }
  }

  // ---- inelastic-collapse guard (docs/walls.md) --------------------------------------------

  // A particle whose successive collisions (with any partner: particle, wall or glued sphere)
  // come ever closer in time, max_streak times in a row.
  void guard_collision(std::int32_t i, double t, std::int32_t partner) {
    // Elastic smooth spheres lose no energy: no collapse to guard against (20 B per particle).
    if constexpr (Smooth) return;
    const double dt = t - last_collision_[i];
    if (dt < last_interval_[i] || dt == 0.0) {
      if (++streak_[i] >= collapse::max_streak) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "inelastic collapse: particle " << i << " collided " << streak_[i]
            << " times in a row at ever shorter intervals (last " << dt << " s, with "
            << partner_name(partner) << ") at t = " << t << " s (event " << totals.events << ")"
            << collapse_remedy();
        throw SimulationError(msg.str());
      }
    } else {
      streak_[i] = 0;
    }
    last_interval_[i] = dt;
    last_collision_[i] = t;
  }

  // More than rate_events events within rate_window of simulated time.
  void guard_rate(const Event& e) {
    recent_[totals.events % recent_.size()] = e.owner;
    if (totals.events - rate_events_ < collapse::rate_events) return;
    if (e.t - rate_time_ < collapse::rate_window) {
      // The particles most often involved in the recent events.
      std::array<std::int32_t, 64> ids = recent_;
      std::sort(ids.begin(), ids.end());
      std::ostringstream who;
      int shown = 0;
      for (std::size_t k = 0; k < ids.size() && shown < 4;) {
        std::size_t m = k;
        while (m < ids.size() && ids[m] == ids[k]) ++m;
        if (m - k >= 8) {
          who << (shown++ ? ", " : "") << "particle " << ids[k] << " (" << m - k << " of the last 64)";
        }
        k = m;
      }
      std::ostringstream msg;
      msg.precision(17);
      msg << "inelastic collapse: " << totals.events - rate_events_ << " events within "
          << e.t - rate_time_ << " s of simulated time, up to t = " << e.t << " s (event "
          << totals.events << "; last event of particle " << e.owner << ", "
          << (e.kind == EventKind::pair ? partner_name(e.partner) : std::string("not a pair"))
          << (shown ? "; most involved: " + who.str() : std::string()) << ")";
      if (scene_.dissipates()) msg << collapse_remedy();
      throw SimulationError(msg.str());
    }
    rate_events_ = totals.events;
    rate_time_ = e.t;
  }

  // What the collapse guards' messages advise for a dissipative run (the TC model acts on wall
  // and glued contacts too, so elastic, smooth particles between dissipative walls get it).
  std::string collapse_remedy() const {
    if (!(scene_.tc > 0.0)) return "; enable the TC model (run.tc, e.g. 1e-6 s) or raise the restitution";
    std::ostringstream m;
    m << "; raise run.tc (now " << scene_.tc << " s) or the restitution";
    return m.str();
  }

  static std::string partner_name(std::int32_t partner) { return engine_errors::partner_name(partner); }

  // Whether three consecutive cells along x, in one image, are one run (neighbour_axis's
  // cells and images along x).
  static bool consecutive(int nx, const int* qx, const int* sx) {
    return nx == 3 && qx[1] == qx[0] + 1 && qx[2] == qx[1] + 1 && sx[0] == sx[1] && sx[1] == sx[2];
  }
  // The members of the 27 grid cells about the cell at coordinates c (neighbour_axis's cells and
  // images) appended to out as pair_scan entries (id << shift | the cell's image code; shift 0:
  // the ids), in the cells' order; returns how many. Three cells in a row along x in one image
  // go at once where gather_cell_runs can (the AVX-512 kernel, rows of 4, 8 or 16 entries);
  // otherwise cell by cell, four entries whatever the count (every row has at least four slots;
  // the next cell's entries overwrite the surplus: no loop exit to mispredict per cell, which
  // holds one to three particles), the rest for a fuller cell. out needs 27 * capacity + 16 slots.
  int gather_cells_about(const std::array<int, 3>& c, int shift, std::uint32_t* out) const {
    int qx[3], qy[3], qz[3], sx[3], sy[3], sz[3];
    const int nx = grid_.neighbour_axis(0, c[0], qx, sx);
    const int ny = grid_.neighbour_axis(1, c[1], qy, sy);
    const int nz = grid_.neighbour_axis(2, c[2], qz, sz);
    if (runs_ && cell_runs_fit(members_.capacity()) && consecutive(nx, qx, sx)) {
      CellRuns runs{members_.row(0), members_.counts(0), members_.capacity(), shift, ny * nz, {}, {}};
      for (int kz = 0, k = 0; kz < nz; ++kz)
        for (int ky = 0; ky < ny; ++ky, ++k) {
          runs.first[k] = grid_.index(qx[0], qy[ky], qz[kz]);
          runs.code[k] = shift ? image_code(sx[0], sy[ky], sz[kz]) : 0u;
        }
      return gather_cell_runs(runs, out);
    }
    int n = 0;
    for (int kz = 0; kz < nz; ++kz)
      for (int ky = 0; ky < ny; ++ky)
        for (int kx = 0; kx < nx; ++kx) {
          const std::int32_t cell = grid_.index(qx[kx], qy[ky], qz[kz]);
          const std::int32_t* row = members_.row(cell);
          const int count = members_.count(cell);
          const std::uint32_t code = shift ? image_code(sx[kx], sy[ky], sz[kz]) : 0u;
          for (int k = 0; k < 4; ++k) out[n + k] = static_cast<std::uint32_t>(row[k]) << shift | code;
          for (int k = 4; k < count; ++k) out[n + k] = static_cast<std::uint32_t>(row[k]) << shift | code;
          n += count;
        }
    return n;
  }

  // The pair loop's candidates (pair_scan.hpp entries).
  std::vector<std::uint32_t> cand_;
  // Runs of three cells gathered at once (gather_cell_runs: the AVX-512 kernel; the others copy
  // cell by cell as before). The candidates and their order are the same either way.
  bool runs_ = simd() == Simd::avx512;
  // Prefetch while gathering: the particle array exceeds what the caches hold.
  bool gather_ = false;

  Scene scene_;
  Vec3 box_ = Vec3::Zero(), half_box_ = Vec3::Zero();
  CellGrid grid_;
  CellGrid window_;  // kWindowCells: the cells of the flight windows
  CellMembers members_;
  // Neighbour shells.
  double shell_ = 0.0;
  double face_[3] = {0.0, 0.0, 0.0};
  std::vector<std::uint32_t> found_;
  NeighbourLists lists_;
  std::array<IdRing, 2> ahead_;
  bool released_ = false;
  std::uint64_t rebuilds_ = 0;
  CalendarQueue queue_;
  TopWall top_;
  Bottom bottom_;
  InnerCylinder inner_;
  OuterCylinder outer_;
  GluedSpheres glued_;
  StressRule rule_;
  std::vector<std::int32_t> redo_;
  double ke_now_ = 0.0, ke_time_ = 0.0;
  // Collapse guard (diagnostics only: never read by the dynamics).
  std::vector<double> last_collision_, last_interval_;
  std::vector<std::uint32_t> streak_;
  std::array<std::int32_t, 64> recent_{};
  double rate_time_ = 0.0;
  std::uint64_t rate_events_ = 0;
  // kWindow: the kind of event being executed, for failed_prediction's message (last: it is never
  // read in the loop).
  EventKind executing_ = EventKind::none;
};

}  // namespace shearcell

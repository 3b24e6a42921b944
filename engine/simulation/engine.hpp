#pragma once
// The event loop, specialised at compile time for the scene (STYLE 4): Periodic selects the
// periodic cuboid without walls (minimum-image pairs) or the Couette cell with its walls;
// Smooth selects the lean elastic smooth-sphere pair rule. One event per particle in an indexed
// heap; predictions are canonical functions of the stored states (SPEC §7): a pair is predicted
// from both particles streamed to the later of their local times, lower id first.
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/collision/collision_rule.hpp"
#include "engine/core/error.hpp"
#include "engine/dynamics/free_flight.hpp"
#include "engine/scheduler/cell_grid.hpp"
#include "engine/scheduler/event_queue.hpp"
#include "engine/simulation/engine_base.hpp"
#include "engine/walls/cylinder_wall.hpp"
#include "engine/walls/plane_wall.hpp"

namespace shearcell {

template <bool Periodic, bool Smooth>
class Engine final : public EngineBase {
 public:
  Engine(const Scene& scene, EngineState state) : scene_(scene) {
    time = state.time;
    particles = std::move(state.particles);
    totals = state.totals;
    next_sample = std::move(state.next_sample);
    rng_state = state.rng_state;
    box_ = scene.box;
    half_box_ = 0.5 * box_;
    if constexpr (Periodic) {
      grid_ = CellGrid(Vec3::Zero(), box_, scene.d_max, {true, true, true});
    } else {
      const double margin = scene.d_max;
      const double y_lo = -scene.amplitude - margin;
      grid_ = CellGrid(Vec3(-scene.r_outer - margin, y_lo, -scene.r_outer - margin),
                       Vec3(scene.r_outer + margin, scene.y_top + margin, scene.r_outer + margin),
                       scene.d_max, {false, false, false});
      top_ = TopWall{scene.y_top, scene.top_omega};
      bottom_ = FixedBottomWall{0.0, scene.bottom_omega};
      inner_ = InnerCylinder{scene.r_inner};
      outer_ = OuterCylinder{scene.r_outer};
    }
    grid_.resize_particles(particles.size());
    for (std::size_t i = 0; i < particles.size(); ++i) {
      Particle& p = particles[i];
      if (p.cell < 0) p.cell = grid_.cell_of(p.position_at(time));
      grid_.insert(static_cast<std::int32_t>(i), p.cell);
    }
    queue_.reset(particles.size());
    for (std::size_t i = 0; i < particles.size(); ++i) predict(static_cast<std::int32_t>(i));
    ke_now_ = ke_trans();
    ke_time_ = time;
  }

  StopReason run_until(double t_end, const std::atomic<bool>* stop) override {
    std::uint64_t n = 0;
    while (true) {
      const Event& e = queue_.top();
      const double tg = next_sample_time();
      if (e.t <= tg && e.t <= t_end) {
        process(e);
        if (stop && (++n & 255) == 0 && stop->load(std::memory_order_relaxed))
          return StopReason::stop_requested;
        continue;
      }
      if (tg <= t_end) {
        time = std::max(time, tg);
        fire_samples(tg);
        continue;
      }
      time = std::max(time, t_end);
      return StopReason::reached_end;
    }
  }

  void run_events(std::uint64_t count) override {
    for (std::uint64_t k = 0; k < count; ++k) {
      const Event& e = queue_.top();
      if (e.kind == EventKind::none) return;
      const double tg = next_sample_time();
      if (tg < e.t) {
        time = std::max(time, tg);
        fire_samples(tg);
        --k;
        continue;
      }
      process(e);
    }
  }

  double ke_integral() const override {
    // Smooth elastic: kinetic energy is constant between and across collisions.
    if constexpr (Smooth) return ke_now_ * (time - totals.measure_from);
    else return totals.ke_integral + ke_now_ * (time - ke_time_);
  }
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

  // The next event of particle i, from the stored states only.
  void predict(std::int32_t i) {
    const Particle& a = particles[i];
    Event best;
    best.owner = i;
    // Cell crossing.
    const auto c = grid_.coords(a.cell);
    for (int axis = 0; axis < 3; ++axis) {
      const double v = a.v[axis];
      if (v > 0.0) {
        const double t = a.t + (grid_.upper(axis, c[axis]) - a.r[axis]) / v;
        consider(best, Event{t, EventKind::cell, i, 2 * axis + 1, 0});
      } else if (v < 0.0) {
        const double t = a.t + (grid_.lower(axis, c[axis]) - a.r[axis]) / v;
        consider(best, Event{t, EventKind::cell, i, 2 * axis, 0});
      }
    }
    // Walls.
    if constexpr (!Periodic) {
      consider(best, Event{top_.predict(a), EventKind::wall, i, static_cast<int>(WallId::top), 0});
      consider(best, Event{bottom_.predict(a), EventKind::wall, i, static_cast<int>(WallId::bottom), 0});
      consider(best, Event{inner_.predict(a), EventKind::wall, i, static_cast<int>(WallId::inner), 0});
      consider(best, Event{outer_.predict(a), EventKind::wall, i, static_cast<int>(WallId::outer), 0});
    }
    // Pairs in the neighbouring cells.
    for (const std::int32_t* cell = grid_.neighbours_begin(a.cell); cell != grid_.neighbours_end(a.cell); ++cell) {
      for (std::int32_t j = grid_.head(*cell); j >= 0; j = grid_.next(j)) {
        if (j == i) continue;
        const Particle& b = particles[j];
        const Particle& lo = i < j ? a : b;
        const Particle& hi = i < j ? b : a;
        const double t_ref = std::max(lo.t, hi.t);
        Vec3 dr = (lo.r + lo.v * (t_ref - lo.t)) - (hi.r + hi.v * (t_ref - hi.t));
        if constexpr (Periodic) minimum_image(dr);
        const Vec3 dv = lo.v - hi.v;
        const double dt = flight::pair_contact(dr, dv, lo.radius + hi.radius);
        if (dt == flight::never) continue;
        consider(best, Event{t_ref + dt, EventKind::pair, i, j, b.counter});
      }
    }
    queue_.set(i, best);
  }

  void process(const Event& ev) {
    const Event e = ev;  // the queue slot is overwritten below
    ++totals.events;
    switch (e.kind) {
      case EventKind::pair: {
        if (particles[e.partner].counter != e.partner_counter) {
          ++totals.stale_events;
          predict(e.owner);
          return;
        }
        collide(e.lo(), e.hi(), e.t);
        return;
      }
      case EventKind::wall:
        if constexpr (!Periodic) collide_wall(e.owner, static_cast<WallId>(e.partner), e.t);
        return;
      case EventKind::cell:
        cross(e.owner, e.partner, e.t);
        return;
      case EventKind::glued:
      case EventKind::none:
        return;
    }
  }

  void collide(std::int32_t i, std::int32_t j, double t) {
    Particle& a = particles[i];
    Particle& b = particles[j];
    time = std::max(time, t);
    guard_collapse(i, j, t);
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
    } else {
      const bool tc = scene_.tc > 0.0 && (t - a.t_collision < scene_.tc || t - b.t_collision < scene_.tc);
      const CollisionResult r = collide_pair(a, b, n, scene_.particle_law, tc);
      j1 = r.impulse;
      totals.dissipated_pp += r.dissipated;
      ke_now_ += 0.5 * (a.mass * a.v.squaredNorm() + b.mass * b.v.squaredNorm()) - ke_before;
    }
    totals.virial += dr.dot(j1);
    a.t_collision = b.t_collision = t;
    ++a.counter;
    ++b.counter;
    ++totals.pair_collisions;
    predict(i);
    predict(j);
  }

  void collide_wall(std::int32_t i, WallId wall, double t) {
    Particle& p = particles[i];
    time = std::max(time, t);
    p.stream_to(t);
    SurfaceContact c;
    const ContactLaw* law = nullptr;
    switch (wall) {
      case WallId::top: c = top_.contact(p); law = &scene_.top_law; break;
      case WallId::bottom: c = bottom_.contact(p); law = &scene_.bottom_law; break;
      case WallId::inner: c = inner_.contact(p); law = &scene_.inner_law; break;
      case WallId::outer: c = outer_.contact(p); law = &scene_.outer_law; break;
    }
    const double e_before = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    const double ke_before = 0.5 * p.mass * p.v.squaredNorm();
    const bool tc = scene_.tc > 0.0 && t - p.t_collision < scene_.tc;
    const CollisionResult r = collide_with_surface(p, c.normal, c.velocity, *law, tc);
    const double e_after = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    const int w = static_cast<int>(wall);
    if constexpr (!Smooth) {
      totals.ke_integral += ke_now_ * (t - ke_time_);
      ke_time_ = t;
      ke_now_ += 0.5 * p.mass * p.v.squaredNorm() - ke_before;
    }
    totals.work[w] += e_after - e_before;
    totals.dissipated_wall[w] += r.dissipated;
    totals.torque[w] += c.point.z() * r.impulse.x() - c.point.x() * r.impulse.z();
    ++totals.wall_collisions[w];
    p.t_collision = t;
    ++p.counter;
    if (!wall_observers[w].empty()) {
      WallContact wc{t, wall, false, i, 2.0 * p.radius, c.point, r.impulse, bottom_.velocity(t)};
      for (Observer* o : wall_observers[w]) o->on_wall_contact(wc);
    }
    predict(i);
  }

  void cross(std::int32_t i, int code, double t) {
    Particle& p = particles[i];
    time = std::max(time, t);
    const int axis = code / 2;
    const int dir = (code % 2) ? 1 : -1;
    auto c = grid_.coords(p.cell);
    int q = c[axis] + dir;
    if (q < 0 || q >= grid_.dim(axis)) {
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
    grid_.remove(i, p.cell);
    p.cell = grid_.index(c[0], c[1], c[2]);
    grid_.insert(i, p.cell);
    ++totals.cell_crossings;
    predict(i);
  }

  // Inelastic collapse: the same pair colliding again and again with vanishing intervals.
  void guard_collapse(std::int32_t i, std::int32_t j, double t) {
    if (i == last_i_ && j == last_j_ && t - last_t_ < 1e-12) {
      if (++repeats_ > 100000) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "inelastic collapse: particles " << i << " and " << j << " collided " << repeats_
            << " times in a row within 1e-12 s at t = " << t << " s (event " << totals.events
            << "); enable the TC model (run.tc) or raise the restitution";
        throw SimulationError(msg.str());
      }
    } else {
      repeats_ = 0;
    }
    last_i_ = i;
    last_j_ = j;
    last_t_ = t;
  }

  Scene scene_;
  Vec3 box_ = Vec3::Zero(), half_box_ = Vec3::Zero();
  CellGrid grid_;
  EventQueue queue_;
  TopWall top_;
  FixedBottomWall bottom_;
  InnerCylinder inner_;
  OuterCylinder outer_;
  double ke_now_ = 0.0, ke_time_ = 0.0;
  std::int32_t last_i_ = -1, last_j_ = -1;
  double last_t_ = 0.0;
  std::uint64_t repeats_ = 0;
};

}  // namespace shearcell

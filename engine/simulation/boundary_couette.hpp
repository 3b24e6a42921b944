#pragma once
// The Couette cell: the rotating top plane, the bottom wall of the scene's mode (Bottom:
// FixedBottomWall, OscillatingBottomWall or StressBottomWall, physics/), the two side
// cylinders and, when the scene has them, the top wall's glued particles. An event loop's
// Boundary (event_loop.hpp): it predicts each particle's earliest surface contact, executes wall
// and glued collisions through the loop's contact ledger, and for the stress-controlled bottom
// runs the controller, one global event at t0 + k dtau (docs/walls.md). A new bottom mode is one
// wall class with the interface of plane_wall.hpp and one line where the loop is chosen
// (simulation.cpp).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <type_traits>
#include <vector>

#include "physics/collision_rule.hpp"
#include "core/error.hpp"
#include "physics/contact_functions.hpp"
#include "physics/root_finder.hpp"
#include "engine/observers/observer.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/cell_search.hpp"
#include "engine/simulation/engine_errors.hpp"
#include "engine/simulation/partner.hpp"
#include "physics/cylinder_wall.hpp"
#include "physics/glued_particles.hpp"
#include "physics/oscillating_wall.hpp"
#include "physics/plane_wall.hpp"
#include "physics/stress_wall.hpp"

namespace shearcell {

template <class Bottom, bool Glued>
class CouetteCell {
 public:
  static constexpr bool periodic = false;
  static constexpr bool stress = std::is_same_v<Bottom, StressBottomWall>;
  // Contacts found by root searches (an oscillating bottom, glued spheres) are searched within the
  // particle's flight window in a grid cell of d_max.
  static constexpr bool needs_window = std::is_same_v<Bottom, OscillatingBottomWall> || Glued;
  static constexpr bool controlled = stress;

  CouetteCell(const Scene& scene, ControllerState& controller, double time, const std::vector<GluedParticle>& glued)
      : scene_(&scene) {
    top_ = TopWall{scene.y_top, scene.top_omega};
    inner_ = InnerCylinder{scene.r_inner};
    outer_ = OuterCylinder{scene.r_outer};
    if constexpr (std::is_same_v<Bottom, FixedBottomWall>) {
      bottom_ = FixedBottomWall{0.0, scene.bottom_omega};
    } else if constexpr (std::is_same_v<Bottom, OscillatingBottomWall>) {
      bottom_ = OscillatingBottomWall{scene.bottom_oscillation(), scene.bottom_omega,
                                      scene.root_tolerance};
    } else {
      if (controller.steps == 0) controller.origin = time;
      rule_ = StressRule{scene.stress, scene.stress_band, scene.stress_vmax};
      bottom_.omega = scene.bottom_omega;
      sync(controller);
    }
    if constexpr (Glued)
      glued_ = GluedSpheres(glued, scene.top_omega, scene.y_top, scene.r_inner, 0.5 * scene.d_max, scene.root_tolerance);
  }

  // The space the neighbour grids cover: the cell's bounding box with a margin of d_max, and below
  // the rest position room for the lowest wall position: the oscillation's trough, or for the
  // stress-controlled wall an expansion to twice the cell height.
  Vec3 grid_lo() const {
    const Scene& s = *scene_;
    const double margin = s.d_max;
    const double depth = stress ? s.height : s.amplitude;
    return Vec3(-s.r_outer - margin, -depth - margin, -s.r_outer - margin);
  }
  Vec3 grid_hi() const {
    const Scene& s = *scene_;
    return Vec3(s.r_outer + s.d_max, s.y_top + s.d_max, s.r_outer + s.d_max);
  }
  Vec3 box() const { return scene_->box; }  // zero: the pair kernels subtract 0 * 0 from separations
  void nearest_image(Vec3&) const {}
  double bottom_velocity(double t) const { return bottom_.velocity(t); }

  // ---- prediction -------------------------------------------------------------------------

  // The walls' and glued spheres' earliest contact with the stored state a of particle i, whose
  // flight window is [t_in, t_out]. A root search that meets numbers it cannot work with stops
  // the run naming the particle.
  template <class Loop>
  void predict(const Loop& loop, const Particle& a, std::int32_t i, double t_in, double t_out, Event& best) const {
    consider(best, Event{top_.predict(a), EventKind::wall, i, static_cast<int>(WallId::top), 0});
    if constexpr (needs_window) {
      try {
        predict_searched(loop, a, i, t_in, t_out, best);
      } catch (const RootSearchError& e) {
        engine_errors::failed_prediction(i, a, loop.time, loop.totals.events, executing_, e.what(), *scene_);
      }
    } else {
      consider(best, Event{bottom_.predict(a, t_in, t_out), EventKind::wall, i, static_cast<int>(WallId::bottom), 0});
    }
    consider(best, Event{inner_.predict(a), EventKind::wall, i, static_cast<int>(WallId::inner), 0});
    consider(best, Event{outer_.predict(a), EventKind::wall, i, static_cast<int>(WallId::outer), 0});
  }
  // The kind of event the loop executes (a failed root search's message names it).
  void executing(EventKind kind) {
    if constexpr (needs_window) executing_ = kind;
  }

  // ---- collisions -------------------------------------------------------------------------

  template <class Loop>
  void collide_wall(Loop& loop, std::int32_t i, WallId wall, double t) {
    Particle& p = loop.particles[i];
    loop.time = std::max(loop.time, t);
    const int w = static_cast<int>(wall);
    Totals& totals = loop.totals;
    loop.contacts().guard(i, t, Partner::wall(wall), totals);
    p.stream_to(t);
    if (wall == WallId::outer && outer_.project(p) && !outer_.approaching(p)) {
      // Only put back on the circle (no collision): its flight now runs along a chord.
      ++p.counter;
      loop.predict(i);
      return;
    }
    SurfaceContact c;
    const ContactLaw* law = nullptr;
    switch (wall) {
      case WallId::top: c = top_.contact(p); law = &scene_->top_law; break;
      case WallId::bottom: c = bottom_.contact(p, t); law = &scene_->bottom_law; break;
      case WallId::inner: c = inner_.contact(p); law = &scene_->inner_law; break;
      case WallId::outer: c = outer_.contact(p); law = &scene_->outer_law; break;
    }
    const CollisionResult r = loop.contacts().surface(i, Partner::wall(wall), p, c, *law, t, totals.work[w],
                                                      totals.dissipated_wall[w], totals.torque[w], totals);
    ++totals.wall_collisions[w];
    if constexpr (stress)
      if (wall == WallId::bottom) loop.controller.impulse += r.impulse.y();
    if (!loop.wall_observers[w].empty()) {
      const WallContact wc{t, wall, false, i, 2.0 * p.radius, c.point, r.impulse, bottom_.velocity(t)};
      for (Observer* o : loop.wall_observers[w]) o->on_wall_contact(wc);
    }
    loop.predict(i);
  }

  // Particle i against glued particle g: the glued sphere's centre on its circle at t (from the
  // same expression the root search used), its surface velocity Omega_top y-hat x r_c at the
  // contact point, the particles' material. The impulse is a top-wall impulse.
  template <class Loop>
  void collide_glued(Loop& loop, std::int32_t i, std::int32_t g, double t) {
    if constexpr (Glued) {
      Particle& p = loop.particles[i];
      loop.time = std::max(loop.time, t);
      Totals& totals = loop.totals;
      loop.contacts().guard(i, t, Partner::glued(g), totals);
      const GluedParticle& s = glued_[static_cast<std::size_t>(g)];
      const double omega = glued_.omega();
      const GluedPath path{omega};
      const Vec3 centre = path.advance(path.centre(s.c0, p.t), t - p.t);
      p.stream_to(t);
      const Vec3 n = (p.r - centre).normalized();
      const Vec3 point = centre + s.radius * n;
      const SurfaceContact c{n, point, path.velocity(point)};
      const CollisionResult r = loop.contacts().surface(i, Partner::glued(g), p, c, scene_->particle_law, t,
                                                        totals.work_glued, totals.dissipated_glued, totals.torque_glued,
                                                        totals);
      ++totals.glued_collisions;
      constexpr int w = static_cast<int>(WallId::top);
      if (!loop.wall_observers[w].empty()) {
        const WallContact wc{t, WallId::top, true, i, 2.0 * p.radius, point, r.impulse, bottom_.velocity(t)};
        for (Observer* o : loop.wall_observers[w]) o->on_wall_contact(wc);
      }
      loop.predict(i);
    }
  }

  // A particle left the cell through a grid face (round-off beyond every guard): the run stops.
  [[noreturn]] static void escaped(std::int32_t i, const Particle& p, double t, std::uint64_t events) {
    std::ostringstream msg;
    msg.precision(17);
    const Vec3 r = p.position_at(t);
    msg << "particle " << i << " left the cell at t = " << t << " s (position " << r.x() << ", " << r.y() << ", "
        << r.z() << "; event " << events << ")";
    throw SimulationError(msg.str());
  }

  // ---- the stress-controlled bottom wall --------------------------------------------------

  double next_step_time(const ControllerState& controller) const {
    return controller.origin + static_cast<double>(controller.steps) * scene_->dtau;
  }

  // One controller step at t_k = t0 + k dtau (docs/model.md, "The stress-controlled bottom wall").
  template <class Loop>
  void controller_step(Loop& loop) {
    if constexpr (stress) {
      ControllerState& controller = loop.controller;
      const Scene& s = *scene_;
      const double t = next_step_time(controller);
      loop.time = std::max(loop.time, t);
      const double sigma = controller.impulse / (s.annulus_area() * s.dtau);
      const double y = controller.steps == 0 ? controller.y : bottom_.position(t);
      const double v = rule_.velocity(sigma);
      const double y_reach_lo = y + std::min(v, 0.0) * s.dtau;
      const double y_reach_hi = y + std::max(v, 0.0) * s.dtau;
      const double floor = loop.neighbours().grid().lower(1, 0) + s.d_max;
      if (y_reach_lo < floor || y_reach_hi > s.y_top - s.d_max) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "stress-controlled bottom wall at y = " << y << " <d> (t = " << t << " s, sigma = " << sigma
            << ") would leave the range [" << floor << ", " << s.y_top - s.d_max << "]: the cell "
            << (v < 0.0 ? "expanded" : "collapsed") << " too far; check bottom.stress = " << s.stress;
        throw SimulationError(msg.str());
      }
      controller.y = y;
      controller.v = v;
      controller.impulse = 0.0;
      ++controller.steps;
      sync(controller);
      const ControllerStep row{t, y, v, sigma};
      for (Observer* o : loop.observers) o->on_controller(row);
      repredict_near_bottom(loop);
    }
  }

 private:
  // The wall's current interval from the controller state (the same in a resumed run).
  void sync(const ControllerState& controller) {
    if constexpr (stress) {
      bottom_.t_start = controller.origin + static_cast<double>(controller.steps - 1) * scene_->dtau;
      bottom_.t_end = next_step_time(controller);
      bottom_.y = controller.y;
      bottom_.v = controller.v;
    }
  }

  // After a controller step every prediction against the bottom wall has expired (they were
  // bounded by the interval's end). Which particles can touch the wall before t_end and before
  // their own next event t_e: until t_e a particle stays within its neighbour scheme's reach of
  // its grid cell (its crossing or shell exit is among the candidates of its prediction), so one
  // whose layer starts above the highest wall position plus that reach cannot; within the low
  // layers a particle can only if its lowest point over [t_start, min(t_end, t_e)], at one end of
  // the straight flight, comes down to that height. Every other prediction is what a fresh one
  // would be.
  template <class Loop>
  void repredict_near_bottom(Loop& loop) {
    const double t0 = bottom_.t_start, t1 = bottom_.t_end;
    const double reach = bottom_.y + std::max(bottom_.v, 0.0) * (t1 - t0) + 1e-9;
    redo_.clear();
    loop.neighbours().for_each_near_floor(bottom_.y, reach, scene_->d_max, [&](std::int32_t j) {
      const Particle& p = loop.particles[j];
      const double te = std::min(t1, loop.queue().of(j).t);
      const double y_low = std::min(p.r.y() + p.v.y() * (t0 - p.t), p.r.y() + p.v.y() * (te - p.t));
      if (y_low - p.radius <= reach) redo_.push_back(j);
    });
    for (std::int32_t j : redo_) loop.predict(j);
  }

  // The contacts found by root searches: an oscillating bottom, glued spheres.
  template <class Loop>
  void predict_searched(const Loop& loop, const Particle& a, std::int32_t i, double t_in, double t_out,
                        Event& best) const {
    consider(best, Event{bottom_.predict(a, t_in, t_out), EventKind::wall, i, static_cast<int>(WallId::bottom), 0});
    if constexpr (Glued) {
      const GluedPrediction g = glued_.predict(a, t_in, t_out, loop.time);
      if (g.index >= 0) consider(best, Event{g.t, EventKind::glued, i, g.index, 0});
      consider(best, Event{g.horizon, EventKind::horizon, i, 0, 0});
    }
  }

  const Scene* scene_;
  TopWall top_;
  Bottom bottom_;
  InnerCylinder inner_;
  OuterCylinder outer_;
  GluedSpheres glued_;
  StressRule rule_;
  std::vector<std::int32_t> redo_;
  // needs_window: the kind of event being executed, for failed_prediction's message (last: it is
  // never read in the loop).
  EventKind executing_ = EventKind::none;
};

}  // namespace shearcell

#pragma once
// What every collision shares, with another particle or with a surface (a wall, a glued
// particle): the collision rule of the scene's law, the totals it books (energy, dissipation,
// angular impulse, the virial), the translational kinetic-energy integral, the TC model and the
// inelastic-collapse guards (docs/walls.md). Two kinds, chosen once per scene:
//   ElasticContacts  elastic smooth spheres (the periodic validation box): the lean rule, kinetic
//                    energy constant, no collapse to guard against;
//   WaltonContacts   rough inelastic spheres (every Couette scene): Walton's rule with e(v_n),
//                    the TC model, the integral booked at each collision, both guards.
// The ledger changes the particles it is handed and the totals; it never predicts.
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "physics/collision_rule.hpp"
#include "core/error.hpp"
#include "physics/particle.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/event.hpp"
#include "engine/simulation/engine_errors.hpp"
#include "engine/simulation/partner.hpp"
#include "engine/simulation/totals.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

// Limits of the inelastic-collapse guard (docs/walls.md).
namespace collapse {
// A particle whose successive collisions come ever closer in time this many times in a row.
inline constexpr std::uint32_t max_streak = 100000;
// More than rate_events events within rate_window seconds of simulated time.
inline constexpr std::uint64_t rate_events = std::uint64_t{1} << 20;
inline constexpr double rate_window = 1e-9;
}  // namespace collapse

template <bool Dissipative>
class ContactLedger {
 public:
  static constexpr bool dissipative = Dissipative;

  ContactLedger(const Scene& scene, std::size_t particles, double time, std::uint64_t events)
      : scene_(&scene), rate_time_(time), rate_events_(events) {
    if constexpr (Dissipative) {
      last_collision_.assign(particles, -std::numeric_limits<double>::infinity());
      last_interval_.assign(particles, std::numeric_limits<double>::infinity());
      streak_.assign(particles, 0);
    }
  }

  // ---- the kinetic-energy integral --------------------------------------------------------

  // Its running level and the time it was last booked at, from the particles or a checkpoint.
  void set_kinetic(double level, double since) {
    ke_now_ = level;
    ke_time_ = since;
  }
  double ke_integral(const Totals& totals, double time) const {
    // Elastic smooth: kinetic energy is constant between and across collisions.
    if constexpr (!Dissipative) return ke_now_ * (time - totals.measure_from);
    else return totals.ke_integral + ke_now_ * (time - ke_time_);
  }
  std::array<double, 3> kinetic_state(const Totals& totals) const { return {totals.ke_integral, ke_now_, ke_time_}; }

  // ---- a pair collision -------------------------------------------------------------------

  // Before the pair is streamed to the contact time t: the guards, and the integral up to t.
  // Returns the pair's kinetic energy before (pair() needs it).
  [[gnu::always_inline]] double pair_begin(std::int32_t i, std::int32_t j, const Particle& a, const Particle& b, double t, Totals& totals) {
    guard(i, t, Partner::particle(j), totals);
    guard(j, t, Partner::particle(i), totals);
    const double ke_before = Dissipative ? 0.5 * (a.mass * a.v.squaredNorm() + b.mass * b.v.squaredNorm()) : 0.0;
    if constexpr (Dissipative) {
      totals.ke_integral += ke_now_ * (t - ke_time_);
      ke_time_ = t;
    }
    return ke_before;
  }

  // The collision of the pair, streamed to t, along the unit normal n (from b to a): the new
  // velocities and spins, the dissipation booked; returns the impulse on a. A non-finite outcome
  // stops the run before anything is booked.
  [[gnu::always_inline]] Vec3 pair(std::int32_t i, std::int32_t j, Particle& a, Particle& b, const Vec3& n, double t, double ke_before,
            Totals& totals) {
    if constexpr (!Dissipative) {
      const Vec3 j1 = collide_pair_elastic_smooth(a, b, n);
      // The velocities change by finite amounts exactly when the impulse is finite.
      if (!finite(j1.sum())) [[unlikely]]
        engine_errors::non_finite_collision(i, a, Partner::particle(j), &b, t, totals.events, j1, *scene_);
      return j1;
    } else {
      const double tc_time = scene_->tc;
      const bool tc = tc_time > 0.0 && (t - a.t_collision < tc_time || t - b.t_collision < tc_time);
      const CollisionResult r = collide_pair(a, b, n, scene_->particle_law, tc);
      const double ke_after = 0.5 * (a.mass * a.v.squaredNorm() + b.mass * b.v.squaredNorm());
      // Velocities (their squares in ke_after; the impulse is finite with them), spins and the
      // dissipated energy finite: nothing non-finite is booked or predicted from.
      if (!finite(ke_after + r.dissipated + (a.w + b.w).sum())) [[unlikely]]
        engine_errors::non_finite_collision(i, a, Partner::particle(j), &b, t, totals.events, r.impulse, *scene_);
      totals.dissipated_pp += r.dissipated;
      ke_now_ += ke_after - ke_before;
      return r.impulse;
    }
  }

  // ---- a surface collision ----------------------------------------------------------------

  // Particle i (p, streamed to t) against an infinitely massive surface: the collision rule, the
  // energy and angular-impulse (about the cell axis, at the contact point) bookkeeping of the
  // surface (work, dissipated, torque), the TC model.
  CollisionResult surface(std::int32_t i, Partner partner, Particle& p, const SurfaceContact& c, const ContactLaw& law,
                          double t, double& work, double& dissipated, double& torque, Totals& totals) {
    const double e_before = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    const double ke_before = 0.5 * p.mass * p.v.squaredNorm();
    const bool tc = scene_->tc > 0.0 && t - p.t_collision < scene_->tc;
    const CollisionResult r = collide_with_surface(p, c.normal, c.velocity, law, tc);
    const double e_after = 0.5 * (p.mass * p.v.squaredNorm() + p.inertia * p.w.squaredNorm());
    // Velocity and spin (their squares in e_after; the impulse is finite with the velocity) and the
    // dissipated energy finite, before anything is booked or logged.
    if (!finite(e_after + r.dissipated)) [[unlikely]]
      engine_errors::non_finite_collision(i, p, partner, nullptr, t, totals.events, r.impulse, *scene_);
    if constexpr (Dissipative) {
      totals.ke_integral += ke_now_ * (t - ke_time_);
      ke_time_ = t;
      ke_now_ += 0.5 * p.mass * p.v.squaredNorm() - ke_before;
    }
    work += e_after - e_before;
    dissipated += r.dissipated;
    torque += c.point.z() * r.impulse.x() - c.point.x() * r.impulse.z();
    p.t_collision = t;
    ++p.counter;
    return r;
  }
  // ---- the inelastic-collapse guards (docs/walls.md) ---------------------------------------

  // A particle whose successive collisions (with any partner: particle, wall or glued sphere)
  // come ever closer in time, max_streak times in a row.
  void guard(std::int32_t i, double t, Partner partner, const Totals& totals) {
    // Elastic smooth spheres lose no energy: no collapse to guard against (20 B per particle).
    if constexpr (!Dissipative) return;
    const double dt = t - last_collision_[i];
    if (dt < last_interval_[i] || dt == 0.0) {
      if (++streak_[i] >= collapse::max_streak) [[unlikely]]
        streak_collapse(i, dt, t, partner, totals);
    } else {
      streak_[i] = 0;
    }
    last_interval_[i] = dt;
    last_collision_[i] = t;
  }

  // More than rate_events events within rate_window of simulated time.
  void guard_rate(const Event& e, const Totals& totals) {
    recent_[totals.events % recent_.size()] = e.owner;
    if (totals.events - rate_events_ < collapse::rate_events) return;
    if (e.t - rate_time_ < collapse::rate_window) [[unlikely]]
      rate_collapse(e, totals);
    rate_events_ = totals.events;
    rate_time_ = e.t;
  }

  // x - x is +0 for a finite x and NaN otherwise (no -ffinite-math-only: never folded). A sum of
  // numbers is finite exactly when each is: the speeds stay below 1e100 <d>/s, so no sum of finite
  // ones overflows.
  static bool finite(double x) { return x - x == 0.0; }

 private:
  // The guards' messages (out of line: the checks stay small enough to be inlined in the loop).
  __attribute__((cold, noinline)) void streak_collapse(std::int32_t i, double dt, double t, Partner partner,
                                                       const Totals& totals) const {
    std::ostringstream msg;
    msg.precision(17);
    msg << "inelastic collapse: particle " << i << " collided " << streak_[i]
        << " times in a row at ever shorter intervals (last " << dt << " s, with " << partner.name() << ") at t = " << t
        << " s (event " << totals.events << ")" << collapse_remedy();
    throw SimulationError(msg.str());
  }
  __attribute__((cold, noinline)) void rate_collapse(const Event& e, const Totals& totals) const {
    // The particles most often involved in the recent events.
    std::array<std::int32_t, 64> ids = recent_;
    std::sort(ids.begin(), ids.end());
    std::ostringstream who;
    int shown = 0;
    for (std::size_t k = 0; k < ids.size() && shown < 4;) {
      std::size_t m = k;
      while (m < ids.size() && ids[m] == ids[k]) ++m;
      if (m - k >= 8) who << (shown++ ? ", " : "") << "particle " << ids[k] << " (" << m - k << " of the last 64)";
      k = m;
    }
    std::ostringstream msg;
    msg.precision(17);
    msg << "inelastic collapse: " << totals.events - rate_events_ << " events within " << e.t - rate_time_
        << " s of simulated time, up to t = " << e.t << " s (event " << totals.events << "; last event of particle "
        << e.owner << ", " << (e.kind == EventKind::pair ? Partner::particle(e.partner).name() : std::string("not a pair"))
        << (shown ? "; most involved: " + who.str() : std::string()) << ")";
    if (scene_->dissipates()) msg << collapse_remedy();
    throw SimulationError(msg.str());
  }

  // What the collapse guards' messages advise for a dissipative run (the TC model acts on wall
  // and glued contacts too, so elastic, smooth particles between dissipative walls get it).
  std::string collapse_remedy() const {
    if (!(scene_->tc > 0.0)) return "; enable the TC model (run.tc, e.g. 1e-6 s) or raise the restitution";
    std::ostringstream m;
    m << "; raise run.tc (now " << scene_->tc << " s) or the restitution";
    return m.str();
  }

  const Scene* scene_;
  double ke_now_ = 0.0, ke_time_ = 0.0;
  // Collapse guard (diagnostics only: never read by the dynamics).
  std::vector<double> last_collision_, last_interval_;
  std::vector<std::uint32_t> streak_;
  std::array<std::int32_t, 64> recent_{};
  double rate_time_ = 0.0;
  std::uint64_t rate_events_ = 0;
};

using ElasticContacts = ContactLedger<false>;
using WaltonContacts = ContactLedger<true>;

}  // namespace shearcell

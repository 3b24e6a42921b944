#include "engine/simulation/engine_errors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/numerical_range.hpp"
#include "engine/scheduler/cell_search.hpp"

namespace shearcell::engine_errors {

namespace {

const char* kind_name(EventKind k) {
  switch (k) {
    case EventKind::pair: return "pair collision";
    case EventKind::wall: return "wall collision";
    case EventKind::glued: return "glued collision";
    case EventKind::cell: return "cell crossing";
    case EventKind::horizon: return "horizon";
    case EventKind::shell: return "shell exit";
    case EventKind::none: break;
  }
  return "start or controller step";
}

void state(std::ostringstream& m, std::int32_t i, const Particle& p) {
  m << "particle " << i << " velocity (" << p.v.x() << ", " << p.v.y() << ", " << p.v.z() << "), spin (" << p.w.x()
    << ", " << p.w.y() << ", " << p.w.z() << ")";
}

// The fastest wall in the scene (the configuration refuses scenes faster than the doubles hold,
// so a state from elsewhere or round-off remains).
std::string likely_cause(const Scene& s) {
  double v = std::abs(s.top_omega) * s.r_outer;
  std::string what = "the top wall's |Omega| R_o";
  const auto faster = [&](double x, const char* name) {
    if (x > v) v = x, what = name;
  };
  faster(std::abs(s.bottom_omega) * s.r_outer, "the bottom wall's |Omega| R_o");
  if (s.bottom_mode == BottomMode::oscillating) faster(s.amplitude * s.angular_frequency, "the oscillating bottom's A omega");
  if (s.bottom_mode == BottomMode::stress) faster(s.stress_vmax, "the stress-controlled bottom's speed");
  std::ostringstream m;
  m.precision(3);
  if (s.geometry == Geometry::periodic) {
    m << "a state with particles faster than the doubles hold (init.from, a checkpoint), or round-off: please report "
         "(configuration and run directory)";
  } else if (!(v <= numerical_range::max_speed)) {
    m << "the scene's fastest speed, " << v << " <d>/s (" << what << "), is beyond the 1e+100 <d>/s the engine's "
      << "doubles hold";
  } else {
    m << "the scene's fastest wall speed is " << v << " <d>/s (" << what << "), well within what doubles hold: a "
      << "state with far faster particles (init.from, a checkpoint), or round-off: please report (configuration and "
         "run directory)";
  }
  return m.str();
}

}  // namespace

void non_finite_collision(std::int32_t i, const Particle& p, Partner partner, const Particle* q, double t,
                          std::uint64_t event, const Vec3& impulse, const Scene& scene) {
  std::ostringstream m;
  m.precision(17);
  m << "non-finite outcome of a collision of particle " << i << " with " << partner.name() << " at t = " << t
    << " s (event " << event << ", a " << partner.collision() << " collision): ";
  state(m, i, p);
  if (q) {
    m << "; ";
    state(m, partner.index, *q);
  }
  m << "; impulse (" << impulse.x() << ", " << impulse.y() << ", " << impulse.z() << "); likely cause: ";
  // A sphere far below the contact resolution (no configuration draws one): its spin jumps ~1/radius.
  const double tiny = 0.5 * numerical_range::contact_resolution;
  const bool p_tiny = p.radius < tiny, q_tiny = q && q->radius < tiny;
  if (p_tiny || q_tiny)
    m << "particle " << (p_tiny ? i : partner.index) << "'s radius, " << (p_tiny ? p.radius : q->radius)
      << " <d>, is below the contact resolution (a state from init.from or a checkpoint; the configuration draws "
         "no diameter below particles.d_min >= 1e-9)";
  else
    m << likely_cause(scene);
  throw SimulationError(m.str());
}

void failed_prediction(std::int32_t i, const Particle& p, double t, std::uint64_t event, EventKind executing,
                       const char* what, const Scene& scene) {
  std::ostringstream m;
  m.precision(17);
  m << "cannot predict the next wall or glued contact of particle " << i << " at t = " << t << " s (event " << event
    << ", after a " << kind_name(executing) << "; velocity (" << p.v.x() << ", " << p.v.y() << ", " << p.v.z()
    << ")): " << what << "; likely cause: " << likely_cause(scene);
  throw SimulationError(m.str());
}

void no_event(std::int32_t i, const Particle& p, double t, std::uint64_t event, const Scene& scene) {
  std::ostringstream m;
  m.precision(17);
  m << "no next event for particle " << i << " at t = " << t << " s (event " << event
    << ") although it moves (velocity (" << p.v.x() << ", " << p.v.y() << ", " << p.v.z()
    << ")): its contact times were not numbers; likely cause: " << likely_cause(scene);
  throw SimulationError(m.str());
}

}  // namespace shearcell::engine_errors

namespace shearcell {

void outside_grid(std::size_t i, std::int64_t cell, std::size_t cells) {
  throw StateError("state: particle " + std::to_string(i) + " is in cell " + std::to_string(cell) +
                   ", outside the grid of " + std::to_string(cells) + " cells");
}

std::string Partner::name() const {
  switch (kind) {
    case Kind::particle: return "particle " + std::to_string(index);
    case Kind::wall: return std::string(wall_name(static_cast<WallId>(index))) + " wall";
    case Kind::glued: return "glued particle " + std::to_string(index);
  }
  return "?";
}

const char* Partner::collision() const {
  switch (kind) {
    case Kind::particle: return "pair";
    case Kind::wall: return "wall";
    case Kind::glued: return "glued";
  }
  return "?";
}

}  // namespace shearcell

#pragma once
// The stress-controlled (constant-pressure) bottom wall of docs/model.md. Time is cut into intervals
// [t0 + k dtau, t0 + (k+1) dtau); at the start of each the controller measures the normal stress
// sigma = J / (A_base dtau) from the normal impulse J the particles put on the bottom wall during
// the previous interval, and sets the wall's velocity for the whole interval:
//   -vmax if sigma > target + band/2,  +vmax if sigma < target - band/2,  0 otherwise
// (+y is into the cell). The wall moves linearly within an interval, so contacts are closed-form;
// predictions are bounded by the end of the current interval, and a controller step re-predicts
// the particles the wall can reach in the new one (boundary_couette.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "physics/bottom_motion.hpp"
#include "physics/free_flight.hpp"
#include "physics/particle.hpp"
#include "physics/surface_contact.hpp"

namespace shearcell {

// The controller's state: plain data, checkpointed with the run (EngineState).
struct ControllerState {
  std::int64_t steps = 0;  // controller steps taken; the next one is at origin + steps * dtau
  double origin = 0.0;     // t0 (s); a state with steps = 0 starts at its own time
  double y = 0.0;          // wall position at the last step, origin + (steps - 1) dtau (<d>)
  double v = 0.0;          // wall velocity since the last step (<d>/s)
  double impulse = 0.0;    // normal impulse on the wall since the last step (rho_s <d>^4/s)
  bool operator==(const ControllerState&) const = default;
};

// The controller's rule: the wall velocity for a measured stress.
struct StressRule {
  double target = 0.0;  // sigma-bar
  double band = 0.0;    // delta-sigma (full width of the dead band)
  double vmax = 0.0;    // v-bar_b
  double velocity(double sigma) const {
    if (sigma > target + 0.5 * band) return -vmax;
    if (sigma < target - 0.5 * band) return vmax;
    return 0.0;
  }
};

struct StressBottomWall {
  double omega = 0.0;     // rotation about +y (rad/s)
  double t_start = 0.0;   // current interval [t_start, t_end)
  double t_end = 0.0;
  double y = 0.0;         // position at t_start
  double v = 0.0;         // velocity in the interval

  // Earliest contact within the current interval (the wall's motion after t_end is not known
  // yet), or +inf.
  double predict(const Particle& p, double /*t_in*/, double /*t_out*/) const {
    const double u = p.v.y() - v;  // approach speed < 0, resolvable (flight::resolution)
    if (!(u < -flight::resolution * (std::abs(p.v.y()) + std::abs(v)))) return flight::never;
    const double t_ref = std::max(p.t, t_start);
    const double gap = p.r.y() + p.v.y() * (t_ref - p.t) - p.radius - position(t_ref);
    const double t = gap <= 0.0 ? t_ref : t_ref + gap / -u;
    return t < t_end ? t : flight::never;
  }
  SurfaceContact contact(const Particle& p, double t) const {
    const Vec3 point(p.r.x(), position(t), p.r.z());
    Vec3 u = rotating_surface_velocity(omega, point);
    u.y() = v;
    return {Vec3(0.0, 1.0, 0.0), point, u};
  }
  double position(double t) const { return glide(y, v, t_start, t); }
  double velocity(double) const { return v; }
};

}  // namespace shearcell

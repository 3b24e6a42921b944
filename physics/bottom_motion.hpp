#pragma once
// The bottom wall's height y_b(t), written once for each mode (docs/model.md, "Walls"):
// fixed at 0; oscillating, y_b = A sin(omega t + phi); stress-controlled, moving linearly from
// each controller step. The engine's walls, the observers, the offline re-binning and a new run
// continuing another's state all take it from here.
#include <algorithm>
#include <cmath>
#include <span>

#include "physics/cell_model.hpp"
#include "physics/rotation.hpp"

namespace shearcell {

// y_b(t) = A sin(omega t + phi). The phase is reduced in long double at the time asked
// (reduced_phase): accurate at the hundreds of seconds of a long run.
struct Oscillation {
  double amplitude = 0.0;          // A (<d>)
  double angular_frequency = 0.0;  // omega (rad/s)
  double phase = 0.0;              // phi (rad)

  double phase_at(double t) const { return reduced_phase(angular_frequency, t, phase); }
  // Height and velocity at the phase psi (the contact searches step psi in their own local time).
  double height_at_phase(double psi) const { return amplitude * std::sin(psi); }
  double velocity_at_phase(double psi) const { return amplitude * angular_frequency * std::cos(psi); }
  double position(double t) const { return height_at_phase(phase_at(t)); }
  double velocity(double t) const { return velocity_at_phase(phase_at(t)); }
};

// A wall at height y0 at time t0 moving with velocity v: the stress-controlled wall between two
// controller steps.
inline double glide(double y0, double v, double t0, double t) { return y0 + v * (t - t0); }

// One step of the stress controller as the run file logs it (/controller): at t the wall is at yb
// and moves with vb until the next step; sigma is the stress measured over the interval before.
struct ControllerRow {
  double t = 0, yb = 0, vb = 0, sigma = 0;
  bool operator==(const ControllerRow&) const = default;
};

// The stress-controlled wall's height at t from its steps (rows in time order): the last step at
// or before t and the wall's velocity since it; before the first step the first row's height,
// with no rows 0 (the wall's rest position).
inline double controller_bottom_at(std::span<const ControllerRow> rows, double t) {
  if (rows.empty()) return 0.0;
  auto it = std::upper_bound(rows.begin(), rows.end(), t, [](double v, const ControllerRow& r) { return v < r.t; });
  if (it == rows.begin()) return rows.front().yb;
  --it;
  return glide(it->yb, it->vb, it->t, t);
}

// The bottom's height for any mode; `steps` (the stress-controlled mode's log) must outlive it.
struct BottomMotion {
  BottomMode mode = BottomMode::fixed;
  Oscillation oscillation;
  std::span<const ControllerRow> steps;

  double position(double t) const {
    switch (mode) {
      case BottomMode::oscillating: return oscillation.position(t);
      case BottomMode::stress: return controller_bottom_at(steps, t);
      case BottomMode::fixed: break;
    }
    return 0.0;
  }
};

}  // namespace shearcell

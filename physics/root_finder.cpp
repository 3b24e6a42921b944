#include "physics/root_finder.hpp"

#include "core/text.hpp"

namespace shearcell::root_detail {

double safe_step(double excess, double slope, double F1, double F2) {
  constexpr double infinity = std::numeric_limits<double>::infinity();
  // A measured slope beyond the bound means the bound is off by round-off; never trust it less
  // than the measurement.
  const double F1e = F1 > -slope ? F1 : -slope;
  if (!(F2 > 0.0)) {
    // f'' >= 0: f' never drops below the current slope.
    return slope < 0.0 ? excess / -slope : infinity;
  }
  // Quadratic part: excess + slope s - F2 s^2 / 2 = 0, positive root without cancellation.
  const double root = std::sqrt(slope * slope + 2.0 * F2 * excess);
  const double s_quadratic = slope >= 0.0 ? (slope + root) / F2 : 2.0 * excess / (root - slope);
  // The quadratic bound holds until its slope slope - F2 s reaches -F1; after that the
  // Lipschitz bound (slope -F1) is the stronger one.
  const double s_switch = (slope + F1e) / F2;
  if (s_quadratic <= s_switch) return s_quadratic;
  if (!(F1e > 0.0)) return infinity;
  const double excess_at_switch = excess - (F1e - slope) * (F1e + slope) / (2.0 * F2);
  return s_switch + excess_at_switch / F1e;
}

void throw_no_convergence(double t, double value, double slope, double t_lo, double t_hi, double F1,
                          double F2, double tolerance) {
  throw RootSearchError("earliest_root: no convergence after " + std::to_string(max_evaluations) +
                        " evaluations at t = " + shortest_text(t) + " (gap " + shortest_text(value) +
                        ", slope " + shortest_text(slope) + ") on [" + shortest_text(t_lo) + ", " +
                        shortest_text(t_hi) + "], |f'| <= " + shortest_text(F1) + ", f'' >= -" +
                        shortest_text(F2) + ", tolerance " + shortest_text(tolerance));
}

void throw_not_finite(double t, double value, double slope) {
  throw RootSearchError("earliest_root: contact function is not finite at t = " + shortest_text(t) +
                        " (gap " + shortest_text(value) + ", slope " + shortest_text(slope) + ")");
}

void check_arguments(double t_lo, double t_hi, double F1, double F2, double tolerance) {
  auto bad = [&](const char* what, double v, const char* expected) {
    throw std::invalid_argument(std::string("earliest_root: ") + what + " = " + shortest_text(v) +
                                ": must be " + expected);
  };
  // Numbers out of the doubles' range (a state or scene beyond what they hold): the simulation
  // cannot go on. The slope bound may be +inf (no bound): the steps then only use the curvature.
  auto not_finite = [&](const char* what, double v) {
    throw RootSearchError(std::string("earliest_root: ") + what + " = " + shortest_text(v) + " is not finite");
  };
  if (!std::isfinite(t_lo)) not_finite("t_lo", t_lo);
  if (!std::isfinite(t_hi)) not_finite("t_hi", t_hi);
  if (std::isnan(F1)) not_finite("fprime_bound", F1);
  if (!std::isfinite(F2)) not_finite("fsecond_bound", F2);
  if (!(t_hi >= t_lo)) bad("t_hi", t_hi, ">= t_lo");
  if (!(F1 >= 0.0)) bad("fprime_bound", F1, ">= 0");
  if (!(F2 >= 0.0)) bad("fsecond_bound", F2, ">= 0");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    bad("tolerance", tolerance, "finite and > 0 (in <d>)");
}

}  // namespace shearcell::root_detail

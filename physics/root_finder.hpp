#pragma once
// Earliest root of a smooth, non-polynomial contact function ("gap") with guaranteed bounds:
// the oscillating bottom wall and free–glued-particle contacts (docs/model.md). The guarantees and the
// measured cost are in docs/root-finder.md.
//
// The gap f(t) is a signed distance (positive = apart, in <d>); the caller supplies f and f'
// and two bounds valid on the searched interval:
//   |f'(t)| <= F1   (slope bound)
//   f''(t) >= -F2   (curvature bound; |f''| <= F2 is the usual way to get one, but only the
//                    lower side is used, so a tighter one-sided bound may be passed)
//
// The event searched for is the earliest instant at which the pair is in contact and
// approaching, f <= 0 with f' < 0 (stable event detection, Bannerman et al. 2014): a pair that
// starts overlapping but separating is left alone until it comes back, and an exactly tangent
// touch (f = 0 with f' = 0, no normal velocity) is not an event.
//
// Method: from a point t where f(t) > L >= 0 the function cannot reach the level L before
// t + h, where h is the first positive root of the lower bound
//   B(s) = f(t) - L + ∫_0^s max(f'(t) - F2 u, -F1) du
// (quadratic while the slope bound f' >= f'(t) - F2 s is the stronger one, then linear). Steps of
// that length never jump over a root, converge quadratically onto a simple root and, for a
// near-tangent pass, resolve the minimum exactly as far as the bounds require: the iteration
// keeps stepping across a minimum that stays above L and lands on the first crossing otherwise.
// While f > tolerance the target level is L = tolerance / 2, so every iterate keeps a margin of
// tolerance / 2 against round-off in f; the search stops at the first iterate with
// f <= tolerance and f' < 0.
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "core/error.hpp"

namespace shearcell {

// One evaluation of a contact function: the gap f(t) (<d>) and its time derivative f'(t) (<d>/s).
struct GapSample {
  double value;
  double slope;
};

// Bounds of a contact function on an interval: |f'| <= slope, f'' >= -curvature.
struct GapBounds {
  double slope;      // <d>/s
  double curvature;  // <d>/s^2
};

struct RootSearchStats {
  int evaluations = 0;  // calls of the contact function
};

// A search that met numbers it cannot work with (a non-finite bound, interval end or gap) or did
// not converge: the simulation cannot go on. The engine adds which particle, event and time.
struct RootSearchError : SimulationError {
  using SimulationError::SimulationError;
};

namespace root_detail {

inline constexpr int max_evaluations = 1'000'000;

// First positive root of  excess + ∫_0^s max(slope - F2 u, -F1) du  (excess > 0), +inf if the
// bound never reaches zero.
double safe_step(double excess, double slope, double F1, double F2);

[[noreturn]] void throw_no_convergence(double t, double value, double slope, double t_lo,
                                       double t_hi, double F1, double F2, double tolerance);
[[noreturn]] void throw_not_finite(double t, double value, double slope);
void check_arguments(double t_lo, double t_hi, double F1, double F2, double tolerance);

}  // namespace root_detail

// The earliest t in [t_lo, t_hi] (a finite interval) at which f is within `tolerance` of contact
// and approaching.
//
// f(t) must return a GapSample. Guarantees, given valid bounds (F1, F2) on [t_lo, t_hi] and up to
// round-off in evaluating f (which the tolerance / 2 margin absorbs while |error| < tolerance / 2):
//  * a returned t satisfies f(t) <= tolerance and f'(t) < 0, and t is never later than the
//    earliest instant with f <= 0 and f' < 0 (the true contact): the particle is never moved
//    through the surface, it is at most `tolerance` away from it when the event executes;
//  * nullopt means no instant of [t_lo, t_hi] has f <= 0 with f' < 0: no contact, grazing or
//    not, is missed;
//  * a pass whose minimum gap lies in (0, tolerance] may be reported as a contact (at the
//    instant it is within tolerance and approaching), a pass whose minimum gap exceeds tolerance
//    is never reported;
//  * t_lo itself is returned only if f(t_lo) <= tolerance and f'(t_lo) < 0 ("overlapping and
//    approaching collides now"); a pair in contact but separating at t_lo is not re-collided.
// Throws RootSearchError (a SimulationError) if more than root_detail::max_evaluations evaluations
// are needed (which valid bounds make unreachable in practice) rather than hanging, or if a bound,
// an interval end or the function is not finite; std::invalid_argument for arguments no numbers
// can produce (negative bounds, t_hi < t_lo, a tolerance outside (0, inf)).
template <class F>
std::optional<double> earliest_root(F&& f, double t_lo, double t_hi, double fprime_bound,
                                    double fsecond_bound, double tolerance,
                                    RootSearchStats* stats = nullptr) {
  root_detail::check_arguments(t_lo, t_hi, fprime_bound, fsecond_bound, tolerance);
  constexpr double infinity = std::numeric_limits<double>::infinity();
  const double F1 = fprime_bound;
  const double F2 = fsecond_bound;
  const double level = 0.5 * tolerance;
  double t = t_lo;
  for (int n = 1;; ++n) {
    const GapSample s = f(t);
    if (stats) stats->evaluations = n;
    if (!std::isfinite(s.value) || !std::isfinite(s.slope))
      root_detail::throw_not_finite(t, s.value, s.slope);
    if (s.value <= tolerance && s.slope < 0.0) return t;
    if (t >= t_hi) return std::nullopt;
    if (n >= root_detail::max_evaluations)
      root_detail::throw_no_convergence(t, s.value, s.slope, t_lo, t_hi, F1, F2, tolerance);
    double h;
    if (s.value > tolerance) {
      h = root_detail::safe_step(s.value - level, s.slope, F1, F2);
    } else if (s.value > 0.0) {
      // Within tolerance but not approaching (e.g. just after a collision): keep f > 0.
      h = root_detail::safe_step(s.value, s.slope, F1, F2);
    } else {
      // In contact and separating (slope >= 0): f' >= slope - F2 s stays >= 0 for s <= slope/F2,
      // so no approach can start before that.
      h = F2 > 0.0 ? s.slope / F2 : infinity;
    }
    double next = t + h;
    if (!(next > t)) next = std::nextafter(t, infinity);  // progress by at least one ulp
    t = next < t_hi ? next : t_hi;
  }
}

}  // namespace shearcell

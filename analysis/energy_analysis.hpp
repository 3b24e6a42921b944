#pragma once
// The scaled-energy series (docs/analysis.md, the paper's figs. bnosh5, bnosh3):
//  * steady level: mean over the last `steady_fraction` of the time span, with a blocking
//    (Flyvbjerg-Petersen) standard error: samples are averaged in pairs repeatedly; at each level
//    the standard error of the mean is sqrt(var / (n_blocks - 1)); the estimate is the largest
//    value over the levels that keep at least 16 blocks (the plateau for correlated data).
//  * tangent method: the series is smoothed by a centred moving average of `smooth` samples (odd;
//    truncated symmetrically at the ends), its slope at sample i is the central difference
//    (s[i+h] - s[i-h]) / (t[i+h] - t[i-h]) with h = max(1, smooth/2), and the tangent is taken at
//    the sample of maximum slope before the steady window.
//    t_c = where the tangent crosses zero, t_e = where it reaches the steady level. A crossing
//    outside the analysed series [t.front(), t.back()] is not a time the run shows: it is
//    reported as none (NaN) with the reason in t_c_none / t_e_none, the crossing itself kept in
//    tangent_zero / tangent_steady (e.g. t_c = -4.2 s: the energy rises from the series' start).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace shearcell::analysis {

struct SteadyLevel {
  double mean = 0.0;
  double error = 0.0;       // blocking standard error
  double t_from = 0.0;      // s: start of the averaged part
  std::uint64_t n_samples = 0;
};

struct TangentSpec {
  double steady_fraction = 0.25;  // last fraction of the time span taken as steady state
  int smooth = 0;                 // moving-average width in samples (odd); 0: n/50 made odd, >= 1
};

// The tangent method finds no rise: the scaled energy never increases before the steady window
// (a run that never leaves its initial state, e.g. mu_w below mu_c), or only by less than its
// plateau's fluctuations (a run whose energy just falls to its level). A physical outcome of the
// run, which the across-run fits report and leave out, not bad input.
struct NoTransition : InputError {
  using InputError::InputError;
};

struct TangentResult {
  SteadyLevel steady;
  double t_max_slope = 0.0;  // s
  double e_max_slope = 0.0;  // smoothed energy there
  double slope = 0.0;        // 1/s
  double t_c = 0.0;          // s; NaN when the crossing is outside the series (t_c_none says why)
  double t_e = 0.0;          // s; NaN likewise (t_e_none)
  double tangent_zero = 0.0;    // s: where the tangent crosses zero, inside the series or not
  double tangent_steady = 0.0;  // s: where it reaches the steady level
  std::string t_c_none, t_e_none;  // empty when t_c / t_e lie inside the series
  int smooth = 1;
};

double blocking_error(std::span<const double> x);
SteadyLevel steady_level(std::span<const double> t, std::span<const double> e, double steady_fraction);
std::vector<double> moving_average(std::span<const double> x, int width);
TangentResult tangent_method(std::span<const double> t, std::span<const double> e, const TangentSpec& spec = {});

}  // namespace shearcell::analysis

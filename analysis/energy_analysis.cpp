#include "analysis/energy_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "analysis/format.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

double blocking_error(std::span<const double> x) {
  std::vector<double> b(x.begin(), x.end());
  double best = 0.0;
  bool first = true;
  while (b.size() >= 16 || first) {
    const double n = static_cast<double>(b.size());
    if (b.size() < 2) break;
    double mean = 0.0;
    for (double v : b) mean += v;
    mean /= n;
    double var = 0.0;
    for (double v : b) var += (v - mean) * (v - mean);
    var /= n;
    best = std::max(best, std::sqrt(var / (n - 1.0)));
    first = false;
    std::vector<double> next(b.size() / 2);
    for (std::size_t i = 0; i < next.size(); ++i) next[i] = 0.5 * (b[2 * i] + b[2 * i + 1]);
    b.swap(next);
  }
  return best;
}

SteadyLevel steady_level(std::span<const double> t, std::span<const double> e, double steady_fraction) {
  if (t.size() != e.size()) throw InputError("energy: time and energy series differ in length");
  if (t.size() < 2) throw InputError("energy: " + std::to_string(t.size()) + " samples; need at least 2");
  if (!(steady_fraction > 0.0 && steady_fraction <= 1.0)) {
    std::ostringstream s;
    s << "--steady-fraction = " << steady_fraction << ": must be in (0, 1]";
    throw InputError(s.str());
  }
  const double t_from = t.back() - steady_fraction * (t.back() - t.front());
  const auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t_from) - t.begin());
  const std::span<const double> tail = e.subspan(std::min(first, e.size() - 1));
  SteadyLevel s;
  s.t_from = t[std::min(first, t.size() - 1)];
  s.n_samples = tail.size();
  for (double v : tail) s.mean += v;
  s.mean /= static_cast<double>(tail.size());
  s.error = blocking_error(tail);
  return s;
}

std::vector<double> moving_average(std::span<const double> x, int width) {
  const auto n = static_cast<std::int64_t>(x.size());
  const std::int64_t h = std::max(width, 1) / 2;
  std::vector<double> out(x.size());
  // Prefix sums make every window O(1); the window shrinks symmetrically near the ends.
  std::vector<double> prefix(x.size() + 1, 0.0);
  for (std::int64_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int64_t r = std::min({h, i, n - 1 - i});
    out[i] = (prefix[i + r + 1] - prefix[i - r]) / static_cast<double>(2 * r + 1);
  }
  return out;
}

TangentResult tangent_method(std::span<const double> t, std::span<const double> e, const TangentSpec& spec) {
  TangentResult r;
  r.steady = steady_level(t, e, spec.steady_fraction);
  if (t.size() < 3) throw InputError("energy: fewer than 3 samples for the tangent method");
  int w = spec.smooth > 0 ? spec.smooth : static_cast<int>(t.size() / 50);
  if (w % 2 == 0) ++w;
  r.smooth = w;
  const std::vector<double> s = moving_average(e, w);
  // Slope over the smoothing half-width h: a central difference of the smoothed series whose
  // baseline matches the smoothing, so the noise left after smoothing is not amplified.
  const std::size_t h = std::max<std::size_t>(1, static_cast<std::size_t>(w / 2));
  // The rise the tangent belongs to: from the smoothed minimum before the steady window (after
  // an initial transient's fall, or at the end of a metastable state) to where the smoothed curve
  // first reaches the steady level. A steeper fluctuation on the plateau after that is not the
  // rise (the paper's tangent is "at the point where the energy increase rate is maximum" of the
  // transition); if the curve never reaches the level before the steady window, the search runs
  // to the window as before.
  std::size_t end = h;
  while (end + h < t.size() && t[end] < r.steady.t_from) ++end;
  // No sample has a full slope window before the steady window (a smoothing as wide as the series).
  if (end <= h)
    throw NoTransition("energy: the scaled energy never increases before the steady window (no sample with a "
                       "full slope window of " + std::to_string(2 * h + 1) + " samples before it); no tangent");
  std::size_t lowest = h;
  for (std::size_t i = h; i < end; ++i)
    if (s[i] < s[lowest]) lowest = i;
  for (std::size_t i = lowest; i < end; ++i)
    if (s[i] >= r.steady.mean) {
      end = std::min(end, i + 1);
      break;
    }
  // A rise no larger than the smoothed curve's own fluctuation on the plateau (three standard
  // deviations over the steady window) is noise: a cell whose energy only falls to its level has
  // no transition.
  // (The steady window is steady_level's: its last n_samples samples.)
  const std::span<const double> plateau = std::span<const double>(s).last(r.steady.n_samples);
  double mean = 0.0, var = 0.0;
  for (double v : plateau) mean += v;
  mean /= static_cast<double>(plateau.size());
  for (double v : plateau) var += (v - mean) * (v - mean);
  const double spread = plateau.size() > 1 ? std::sqrt(var / static_cast<double>(plateau.size() - 1)) : 0.0;
  if (!(r.steady.mean - s[lowest] > 3.0 * spread))
    throw NoTransition("energy: the scaled energy never increases above its plateau's fluctuations before the "
                       "steady window; no tangent");
  std::size_t best = 0;
  double best_slope = -1e300;
  for (std::size_t i = std::max(h, lowest); i < end; ++i) {
    const double slope = (s[i + h] - s[i - h]) / (t[i + h] - t[i - h]);
    if (slope > best_slope) {
      best_slope = slope;
      best = i;
    }
  }
  if (best == 0 || !(best_slope > 0.0))
    throw NoTransition("energy: the scaled energy never increases before the steady window; no tangent");
  r.t_max_slope = t[best];
  r.e_max_slope = s[best];
  r.slope = best_slope;
  r.tangent_zero = r.t_max_slope - r.e_max_slope / r.slope;
  r.tangent_steady = r.t_max_slope + (r.steady.mean - r.e_max_slope) / r.slope;
  r.t_c = r.tangent_zero;
  r.t_e = r.tangent_steady;
  const std::string range = "the series [" + fmt(t.front()) + ", " + fmt(t.back()) + "] s";
  if (!(r.t_c >= t.front())) {
    r.t_c_none = "the tangent crosses 0 at t = " + fmt(r.tangent_zero) + " s, before " + range +
                 ": the energy rises from the start";
    r.t_c = std::nan("");
  }
  if (!(r.t_e <= t.back())) {
    r.t_e_none = "the tangent reaches the steady level at t = " + fmt(r.tangent_steady) + " s, after " + range;
    r.t_e = std::nan("");
  }
  return r;
}

}  // namespace shearcell::analysis

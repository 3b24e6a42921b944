#include "analysis/window_grid.hpp"
#include "analysis/format.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace shearcell::analysis {

std::int64_t WindowGrid::count(double t_from, double t_to, double dt) {
  if (!std::isfinite(dt) || !(dt > 0.0))
    throw InputError("--dt = " + fmt(dt) + ": the averaging time must be > 0 (in s)");
  if (!std::isfinite(t_from) || !std::isfinite(t_to))
    throw InputError("time range [" + fmt(t_from) + ", " + fmt(t_to) + "): must be finite (in s)");
  if (!(t_to > t_from))
    throw InputError("time range [" + fmt(t_from) + ", " + fmt(t_to) +
                     "): empty, --to must be > --from (in s)");
  const double u = (t_to - t_from) / dt;
  if (!(u < 1e12))
    throw InputError("--dt = " + fmt(dt) + " s: " + fmt(u) + " windows in [" + fmt(t_from) + ", " + fmt(t_to) +
                     ") s, too many; use a larger --dt or a shorter range");
  return static_cast<std::int64_t>(std::floor(u * (1.0 + 1e-9)));
}

WindowGrid::WindowGrid(double t_from, double t_to, double dt)
    : t_from_(t_from), dt_(dt), n_(count(t_from, t_to, dt)) {
  if (n_ < 1)
    throw InputError("time range [" + fmt(t_from) + ", " + fmt(t_to) + ") is shorter than --dt = " +
                     fmt(dt) + " s: no whole averaging window");
}

WindowGrid WindowGrid::with_count(double t_from, double dt, std::int64_t n) {
  if (!std::isfinite(dt) || !(dt > 0.0))
    throw InputError("--dt = " + fmt(dt) + ": the averaging time must be > 0 (in s)");
  if (n < 1) throw InputError("window count " + std::to_string(n) + ": must be >= 1");
  return WindowGrid(t_from, dt, n, 0);
}

}  // namespace shearcell::analysis

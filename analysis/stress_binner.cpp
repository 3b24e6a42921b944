#include "analysis/stress_binner.hpp"

#include "analysis/hit.hpp"
#include "core/error.hpp"

namespace shearcell::analysis {

namespace {
StressSeries empty_series(const SensorLayout& layout, const CellGeometry& cell, const StressSpec& spec,
                          const WindowGrid& grid) {
  StressSeries s;
  s.n_sensors = layout.size();
  s.n_windows = grid.size();
  s.t_from = grid.t_from();
  s.dt = grid.dt();
  s.base_area = spec.wall.surface_area(cell);
  for (int k = 0; k < layout.size(); ++k) s.area.push_back(layout.area(k));
  const std::size_t n = static_cast<std::size_t>(s.n_sensors) * static_cast<std::size_t>(s.n_windows);
  // 2^27 values need ~2.7 GB here and as much again for the statistics and the result file.
  if (n > (std::size_t{1} << 27))
    throw InputError(std::to_string(s.n_sensors) + " sensors x " + std::to_string(s.n_windows) +
                     " windows: too many stress values to hold; use a larger --dt or a shorter range");
  s.jn.assign(n, 0.0);
  s.jt.assign(n, 0.0);
  s.count.assign(n, 0);
  return s;
}
}  // namespace

StressBinner::StressBinner(const SensorLayout& layout, const CellGeometry& cell, const StressSpec& spec)
    : layout_(layout),
      sel_(spec.wall),
      grid_(spec.t_from, spec.t_to, spec.dt),
      horizontal_(spec.wall.horizontal()),
      sign_(cell.tangent_sign()),
      out_(empty_series(layout, cell, spec, grid_)) {
  if (layout.horizontal() != horizontal_)
    throw InputError("sensor layout " + layout.spec() + " was built for another wall than " +
                     to_string(spec.wall.wall));
}

StressSeries reference_binning(std::span<const Hit> records, const SensorLayout& layout,
                               const CellGeometry& cell, const StressSpec& spec) {
  const WindowGrid grid(spec.t_from, spec.t_to, spec.dt);
  StressSeries s = empty_series(layout, cell, spec, grid);
  const bool horizontal = spec.wall.horizontal();
  const double sign = cell.tangent_sign();
  for (const Hit& r : records) {
    if (!spec.wall.accepts(r)) continue;
    const ImpulseParts p = impulse_parts(horizontal, sign, r.x, r.z, r.jx, r.jy, r.jz);
    for (std::int64_t w = 0; w < grid.size(); ++w) {
      if (!(r.t >= grid.start(w) && r.t < grid.start(w + 1))) continue;
      s.total_jn += p.n;
      s.total_jt += p.t;
      ++s.total_records;
      for (int k = 0; k < layout.size(); ++k) {
        if (!layout.contains(k, r.x, r.y, r.z)) continue;
        s.jn[s.at(k, w)] += p.n;
        s.jt[s.at(k, w)] += p.t;
        ++s.count[s.at(k, w)];
        ++s.sensor_records;
      }
    }
  }
  return s;
}

}  // namespace shearcell::analysis

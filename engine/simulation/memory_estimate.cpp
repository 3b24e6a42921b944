#include "engine/simulation/memory_estimate.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/machine_memory.hpp"

namespace shearcell {

MemoryEstimate estimate_memory(const Config& c, const Scene& s) {
  MemoryEstimate m;
  const double d = s.d_max;
  if (s.geometry == Geometry::periodic) {
    m.cells = (s.box[0] / d) * (s.box[1] / d) * (s.box[2] / d);
  } else {
    // The engine's grid: d_max beyond every wall, below the rest position down to the oscillation's
    // trough or, for the stress-controlled bottom, a whole height.
    const double depth = s.bottom_mode == BottomMode::stress ? s.height : s.amplitude;
    const double side = (2.0 * s.r_outer + 2.0 * d) / d;
    m.cells = side * side * ((s.y_top + depth + 2.0 * d) / d);
  }
  m.bytes = memory_estimate::base + memory_estimate::per_particle * static_cast<double>(c.particles.n) +
            memory_estimate::per_cell * m.cells;
  return m;
}

void check_memory(const Config& c) {
  const Scene scene = make_scene(c, expected_solid_volume(c));
  const MemoryEstimate m = estimate_memory(c, scene);
  const auto count = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", x);
    return std::string(buf);
  };
  // The grid's length named where its cells, not the particles, make the estimate.
  const bool cells_dominate = memory_estimate::per_cell * m.cells > memory_estimate::per_particle * c.particles.n;
  std::string key = "particles.n = " + std::to_string(c.particles.n);
  if (cells_dominate)
    key = scene.geometry == Geometry::couette && !(scene.height > 2.0 * scene.r_outer)
              ? "cell.r_outer = " + count(c.cell.r_outer)
              : volume_source(c);
  const MemoryLimit limit = memory_limit();
  const double max_cells = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  if (limit.bytes == 0 || m.bytes <= static_cast<double>(limit.bytes)) {
    if (m.cells <= max_cells) return;
    throw InputError(key + ": the cell's grid would have " + count(m.cells) + " cells of particles.d_max = " +
                     count(scene.d_max) + " <d>, more than its 32-bit indices count (2^31 - 1)");
  }
  throw InputError(key + ": a run of this size needs about " + format_bytes(m.bytes) + " (" +
                   count(static_cast<double>(c.particles.n)) + " particles at " +
                   count(memory_estimate::per_particle) + " B and " + count(m.cells) + " grid cells at " +
                   count(memory_estimate::per_cell) + " B, measured peak RSS with packing and checkpoints; "
                   "docs/reliability.md, Numerical range), more than this machine's memory (" + limit.what + ")");
}

}  // namespace shearcell

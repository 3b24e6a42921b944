#pragma once
// The peak resident memory of a new run (its packing, the run with its observers, and checkpoint
// writing), estimated from the configuration before anything is drawn or allocated, so that a run
// the machine cannot hold is refused at once: particles.n = 10^8 ended after 48 s at 4.7 GB in
// std::bad_alloc. Measured peak RSS (docs/reliability.md, "Numerical range"): a base of the libraries and
// the run file's buffers, bytes per particle, and bytes per cell of the grids of d_max over the
// cell's bounding box (the packer's, the engine's cells or window cells, the near-contact count's).
#include <cstdint>

#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"

namespace shearcell {

namespace memory_estimate {
inline constexpr double base = 32.0 * 1024 * 1024;  // B
inline constexpr double per_particle = 400.0;       // B
inline constexpr double per_cell = 40.0;            // B per grid cell of d_max
}  // namespace memory_estimate

struct MemoryEstimate {
  double cells = 0.0;  // grid cells of d_max over the cell's bounding box
  double bytes = 0.0;
};

// For the scene the configuration gives (make_scene with expected_solid_volume).
MemoryEstimate estimate_memory(const Config& config, const Scene& scene);

// Refuses (InputError naming particles.n, or the length that makes the grid large, with the
// estimate and the machine's memory: MemTotal, a lower cgroup or address-space limit) a new run
// whose estimate exceeds the memory this process may use, or whose grid has more cells than its
// 32-bit cell indices count.
void check_memory(const Config& config);

}  // namespace shearcell

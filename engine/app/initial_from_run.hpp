#pragma once
// A new run's initial state taken from another run (docs/model.md; docs/init-from.md): config.init.from names a run directory (its newest usable checkpoint), a
// checkpoint file or a run file (its snapshot config.init.snapshot). The free particles keep their
// diameters, velocities and spins and their positions at the source's time; in a Couette cell
// whose height differs from the source's (another cell.nu or cell.height, as the paper goes from
// nu = 40 % to 50 %) their heights above the bottom wall are scaled by the ratio of the two cells'
// heights and the overlaps this makes are relaxed away (relax_positions). The glued particles are
// the source's, rotated to this run's start, when the numbers agree, else drawn from the seed.
// The new run starts at run.start_time with fresh totals; it is exactly reproducible from the same
// source and seed.
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

struct StateFromRun {
  // The configuration with init.from made absolute and naming the file read (a run directory
  // becomes its checkpoint file) and init.snapshot the index used: what the run file records.
  Config config;
  EngineState state;
};

// Throws InputError (a source that does not fit this configuration: geometry, radii, periodic box,
// particle count, snapshot index) or FileError (a source that cannot be read), one line naming
// init.from.
StateFromRun state_from_run(const Config& config);

}  // namespace shearcell

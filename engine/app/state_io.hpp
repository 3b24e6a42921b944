#pragma once
// The engine state in a checkpoint, section by section (docs/checkpoints.md), so a resumed run
// continues bit for bit. Each section is declared once, in state_io.cpp (particles, engine,
// observers, totals, controller, glued) or by its observer (profiles: run_observers.cpp): its
// fields, their names, sizes, units and what a reader accepts; writing and reading walk it.
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

void store_engine_state(const EngineState& state, CheckpointData& data);
// The same fields from a running simulation, read from its particles in place (the checkpoint of a
// large run holds the particles once in the engine and once as the checkpoint's arrays).
void store_engine_state(const Simulation& sim, CheckpointData& data);
// Throws FileError naming the missing or inconsistent section or field. A checkpoint of format 1
// is read through checkpoint_in_sections (a copy of its arrays).
EngineState load_engine_state(const CheckpointData& data);

// A checkpoint in the sections of the current format: one of format 1 (shearcell 0.1.0:
// positional arrays, no sections) converted, its values moved bit for bit into the named fields
// of each section's first version (docs/checkpoints.md, "Format 1"); one of the current format
// as it is. FileError naming a format-1 field that is missing or of the wrong size.
CheckpointData checkpoint_in_sections(CheckpointData data);

// The sections of the engine state, in the order they are written (docs and tests).
std::vector<const SectionDeclaration*> engine_state_sections();

}  // namespace shearcell

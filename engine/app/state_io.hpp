#pragma once
// The engine state in a checkpoint, field by field, so a resumed run continues bit for bit.
#include "checkpoints/checkpoint_file.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {

void store_engine_state(const EngineState& state, CheckpointData& data);
// The same fields from a running simulation, read from its particles in place (the checkpoint of a
// large run holds the particles once in the engine and once as the checkpoint's arrays).
void store_engine_state(const Simulation& sim, CheckpointData& data);
// Throws FileError naming the missing or inconsistent field.
EngineState load_engine_state(const CheckpointData& data);

}  // namespace shearcell

#pragma once
// The event loop's messages for numbers beyond what doubles hold (docs/walls.md, "Numbers beyond
// what doubles hold"): each throws a one-line SimulationError naming the particle, its state, the
// event count, the time and the likely cause. Built here, outside the loop's template: a message
// builder in each of its instances grew the translation unit enough that GCC inlined less of the
// periodic loop (1.5 % fewer collisions per second, docs/journal/reliability-rounds.md).
#include <cstdint>
#include <string>

#include "physics/particle.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/event.hpp"
#include "engine/simulation/partner.hpp"

namespace shearcell::engine_errors {

// Particle i (state p) collided with `partner` (state q if a particle, else null) at t, in event
// `event`, and the outcome (velocities, spins, impulse, energies) is not finite.
[[noreturn]] void non_finite_collision(std::int32_t i, const Particle& p, Partner partner, const Particle* q,
                                       double t, std::uint64_t event, const Vec3& impulse, const Scene& scene);

// The root search predicting particle i's next wall or glued contact at t failed (`what`, from a
// RootSearchError) while the engine executed an event of kind `executing`.
[[noreturn]] void failed_prediction(std::int32_t i, const Particle& p, double t, std::uint64_t event,
                                    EventKind executing, const char* what, const Scene& scene);

// Particle i moves but no event could be predicted for it (its contact times were NaN).
[[noreturn]] void no_event(std::int32_t i, const Particle& p, double t, std::uint64_t event, const Scene& scene);

}  // namespace shearcell::engine_errors

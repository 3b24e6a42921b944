#pragma once
// Where a new run's glued particles sit on the top wall (docs/model.md, Glued particles).
#include <vector>

#include "core/rng.hpp"
#include "physics/glued_particles.hpp"

namespace shearcell {

struct Config;
struct Scene;

// Random sequential placement of config.top.glued spheres (diameters from the free particles'
// distribution) without overlap on the top plane, each sphere wholly inside R_i <= rho <= R_o.
// Throws InputError when they do not fit.
std::vector<GluedParticle> place_glued_particles(const Config& config, const Scene& scene, Rng& rng);

}  // namespace shearcell

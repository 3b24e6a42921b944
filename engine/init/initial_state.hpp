#pragma once
// Initial states (SPEC §5): polydisperse, random, non-overlapping, with random velocities of a
// given granular temperature and zero total momentum.
#include <vector>

#include "engine/core/rng.hpp"
#include "engine/particles/particle.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"

namespace shearcell {

// Diameters uniform in [d_min, d_max] (the first draws of the run's generator).
std::vector<double> draw_diameters(const Config& config, Rng& rng);

// Non-overlapping random positions for the given diameters: a lattice with the spheres shrunk to
// fit, then Monte-Carlo moves with growth of the spheres back to full size (a Monte-Carlo analogue
// of Lubachevsky–Stillinger compression). Throws InputError when the packing cannot be reached.
std::vector<Particle> random_packing(const Scene& scene, const std::vector<double>& diameters, Rng& rng);

// Gaussian velocities with <v^2>/3 = temperature and zero total momentum; zero spins.
void draw_velocities(std::vector<Particle>& particles, double temperature, Rng& rng);

// Smallest gap between two particles or a particle and a wall (negative = overlap), brute force.
double minimum_gap(const Scene& scene, const std::vector<Particle>& particles);

}  // namespace shearcell

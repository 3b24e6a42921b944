#pragma once
// Initial states (SPEC §5): polydisperse, random, non-overlapping, with random velocities of a
// given granular temperature and zero total momentum.
#include <functional>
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

// A fixed sphere the packing keeps clear of (a glued particle at the start time).
struct Obstacle {
  Vec3 centre = Vec3::Zero();
  double radius = 0.5;
};

// The free particles of a new run: random_packing's positions, kept clear of the obstacles too,
// with draw_velocities' velocities. The generator is drawn in this order: lattice sites and their
// randomisation, velocities, then draw_obstacles (the glued particles, drawn after the free
// particles). The relaxation itself draws nothing, so without obstacles the result is exactly
// random_packing followed by draw_velocities.
std::vector<Particle> initial_particles(const Scene& scene, const std::vector<double>& diameters,
                                        double temperature, Rng& rng,
                                        const std::function<std::vector<Obstacle>(Rng&)>& draw_obstacles);

// Removes the overlaps of spheres of the given diameters at `positions` (in place), kept clear of
// the obstacles: the deterministic relaxation of initial_particles (no random draws), from these
// positions instead of a lattice. Gaps afterwards >= 5e-7 of a contact distance. Throws
// InputError when the overlaps cannot be removed (a volume fraction near jamming).
void relax_positions(const Scene& scene, const std::vector<double>& diameters, std::vector<Vec3>& positions,
                     std::vector<Obstacle> obstacles);

// Gaussian velocities with <v^2>/3 = temperature and zero total momentum; zero spins.
void draw_velocities(std::vector<Particle>& particles, double temperature, Rng& rng);

// Smallest gap between two particles or a particle and a wall (negative = overlap), brute force.
double minimum_gap(const Scene& scene, const std::vector<Particle>& particles);

}  // namespace shearcell

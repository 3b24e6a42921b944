#pragma once
// Initial states (docs/model.md): polydisperse, random, non-overlapping, with random velocities of a
// given granular temperature and zero total momentum.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "physics/particle.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"

namespace shearcell {

// Diameters uniform in [d_min, d_max] (the first draws of the run's generator).
std::vector<double> draw_diameters(const Config& config, Rng& rng);

// Non-overlapping random positions for the given diameters: the sites of a simple cubic lattice
// (its spacing shrunk until N fit), randomly displaced, then relaxed to zero overlap by FIRE
// minimisation of spheres inflated by 1e-6. Throws InputError when the packing cannot be reached.
// The relaxation ends where the last overlaps vanish, so close to jamming it leaves many spheres
// almost touching; such a packing is relaxed again with the spheres inflated by 1e-2 (gaps >=
// 5e-3 of a contact distance) where that converges (docs/config.md, Dense packings).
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

// The densest packings the packer reaches (the randomised lattice relaxed by FIRE within its
// 200000 steps), measured (docs/config.md, Dense packings): in the periodic box it packed 0.635
// and failed at 0.64; walls leave a looser layer, so in the Couette cell it reaches less, the more
// wall per volume: the default cell (S/V = 0.77 per <d>) packed 0.57 and failed at 0.575, one of
// four times its height (S/V = 0.57) packed 0.58 and failed at 0.59. packing_reach is the line
// through the failures, 0.64 - 0.084 <d> S/V, with S/V = 2/(R_o - R_i) + 2/h for a packing height
// h, taken at most 0.773 per <d> (no cell with more wall was measured: a thinner one is not refused
// below 0.575, though its packing may fail after minutes, with a progress line).
constexpr double kPackingReachPeriodic = 0.64;
constexpr double kPackingReachWallSlope = 0.084;      // <d>
constexpr double kPackingReachMaxWallPerVolume = 0.773;  // per <d>
double packing_reach(const Scene& scene, double height);
// Throws InputError ("infeasible packing: ...") when the free particles' volume solid_volume would
// fill more of the scene's packing volume than packing_reach there, and then check_bottom_room.
// Above the reach the packer cannot remove the overlaps, and found so only after minutes
// (cell.nu = 0.70 in the default cell: 3.5 minutes). random_packing, initial_particles and
// relax_positions ask before they start; a new run's Simulation asks first, naming in `source`
// what sets the volume ("cell.nu = 0.7": volume_source).
void check_packing_reach(const Scene& scene, double solid_volume, const std::string& source = "");
// For an oscillating bottom: throws InputError when the room its highest position y = A leaves is
// no higher than particles.d_max, or the particles would fill more of it than packing_reach there
// (a run packed at that phase starts there, and every period the wall comes up to it). Also asked
// for a state from elsewhere (Simulation(config, state)).
void check_bottom_room(const Scene& scene, double solid_volume, const std::string& source = "");

// Removes the overlaps of spheres of the given diameters at `positions` (in place), kept clear of
// the obstacles: the deterministic relaxation of initial_particles (no random draws), from these
// positions instead of a lattice, nearly jammed results relaxed again with wider gaps alike.
// Gaps afterwards >= 5e-7 of a contact distance. Throws InputError when the overlaps cannot be
// removed (a volume fraction near jamming).
void relax_positions(const Scene& scene, const std::vector<double>& diameters, std::vector<Vec3>& positions,
                     std::vector<Obstacle> obstacles);

// Gaussian velocities with <v^2>/3 = temperature and zero total momentum; zero spins.
void draw_velocities(std::vector<Particle>& particles, double temperature, Rng& rng);

// Pairs of particles whose surfaces are less than `gap` apart at time t (each particle streamed
// there), per particle and counted for both: ~0.1 at gap = 1e-5 in a packing of the default cell
// at nu = 0.50; 3.5 at nu = 0.55 after the first relaxation, which is nearly jammed there.
double near_contacts_per_sphere(const Scene& scene, std::span<const Particle> particles, double t, double gap);
// A packing with more than kNearlyJammed neighbours per sphere within kNearContactGap <d> is
// nearly jammed: relaxed again with wider gaps (initial_particles), said by `shearcell run` if
// it stays so.
constexpr double kNearContactGap = 1e-5;
constexpr double kNearlyJammed = 1.0;

// Smallest gap between two particles or a particle and a wall (negative = overlap), brute force.
double minimum_gap(const Scene& scene, const std::vector<Particle>& particles);

}  // namespace shearcell

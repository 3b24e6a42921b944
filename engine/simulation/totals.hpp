#pragma once
// Running totals of a run: event counts and the energy and angular-momentum bookkeeping of every
// wall. Part of the checkpointed state; never read by the dynamics.
#include <array>
#include <cstdint>

namespace shearcell {

struct Totals {
  std::uint64_t events = 0;             // executed events of every kind
  std::uint64_t pair_collisions = 0;
  std::array<std::uint64_t, 4> wall_collisions{};  // by WallId (glued contacts not included)
  std::uint64_t glued_collisions = 0;
  std::uint64_t cell_crossings = 0;
  std::uint64_t stale_events = 0;       // popped events found invalid and re-predicted

  // Collisions with the walls and the glued particles; every collision (pairs too).
  std::uint64_t surface_collisions() const {
    std::uint64_t c = glued_collisions;
    for (const std::uint64_t w : wall_collisions) c += w;
    return c;
  }
  std::uint64_t collisions() const { return pair_collisions + surface_collisions(); }

  // Net energy given to the particles by each wall (kinetic energy change in its collisions),
  // and the energy dissipated in those collisions; work + dissipated = J . u (the wall's work).
  std::array<double, 4> work{};
  double work_glued = 0.0;
  std::array<double, 4> dissipated_wall{};
  double dissipated_glued = 0.0;
  double dissipated_pp = 0.0;  // in particle-particle collisions
  // y angular impulse given to the particles by each wall, about the cell axis.
  std::array<double, 4> torque{};
  double torque_glued = 0.0;

  // Collision virial sum over pair collisions, (r1 - r2) . J1, and the time integral of the
  // translational kinetic energy since `measure_from`, for the pressure of periodic scenes.
  double virial = 0.0;
  double ke_integral = 0.0;
  double measure_from = 0.0;
};

}  // namespace shearcell

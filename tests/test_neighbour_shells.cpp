// The periodic engine's two neighbour schemes, cell lists and neighbour shells
// (engine/simulation/neighbours_*.hpp), give the same trajectory bit for bit: both find the earliest
// canonical pair contact among every possible partner, and both wrap the stored positions at the
// same faces. The cell engine is itself checked against the brute-force all-pairs prediction
// (test_engine_periodic.cpp), so this compares the shells with that reference, collision by
// collision, over many shell rebuilds and wraps.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/neighbour_lists.hpp"
#include "engine/simulation/neighbours_shells.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {
namespace {

class NeighboursScope {
 public:
  ~NeighboursScope() { set_neighbour_scheme(NeighbourScheme::automatic); }
};

struct End {
  EngineState state;
  double pressure;
  std::uint64_t shell_rebuilds;
};

End run_with(NeighbourScheme scheme, const Config& config, double t_end) {
  set_neighbour_scheme(scheme);
  Simulation sim(config);
  sim.run_until(t_end);
  return End{sim.state(), sim.compressibility(), sim.shell_rebuilds()};
}

// ends: both runs' ends (cells, shells) for further checks, if wanted.
void expect_same_trajectory(const std::vector<std::string>& keys, double t_end, std::uint64_t min_collisions,
                            std::pair<End, End>* ends = nullptr) {
  NeighboursScope scope;
  const Config config = parse_config_text("", keys);
  const End cells = run_with(NeighbourScheme::cells, config, t_end);
  const End shells = run_with(NeighbourScheme::shells, config, t_end);
  if (ends) *ends = {cells, shells};
  const Totals& a = cells.state.totals;
  const Totals& b = shells.state.totals;
  ASSERT_GE(a.pair_collisions, min_collisions) << "too short a run to say much";
  EXPECT_EQ(cells.shell_rebuilds, 0u);
  EXPECT_GT(shells.shell_rebuilds, min_collisions / 100) << "the shells were not used, or hardly";
  EXPECT_EQ(a.pair_collisions, b.pair_collisions);
  EXPECT_EQ(a.virial, b.virial);
  EXPECT_EQ(a.ke_integral, b.ke_integral);
  EXPECT_EQ(a.dissipated_pp, b.dissipated_pp);
  EXPECT_EQ(a.wall_collisions, b.wall_collisions);
  EXPECT_EQ(a.work, b.work);
  EXPECT_EQ(a.dissipated_wall, b.dissipated_wall);
  EXPECT_EQ(a.torque, b.torque);
  EXPECT_EQ(cells.pressure, shells.pressure);
  EXPECT_EQ(cells.state.controller.steps, shells.state.controller.steps);
  EXPECT_EQ(cells.state.controller.y, shells.state.controller.y);
  EXPECT_EQ(cells.state.controller.v, shells.state.controller.v);
  ASSERT_EQ(cells.state.time, shells.state.time);
  ASSERT_EQ(cells.state.particles.size(), shells.state.particles.size());
  for (std::size_t i = 0; i < cells.state.particles.size(); ++i) {
    const Particle& p = cells.state.particles[i];
    const Particle& q = shells.state.particles[i];
    ASSERT_EQ(p.r, q.r) << "particle " << i;
    ASSERT_EQ(p.v, q.v) << "particle " << i;
    ASSERT_EQ(p.w, q.w) << "particle " << i;
    ASSERT_EQ(p.t, q.t) << "particle " << i;
    ASSERT_EQ(p.counter, q.counter) << "particle " << i;
  }
}

const std::vector<std::string> kElastic = {"cell.geometry=periodic", "particles.epsilon=1", "particles.mu=0"};

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& extra) {
  base.insert(base.end(), extra.begin(), extra.end());
  return base;
}

TEST(NeighbourShells, SameTrajectoryAsTheCellListsDense) {
  expect_same_trajectory(with(kElastic, {"particles.n=1000", "cell.nu=0.5", "run.seed=3"}), 2.0, 100000);
}

TEST(NeighbourShells, SameTrajectoryAsTheCellListsPolydisperseDilute) {
  // Long flights: many wraps and shell exits per collision.
  expect_same_trajectory(with(kElastic, {"particles.n=800", "cell.nu=0.1", "run.seed=4", "particles.d_min=0.6",
                                         "particles.d_max=1.4"}),
                         6.0, 20000);
}

TEST(NeighbourShells, SameTrajectoryRoughInelastic) {
  expect_same_trajectory({"cell.geometry=periodic", "particles.n=600", "cell.nu=0.45", "run.seed=5",
                          "particles.epsilon=0.9", "particles.mu=0.3"},
                         0.5, 8000);
}

// More than 8192 particles: the engine prefetches and looks ahead through the queue (the particle
// array exceeds 1 MiB), and its shells are 0.3 d_max instead of 0.25: paths the smaller boxes do
// not take.
TEST(NeighbourShells, SameTrajectoryInALargeBox) {
  expect_same_trajectory(with(kElastic, {"particles.n=10000", "cell.nu=0.4", "run.seed=9"}), 0.15, 100000);
}

// The Couette cell has neighbour shells too: no images, the walls and glued spheres predicted as
// the cell engine predicts them. The same trajectory bit for bit, walls and controller included.
// Without a root search (fixed or stress-controlled bottom, no glued particles) the shells have
// no cell events at all (the cell engine's crossings change no state); with one (an oscillating
// bottom, glued particles) the searches keep the flight window of a grid cell of d_max, whose
// crossings are then the cell engine's, one for one.
void expect_same_couette_trajectory(const std::vector<std::string>& keys, double t_end, std::uint64_t min_collisions,
                                    bool window_cells = false) {
  std::pair<End, End> ends;
  expect_same_trajectory(keys, t_end, min_collisions, &ends);
  const Totals& a = ends.first.state.totals;
  const Totals& b = ends.second.state.totals;
  EXPECT_GT(a.cell_crossings, 1000u);
  if (window_cells) {
    EXPECT_EQ(b.cell_crossings, a.cell_crossings);
    EXPECT_EQ(b.events, a.events);
  } else {
    EXPECT_EQ(b.cell_crossings, 0u) << "the shells were not used";
  }
  EXPECT_EQ(a.glued_collisions, b.glued_collisions);
  EXPECT_EQ(a.work_glued, b.work_glued);
  EXPECT_EQ(a.torque_glued, b.torque_glued);
  EXPECT_GT(b.surface_collisions(), min_collisions / 50) << "too few wall collisions to say much";
}

TEST(NeighbourShells, CouetteCellSameTrajectoryAsTheCellLists) {
  expect_same_couette_trajectory({"particles.n=800", "run.seed=3"}, 0.3, 20000);
}

TEST(NeighbourShells, CouettePolydisperseSmoothWallsSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=600", "run.seed=4", "particles.d_min=0.7", "particles.d_max=1.3",
                                  "cell.nu=0.25", "top.mu=0", "particles.epsilon=0.95"},
                                 1.2, 6000);
}

TEST(NeighbourShells, StressControlledCouetteCellSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=600", "run.seed=5", "bottom.mode=stress", "bottom.dtau=0.005"}, 0.3,
                                 10000);
}

TEST(NeighbourShells, OscillatingBottomSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=800", "run.seed=7", "bottom.mode=oscillating", "bottom.amplitude=0.3"},
                                 0.1, 20000, true);
}

TEST(NeighbourShells, GluedParticlesAndOscillatingBottomSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=1000", "run.seed=8", "top.glued=60", "bottom.mode=oscillating",
                                  "bottom.amplitude=0.3", "top.omega=-2"},
                                 0.2, 20000, true);
}

TEST(NeighbourShells, GluedParticlesUnderAStressControlledBottomSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=800", "run.seed=9", "top.glued=40", "bottom.mode=stress",
                                  "bottom.dtau=0.005"},
                                 0.2, 10000, true);
}

// A Couette cell of more than 8192 particles: the look-ahead through the queue and its hints.
TEST(NeighbourShells, LargeCouetteCellSameTrajectory) {
  expect_same_couette_trajectory({"particles.n=9000", "run.seed=6"}, 0.02, 20000);
}

// Shells by default except where a root search needs a cell's flight window (an oscillating bottom,
// glued particles: slower there, docs/journal/performance-rounds.md §14.1), where they are used only when asked;
// the cell lists whenever asked.
TEST(NeighbourShells, TheSchemeByScene) {
  NeighboursScope scope;
  const auto scene_of = [](const std::vector<std::string>& keys) {
    const Config c = parse_config_text("", keys);
    return make_scene(c, std::vector<double>(static_cast<std::size_t>(c.particles.n), 1.0));
  };
  const std::vector<std::vector<std::string>> with_windows = {
      {"particles.n=100", "bottom.mode=oscillating"}, {"particles.n=100", "top.glued=10", "bottom.mode=stress"}};
  const std::vector<std::vector<std::string>> scenes = {
      {"particles.n=100"}, {"particles.n=100", "bottom.mode=stress"}, kElastic, with_windows[0], with_windows[1]};
  for (const auto& keys : scenes) {
    set_neighbour_scheme(NeighbourScheme::automatic);
    const bool window = keys == with_windows[0] || keys == with_windows[1];
    EXPECT_EQ(engine_uses_shells(scene_of(keys)), !window) << keys.back();
    set_neighbour_scheme(NeighbourScheme::shells);
    EXPECT_TRUE(engine_uses_shells(scene_of(keys))) << keys.back();
    set_neighbour_scheme(NeighbourScheme::cells);
    EXPECT_FALSE(engine_uses_shells(scene_of(keys))) << keys.back();
  }
}

// The width rule (neighbours_shells.hpp): 0.25 d_max, or 0.3 d_max in a large box, capped where the box
// leaves less room than three grid cells of d_max + 2 w per side; zero (cell lists) exactly when
// that room is below 1e-3 d_max, whichever the box's size class.
TEST(NeighbourShells, ShellWidthByBoxSize) {
  const auto scene_of = [](const std::string& box) {
    const Config c = parse_config_text("", with(kElastic, {"cell.box=" + box, "particles.n=12", "particles.d_min=0.9",
                                                           "particles.d_max=1.1"}));
    return make_scene(c, std::vector<double>(12, 1.0));
  };
  const Scene wide = scene_of("40,40,40");
  EXPECT_DOUBLE_EQ(neighbour_shell_width(wide, false), 0.25 * 1.1);
  EXPECT_DOUBLE_EQ(neighbour_shell_width(wide, true), 0.3 * 1.1);
  EXPECT_FALSE(large_box(8192));
  EXPECT_TRUE(large_box(8193));
  // Side 4.5: room 0.5 (4.5 / 3 - 1.1) = 0.2 < 0.275: both capped alike.
  const Scene snug = scene_of("4.5,4.5,4.5");
  EXPECT_NEAR(neighbour_shell_width(snug, false), 0.2, 1e-9);
  EXPECT_EQ(neighbour_shell_width(snug, false), neighbour_shell_width(snug, true));
  // Side 3.3001, just over 3 d_max (the least a configuration allows): room 1.7e-5 <d>, below
  // 1e-3 d_max.
  const Scene tight = scene_of("3.3001,3.3001,3.3001");
  EXPECT_EQ(neighbour_shell_width(tight, false), 0.0);
  EXPECT_EQ(neighbour_shell_width(tight, true), 0.0);
}

TEST(NeighbourShells, SameTrajectoryInABoxOfBarelyThreeCells) {
  // Side 3.5 <d> for d_max = 1.1: shells of 0.033 <d>, every pair through the images.
  expect_same_trajectory(with(kElastic, {"cell.box=3.5,3.5,3.5", "particles.n=12", "run.seed=6", "particles.d_min=0.9",
                                         "particles.d_max=1.1"}),
                         60.0, 10000);
}

// Freeing the shells for a checkpoint (release_rebuildable) and building them afresh changes
// nothing of the trajectory, nor the count of events.
TEST(NeighbourShells, ReleasingAndRebuildingTheShellsChangesNothing) {
  const Config config = parse_config_text("", with(kElastic, {"particles.n=700", "cell.nu=0.45", "run.seed=8"}));
  Simulation straight(config), released(config);
  for (int k = 1; k <= 20; ++k) {
    straight.run_until(0.05 * k);
    released.run_until(0.05 * k);
    released.release_rebuildable();
    if (k % 3 == 0) released.release_rebuildable();  // twice in a row: the second is a no-op
  }
  const EngineState a = straight.state(), b = released.state();
  ASSERT_GT(a.totals.pair_collisions, 20000u);
  EXPECT_EQ(a.totals.events, b.totals.events);
  EXPECT_EQ(a.totals.virial, b.totals.virial);
  ASSERT_EQ(a.time, b.time);
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    ASSERT_EQ(a.particles[i].r, b.particles[i].r) << i;
    ASSERT_EQ(a.particles[i].v, b.particles[i].v) << i;
    ASSERT_EQ(a.particles[i].t, b.particles[i].t) << i;
  }
}

// A state with particle 17 moved to x (a damaged checkpoint with a valid checksum) is refused
// with one line naming the particle, without undefined behaviour on the way.
void expect_refused(const Config& config, const std::vector<double>& xs, const std::string& message) {
  for (const double x : xs) {
    EngineState state = Simulation(config).state();
    state.particles[17].r.x() = x;
    try {
      Simulation sim(config, std::move(state));
      sim.run_events(10);
      ADD_FAILURE() << "x = " << x << " accepted";
    } catch (const SimulationError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

TEST(NeighbourShells, AParticleFarOutsideTheBoxIsRefused) {
  expect_refused(parse_config_text("", with(kElastic, {"particles.n=200", "cell.nu=0.3", "run.seed=2"})),
                 {1e300, -1e300, std::numeric_limits<double>::infinity(), 1e6},
                 "particle 17 is outside the periodic box");
}

// Likewise in the Couette cell, whose shell grid reaches d_max beyond the walls; NaN too.
TEST(NeighbourShells, AParticleFarOutsideTheCouetteCellIsRefused) {
  expect_refused(parse_config_text("", {"particles.n=300", "run.seed=2"}),
                 {1e300, -1e300, std::numeric_limits<double>::infinity(), 1e6,
                  std::numeric_limits<double>::quiet_NaN()},
                 "particle 17 left the cell");
}

// NeighbourLists against a plain model (one std::vector per particle) over random appends,
// removals and clears that take lists far beyond the entries held in place and back: the same
// entries in the same order, spilled vectors given back and reused, and the shell fields that
// share each record (centre, radius, cell, image) never touched by the list operations.
TEST(NeighbourShells, ListsSpillAndComeBackAsAPlainModelDoes) {
  constexpr int kParticles = 40;
  std::mt19937_64 rng(20261213);
  NeighbourLists lists;
  lists.reset(kParticles);
  std::vector<std::vector<std::uint32_t>> model(kParticles);
  for (std::int32_t i = 0; i < kParticles; ++i) {
    lists.centre(i) = ShellCentre{{1.0 * i, 2.0 * i, 3.0 * i}, 0.5 + i};
    lists.cell(i) = 7 * i;
    lists.image(i) = {static_cast<std::int8_t>(i % 3 - 1), 0, 1};
  }
  std::size_t max_spilled = 0;
  for (int step = 0; step < 200000; ++step) {
    const auto i = static_cast<std::int32_t>(rng() % kParticles);
    const std::uint64_t op = rng() % 100;
    std::vector<std::uint32_t>& m = model[static_cast<std::size_t>(i)];
    // Lists grow to ~3 times the in-place capacity, then shrink (the drift turns every 20000 steps).
    const bool growing = (step / 20000) % 2 == 0;
    if (op < 2) {
      lists.clear(i);
      m.clear();
    } else if (!m.empty() && op < (growing ? 35u : 75u)) {
      const int k = static_cast<int>(rng() % m.size());
      lists.remove_at(i, k);
      m[static_cast<std::size_t>(k)] = m.back();
      m.pop_back();
    } else if (m.size() < 3 * NeighbourLists::kInline) {
      const auto e = static_cast<std::uint32_t>(rng());
      lists.append(i, e);
      m.push_back(e);
    }
    max_spilled = std::max(max_spilled, lists.spilled());
    ASSERT_EQ(lists.count(i), static_cast<int>(m.size())) << "step " << step;
    ASSERT_TRUE(std::equal(m.begin(), m.end(), lists.row(i))) << "step " << step << ", particle " << i;
    if (!m.empty()) {
      const auto j = static_cast<std::int32_t>(m[static_cast<std::size_t>(rng() % m.size())] >> kImageBits);
      const int k = lists.position(i, j);
      ASSERT_EQ(lists.row(i)[k] >> kImageBits, static_cast<std::uint32_t>(j)) << "step " << step;
    }
  }
  EXPECT_GT(max_spilled, static_cast<std::size_t>(kParticles / 2)) << "the lists never spilled";
  std::size_t spilled_now = 0;
  for (std::int32_t i = 0; i < kParticles; ++i) {
    const std::vector<std::uint32_t>& m = model[static_cast<std::size_t>(i)];
    ASSERT_EQ(lists.count(i), static_cast<int>(m.size()));
    ASSERT_TRUE(std::equal(m.begin(), m.end(), lists.row(i))) << "particle " << i;
    spilled_now += m.size() > static_cast<std::size_t>(NeighbourLists::kInline);
    const ShellCentre& c = lists.centre(i);
    EXPECT_EQ(c.c[0], 1.0 * i);
    EXPECT_EQ(c.c[1], 2.0 * i);
    EXPECT_EQ(c.c[2], 3.0 * i);
    EXPECT_EQ(c.radius, 0.5 + i);
    EXPECT_EQ(lists.cell(i), 7 * i);
    EXPECT_EQ(lists.image(i), (std::array<std::int8_t, 3>{static_cast<std::int8_t>(i % 3 - 1), 0, 1}));
    // find_shells reads the centres a stride apart from the first record.
    EXPECT_EQ(&lists.centres()[static_cast<std::size_t>(i) * NeighbourLists::stride()], &c);
  }
  // A list that shrank back below the in-place capacity may keep its vector until it is
  // cleared; none is spilled without being longer than the capacity at some point, and a
  // cleared list holds none.
  EXPECT_GE(lists.spilled(), spilled_now);
  for (std::int32_t i = 0; i < kParticles; ++i) lists.clear(i);
  EXPECT_EQ(lists.spilled(), 0u);
}

}  // namespace
}  // namespace shearcell

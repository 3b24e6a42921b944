// Long stability runs of the full Couette cell (label "slow": ctest -L slow), each >= 1e7 events:
// no pair overlap or wall penetration beyond 1e-9 <d> (sampled, brute force), no particle leaving
// the cell, no NaN, no stall (simulated time keeps advancing), glued particles on. Prints events/s
// and the worst overlap.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"
#include "tests/support/wall_checks.hpp"

namespace shearcell {
namespace {

struct Worst {
  double pair = -1e300, wall = -1e300, glued = -1e300;
  bool finite = true;
  int samples = 0;
};

void inspect(const Simulation& sim, const std::vector<GluedParticle>& glued, const testing::BottomTrack& bottom,
             Worst& w) {
  const std::vector<Particle> ps = sim.streamed_particles();
  w.pair = std::max(w.pair, testing::worst_pair_overlap(sim.scene(), ps));
  w.wall = std::max(w.wall, testing::worst_wall_overlap(sim.scene(), ps, bottom.at(sim.time())));
  for (const Particle& p : ps) {
    w.finite = w.finite && p.r.allFinite() && p.v.allFinite() && p.w.allFinite();
    for (const GluedParticle& g : glued)
      w.glued = std::max(w.glued, p.radius + g.radius -
                                      (p.r - testing::glued_centre_reference(g, sim.scene().top_omega, sim.time())).norm());
  }
  ++w.samples;
}

class Stability : public ::testing::TestWithParam<std::vector<std::string>> {};

TEST_P(Stability, TenMillionEvents) {
  std::vector<std::string> keys = {"run.seed=31", "top.glued=100"};
  for (const std::string& k : GetParam()) keys.push_back(k);
  const Config c = parse_config_text("", keys);
  Simulation sim(c);
  const std::vector<GluedParticle> glued = sim.state().glued;
  testing::ContactChecker contacts(sim, glued);  // also follows a stress-controlled bottom
  sim.add_observer(&contacts);
  Worst w;
  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t total = 10'000'000, chunk = 500'000;
  double t_prev = sim.time();
  int stalled = 0;
  while (sim.totals().events < total) {
    sim.run_events(chunk);
    inspect(sim, glued, contacts.bottom, w);
    stalled += !(sim.time() > t_prev);
    t_prev = sim.time();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string name;
  for (const std::string& k : GetParam()) name += k + " ";
  std::printf("%s: %.3g events in %.1f s (%.3g events/s), simulated %.3f s; worst pair overlap %.3g, wall %.3g, "
              "glued %.3g <d>; contacts off their wall by at most %.3g <d>\n",
              name.c_str(), static_cast<double>(sim.totals().events), wall, sim.totals().events / wall, sim.time(),
              w.pair, w.wall, w.glued,
              std::max({contacts.worst_wall[0], contacts.worst_wall[1], contacts.worst_wall[2], contacts.worst_wall[3],
                        contacts.worst_glued}));
  EXPECT_LT(w.pair, 1e-9);
  EXPECT_LT(w.wall, 1e-9);
  EXPECT_LT(w.glued, 1e-9);
  EXPECT_TRUE(w.finite);
  EXPECT_EQ(stalled, 0);
  for (int k = 0; k < 4; ++k) EXPECT_LT(contacts.worst_wall[k], 1e-9) << "wall " << k;
  EXPECT_LT(contacts.worst_glued, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(
    Cell, Stability,
    ::testing::Values(
        // Dense cell, slow shear. With these 100 glued particles (seed 31) the packing at 0.55
        // stays nearly jammed (its second relaxation does not converge: docs/config.md, Dense
        // packings), so these 1e7 events cover less than 5e-4 s: a stress test of near contacts.
        std::vector<std::string>{"cell.nu=0.55", "top.omega=1"},
        // Very inelastic, very rough walls. Without the TC model this one collapses within ~1e5
        // events: a free particle wedged between the outer wall and a glued sphere riding along it
        // is plowed forward in a two-contact cycle of constant speed and vanishing gap (docs/walls.md).
        std::vector<std::string>{"top.epsilon=0.1", "top.mu=0.9", "bottom.epsilon=0.1", "bottom.mu=0.9",
                                 "side.epsilon=0.1", "side.mu=0.9", "run.tc=1e-6"},
        // Elastic smooth side walls, bottom at mu_w = 0.25.
        std::vector<std::string>{"side.epsilon=1", "side.mu=0", "bottom.mu=0.25"},
        // Strong oscillation.
        std::vector<std::string>{"bottom.mode=oscillating", "bottom.amplitude=2", "bottom.angular_frequency=460"}));

}  // namespace
}  // namespace shearcell

// Balances of the full Couette cell, over runs with every wall feature on (rotating top with glued
// particles, oscillating or stress-controlled rotating bottom, inelastic rough walls):
//  * angular momentum about the axis: the particles' change (orbital + spin) equals the summed
//    angular impulses of the walls and the glued particles;
//  * energy: the change of kinetic energy (translational + rotational) equals the walls' net work
//    (Totals::work + work_glued) minus the energy dissipated between particles;
// and a run resumed from Simulation(config, state()) continues bit for bit like the straight run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {
namespace {

std::vector<std::string> all_features(const std::string& bottom_mode) {
  return {"run.seed=17", "particles.n=1000", "cell.r_inner=5", "cell.r_outer=9", "cell.height=10", "top.glued=40",
          "top.omega=12", "bottom.mode=" + bottom_mode, "bottom.omega=-4", "bottom.dtau=0.002",
          "bottom.vmax=2", "bottom.stress=150", "inner.mu=0.3", "outer.epsilon=0.7"};
}

double total_energy(std::span<const Particle> ps) { return translational_energy(ps) + rotational_energy(ps); }

class Balance : public ::testing::TestWithParam<std::string> {};

TEST_P(Balance, AngularMomentumAndEnergy) {
  const Config c = parse_config_text("", all_features(GetParam()));
  Simulation sim(c);
  const double L0 = angular_momentum_y(sim.particles());
  const double E0 = total_energy(sim.particles());
  sim.run_events(400'000);
  const std::vector<Particle> ps = sim.streamed_particles();
  const Totals& t = sim.totals();
  const double L1 = angular_momentum_y(ps), E1 = total_energy(ps);
  double torque = t.torque_glued, work = t.work_glued, torque_abs = std::abs(t.torque_glued);
  for (int w = 0; w < 4; ++w) {
    torque += t.torque[w];
    work += t.work[w];
    torque_abs += std::abs(t.torque[w]);
  }
  const double dL = L1 - L0, dE = E1 - E0;
  const double rel_L = std::abs(dL - torque) / torque_abs;
  const double rel_E = std::abs(dE - (work - t.dissipated_pp)) / (std::abs(work) + t.dissipated_pp);
  std::printf("%s: t = %.3f s, %llu glued contacts; dL = %.6g, wall + glued angular impulse %.6g (top %.4g, glued %.4g, "
              "bottom %.4g): residual %.2g relative; dE = %.6g, work %.6g - dissipated %.6g: residual %.2g relative\n",
              GetParam().c_str(), sim.time(), static_cast<unsigned long long>(t.glued_collisions), dL, torque,
              t.torque[0], t.torque_glued, t.torque[1], rel_L, dE, work, t.dissipated_pp, rel_E);
  EXPECT_GT(t.glued_collisions, 1000u);
  EXPECT_GT(std::abs(t.torque_glued), 0.0);
  EXPECT_GT(std::abs(t.torque[1]), 0.0);
  EXPECT_LT(rel_L, 1e-9);
  EXPECT_LT(rel_E, 1e-9);
}

TEST_P(Balance, ResumedRunContinuesBitForBit) {
  const Config c = parse_config_text("", all_features(GetParam()));
  Simulation straight(c);
  straight.run_until(0.3);
  Simulation first(c);
  first.run_until(0.1);
  const EngineState mid = first.state();
  Simulation resumed(c, mid);
  ASSERT_EQ(resumed.state().glued, mid.glued);
  ASSERT_EQ(resumed.state().controller, mid.controller);
  resumed.run_until(0.2);
  Simulation resumed_again(c, resumed.state());  // and once more
  resumed_again.run_until(0.3);
  const auto a = straight.particles(), b = resumed_again.particles();
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    differ += !(a[i].r == b[i].r && a[i].v == b[i].v && a[i].w == b[i].w && a[i].t == b[i].t &&
                a[i].counter == b[i].counter && a[i].cell == b[i].cell);
  EXPECT_EQ(differ, 0);
  const Totals &ta = straight.totals(), &tb = resumed_again.totals();
  EXPECT_EQ(ta.events, tb.events);
  EXPECT_EQ(ta.pair_collisions, tb.pair_collisions);
  EXPECT_EQ(ta.wall_collisions, tb.wall_collisions);
  EXPECT_EQ(ta.glued_collisions, tb.glued_collisions);
  EXPECT_EQ(ta.torque, tb.torque);
  EXPECT_EQ(ta.torque_glued, tb.torque_glued);
  EXPECT_EQ(straight.state().controller, resumed_again.state().controller);
  std::printf("%s: %llu events, %llu glued contacts, %lld controller steps: %d particles differ\n", GetParam().c_str(),
              static_cast<unsigned long long>(ta.events), static_cast<unsigned long long>(ta.glued_collisions),
              static_cast<long long>(straight.state().controller.steps), differ);
}

INSTANTIATE_TEST_SUITE_P(Bottom, Balance, ::testing::Values("oscillating", "stress", "fixed"));

}  // namespace
}  // namespace shearcell

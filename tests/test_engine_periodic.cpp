// The engine on the periodic validation scene: prediction against a brute-force reference,
// conservation laws, and the hard-sphere equation of state.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <utility>

#include "engine/init/initial_state.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"

namespace shearcell {
namespace {

Config periodic_config(int n, double nu, std::uint64_t seed, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"cell.geometry=periodic", "particles.n=" + std::to_string(n),
                                "cell.nu=" + std::to_string(nu), "run.seed=" + std::to_string(seed),
                                "particles.epsilon=1", "particles.mu=0", "particles.temperature=1"};
  o.insert(o.end(), extra.begin(), extra.end());
  return parse_config_text("", o);
}

double total_energy(std::span<const Particle> ps) { return translational_energy(ps) + rotational_energy(ps); }

// The engine's next collision is the brute-force earliest one over all pairs: it happens inside
// a window of 1e-9 s around the reference time, and not before.
void check_next_collision_against_brute_force(const Config& config, int trials) {
  Simulation sim(config);
  for (int trial = 0; trial < trials; ++trial) {
    sim.run_events(97 + 13 * trial);
    const std::vector<Particle> now = sim.streamed_particles();
    const testing::BruteEvent ref = testing::earliest_collision(sim.scene(), now, sim.time());
    ASSERT_TRUE(std::isfinite(ref.t)) << "seed " << config.run.seed;
    const double window = 1e-9;
    Simulation a(config, sim.state());
    const auto collisions = [](const Totals& t) { return t.collisions(); };
    const std::uint64_t before = collisions(a.totals());
    a.run_until(ref.t - window);
    ASSERT_EQ(collisions(a.totals()), before) << "a collision before the brute-force earliest one at t = "
                                              << ref.t << " (trial " << trial << ", seed " << config.run.seed << ")";
    a.run_until(ref.t + window);
    ASSERT_GE(collisions(a.totals()), before + 1) << "missed the collision of " << ref.i << " and " << ref.j
                                                  << " at t = " << ref.t << " (trial " << trial << ")";
    const std::vector<Particle> after = a.streamed_particles();
    EXPECT_NE(after[ref.i].v, now[ref.i].v) << "particle " << ref.i << " did not collide (trial " << trial << ")";
    if (ref.j >= 0) {
      EXPECT_NE(after[ref.j].v, now[ref.j].v) << "particle " << ref.j << " did not collide";
    }
  }
}

TEST(EnginePeriodic, NextCollisionMatchesBruteForce) {
  check_next_collision_against_brute_force(periodic_config(300, 0.3, 11), 150);
  check_next_collision_against_brute_force(periodic_config(300, 0.5, 12, {"particles.d_min=0.8", "particles.d_max=1.2"}), 150);
}

TEST(EnginePeriodic, ElasticSmoothConservesEnergyOverAMillionCollisions) {
  Simulation sim(periodic_config(2000, 0.4, 3, {"particles.d_min=0.9", "particles.d_max=1.1"}));
  const double e0 = total_energy(sim.particles());
  while (sim.totals().pair_collisions < 1'000'000) sim.run_events(100000);
  const double e1 = total_energy(sim.particles());
  EXPECT_NEAR(e1 / e0 - 1.0, 0.0, 1e-10);
  // No pair overlaps at the end.
  const std::vector<Particle> ps = sim.streamed_particles();
  EXPECT_LT(testing::worst_pair_overlap(sim.scene(), ps), 1e-10);
}

TEST(EnginePeriodic, ElasticPerfectlyRoughConservesTranslationalPlusRotationalEnergy) {
  // beta0 = 1 and a huge mu: every contact (but a vanishing fraction of grazing ones) rolls with beta = 1, e = 1, nothing is dissipated.
  Simulation sim(periodic_config(1000, 0.35, 4, {"particles.mu=1e9", "particles.beta0=1"}));
  const double e0 = total_energy(sim.particles());
  while (sim.totals().pair_collisions < 300'000) sim.run_events(100000);
  const double e1 = total_energy(sim.particles());
  EXPECT_GT(rotational_energy(sim.particles()), 0.05 * e0) << "spins should have been excited";
  EXPECT_NEAR(e1 / e0 - 1.0, 0.0, 1e-10);
  EXPECT_NEAR(sim.totals().dissipated_pp / e0, 0.0, 1e-12);
}

// Carnahan & Starling, J. Chem. Phys. 51, 635 (1969): Z = (1 + φ + φ² − φ³)/(1 − φ)³, within about
// 0.3% of simulation data up to φ = 0.5 (DynamO measures Z = 6.948 at φ = 0.40 against CS 6.926);
// we ask for 1%.
double carnahan_starling(double phi) {
  return (1 + phi + phi * phi - phi * phi * phi) / std::pow(1 - phi, 3);
}

class EquationOfState : public ::testing::TestWithParam<double> {};

TEST_P(EquationOfState, CompressibilityWithinOnePercentOfCarnahanStarling) {
  const double phi = GetParam();
  Simulation sim(periodic_config(2048, phi, 21, {"particles.d_min=1", "particles.d_max=1"}));
  while (sim.totals().pair_collisions < 400'000) sim.run_events(100000);  // equilibrate
  sim.reset_pressure_measurement();
  const std::uint64_t c0 = sim.totals().pair_collisions;
  while (sim.totals().pair_collisions - c0 < 1'500'000) sim.run_events(100000);
  const double z = sim.compressibility();
  const double cs = carnahan_starling(phi);
  RecordProperty("Z", std::to_string(z));
  std::printf("phi %.2f: Z = %.4f, Carnahan-Starling %.4f\n", phi, z, cs);
  EXPECT_NEAR(z / cs, 1.0, 0.01) << "phi " << phi << ": Z = " << z << ", Carnahan-Starling " << cs;
}

INSTANTIATE_TEST_SUITE_P(Densities, EquationOfState, ::testing::Values(0.2, 0.4, 0.5));

TEST(EnginePeriodic, SameSeedSameRunBitForBit) {
  const Config c = periodic_config(500, 0.45, 8, {"particles.epsilon=0.8", "particles.mu=0.3"});
  Simulation a(c), b(c);
  a.run_until(0.5);
  b.run_until(0.5);
  ASSERT_EQ(a.totals().events, b.totals().events);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    ASSERT_EQ(a.particles()[i].r, b.particles()[i].r) << i;
    ASSERT_EQ(a.particles()[i].v, b.particles()[i].v) << i;
    ASSERT_EQ(a.particles()[i].w, b.particles()[i].w) << i;
  }
}

TEST(EnginePeriodic, InitialPackingReachesSixtyPercent) {
  const Config c = periodic_config(2000, 0.60, 5, {"particles.d_min=0.9", "particles.d_max=1.1"});
  Simulation sim(c);
  const std::vector<Particle> ps = sim.streamed_particles();
  EXPECT_LT(testing::worst_pair_overlap(sim.scene(), ps), 0.0);
  sim.run_events(200000);
  EXPECT_LT(testing::worst_pair_overlap(sim.scene(), sim.streamed_particles()), 1e-10);
}

// near_contacts_per_sphere against every pair counted directly under the minimum image: the cell
// search in a box of many cells, and the pair-by-pair search in one too small for three cells
// of reach per side.
TEST(EnginePeriodic, NearContactsAreEveryPairCloserThanTheGap) {
  for (const auto& [n, nu] : {std::pair{2000, 0.60}, std::pair{40, 0.50}}) {
    const Config c = periodic_config(n, nu, 5, {"particles.d_min=0.9", "particles.d_max=1.1"});
    Simulation sim(c);
    const std::vector<Particle> ps = sim.streamed_particles();
    const Vec3 box = sim.scene().box;
    for (const double gap : {1e-5, 1e-2, 0.2}) {
      std::size_t pairs = 0;
      for (std::size_t i = 0; i < ps.size(); ++i)
        for (std::size_t j = i + 1; j < ps.size(); ++j) {
          Vec3 d = ps[i].r - ps[j].r;
          for (int k = 0; k < 3; ++k) d[k] -= box[k] * std::round(d[k] / box[k]);
          pairs += d.norm() - ps[i].radius - ps[j].radius < gap ? 1 : 0;
        }
      EXPECT_DOUBLE_EQ(near_contacts_per_sphere(sim.scene(), sim.particles(), sim.time(), gap),
                       2.0 * static_cast<double>(pairs) / static_cast<double>(ps.size()))
          << "N = " << n << ", gap " << gap;
    }
  }
}

}  // namespace
}  // namespace shearcell

// Wall contacts of the full Couette cell: every contact lies on its wall at its instant (planes,
// the oscillating bottom, cylinders, glued particles on their circles), the glued particles'
// angular index finds what a brute-force search finds, their placement, and the oscillating wall
// never lets a particle through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/units.hpp"
#include "physics/contact_functions.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"
#include "tests/support/wall_checks.hpp"

namespace shearcell {
namespace {

TEST(WallContacts, EveryContactLiesOnItsWall) {
  // The typical cell with 100 glued particles, the oscillating bottom (also rotating).
  const Config c = parse_config_text("", {"run.seed=11", "top.glued=100", "bottom.mode=oscillating",
                                          "bottom.omega=-3", "bottom.phase=0.7"});
  Simulation sim(c);
  const std::vector<GluedParticle> glued = sim.state().glued;
  ASSERT_EQ(glued.size(), 100u);
  testing::ContactChecker check(sim, glued);
  sim.add_observer(&check);
  sim.run_events(600'000);
  std::printf("t = %.4f s, contacts: top %ld, bottom %ld, inner %ld, outer %ld, glued %ld\n", sim.time(),
              check.count[0], check.count[1], check.count[2], check.count[3], check.glued);
  std::printf("worst distance from the wall: top %.3g, bottom %.3g, inner %.3g, outer %.3g, glued %.3g <d>;"
              " point off the particle %.3g, vb error %.3g\n",
              check.worst_wall[0], check.worst_wall[1], check.worst_wall[2], check.worst_wall[3],
              check.worst_glued, check.worst_surface, check.worst_vb);
  for (int w = 0; w < 4; ++w) {
    EXPECT_GT(check.count[w], 100) << "wall " << w;
    EXPECT_LT(check.worst_wall[w], 1e-9) << "wall " << w;
  }
  EXPECT_GT(check.glued, 100);
  EXPECT_EQ(static_cast<std::uint64_t>(check.glued), sim.totals().glued_collisions);
  EXPECT_LT(check.worst_glued, 1e-9);
  EXPECT_LT(check.worst_surface, 1e-9);
  EXPECT_EQ(check.worst_time, 0.0);
  EXPECT_EQ(check.worst_d, 0.0);
  EXPECT_LT(check.worst_vb, 1e-9);
  // Nobody overlaps anything at the end either.
  const std::vector<Particle> ps = sim.streamed_particles();
  EXPECT_LT(testing::worst_pair_overlap(sim.scene(), ps), 1e-9);
  EXPECT_LT(testing::worst_wall_overlap(sim.scene(), ps, check.bottom.at(sim.time())), 1e-9);
  double worst_glued_overlap = -1.0;
  for (const Particle& p : ps)
    for (const GluedParticle& g : glued)
      worst_glued_overlap = std::max(worst_glued_overlap, p.radius + g.radius -
                                     (p.r - testing::glued_centre_reference(g, c.top.omega, sim.time())).norm());
  EXPECT_LT(worst_glued_overlap, 1e-9);
}

TEST(WallContacts, GluedIndexFindsWhatBruteForceFinds) {
  // Random free particles near the top wall against the glued particles of the typical cell:
  // the angular index and the ordered, shrinking search give the brute-force result.
  const Config c = parse_config_text("", {"run.seed=5", "top.glued=100"});
  Simulation sim(c);
  const Scene& s = sim.scene();
  for (double omega : {10.0, -7.0}) {
    const GluedSpheres index(sim.state().glued, omega, s.y_top, s.r_inner, 0.5 * s.d_max, 1e-12);
    Rng rng(77);
    int hits = 0, horizons = 0;
    for (int trial = 0; trial < 20000; ++trial) {
      Particle p;
      p.radius = 0.5 * rng.uniform(0.9, 1.1);
      const double rho = rng.uniform(s.r_inner + p.radius, s.r_outer - p.radius);
      const double th = rng.uniform(0.0, 2.0 * units::pi);
      p.r = Vec3(rho * std::cos(th), s.y_top - p.radius - rng.uniform(0.0, 1.5), rho * std::sin(th));
      p.v = Vec3(rng.normal(), rng.normal(), rng.normal()) * rng.uniform(0.0, 40.0);
      p.t = rng.uniform(0.0, 300.0);
      const double window = rng.uniform(0.0, 0.3);
      const double now = p.t + rng.uniform(0.0, window);
      const GluedPrediction fast = index.predict(p, p.t, p.t + window, now);
      const GluedPrediction ref = index.predict_brute_force(p, p.t, p.t + window, now);
      ASSERT_EQ(fast.index >= 0, ref.index >= 0) << "trial " << trial << ": fast t = " << fast.t << ", reference t = " << ref.t;
      EXPECT_EQ(fast.horizon, ref.horizon) << "trial " << trial;
      if (fast.index >= 0) {
        ++hits;
        EXPECT_NEAR(fast.t, ref.t, 1e-12 * std::max(1.0, ref.t)) << "trial " << trial;
        if (fast.index != ref.index) {
          EXPECT_NEAR(fast.t, ref.t, 1e-13) << "trial " << trial;
        }
      }
      horizons += std::isfinite(fast.horizon);
    }
    std::printf("omega %g: %d of 20000 windows with a glued contact, %d with a horizon\n", omega, hits, horizons);
    EXPECT_GT(hits, 1000);
  }
}

TEST(WallContacts, GluedParticlesArePlacedOnTheTopPlane) {
  const Config with = parse_config_text("", {"run.seed=3", "top.glued=100"});
  const Config without = parse_config_text("", {"run.seed=3"});
  Simulation a(with), b(without);
  const EngineState sa = a.state(), sb = b.state();
  const Scene& s = a.scene();
  ASSERT_EQ(sa.glued.size(), 100u);
  double area = 0.0;
  for (std::size_t g = 0; g < sa.glued.size(); ++g) {
    const GluedParticle& q = sa.glued[g];
    const double rho = std::hypot(q.c0.x(), q.c0.z());
    EXPECT_EQ(q.c0.y(), s.y_top);
    EXPECT_GE(rho, s.r_inner + q.radius);
    EXPECT_LE(rho, s.r_outer - q.radius);
    EXPECT_GE(q.radius, 0.45);
    EXPECT_LE(q.radius, 0.55);
    for (std::size_t h = 0; h < g; ++h) EXPECT_GE((q.c0 - sa.glued[h].c0).norm(), q.radius + sa.glued[h].radius);
    area += units::pi * q.radius * q.radius;
  }
  const double fraction = area / s.annulus_area();
  std::printf("glued area fraction %.3f\n", fraction);
  EXPECT_NEAR(fraction, 0.31, 0.03);
  // The free particles keep their diameters and velocities; the packing is clear of the glued ones.
  ASSERT_EQ(sa.particles.size(), sb.particles.size());
  double clearance = 1e300;
  int moved = 0;
  for (std::size_t i = 0; i < sa.particles.size(); ++i) {
    EXPECT_EQ(sa.particles[i].radius, sb.particles[i].radius);
    EXPECT_EQ(sa.particles[i].v, sb.particles[i].v);
    moved += sa.particles[i].r != sb.particles[i].r;
    for (const GluedParticle& q : sa.glued)
      clearance = std::min(clearance, (sa.particles[i].r - q.c0).norm() - sa.particles[i].radius - q.radius);
  }
  std::printf("smallest free-glued gap %.3g <d>; %d free particles moved by the glued ones\n", clearance, moved);
  EXPECT_GT(clearance, 0.0);
  EXPECT_GT(moved, 0);
  EXPECT_GT(minimum_gap(s, sa.particles), 0.0);
}

// Every particle stays above the oscillating wall: at each of its bottom contacts, and at samples.
class AboveTheWall : public Observer {
 public:
  AboveTheWall(const Simulation& sim, double dt) : sim_(sim), dt_(dt), track_(sim.config()) {}
  double sample_interval() const override { return dt_; }
  void sample(double t, const SampleView& ps) override {
    const double yb = track_.at(t);
    for (const Particle& p : ps) worst = std::max(worst, yb + p.radius - p.r.y());
    ++samples;
  }
  bool wants_wall(WallId w) const override { return w == WallId::bottom; }
  void on_wall_contact(const WallContact& c) override {
    const Particle& p = sim_.particles()[c.pid];
    worst = std::max(worst, track_.at(c.t) + p.radius - p.r.y());
    ++contacts;
  }
  double worst = -1e300;
  long samples = 0, contacts = 0;

 private:
  const Simulation& sim_;
  double dt_;
  testing::BottomTrack track_;
};

TEST(WallContacts, OscillatingWallNeverLetsAParticleThrough) {
  // The typical cell shaken with the paper's amplitude and frequency: many grazing and repeated
  // contacts, particles caught by the rising wall.
  const Config c = parse_config_text("", {"run.seed=21", "bottom.mode=oscillating", "bottom.epsilon=0.3"});
  Simulation sim(c);
  AboveTheWall check(sim, c.wall_period() / 7.3);
  sim.add_observer(&check);
  sim.run_events(1'000'000);
  std::printf("%ld bottom contacts, %ld samples over %.3f s: worst penetration %.3g <d>\n", check.contacts,
              check.samples, sim.time(), check.worst);
  EXPECT_GT(check.contacts, 3000);
  EXPECT_GT(check.samples, 10);
  EXPECT_LT(check.worst, 1e-9);
}

}  // namespace
}  // namespace shearcell

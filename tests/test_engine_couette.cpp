// The engine in the Couette cell: rough inelastic particles, rotating top wall, fixed bottom.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"

namespace shearcell {
namespace {

// Checks, at every sample, that no pair overlaps and no particle is outside the cell.
class Inspector : public Observer {
 public:
  Inspector(const Scene& s, double dt) : scene_(s), dt_(dt) {}
  double sample_interval() const override { return dt_; }
  void sample(double, const SampleView& view) override {
    const std::vector<Particle> ps = view.streamed();
    worst_pair = std::max(worst_pair, testing::worst_pair_overlap(scene_, ps));
    worst_wall = std::max(worst_wall, testing::worst_wall_overlap(scene_, ps));
    for (const Particle& p : ps) all_finite = all_finite && p.r.allFinite() && p.v.allFinite() && p.w.allFinite();
    ++samples;
  }
  double worst_pair = -1e300, worst_wall = -1e300;
  bool all_finite = true;
  int samples = 0;

 private:
  const Scene& scene_;
  double dt_;
};

// Samples far more often than events happen (every 1e-9 s), counting them.
class Counter : public Observer {
 public:
  explicit Counter(double dt) : dt_(dt) {}
  double sample_interval() const override { return dt_; }
  void sample(double, const SampleView&) override { ++samples; }
  long samples = 0;

 private:
  double dt_;
};

// A stop request (SIGINT/SIGTERM, the progress ticker) is seen within 256 steps of any kind: it
// used to be looked at only after events, so a run whose observers sampled every 1e-12 s went on
// sampling for minutes after SIGTERM (with 256 events ~1e-3 s apart here: ~1e6 samples first).
TEST(EngineCouette, AStopRequestIsSeenBetweenSamples) {
  const Config c = parse_config_text("", {"run.seed=3"});
  Simulation sim(c);
  sim.run_events(1000);
  Counter counter(1e-9);
  sim.add_observer(&counter);
  const double t0 = sim.time();
  const std::atomic<bool> stop{true};
  EXPECT_EQ(sim.run_until(t0 + 1.0, &stop), StopReason::stop_requested);
  EXPECT_LE(counter.samples, 256);
  EXPECT_LT(sim.time(), t0 + 1e-6);
}

// What observers are handed is, particle by particle, what stream_to makes of a copy, bit for bit
// (SampleView replaced a streamed copy of the whole array; the run's outputs must not change).
TEST(EngineCouette, SampleViewIsTheStreamedCopyBitForBit) {
  const Config c = parse_config_text("", {"run.seed=11"});
  Simulation sim(c);
  sim.run_events(20000);
  const std::vector<Particle> copy = sim.streamed_particles();  // stream_to on a copy
  const SampleView view(sim.time(), sim.particles());
  ASSERT_EQ(view.size(), copy.size());
  int lagging = 0;  // particles whose stored state is older than the sample time
  std::size_t i = 0;
  for (const Particle& p : view) {
    lagging += sim.particles()[i].t < sim.time() ? 1 : 0;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(p.r[k], copy[i].r[k]) << "particle " << i;
      ASSERT_EQ(view.position(i)[k], copy[i].r[k]) << "particle " << i;
      ASSERT_EQ(p.v[k], copy[i].v[k]);
      ASSERT_EQ(p.w[k], copy[i].w[k]);
    }
    ASSERT_EQ(p.t, copy[i].t);
    ++i;
  }
  EXPECT_GT(lagging, static_cast<int>(copy.size()) / 2) << "the check should stream most particles";
  EXPECT_EQ(angular_momentum_y(view), angular_momentum_y(copy));
  EXPECT_EQ(view.streamed().size(), copy.size());
}

TEST(EngineCouette, NoOverlapNoEscapeOverAMillionEvents) {
  const Config c = parse_config_text("", {"run.seed=7"});  // the typical cell
  Simulation sim(c);
  Inspector inspect(sim.scene(), 0.02);
  sim.add_observer(&inspect);
  while (sim.totals().events < 1'000'000) sim.run_events(50000);
  inspect.sample(sim.time(), SampleView(sim.time(), sim.particles()));
  std::printf("%d samples over %.3f s: worst pair overlap %.3g, worst wall overlap %.3g <d>\n", inspect.samples,
              sim.time(), inspect.worst_pair, inspect.worst_wall);
  EXPECT_GT(inspect.samples, 50);
  EXPECT_LT(inspect.worst_pair, 1e-10);
  EXPECT_LT(inspect.worst_wall, 1e-10);
  EXPECT_TRUE(inspect.all_finite);
  // Every kind of wall was hit.
  for (int w = 0; w < 4; ++w) EXPECT_GT(sim.totals().wall_collisions[w], 0u) << "wall " << w;
}

TEST(EngineCouette, NextCollisionMatchesBruteForce) {
  const Config c = parse_config_text("", {"run.seed=9", "particles.n=400", "cell.r_inner=3", "cell.r_outer=7"});
  Simulation sim(c);
  for (int trial = 0; trial < 150; ++trial) {
    sim.run_events(101 + 7 * trial);
    const std::vector<Particle> now = sim.streamed_particles();
    const testing::BruteEvent ref = testing::earliest_collision(sim.scene(), now, sim.time());
    ASSERT_TRUE(std::isfinite(ref.t));
    Simulation a(c, sim.state());
    auto collisions = [](const Totals& t) {
      return t.pair_collisions + t.wall_collisions[0] + t.wall_collisions[1] + t.wall_collisions[2] + t.wall_collisions[3];
    };
    const auto before = collisions(a.totals());
    a.run_until(ref.t - 1e-9);
    ASSERT_EQ(collisions(a.totals()), before) << "trial " << trial << ": collision before t = " << ref.t;
    a.run_until(ref.t + 1e-9);
    ASSERT_GE(collisions(a.totals()), before + 1) << "trial " << trial << ": missed " << ref.i << "/" << ref.j;
    EXPECT_NE(a.streamed_particles()[ref.i].v, now[ref.i].v) << "trial " << trial;
  }
}

TEST(EngineCouette, SameSeedTwiceGivesIdenticalRuns) {
  const Config c = parse_config_text("", {"run.seed=3"});
  Simulation a(c), b(c);
  a.run_until(0.3);
  b.run_until(0.3);
  ASSERT_EQ(a.totals().events, b.totals().events);
  ASSERT_EQ(a.totals().pair_collisions, b.totals().pair_collisions);
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    ASSERT_EQ(a.particles()[i].r, b.particles()[i].r) << i;
    ASSERT_EQ(a.particles()[i].v, b.particles()[i].v) << i;
    ASSERT_EQ(a.particles()[i].w, b.particles()[i].w) << i;
    ASSERT_EQ(a.particles()[i].t, b.particles()[i].t) << i;
  }
  // A different seed gives a different run.
  Simulation d(parse_config_text("", {"run.seed=4"}));
  d.run_until(0.3);
  EXPECT_NE(d.particles()[0].r, a.particles()[0].r);
}

TEST(EngineCouette, DenseInitialPackingFiftyFivePercent) {
  const Config c = parse_config_text("", {"cell.nu=0.55", "run.seed=2"});
  Simulation sim(c);
  const std::vector<Particle> ps = sim.streamed_particles();
  EXPECT_LT(testing::worst_pair_overlap(sim.scene(), ps), 0.0);
  EXPECT_LT(testing::worst_wall_overlap(sim.scene(), ps), 0.0);
  // The volume fraction is the requested one: H from nu.
  double v = 0;
  for (const Particle& p : ps) v += 4.0 / 3.0 * M_PI * p.radius * p.radius * p.radius;
  EXPECT_NEAR(v / (sim.scene().annulus_area() * sim.scene().height), 0.55, 1e-12);
}

// near_contacts_per_sphere (the start's jamming warning) against every pair counted directly, in
// packings of the default cell on both sides of where the warning begins.
TEST(EngineCouette, NearContactsAreEveryPairCloserThanTheGap) {
  for (const char* nu : {"cell.nu=0.50", "cell.nu=0.53"}) {
    const Config c = parse_config_text("", {nu});
    Simulation sim(c);
    const std::vector<Particle> ps = sim.streamed_particles();
    for (const double gap : {1e-5, 1e-3, 0.05}) {
      std::size_t pairs = 0;
      for (std::size_t i = 0; i < ps.size(); ++i)
        for (std::size_t j = i + 1; j < ps.size(); ++j)
          pairs += (ps[i].r - ps[j].r).norm() - ps[i].radius - ps[j].radius < gap ? 1 : 0;
      EXPECT_DOUBLE_EQ(near_contacts_per_sphere(sim.scene(), sim.particles(), sim.time(), gap),
                       2.0 * static_cast<double>(pairs) / static_cast<double>(ps.size()))
          << nu << ", gap " << gap;
    }
  }
}

// The default cell at nu = 0.55: the first relaxation leaves 3.5 neighbours per sphere within
// 1e-5 <d> and the run stalls (1e7 events in < 5e-4 s, tests/test_stability_slow.cpp); the
// packing relaxes it again with the spheres inflated by 1e-2, which leaves every gap >= 5e-3 of
// a contact distance, and the cell flows.
TEST(EngineCouette, ANearlyJammedPackingIsOpenedAndFlows) {
  const Config c = parse_config_text("", {"cell.nu=0.55", "output.log_walls=none"});
  Simulation sim(c);
  const std::vector<Particle> ps = sim.streamed_particles();
  EXPECT_LT(near_contacts_per_sphere(sim.scene(), sim.particles(), sim.time(), kNearContactGap), kNearlyJammed);
  double closest = 1e300;  // smallest gap relative to the contact distance
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (std::size_t j = i + 1; j < ps.size(); ++j) {
      const double sigma = ps[i].radius + ps[j].radius;
      closest = std::min(closest, ((ps[i].r - ps[j].r).norm() - sigma) / sigma);
    }
  EXPECT_GE(closest, 0.5 * 1e-2 * (1.0 - 1e-9));
  sim.run_events(100000);
  EXPECT_GT(sim.time(), 1e-3) << "100000 events should cover a flowing cell's millisecond";
}

TEST(EngineCouette, InfeasiblePackingIsRefusedWithAClearMessage) {
  const Config c = parse_config_text("", {"cell.nu=0.70", "particles.n=300", "cell.r_inner=3", "cell.r_outer=7"});
  try {
    Simulation sim(c);
    FAIL() << "a 70% packing in the cell should be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("infeasible packing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shearcell

// Tiny analytic systems run through the engine facade (Simulation): two spheres in a periodic box
// (elastic head-on exchange, grazing at the contact distance, inelastic head-on with e(v_n), a
// rough oblique collision) and one sphere in the Couette cell (bouncing between elastic smooth
// walls on a known path, hitting the rotating rough top wall). Expected results come from the
// docs/model.md prescription solved here as a rigid-body impulse problem, not from the engine's formulas.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"

namespace shearcell {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double box = 10.0;

Particle sphere(double d, const Vec3& r, const Vec3& v, const Vec3& w = Vec3::Zero()) { return Particle::sphere(d, r, v, w); }

EngineState state_of(std::vector<Particle> particles) {
  EngineState s;
  s.time = 0.0;
  s.particles = std::move(particles);
  return s;
}

Config periodic_config(std::vector<std::string> extra) {
  std::vector<std::string> o{"cell.geometry=periodic", "cell.box=10,10,10", "particles.n=2",
                             "particles.d_min=0.9", "particles.d_max=1.1"};
  o.insert(o.end(), extra.begin(), extra.end());
  return parse_config_text("", o);
}

Config couette_config(std::vector<std::string> extra) {
  std::vector<std::string> o{"cell.geometry=couette", "cell.r_inner=8", "cell.r_outer=12", "cell.height=4",
                             "particles.n=1", "particles.d_min=1", "particles.d_max=1"};
  o.insert(o.end(), extra.begin(), extra.end());
  return parse_config_text("", o);
}

const std::vector<std::string> elastic_smooth_particles{"particles.epsilon=1", "particles.mu=0"};

// Periodic difference folded into [-L/2, L/2].
double wrap(double x) { return x - box * std::round(x / box); }

double kinetic(std::span<const Particle> ps) { return translational_energy(ps) + rotational_energy(ps); }

// docs/model.md restitutions, written out here.
double spec_e(double vn_abs, double eps, double v0 = 100.0) {
  return vn_abs < v0 ? 1.0 - (1.0 - eps) * std::pow(vn_abs / v0, 0.75) : eps;
}
double spec_beta_slide(double mu, double e, double vn_abs, double vt_abs) {
  return -1.0 + mu * (1.0 + e) * 3.5 * vn_abs / vt_abs;
}

// The impulse J on body 1 (-J on body 2) at the contact point that changes the contact velocity
// by dvc, for spheres with arms -a1 n and +a2 n from their centres (a2 = 0, 1/m2 = 0 for a wall):
// dvc = (1/m1 + 1/m2) J + (a1^2/I1 + a2^2/I2) (J - (J.n) n), solved as a 3x3 linear system.
Vec3 contact_impulse(const Vec3& dvc, const Vec3& n, double inv_m, double arm2_over_i) {
  const Eigen::Matrix3d K = inv_m * Eigen::Matrix3d::Identity() +
                            arm2_over_i * (Eigen::Matrix3d::Identity() - n * n.transpose());
  return K.partialPivLu().solve(dvc);
}

// --- Periodic box: elastic smooth spheres --------------------------------------------------------

TEST(TwoBody, HeadOnEqualElasticSpheresExchangeVelocities) {
  // Centres 3 apart, contact distance 1, closing speed 2: contact at t = 1; then again through the
  // periodic boundary when the gap 10 - 1 - 1 = 8 has closed, at t = 5.
  Simulation sim(periodic_config(elastic_smooth_particles),
                 state_of({sphere(1.0, {3, 5, 5}, {1, 0, 0}), sphere(1.0, {6, 5, 5}, {-1, 0, 0})}));
  const double ke0 = kinetic(sim.particles());
  sim.run_until(1.0 - 1e-9);
  EXPECT_EQ(sim.totals().pair_collisions, 0u);
  sim.run_until(1.0 + 1e-9);
  ASSERT_EQ(sim.totals().pair_collisions, 1u);
  for (const Particle& p : sim.particles()) EXPECT_NEAR(p.t, 1.0, 1e-14);  // stored at the collision
  EXPECT_NEAR((sim.particles()[0].v - Vec3(-1, 0, 0)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((sim.particles()[1].v - Vec3(1, 0, 0)).norm(), 0.0, 1e-14);

  sim.run_until(3.0);
  std::vector<Particle> s = sim.streamed_particles();
  EXPECT_NEAR(wrap(s[0].r.x() - 2.0), 0.0, 1e-12);
  EXPECT_NEAR(wrap(s[1].r.x() - 7.0), 0.0, 1e-12);

  sim.run_until(5.0 - 1e-9);
  EXPECT_EQ(sim.totals().pair_collisions, 1u);
  sim.run_until(5.0 + 1e-9);
  ASSERT_EQ(sim.totals().pair_collisions, 2u);
  EXPECT_NEAR((sim.particles()[0].v - Vec3(1, 0, 0)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((sim.particles()[1].v - Vec3(-1, 0, 0)).norm(), 0.0, 1e-14);

  sim.run_until(7.0);
  s = sim.streamed_particles();
  EXPECT_NEAR(wrap(s[0].r.x() - 2.0), 0.0, 1e-12);
  EXPECT_NEAR(wrap(s[1].r.x() - 7.0), 0.0, 1e-12);
  for (const Particle& p : s) {
    EXPECT_EQ(p.r.y(), 5.0);
    EXPECT_EQ(p.r.z(), 5.0);
  }
  EXPECT_NEAR(kinetic(s), ke0, 1e-14 * ke0);
}

TEST(TwoBody, HeadOnUnequalElasticSpheres) {
  const double d1 = 0.9, d2 = 1.1;  // contact distance 1 again
  Simulation sim(periodic_config(elastic_smooth_particles),
                 state_of({sphere(d1, {3, 5, 5}, {1, 0, 0}), sphere(d2, {6, 5, 5}, {-1, 0, 0})}));
  const double m1 = sim.particles()[0].mass, m2 = sim.particles()[1].mass;
  sim.run_until(1.5);
  ASSERT_EQ(sim.totals().pair_collisions, 1u);
  // 1D elastic collision: v1' = ((m1 - m2) v1 + 2 m2 v2) / (m1 + m2), and symmetrically.
  const double v1 = ((m1 - m2) * 1.0 + 2.0 * m2 * -1.0) / (m1 + m2);
  const double v2 = ((m2 - m1) * -1.0 + 2.0 * m1 * 1.0) / (m1 + m2);
  EXPECT_NEAR(sim.particles()[0].v.x(), v1, 1e-14);
  EXPECT_NEAR(sim.particles()[1].v.x(), v2, 1e-14);
  const std::vector<Particle> s = sim.streamed_particles();
  EXPECT_NEAR(wrap(s[0].r.x() - (4.0 + 0.5 * v1)), 0.0, 1e-12);
  EXPECT_NEAR(wrap(s[1].r.x() - (5.0 + 0.5 * v2)), 0.0, 1e-12);
}

TEST(TwoBody, GrazingCollisionHappensOnlyInsideTheContactDistance) {
  // Sphere 1 moves along x at unit speed; sphere 2 rests with its centre offset by b in y.
  for (double delta : {1e-6, 1e-9}) {
    SCOPED_TRACE("|b - sigma| = " + std::to_string(delta));
    {
      const double b = 1.0 - delta;
      Simulation sim(periodic_config(elastic_smooth_particles),
                     state_of({sphere(1.0, {2, 5, 5}, {1, 0, 0}), sphere(1.0, {6, 5 + b, 5}, {0, 0, 0})}));
      const double tc = 4.0 - std::sqrt(1.0 - b * b);
      sim.run_until(tc - 1e-9);
      EXPECT_EQ(sim.totals().pair_collisions, 0u);
      sim.run_until(tc + 1e-9);
      ASSERT_EQ(sim.totals().pair_collisions, 1u);
      const Particle &p1 = sim.particles()[0], &p2 = sim.particles()[1];
      EXPECT_NEAR(p1.t, tc, 1e-10);
      EXPECT_NEAR((p1.r - p2.r).norm(), 1.0, 1e-12);
      // Equal smooth elastic spheres: the target takes the normal component of the velocity.
      const Vec3 n = Vec3(-std::sqrt(1.0 - b * b), -b, 0.0);
      const Vec3 v2 = Vec3(1, 0, 0).dot(n) * n;
      EXPECT_NEAR((p2.v - v2).norm(), 0.0, 1e-9);
      EXPECT_NEAR((p1.v - (Vec3(1, 0, 0) - v2)).norm(), 0.0, 1e-9);
    }
    {
      const double b = 1.0 + delta;
      Simulation sim(periodic_config(elastic_smooth_particles),
                     state_of({sphere(1.0, {2, 5, 5}, {1, 0, 0}), sphere(1.0, {6, 5 + b, 5}, {0, 0, 0})}));
      sim.run_until(20.0);  // sphere 1 passes sphere 2 twice, once through the boundary
      EXPECT_EQ(sim.totals().pair_collisions, 0u);
      EXPECT_EQ(sim.particles()[0].v, Vec3(1, 0, 0));
      EXPECT_EQ(sim.particles()[1].v, Vec3::Zero());
      EXPECT_NEAR(wrap(sim.streamed_particles()[0].r.x() - 2.0), 0.0, 1e-12);
    }
  }
}

// Two spheres with random velocities in a small periodic box for many crossings of the box, in
// the smallest box the configuration allows (3 cells per axis) and a larger one: at no sampled
// instant may they overlap through any periodic image (brute-force minimum image here).
TEST(TwoBody, SpheresInASmallPeriodicBoxNeverOverlapThroughAnyImage) {
  constexpr std::uint64_t seed = 20240616;
  std::printf("periodic two-body overlap scan: std::mt19937_64 seed %llu\n", static_cast<unsigned long long>(seed));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto random_vec = [&] {
    Vec3 x;
    for (int a = 0; a < 3; ++a) x[a] = uni(rng);  // drawn in a fixed order
    return x;
  };
  for (double L : {3.5, 10.0}) {
    const std::string side = std::to_string(L);
    const Config config = parse_config_text(
        "", {"cell.geometry=periodic", "cell.box=" + side + "," + side + "," + side, "particles.n=2",
             "particles.d_min=0.9", "particles.d_max=1.1", "particles.epsilon=1", "particles.mu=0"});
    std::uint64_t collisions = 0;
    for (int trial = 0; trial < 20; ++trial) {
      SCOPED_TRACE("box " + side + ", trial " + std::to_string(trial) + ", seed " + std::to_string(seed));
      // Roughly aimed at each other, so that they meet early and again through the boundaries.
      const Vec3 r1 = Vec3(0.1, 0.1, 0.1) * L;
      const Vec3 r2 = Vec3(0.5, 0.5, 0.5) * L + 0.2 * random_vec();
      const Vec3 v = 5.0 * (r2 - r1).normalized() + random_vec();
      const Vec3 v2 = -v + 0.3 * random_vec();
      Simulation sim(config, state_of({sphere(1.0, r1, v), sphere(1.0, r2, v2)}));
      double closest = 1e300;
      for (int k = 1; k <= 10000; ++k) {
        sim.run_until(1e-3 * k);
        const std::vector<Particle> s = sim.streamed_particles();
        Vec3 d = s[0].r - s[1].r;
        for (int a = 0; a < 3; ++a) d[a] -= L * std::round(d[a] / L);
        closest = std::min(closest, d.norm());
      }
      EXPECT_GE(closest, 1.0 - 1e-9) << sim.totals().pair_collisions << " collisions";
      collisions += sim.totals().pair_collisions;
    }
    std::printf("  box %g: %llu collisions in 20 runs of 10 s\n", L, static_cast<unsigned long long>(collisions));
    EXPECT_GE(collisions, L < 5.0 ? 100u : 5u);  // both boxes exercised
  }
}

// --- Periodic box: rough inelastic spheres --------------------------------------------------------

TEST(TwoBody, InelasticHeadOnFollowsTheVelocityDependentRestitution) {
  const double eps = 0.6;
  // |v_n| = 2V: 20 (below v0 = 100, e from the power law) and 120 (above, e = eps).
  for (double V : {10.0, 60.0}) {
    SCOPED_TRACE("V = " + std::to_string(V));
    Simulation sim(periodic_config({"particles.epsilon=0.6", "particles.mu=0.5", "particles.beta0=0.35"}),
                   state_of({sphere(1.0, {3, 5, 5}, {V, 0, 0}), sphere(1.0, {6, 5, 5}, {-V, 0, 0})}));
    const double ke0 = kinetic(sim.particles());
    const double m = sim.particles()[0].mass;
    const double tc = 2.0 / (2.0 * V);
    sim.run_until(tc + 1e-6);
    ASSERT_EQ(sim.totals().pair_collisions, 1u);
    const double e = spec_e(2.0 * V, eps);
    if (V > 50.0) {
      EXPECT_EQ(e, eps);
    }
    const Particle &p1 = sim.particles()[0], &p2 = sim.particles()[1];
    EXPECT_NEAR(p1.t, tc, 1e-14);
    EXPECT_NEAR((p1.v - Vec3(-e * V, 0, 0)).norm(), 0.0, 1e-13 * V);
    EXPECT_NEAR((p2.v - Vec3(e * V, 0, 0)).norm(), 0.0, 1e-13 * V);
    EXPECT_EQ(p1.w, Vec3::Zero());
    EXPECT_EQ(p2.w, Vec3::Zero());
    // Loss 1/2 (m/2)(1 - e^2)(2V)^2, booked and seen in the kinetic energy.
    const double loss = 0.5 * (0.5 * m) * (1.0 - e * e) * 4.0 * V * V;
    EXPECT_NEAR(sim.totals().dissipated_pp, loss, 1e-13 * ke0);
    EXPECT_NEAR(ke0 - kinetic(sim.streamed_particles()), loss, 1e-13 * ke0);
  }
}

TEST(TwoBody, RoughObliqueCollisionSpinFollowsWalton) {
  const double eps = 0.6, mu = 0.5, beta0 = 0.35, V = 5.0;
  struct Case {
    double b;
    Vec3 w1, w2;
    int branch;  // +1 sliding expected, -1 rolling, 0 either
  };
  const Case cases[] = {
      {0.5, Vec3::Zero(), Vec3::Zero(), -1},
      {0.95, Vec3::Zero(), Vec3::Zero(), +1},
      {0.3, Vec3(3, -5, 30), Vec3(-10, 4, 7), 0},
      {0.7, Vec3(0, 0, -20), Vec3(0, 40, 0), 0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("b = " + std::to_string(c.b));
    const Particle a0 = sphere(1.0, {2, 5, 5}, {V, 0, 0}, c.w1), b0 = sphere(1.0, {6, 5 + c.b, 5}, {0, 0, 0}, c.w2);
    Simulation sim(periodic_config({"particles.epsilon=0.6", "particles.mu=0.5", "particles.beta0=0.35"}),
                   state_of({a0, b0}));
    const double tc = (4.0 - std::sqrt(1.0 - c.b * c.b)) / V;
    sim.run_until(tc + 1e-6);
    ASSERT_EQ(sim.totals().pair_collisions, 1u);
    const Particle &p1 = sim.particles()[0], &p2 = sim.particles()[1];
    EXPECT_NEAR(p1.t, tc, 1e-12);
    EXPECT_NEAR(p2.t, tc, 1e-12);
    ASSERT_NEAR((p1.r - p2.r).norm(), 1.0, 1e-12);

    // Walton at the contact, from the state before.
    const Vec3 n = (p1.r - p2.r).normalized();
    const double a = 0.5, m = a0.mass, I = a0.inertia;
    const Vec3 vc = (a0.v + a0.w.cross(-a * n)) - (b0.v + b0.w.cross(a * n));
    const double vn = vc.dot(n);
    const Vec3 vt = vc - vn * n;
    ASSERT_LT(vn, 0.0);
    const double e = spec_e(-vn, eps);
    const double bslide = spec_beta_slide(mu, e, -vn, vt.norm());
    if (c.branch != 0) {
      ASSERT_EQ(bslide < beta0, c.branch > 0) << "beta_slide " << bslide;
    }
    const double beta = std::min(bslide, beta0);
    const Vec3 dvc = -(1.0 + e) * vn * n - (1.0 + beta) * vt;  // v_c' = -e v_n - beta v_t
    const Vec3 J = contact_impulse(dvc, n, 2.0 / m, 2.0 * a * a / I);
    const Vec3 v1 = a0.v + J / m, v2 = b0.v - J / m;
    const Vec3 w1 = a0.w + (-a * n).cross(J) / I, w2 = b0.w + (a * n).cross(-J) / I;
    const double vs = V + a * (c.w1.norm() + c.w2.norm());
    EXPECT_NEAR((p1.v - v1).norm(), 0.0, 1e-13 * vs);
    EXPECT_NEAR((p2.v - v2).norm(), 0.0, 1e-13 * vs);
    EXPECT_NEAR((p1.w - w1).norm(), 0.0, 1e-13 * vs / a);
    EXPECT_NEAR((p2.w - w2).norm(), 0.0, 1e-13 * vs / a);
    // And directly: the contact velocity after the collision.
    const Vec3 vc_after = (p1.v + p1.w.cross(-a * n)) - (p2.v + p2.w.cross(a * n));
    EXPECT_NEAR((vc_after - (-e * vn * n - beta * vt)).norm(), 0.0, 1e-13 * vs);
    const double loss = 0.5 * (0.5 * m) * ((1.0 - e * e) * vn * vn + 2.0 / 7.0 * (1.0 - beta * beta) * vt.squaredNorm());
    EXPECT_NEAR(sim.totals().dissipated_pp, loss, 1e-13 * m * vs * vs);
  }
}

// --- Couette cell: one particle -------------------------------------------------------------------

// Free motion with elastic reflections between lo and hi (v > 0): position, velocity and the
// number of hits on each end after time T, from the unfolded coordinate.
struct Bounce {
  double position, velocity;
  long hits_lo, hits_hi;
  double margin;  // distance (in time) of T from the nearest reflection
};
Bounce bounce(double s0, double v, double T, double lo, double hi) {
  const double L = hi - lo;
  const double u0 = s0 - lo, u = u0 + v * T;
  const double phase = std::fmod(u, 2.0 * L);
  Bounce b;
  b.position = lo + (phase <= L ? phase : 2.0 * L - phase);
  b.velocity = phase <= L ? v : -v;
  b.hits_hi = static_cast<long>(std::floor((u - L) / (2.0 * L)) - std::floor((u0 - L) / (2.0 * L)));
  b.hits_lo = static_cast<long>(std::floor(u / (2.0 * L)) - std::floor(u0 / (2.0 * L)));
  const double to_wall = std::min(std::fmod(u, L), L - std::fmod(u, L));
  b.margin = to_wall / v;
  return b;
}

TEST(TwoBody, ParticleBouncesBetweenElasticSmoothWallsOnTheAnalyticPath) {
  const Config config = couette_config({"inner.epsilon=1", "inner.mu=0", "outer.epsilon=1", "outer.mu=0",
                                        "top.epsilon=1", "top.mu=0", "bottom.epsilon=1", "bottom.mu=0",
                                        "top.omega=10"});
  // Radial motion in the plane theta = 0.7 between rho = R_i + a = 8.5 and R_o - a = 11.5, and
  // vertical motion between y = a = 0.5 and H - a = 3.5.
  const double theta = 0.7, rho0 = 10.0, y0 = 1.3, vr = 7.3, vy = 2.9;
  const Vec3 e_r(std::cos(theta), 0.0, std::sin(theta));
  Simulation sim(config, state_of({sphere(1.0, rho0 * e_r + Vec3(0, y0, 0), vr * e_r + Vec3(0, vy, 0))}));
  const double ke0 = kinetic(sim.particles());
  for (double T : {0.37, 2.0, 5.1}) {
    SCOPED_TRACE("T = " + std::to_string(T));
    const Bounce radial = bounce(rho0, vr, T, 8.5, 11.5), vertical = bounce(y0, vy, T, 0.5, 3.5);
    ASSERT_GT(std::min(radial.margin, vertical.margin), 1e-6) << "T too close to a reflection";
    sim.run_until(T);
    const Particle p = sim.streamed_particles()[0];
    const auto& walls = sim.totals().wall_collisions;
    EXPECT_EQ(walls[static_cast<int>(WallId::outer)], static_cast<std::uint64_t>(radial.hits_hi));
    EXPECT_EQ(walls[static_cast<int>(WallId::inner)], static_cast<std::uint64_t>(radial.hits_lo));
    EXPECT_EQ(walls[static_cast<int>(WallId::top)], static_cast<std::uint64_t>(vertical.hits_hi));
    EXPECT_EQ(walls[static_cast<int>(WallId::bottom)], static_cast<std::uint64_t>(vertical.hits_lo));
    EXPECT_NEAR(std::hypot(p.r.x(), p.r.z()), radial.position, 1e-10);
    EXPECT_NEAR(std::atan2(p.r.z(), p.r.x()), theta, 1e-12);
    EXPECT_NEAR(p.r.y(), vertical.position, 1e-10);
    EXPECT_NEAR((p.v - (radial.velocity * e_r + Vec3(0, vertical.velocity, 0))).norm(), 0.0, 1e-10);
    EXPECT_EQ(p.w, Vec3::Zero());
    EXPECT_NEAR(kinetic(sim.streamed_particles()), ke0, 1e-13 * ke0);
  }
  EXPECT_GT(sim.totals().wall_collisions[static_cast<int>(WallId::inner)], 5u);
  EXPECT_GE(sim.totals().wall_collisions[static_cast<int>(WallId::top)], 3u);
}

TEST(TwoBody, RoughRotatingTopWallFollowsWaltonWithTheSurfaceVelocity) {
  const double H = 4.0, omega = 10.0, eps = 0.1, mu = 0.9, beta0 = 0.35, a = 0.5;
  const Config config = couette_config({"top.omega=10", "top.epsilon=0.1", "top.mu=0.9", "top.beta0=0.35"});
  struct Case {
    Vec3 slip;  // horizontal particle velocity minus the wall's surface velocity at the contact
    Vec3 w;
    bool sliding;
  };
  const Case cases[] = {
      {Vec3(0.3, 0, -0.2), Vec3::Zero(), false},
      {Vec3(-20, 0, 15), Vec3(2, -3, 5), true},
      {Vec3(0.1, 0, 0.4), Vec3(1, 7, -2), false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("slip " + std::to_string(c.slip.x()) + ", " + std::to_string(c.slip.z()));
    // Contact at tc = 0.01 s with the centre at rho = 10, theta = 0.4, moving up at 5 <d>/s.
    const double tc = 0.01, vy = 5.0, theta = 0.4;
    const Vec3 centre(10.0 * std::cos(theta), H - a, 10.0 * std::sin(theta));
    const Vec3 rc(centre.x(), H, centre.z());
    const Vec3 u = omega * Vec3::UnitY().cross(rc);
    const Vec3 v = u + c.slip + Vec3(0, vy, 0);
    const Particle p0 = sphere(1.0, centre - v * tc, v, c.w);
    Simulation sim(config, state_of({p0}));
    sim.run_until(tc + 0.002);
    const auto& tot = sim.totals();
    ASSERT_EQ(tot.wall_collisions[static_cast<int>(WallId::top)], 1u);
    EXPECT_EQ(tot.events - tot.cell_crossings - tot.stale_events, 1u);
    const Particle& p = sim.particles()[0];
    EXPECT_NEAR(p.t, tc, 1e-14);
    EXPECT_NEAR((p.r - centre).norm(), 0.0, 1e-12);

    // Walton with the wall's surface velocity; n from the wall into the particle, arm a y-hat.
    const Vec3 n(0, -1, 0), arm = -a * n;
    const Vec3 vc = p0.v + p0.w.cross(arm) - u;
    const double vn = vc.dot(n);
    const Vec3 vt = vc - vn * n;
    const double e = spec_e(-vn, eps);
    const double bslide = spec_beta_slide(mu, e, -vn, vt.norm());
    ASSERT_EQ(bslide < beta0, c.sliding) << "beta_slide " << bslide;
    const double beta = std::min(bslide, beta0);
    const Vec3 vc_after = p.v + p.w.cross(arm) - u;
    const double vs = v.norm() + a * c.w.norm();
    EXPECT_NEAR(vc_after.dot(n), -e * vn, 1e-13 * vs);
    EXPECT_NEAR((vc_after - vc_after.dot(n) * n - (-beta * vt)).norm(), 0.0, 1e-13 * vs);
    // The same from the rigid-body impulse problem with an infinitely massive wall.
    const Vec3 J = contact_impulse(-(1.0 + e) * vn * n - (1.0 + beta) * vt, n, 1.0 / p0.mass, a * a / p0.inertia);
    EXPECT_NEAR((p.v - (p0.v + J / p0.mass)).norm(), 0.0, 1e-13 * vs);
    EXPECT_NEAR((p.w - (p0.w + arm.cross(J) / p0.inertia)).norm(), 0.0, 1e-13 * vs / a);
    // The impulse acts at the contact point: the angular momentum about it is unchanged.
    const Vec3 L0 = p0.mass * (centre - rc).cross(p0.v) + p0.inertia * p0.w;
    const Vec3 L1 = p.mass * (p.r - rc).cross(p.v) + p.inertia * p.w;
    EXPECT_NEAR((L1 - L0).norm(), 0.0, 1e-13 * (L0.norm() + p0.inertia * c.w.norm() + p0.mass * vs));
    // Wall bookkeeping: work = dKE = J.u - D, D the Walton loss with the particle's mass.
    const double dke = kinetic(sim.particles()) - kinetic(std::span<const Particle>(&p0, 1));
    const double loss = 0.5 * p0.mass * ((1.0 - e * e) * vn * vn + 2.0 / 7.0 * (1.0 - beta * beta) * vt.squaredNorm());
    const double scale = p0.mass * vs * vs;
    const int top = static_cast<int>(WallId::top);
    EXPECT_NEAR(tot.dissipated_wall[top], loss, 1e-13 * scale);
    EXPECT_NEAR(tot.work[top], dke, 1e-13 * scale);
    EXPECT_NEAR(dke, J.dot(u) - loss, 1e-12 * scale);
    EXPECT_NEAR(tot.torque[top], rc.cross(J).y(), 1e-12 * p0.mass * vs * 10.0);
  }
}

}  // namespace
}  // namespace shearcell

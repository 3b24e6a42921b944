// Property tests of the Walton collision rule (docs/model.md, collision_rule.hpp) on 10^5 random pairs
// and 10^5 random particle-surface contacts: the contact velocity after the collision, momentum
// and angular momentum, the energy loss, the sliding/rolling switch and the limits of e(v_n).
// e and beta are recomputed here from the formulas of docs/model.md, independently of contact_law.hpp, and
// the contact velocity is taken from the velocities of the two material points at the contact.
// Round-off is measured against the velocity scale of the collision
// V = |v1| + |v2| + a1|w1| + a2|w2| (a relative-to-|v_c| error would only measure cancellation).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "physics/collision_rule.hpp"

namespace shearcell {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double v0 = 100.0;  // <d>/s, docs/model.md
constexpr int n_cases = 100000;
constexpr double tol = 1e-12;

// --- docs/model.md, written out here independently of contact_law.hpp ---------------------------------

double spec_e(double vn_abs, double eps) {
  return vn_abs < v0 ? 1.0 - (1.0 - eps) * std::pow(vn_abs / v0, 0.75) : eps;
}
double spec_beta_slide(double mu, double e, double vn_abs, double vt_abs) {
  return -1.0 + mu * (1.0 + e) * 3.5 * vn_abs / vt_abs;
}
// beta_slide when below beta0 (sliding), else beta0; -1 (no tangential impulse) when |v_t| = 0.
double spec_beta(double mu, double beta0, double e, double vn_abs, double vt_abs) {
  if (vt_abs == 0.0) return -1.0;
  return std::min(spec_beta_slide(mu, e, vn_abs, vt_abs), beta0);
}
// Energy lost, 1/2 m_red [(1 - e^2) v_n^2 + (2/7)(1 - beta^2) v_t^2].
double spec_loss(double m_red, double e, double beta, double vn_abs, double vt_abs) {
  return 0.5 * m_red * ((1.0 - e * e) * vn_abs * vn_abs + 2.0 / 7.0 * (1.0 - beta * beta) * vt_abs * vt_abs);
}

Particle sphere(double d, const Vec3& r, const Vec3& v, const Vec3& w) { return Particle::sphere(d, r, v, w); }

// Velocity of the material point of p at the contact point, offset `arm` from its centre.
Vec3 point_velocity(const Particle& p, const Vec3& arm) { return p.v + p.w.cross(arm); }

double kinetic(const Particle& p) { return 0.5 * p.mass * p.v.squaredNorm() + 0.5 * p.inertia * p.w.squaredNorm(); }
// Angular momentum about `origin`, orbital + spin.
Vec3 angular(const Particle& p, const Vec3& origin) {
  return p.mass * (p.r - origin).cross(p.v) + p.inertia * p.w;
}
double angular_scale(const Particle& p, const Vec3& origin) {
  return p.mass * (p.r - origin).cross(p.v).norm() + p.inertia * p.w.norm();
}

// Worst relative error seen, with the case that produced it (printed and recorded).
struct Worst {
  std::string name;
  double value = 0.0;
  long long which = -1;
  void update(double err, long long k) {
    if (err > value || which < 0) {
      value = std::max(value, err);
      which = k;
    }
  }
  void report() const {
    std::printf("  worst %-34s %.3e (case %lld)\n", name.c_str(), value, which);
    ::testing::Test::RecordProperty("worst_" + name, std::to_string(value));
  }
};

class Gen {
 public:
  explicit Gen(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  Vec3 unit() {
    std::normal_distribution<double> g;
    Vec3 u;
    for (int a = 0; a < 3; ++a) u[a] = g(rng_);  // drawn in a fixed order
    return u.normalized();
  }
  Vec3 perpendicular_unit(const Vec3& n) {
    const Vec3 t = unit();
    return (t - t.dot(n) * n).normalized();
  }
  Vec3 vec(double scale) { return scale * unit(); }
  Vec3 point(double half) {
    Vec3 r;
    for (int a = 0; a < 3; ++a) r[a] = uniform(-half, half);
    return r;
  }
  Material material() {
    Material m;
    m.epsilon = uniform(0.0, 1.0);
    m.mu = uniform(0.0, 2.0);
    m.beta0 = uniform(-1.0, 1.0);
    m.v0 = v0;
    return m;
  }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

 private:
  std::mt19937_64 rng_;
};

// A random contact velocity: |v_n| and |v_t| log-uniform over 1e-3 ... 1e3 <d>/s (v0 = 100 inside),
// approaching (v_c . n < 0).
Vec3 random_contact_velocity(Gen& g, const Vec3& n) {
  const double vn_abs = g.log_uniform(1e-3, 1e3);
  const double vt_abs = g.log_uniform(1e-3, 1e3);
  return -vn_abs * n + vt_abs * g.perpendicular_unit(n);
}

void print_seed(const char* what, std::uint64_t seed) {
  std::printf("%s: std::mt19937_64 seed %llu\n", what, static_cast<unsigned long long>(seed));
  ::testing::Test::RecordProperty("seed", std::to_string(seed));
}

// --- Random pairs ---------------------------------------------------------------------------------

TEST(CollisionRule, RandomPairsSatisfyTheRuleAndConserveMomenta) {
  constexpr std::uint64_t seed = 20240611;
  print_seed("random pairs", seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  Gen g(seed);
  Worst normal{"pair v_n' + e v_n"}, tangential{"pair v_t' + beta v_t"}, e_err{"pair e"},
      beta_err{"pair beta v_t"}, momentum{"pair linear momentum"}, angmom{"pair angular momentum"},
      balance{"pair KE loss - dissipated"}, formula{"pair dissipated - formula"},
      loss_neg{"pair negative KE loss"}, impulse{"pair impulse - m1 dv1"};
  int sliding = 0, above_v0 = 0;
  for (int k = 0; k < n_cases; ++k) {
    const double d1 = g.uniform(0.9, 1.1), d2 = g.uniform(0.9, 1.1);
    const double a1 = 0.5 * d1, a2 = 0.5 * d2;
    const Vec3 n = g.unit();
    const Vec3 r2 = g.point(10.0);
    const Vec3 r1 = r2 + (a1 + a2) * n;
    const Material mat = g.material();
    const ContactLaw law(mat);
    // Bulk velocities and spins of several magnitudes; v1 chosen to give the wanted v_c.
    const Vec3 v2 = g.vec(g.log_uniform(1e-2, 1e2));
    const Vec3 w1 = g.vec(g.log_uniform(1e-2, 1e3)), w2 = g.vec(g.log_uniform(1e-2, 1e3));
    const Vec3 vc_target = random_contact_velocity(g, n);
    const Vec3 v1 = vc_target + v2 + (a1 * w1 + a2 * w2).cross(n);
    const Particle p1 = sphere(d1, r1, v1, w1), p2 = sphere(d2, r2, v2, w2);
    Particle q1 = p1, q2 = p2;
    const CollisionResult res = collide_pair(q1, q2, n, law);

    const Vec3 arm1 = -a1 * n, arm2 = a2 * n;  // centre -> contact point
    const Vec3 vc = point_velocity(p1, arm1) - point_velocity(p2, arm2);
    const Vec3 vc_after = point_velocity(q1, arm1) - point_velocity(q2, arm2);
    const double vn_s = vc.dot(n);
    const Vec3 vt = vc - vn_s * n;
    const double vn_abs = std::abs(vn_s), vt_abs = vt.norm();
    const double e = spec_e(vn_abs, mat.epsilon);
    const double beta = spec_beta(mat.mu, mat.beta0, e, vn_abs, vt_abs);
    const double bslide = spec_beta_slide(mat.mu, e, vn_abs, vt_abs);
    const double V = p1.v.norm() + p2.v.norm() + a1 * p1.w.norm() + a2 * p2.w.norm();
    const double m_red = p1.mass * p2.mass / (p1.mass + p2.mass);

    normal.update(std::abs(vc_after.dot(n) + e * vn_s) / V, k);
    tangential.update((vc_after - vc_after.dot(n) * n + beta * vt).norm() / V, k);
    e_err.update(std::abs(res.e - e), k);
    beta_err.update(std::abs(res.beta - beta) * vt_abs / V, k);
    if (std::abs(bslide - mat.beta0) > 1e-9) {
      EXPECT_EQ(res.sliding, bslide < mat.beta0) << "case " << k;
    }
    sliding += res.sliding;
    above_v0 += vn_abs >= v0;

    const Vec3 P0 = p1.mass * p1.v + p2.mass * p2.v, P1 = q1.mass * q1.v + q2.mass * q2.v;
    momentum.update((P1 - P0).norm() / (p1.mass * p1.v.norm() + p2.mass * p2.v.norm()), k);
    impulse.update((res.impulse - p1.mass * (q1.v - p1.v)).norm() / (p1.mass * V), k);

    const Vec3 origin = g.point(20.0);
    const Vec3 L0 = angular(p1, origin) + angular(p2, origin);
    const Vec3 L1 = angular(q1, origin) + angular(q2, origin);
    angmom.update((L1 - L0).norm() / (angular_scale(p1, origin) + angular_scale(p2, origin)), k);

    const double ke0 = kinetic(p1) + kinetic(p2), ke1 = kinetic(q1) + kinetic(q2);
    const double loss = ke0 - ke1;
    loss_neg.update(std::max(0.0, -loss) / ke0, k);
    balance.update(std::abs(loss - res.dissipated) / ke0, k);
    formula.update(std::abs(res.dissipated - spec_loss(m_red, e, beta, vn_abs, vt_abs)) / (0.5 * m_red * V * V), k);
    EXPECT_GE(res.dissipated, 0.0) << "case " << k;
  }
  std::printf("  %d pairs, %d sliding, %d with |v_n| >= v0\n", n_cases, sliding, above_v0);
  for (const Worst* w : {&normal, &tangential, &e_err, &beta_err, &momentum, &angmom, &balance, &formula,
                         &loss_neg, &impulse})
    w->report();
  // Both branches and both sides of v0 must have been exercised.
  EXPECT_GT(sliding, n_cases / 10);
  EXPECT_LT(sliding, n_cases - n_cases / 10);
  EXPECT_GT(above_v0, n_cases / 20);
  EXPECT_LE(normal.value, tol);
  EXPECT_LE(tangential.value, tol);
  EXPECT_LE(e_err.value, tol);
  EXPECT_LE(beta_err.value, tol);
  EXPECT_LE(momentum.value, tol);
  EXPECT_LE(angmom.value, tol);
  EXPECT_LE(balance.value, tol);
  EXPECT_LE(formula.value, tol);
  EXPECT_LE(loss_neg.value, tol);
  EXPECT_LE(impulse.value, tol);
}

// --- Random particle-surface contacts ---------------------------------------------------------

TEST(CollisionRule, RandomSurfaceContactsSatisfyTheRuleAndTheImpulseBalance) {
  constexpr std::uint64_t seed = 20240612;
  print_seed("random surface contacts", seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  Gen g(seed);
  Worst normal{"surface v_n' + e v_n"}, tangential{"surface v_t' + beta v_t"},
      impulse{"surface impulse - m dv"}, angmom{"surface dL - (r_c - O) x J"},
      work{"surface dKE - (J.u - D)"}, formula{"surface dissipated - formula"},
      gain_at_rest{"surface KE gain (u = 0)"};
  int sliding = 0, at_rest = 0;
  for (int k = 0; k < n_cases; ++k) {
    const double d = g.uniform(0.9, 1.1), a = 0.5 * d;
    const Vec3 n = g.unit();  // from the surface into the particle
    const Vec3 r = g.point(10.0);
    const Vec3 rc = r - a * n;
    const Material mat = g.material();
    const ContactLaw law(mat);
    const bool still = g.chance(0.1);
    const Vec3 u = still ? Vec3::Zero() : g.vec(g.log_uniform(1e-2, 1e3));
    const Vec3 w = g.vec(g.log_uniform(1e-2, 1e3));
    const Vec3 v = random_contact_velocity(g, n) + u + a * w.cross(n);
    const Particle p = sphere(d, r, v, w);
    Particle q = p;
    const CollisionResult res = collide_with_surface(q, n, u, law);

    const Vec3 arm = -a * n;
    const Vec3 vc = point_velocity(p, arm) - u, vc_after = point_velocity(q, arm) - u;
    const double vn_s = vc.dot(n);
    const Vec3 vt = vc - vn_s * n;
    const double vn_abs = std::abs(vn_s), vt_abs = vt.norm();
    const double e = spec_e(vn_abs, mat.epsilon);
    const double beta = spec_beta(mat.mu, mat.beta0, e, vn_abs, vt_abs);
    const double V = p.v.norm() + a * p.w.norm() + u.norm();
    sliding += res.sliding;

    normal.update(std::abs(vc_after.dot(n) + e * vn_s) / V, k);
    tangential.update((vc_after - vc_after.dot(n) * n + beta * vt).norm() / V, k);
    const Vec3 J = p.mass * (q.v - p.v);
    impulse.update((res.impulse - J).norm() / (p.mass * V), k);

    const Vec3 origin = g.point(20.0);
    const Vec3 dL = angular(q, origin) - angular(p, origin);
    const Vec3 expect = (rc - origin).cross(res.impulse);
    angmom.update((dL - expect).norm() / (angular_scale(p, origin) + angular_scale(q, origin) + expect.norm()), k);

    const double ke0 = kinetic(p), ke1 = kinetic(q);
    const double Ju = res.impulse.dot(u);
    work.update(std::abs((ke1 - ke0) - (Ju - res.dissipated)) / (ke0 + ke1 + std::abs(Ju)), k);
    formula.update(std::abs(res.dissipated - spec_loss(p.mass, e, beta, vn_abs, vt_abs)) / (0.5 * p.mass * V * V), k);
    EXPECT_GE(res.dissipated, 0.0) << "case " << k;
    if (still) {
      ++at_rest;
      gain_at_rest.update(std::max(0.0, ke1 - ke0) / ke0, k);
    }
  }
  std::printf("  %d contacts, %d sliding, %d on a surface at rest\n", n_cases, sliding, at_rest);
  for (const Worst* w : {&normal, &tangential, &impulse, &angmom, &work, &formula, &gain_at_rest}) w->report();
  EXPECT_GT(sliding, n_cases / 10);
  EXPECT_LT(sliding, n_cases - n_cases / 10);
  EXPECT_LE(normal.value, tol);
  EXPECT_LE(tangential.value, tol);
  EXPECT_LE(impulse.value, tol);
  EXPECT_LE(angmom.value, tol);
  EXPECT_LE(work.value, tol);
  EXPECT_LE(formula.value, tol);
  EXPECT_LE(gain_at_rest.value, tol);
}

// --- The sliding/rolling switch at beta_slide = beta0 -----------------------------------------

// |v_t| is set a relative 1e-9 on either side of the Walton boundary
// |v_t|* = (7/2) mu (1 + e) |v_n| / (1 + beta0): above it the contact slides (Coulomb's law holds
// with equality, |J_t| = mu |J_n|), below it rolls (beta = beta0, |J_t| < mu |J_n|). beta is
// continuous across the switch.
TEST(CollisionRule, SlidingRollingSwitchIsExactlyAtTheWaltonBoundary) {
  constexpr std::uint64_t seed = 20240613;
  print_seed("Walton boundary", seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  Gen g(seed);
  Worst coulomb{"sliding |J_t| - mu |J_n|"}, jump{"beta jump across the switch"};
  for (int k = 0; k < 10000; ++k) {
    Material mat;
    mat.epsilon = g.uniform(0.0, 1.0);
    mat.mu = g.uniform(0.05, 2.0);
    mat.beta0 = g.uniform(-0.9, 1.0);
    mat.v0 = v0;
    const ContactLaw law(mat);
    const bool surface = k % 2 == 1;
    const Vec3 n = g.unit(), t = g.perpendicular_unit(n);
    const double vn_abs = g.log_uniform(1e-2, 1e3);
    const double e = spec_e(vn_abs, mat.epsilon);
    const double vt_star = 3.5 * mat.mu * (1.0 + e) * vn_abs / (1.0 + mat.beta0);
    double beta_of[2] = {0.0, 0.0};
    for (int side = 0; side < 2; ++side) {  // 0: just below |v_t|* (rolling), 1: just above (sliding)
      const double vt_abs = vt_star * (side == 0 ? 1.0 - 1e-9 : 1.0 + 1e-9);
      const Vec3 vc = -vn_abs * n + vt_abs * t;
      Particle p1 = sphere(1.0, n, vc, Vec3::Zero()), p2 = sphere(1.0, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
      const CollisionResult res =
          surface ? collide_with_surface(p1, n, Vec3::Zero(), law) : collide_pair(p1, p2, n, law);
      ASSERT_EQ(res.sliding, side == 1) << "case " << k << (surface ? " (surface)" : " (pair)")
                                        << ": |v_t|/|v_t|* = " << vt_abs / vt_star;
      if (side == 0) {
        EXPECT_EQ(res.beta, mat.beta0) << "case " << k;
      } else {
        EXPECT_LT(res.beta, mat.beta0) << "case " << k;
      }
      beta_of[side] = res.beta;
      const double Jn = std::abs(res.impulse.dot(n));
      const double Jt = (res.impulse - res.impulse.dot(n) * n).norm();
      if (side == 1) {
        coulomb.update(std::abs(Jt - mat.mu * Jn) / (mat.mu * Jn), k);
      } else {
        EXPECT_LT(Jt, mat.mu * Jn) << "case " << k;
      }
    }
    jump.update(std::abs(beta_of[1] - beta_of[0]), k);
  }
  coulomb.report();
  jump.report();
  EXPECT_LE(coulomb.value, tol);
  EXPECT_LE(jump.value, 1e-8);  // beta_slide moves by (1 + beta0) 2e-9 across the two cases
}

// --- e(v_n) ---------------------------------------------------------------------------------------

TEST(CollisionRule, NormalRestitutionIsContinuousAtV0AndOneAtRest) {
  for (double eps : {0.0, 0.1, 0.6, 0.9, 0.999}) {
    SCOPED_TRACE("epsilon " + std::to_string(eps));
    const ContactLaw law(Material{eps, 0.5, 0.35, v0});
    EXPECT_EQ(law.normal_restitution(0.0), 1.0);
    for (double v : {1e-300, 1e-12, 1e-6, 1e-3}) {
      const double drop = 1.0 - law.normal_restitution(v);
      EXPECT_GE(drop, 0.0);
      EXPECT_LE(drop, (1.0 - eps) * std::pow(v / v0, 0.75) * (1.0 + 1e-12) + 1e-16) << "v_n " << v;
    }
    EXPECT_NEAR(law.normal_restitution(v0 * (1.0 - 1e-12)), eps, 1e-12);
    EXPECT_EQ(law.normal_restitution(v0), eps);
    EXPECT_EQ(law.normal_restitution(v0 * (1.0 + 1e-12)), eps);
    EXPECT_EQ(law.normal_restitution(1e6), eps);
    double previous = 1.0;
    for (double v = 1e-4; v < 2.0 * v0; v *= 1.01) {  // non-increasing in |v_n|
      const double e = law.normal_restitution(v);
      EXPECT_LE(e, previous) << "v_n " << v;
      EXPECT_GE(e, eps - 1e-15) << "v_n " << v;
      previous = e;
    }
    // Through the collision rule, on either side of v0: the rebound speeds differ by O(1e-10 v0).
    double rebound[2];
    for (int side = 0; side < 2; ++side) {
      const double f = side == 0 ? 1.0 - 1e-10 : 1.0 + 1e-10;
      const Vec3 n(0.0, 0.0, 1.0);
      Particle p1 = sphere(1.0, n, -f * v0 * n, Vec3::Zero()), p2 = sphere(1.0, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
      collide_pair(p1, p2, n, law);
      rebound[side] = (p1.v - p2.v).dot(n);
      EXPECT_NEAR(rebound[side], spec_e(f * v0, eps) * f * v0, 1e-12 * v0) << "|v_n| = " << f << " v0";
    }
    EXPECT_NEAR(rebound[0], rebound[1], 1e-8 * v0);
  }
}

// --- No tangential velocity: no tangential impulse ------------------------------------------------

// Along a coordinate axis, v_t is exactly zero: the impulse must be exactly normal and the spins
// (here about the normal) untouched.
TEST(CollisionRule, ZeroTangentialVelocityGivesNoTangentialImpulse) {
  constexpr std::uint64_t seed = 20240614;
  print_seed("zero v_t", seed);
  Gen g(seed);
  for (int k = 0; k < 10000; ++k) {
    const int axis = k % 3;
    const Vec3 n = (k % 2 ? 1.0 : -1.0) * Vec3::Unit(axis);
    const Material mat = g.material();
    const ContactLaw law(mat);
    const double d1 = g.uniform(0.9, 1.1), d2 = g.uniform(0.9, 1.1);
    const Vec3 w1 = g.uniform(-100, 100) * n, w2 = g.uniform(-100, 100) * n;
    const double vn_abs = g.log_uniform(1e-3, 1e3), v2n = g.uniform(-10, 10);
    Particle p1 = sphere(d1, 0.5 * (d1 + d2) * n, (v2n - vn_abs) * n, w1);
    Particle p2 = sphere(d2, Vec3::Zero(), v2n * n, w2);
    Particle s = p1;
    const CollisionResult rp = collide_pair(p1, p2, n, law);
    const CollisionResult rs = collide_with_surface(s, n, v2n * n, law);
    for (const CollisionResult* r : {&rp, &rs}) {
      EXPECT_EQ(r->beta, -1.0) << "case " << k;
      EXPECT_FALSE(r->sliding) << "case " << k;
      for (int b = 0; b < 3; ++b) {
        if (b != axis) {
          EXPECT_EQ(r->impulse[b], 0.0) << "case " << k << ", component " << b;
        }
      }
    }
    EXPECT_EQ(p1.w, w1) << "case " << k;
    EXPECT_EQ(p2.w, w2) << "case " << k;
    EXPECT_EQ(s.w, w1) << "case " << k;
  }
}

// --- Elastic smooth spheres ----------------------------------------------------------------------

TEST(CollisionRule, ElasticSmoothConservesEnergyAndMatchesTheLeanPath) {
  constexpr std::uint64_t seed = 20240615;
  print_seed("elastic smooth", seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  Gen g(seed);
  Worst energy{"elastic smooth energy (rule)"}, energy_lean{"elastic smooth energy (lean)"},
      agree{"lean path vs collide_pair"}, energy_tc{"TC elastic energy"};
  for (int k = 0; k < n_cases; ++k) {
    const double d1 = g.uniform(0.9, 1.1), d2 = g.uniform(0.9, 1.1);
    const Vec3 n = g.unit();
    const ContactLaw law(Material{1.0, 0.0, g.uniform(-1.0, 1.0), v0});
    ASSERT_TRUE(law.elastic_smooth());
    const Vec3 v2 = g.vec(g.log_uniform(1e-2, 1e2));
    const Vec3 w1 = g.vec(g.log_uniform(1e-2, 1e3)), w2 = g.vec(g.log_uniform(1e-2, 1e3));
    const Vec3 v1 = random_contact_velocity(g, n) + v2 + (0.5 * d1 * w1 + 0.5 * d2 * w2).cross(n);
    const Particle p1 = sphere(d1, 0.5 * (d1 + d2) * n, v1, w1), p2 = sphere(d2, Vec3::Zero(), v2, w2);
    const double ke0 = kinetic(p1) + kinetic(p2);
    const double V = v1.norm() + v2.norm() + 0.5 * d1 * w1.norm() + 0.5 * d2 * w2.norm();

    Particle a1 = p1, a2 = p2, b1 = p1, b2 = p2;
    const CollisionResult r = collide_pair(a1, a2, n, law);
    const Vec3 j = collide_pair_elastic_smooth(b1, b2, n);
    energy.update(std::abs(kinetic(a1) + kinetic(a2) - ke0) / ke0, k);
    energy_lean.update(std::abs(kinetic(b1) + kinetic(b2) - ke0) / ke0, k);
    agree.update(std::max({(a1.v - b1.v).norm(), (a2.v - b2.v).norm(), (r.impulse - j).norm() / p1.mass}) / V, k);
    EXPECT_EQ(r.dissipated, 0.0) << "case " << k;
    EXPECT_EQ(a1.w, w1) << "case " << k;
    EXPECT_EQ(a2.w, w2) << "case " << k;
    EXPECT_EQ(b1.w, w1) << "case " << k;

    // The TC model's forced elastic collision of a rough inelastic pair: no loss either.
    Particle c1 = p1, c2 = p2;
    const CollisionResult rtc = collide_pair(c1, c2, n, ContactLaw(g.material()), true);
    EXPECT_EQ(rtc.dissipated, 0.0) << "case " << k;
    energy_tc.update(std::abs(kinetic(c1) + kinetic(c2) - ke0) / ke0, k);
  }
  for (const Worst* w : {&energy, &energy_lean, &agree, &energy_tc}) w->report();
  EXPECT_LE(energy.value, 1e-14);
  EXPECT_LE(energy_lean.value, 1e-14);
  EXPECT_LE(agree.value, 1e-14);
  EXPECT_LE(energy_tc.value, 1e-14);
}

}  // namespace
}  // namespace shearcell

// Numerical range of the absolute simulated time (reliability issue, part 5). Times are absolute
// doubles (ulp(t) = t 2^-52 for t in [2^k, 2^k+1): 1.8e-12 s at t = 1e4 s), so a run started at a
// large run.start_time resolves its event times more coarsely than one started at 0:
//  * the oscillating wall's phase: reduced_phase (long double product and reduction modulo 2 pi)
//    against an exact reference in __float128 (omega t is exact there), for t up to 1e10 s, within
//    the bound of its own round-off; the plain double form sin(omega t + phi) is printed beside it;
//  * the typical cell (100 glued particles, oscillating bottom) and the periodic hard-sphere box
//    started at t0 = 1e4 s behave like runs started at 0 with the same seeds and duration:
//    collision rate per particle, mean translational kinetic energy, mean normal stress on the
//    bottom wall (Couette) or the compressibility Z (periodic) agree within their statistical
//    errors, measured from the spread over seeds; no pair overlap, wall penetration or glued
//    overlap beyond 1e-9 <d>, every wall and glued contact on its wall within 1e-9 <d>.
// The limits at larger t0 are measured with bench/soak.cpp (run.start_time=1e6 ... 1e10).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "physics/contact_functions.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"
#include "tests/support/wall_checks.hpp"

namespace shearcell {
namespace {

// ---- phase of the oscillating wall ------------------------------------------------------------

using quad = __float128;

// 2 pi as the sum of three doubles (2x the classic triple-double pi), exact to ~1e-48.
quad two_pi_quad() {
  return static_cast<quad>(6.283185307179586232e+00) + static_cast<quad>(2.449293598294706414e-16) +
         static_cast<quad>(-5.989539619436679332e-33);
}

// omega t + phi reduced to [0, 2 pi) in quad precision: the product of two doubles is exact in
// 113 bits; the reduction loses ~(omega t) 2^-113.
quad reference_phase(double omega, double t, double phi) {
  const quad x = static_cast<quad>(omega) * static_cast<quad>(t) + static_cast<quad>(phi);
  const quad tp = two_pi_quad();
  quad k = x / tp;
  // floor of a quad: through its integer part (k < 2^63 for every t here).
  long long ki = static_cast<long long>(k);
  quad r = x - static_cast<quad>(ki) * tp;
  while (r < 0) r += tp;
  while (r >= tp) r -= tp;
  return r;
}

// Distance of two phases on the circle.
double phase_distance(quad a, quad b) {
  quad d = a - b;
  const quad tp = two_pi_quad();
  if (d > tp / 2) d -= tp;
  if (d < -tp / 2) d += tp;
  return static_cast<double>(d < 0 ? -d : d);
}

TEST(NumericalRange, OscillationPhaseStaysAccurateAtLargeTimes) {
  const double omega = 230.0, phi = 0.3;  // the default angular frequency, a non-zero phase
  std::printf("worst phase error (rad) over t in [T, 10 T]: reduced_phase (engine) and the plain double omega t + phi\n");
  std::printf("%8s %12s %12s %12s %14s %14s\n", "T/s", "ulp(10T)/s", "omega*ulp", "bound", "reduced_phase",
              "double omega t");
  for (double t_scale : {1e4, 1e6, 1e8, 1e10}) {
    double worst_reduced = 0.0, worst_naive = 0.0;
    // Times spread over a decade, with every bit pattern of the low mantissa.
    for (int k = 0; k < 2000; ++k) {
      const double t = t_scale * (1.0 + 9.0 * k / 2000.0) + 0.123456789 * k;
      const quad ref = reference_phase(omega, t, phi);
      worst_reduced = std::max(worst_reduced, phase_distance(static_cast<quad>(reduced_phase(omega, t, phi)), ref));
      const double naive = std::fmod(omega * t + phi, 2.0 * 3.14159265358979323846);
      worst_naive = std::max(worst_naive, phase_distance(static_cast<quad>(naive < 0 ? naive + 6.283185307179586 : naive), ref));
    }
    const double t_max = 10.0 * t_scale + 0.123456789 * 2000;
    // reduced_phase's own round-off: the long double product and the addition of phi (2^-64 of
    // omega t each), 2 pi in long double (2^-62 absolute, times the period count), and the final
    // rounding to double (half an ulp below 2 pi).
    const double x = omega * t_max;
    const double bound = x * (2.0 * std::ldexp(1.0, -64) + std::ldexp(1.0, -62) / 6.283185307179586) +
                         std::ldexp(1.0, -51);
    const double ulp_max = std::ldexp(1.0, std::ilogb(t_max) - 52);  // ulp of the largest t tried
    std::printf("%8.0e %12.3g %12.3g %12.3g %14.3g %14.3g\n", t_scale, ulp_max, omega * ulp_max, bound,
                worst_reduced, worst_naive);
    EXPECT_LE(worst_reduced, bound) << "t ~ " << t_scale;
  }
  // At the start time of part 5, within the bound for t = 1e4 s itself (3.3e-13 rad).
  const double bound_1e4 = omega * 1e4 * (2.0 * std::ldexp(1.0, -64) + std::ldexp(1.0, -62) / 6.283185307179586) +
                           std::ldexp(1.0, -51);
  EXPECT_LE(phase_distance(static_cast<quad>(reduced_phase(omega, 1e4, phi)), reference_phase(omega, 1e4, phi)),
            bound_1e4);
}

// ---- start time 1e4 s against 0 --------------------------------------------------------------

// Normal impulse on the particles from the bottom wall (not the glued spheres).
class BottomImpulse : public Observer {
 public:
  bool wants_wall(WallId w) const override { return w == WallId::bottom; }
  void on_wall_contact(const WallContact& c) override {
    if (!c.glued && c.wall == WallId::bottom) jy += c.impulse.y();
  }
  double jy = 0.0;
};

std::uint64_t collisions(const Totals& t) {
  return 2 * t.pair_collisions + t.surface_collisions();  // particle participations
}

struct Sample {
  double rate = 0.0;    // collisions per particle per second
  double ke = 0.0;      // mean translational kinetic energy per particle
  double third = 0.0;   // mean bottom stress (Couette) or Z (periodic)
  double overlap = -1e300, wall = -1e300, glued = -1e300, contact = 0.0;  // worst, <d>
};

// One run from t0: `settle` seconds untimed, then statistics over `span` seconds.
Sample run_sample(const Config& c, double settle, double span) {
  Simulation sim(c);
  const std::vector<GluedParticle> glued = sim.state().glued;
  BottomImpulse bottom;
  testing::ContactChecker contacts(sim, glued);
  if (sim.scene().geometry == Geometry::couette) {
    sim.add_observer(&bottom);
    sim.add_observer(&contacts);
  }
  const double t0 = c.run.start_time;
  Sample s;
  const testing::BottomTrack track(c);
  auto check = [&] {
    const std::vector<Particle> ps = sim.streamed_particles();
    s.overlap = std::max(s.overlap, testing::worst_pair_overlap(sim.scene(), ps));
    if (sim.scene().geometry != Geometry::couette) return;
    s.wall = std::max(s.wall, testing::worst_wall_overlap(sim.scene(), ps, track.at(sim.time())));
    std::vector<Vec3> centres;
    for (const GluedParticle& g : glued)
      centres.push_back(testing::glued_centre_reference(g, sim.scene().top_omega, sim.time()));
    for (const Particle& p : ps)
      for (std::size_t k = 0; k < glued.size(); ++k)
        s.glued = std::max(s.glued, p.radius + glued[k].radius - (p.r - centres[k]).norm());
  };
  sim.run_until(t0 + settle);
  check();
  sim.reset_pressure_measurement();
  const Totals before = sim.totals();
  const double jy0 = bottom.jy;
  // In four pieces, checking the invariants between them.
  for (int k = 1; k <= 4; ++k) {
    sim.run_until(t0 + settle + span * k / 4.0);
    check();
  }
  const Totals& after = sim.totals();
  const double n = static_cast<double>(sim.particles().size());
  const double elapsed = sim.time() - (t0 + settle);
  s.rate = static_cast<double>(collisions(after) - collisions(before)) / (n * elapsed);
  s.ke = sim.state().totals.ke_integral / (n * elapsed);
  if (sim.scene().geometry == Geometry::couette) {
    s.third = (bottom.jy - jy0) / (sim.scene().annulus_area() * elapsed);
    s.contact = std::max({contacts.worst_wall[0], contacts.worst_wall[1], contacts.worst_wall[2],
                          contacts.worst_wall[3], contacts.worst_glued});
  } else {
    s.third = sim.compressibility();
  }
  return s;
}

struct MeanErr {
  double mean = 0.0, err = 0.0;  // mean over seeds and its standard error
};
MeanErr mean_err(const std::vector<double>& x) {
  MeanErr m;
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - m.mean) * (v - m.mean);
  m.err = std::sqrt(ss / static_cast<double>(x.size() - 1) / static_cast<double>(x.size()));
  return m;
}

// Runs every seed from 0 and from t0 and compares the statistics: |mean(t0) - mean(0)| within
// k standard errors of the difference, the errors from the spread over seeds. With 5 seeds per
// start time (Welch, ~8 degrees of freedom) |t| > 4.5 has probability ~0.2 %.
void compare_start_times(const std::vector<std::string>& keys, const char* config_file, double t0, double settle,
                         double span, const char* third_name) {
  constexpr int seeds = 5;
  constexpr double k_sigma = 4.5;
  std::vector<Sample> at0, at1;
  for (int seed = 1; seed <= seeds; ++seed)
    for (double start : {0.0, t0}) {
      std::vector<std::string> o = keys;
      o.push_back("run.seed=" + std::to_string(seed));
      char text[64];
      std::snprintf(text, sizeof text, "run.start_time=%.17g", start);
      o.push_back(text);
      const Config c = load_config(config_file ? std::string(SHEARCELL_SOURCE_DIR) + "/" + config_file : "", o);
      (start == 0.0 ? at0 : at1).push_back(run_sample(c, settle, span));
    }
  struct Stat {
    const char* name;
    double Sample::*member;
  };
  for (const Stat& st : {Stat{"collision rate per particle (1/s)", &Sample::rate},
                         Stat{"mean translational KE per particle", &Sample::ke}, Stat{third_name, &Sample::third}}) {
    std::vector<double> a, b;
    for (const Sample& s : at0) a.push_back(s.*st.member);
    for (const Sample& s : at1) b.push_back(s.*st.member);
    const MeanErr ma = mean_err(a), mb = mean_err(b);
    const double err = std::hypot(ma.err, mb.err);
    std::printf("  %-36s t0 = 0: %.6g +- %.2g   t0 = %.4g: %.6g +- %.2g   difference %.2f sigma\n", st.name, ma.mean,
                ma.err, t0, mb.mean, mb.err, std::abs(mb.mean - ma.mean) / err);
    EXPECT_GT(err, 0.0) << st.name;
    EXPECT_LE(std::abs(mb.mean - ma.mean), k_sigma * err) << st.name;
  }
  for (const std::vector<Sample>* v : {&at0, &at1})
    for (const Sample& s : *v) {
      EXPECT_LT(s.overlap, 1e-9);
      EXPECT_LT(s.wall, 1e-9);
      EXPECT_LT(s.glued, 1e-9);
      EXPECT_LT(s.contact, 1e-9);
    }
  double worst = -1e300, worst_contact = 0.0;
  for (const Sample& s : at1) {
    worst = std::max({worst, s.overlap, s.wall, s.glued});
    worst_contact = std::max(worst_contact, s.contact);
  }
  std::printf("  t0 = %.4g: worst overlap or penetration %.3g <d>, contacts off their wall by %.3g <d>\n", t0, worst,
              worst_contact);
}

TEST(NumericalRange, CouetteCellStartedAtLargeTimeBehavesLikeOneStartedAtZero) {
  // The walls' phases at the start are part of the physics (a run that starts at another phase of
  // the oscillation, with the glued spheres elsewhere, is another run: over the first 0.1 s even
  // t0 = 1 s differs from t0 = 0 far beyond the seed-to-seed spread). So t0 is the whole number
  // of top-wall turns (2 pi / 10 rad/s, = 23 oscillation periods of 2 pi / 230 rad/s) nearest
  // 1e4 s: the same physical start, only the time's representation differs.
  const double turn = 2.0 * 3.14159265358979323846 / 10.0;
  const double t0 = std::round(1e4 / turn) * turn;
  std::printf("typical cell, 100 glued particles, oscillating bottom; t0 = %.17g s; 5 seeds per start time\n", t0);
  compare_start_times({"top.glued=100", "bottom.mode=oscillating", "top.omega=10", "bottom.angular_frequency=230"},
                      "recipes/configs/typical.ini", t0, 0.03, 0.03, "mean normal stress on the bottom");
}

TEST(NumericalRange, PeriodicBoxStartedAtLargeTimeBehavesLikeOneStartedAtZero) {
  std::printf("periodic elastic hard spheres, N = 1000, nu = 0.40; 5 seeds per start time\n");
  compare_start_times({"cell.geometry=periodic", "particles.n=1000", "cell.nu=0.40", "particles.epsilon=1",
                       "particles.mu=0", "particles.temperature=1"},
                      nullptr, 1e4, 2.0, 4.0, "compressibility Z");
}

}  // namespace
}  // namespace shearcell

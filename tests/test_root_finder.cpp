// The earliest-root finder (root_finder.hpp) and the two non-polynomial contact functions
// (contact_functions.hpp), held against independent references on random cases:
//  * oscillating wall: the exact earliest root from the analytic critical points (long double);
//  * glued particle: recursive bisection of the squared gap with an interpolation bound
//    (long double), written from the glued centre's azimuth rather than the rotation;
//  * polynomial limits (fixed wall, glued particle at rest): the closed-form root.
// Every case is checked for: no missed contact, never later than the reference, gap at the
// returned time within the tolerance (and not through the surface), approaching at that time.
// Seeds are fixed and printed with every failure, with the case's parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>

#include "core/rng.hpp"
#include "physics/contact_functions.hpp"
#include "physics/free_flight.hpp"
#include "physics/root_finder.hpp"

using namespace shearcell;

namespace {

constexpr double pi = std::numbers::pi;
constexpr int cases = 100000;
// Round-off of the double evaluation of a gap (terms up to ~20 <d>): allowed beyond the
// tolerance when checking the gap at a returned time.
constexpr double noise = 2e-14;

// Log-uniform tolerance in [1e-13, 1e-6]; one case in three uses the default 1e-12.
double random_tolerance(Rng& rng) {
  if (rng.uniform() < 1.0 / 3.0) return 1e-12;
  return std::pow(10.0, rng.uniform(-13.0, -6.0));
}

// Near-tangent offset of the minimum gap: within +-1e-9, half of them log-uniform in magnitude
// down to 1e-14 (so that every scale around the tolerance is hit), a few exactly tangent.
double random_dip(Rng& rng) {
  const double u = rng.uniform();
  if (u < 0.02) return 0.0;
  const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
  if (u < 0.5) return sign * std::pow(10.0, rng.uniform(-14.0, -9.0));
  return rng.uniform(-1e-9, 1e-9);
}

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = p.norm();
    if (n > 0.1 && n <= 1.0) return p / n;
  }
}

struct Tally {
  int searches = 0;
  int contacts = 0;      // reference contacts
  int found = 0;         // contacts returned
  int near_misses = 0;   // returned where the reference has none (minimum gap <= tolerance)
  int ambiguous = 0;     // reference could not decide (minimum within ~1e-16 of contact)
  int earlier_pass = 0;  // returned an earlier pass within tolerance, before the reference contact
  long evaluations = 0;
  int max_evaluations = 0;
  double worst_gap_over_tolerance = 0;  // max gap(t_found) / tolerance
  double worst_early =
      0;  // max (t_ref - t_found) |f'(t_ref)| / tolerance: the time error in gap units
  void print(const char* name) const {
    std::printf(
        "%s: %d searches, %d reference contacts, %d returned, %d near misses and %d "
        "earlier passes within tolerance reported, %d ambiguous; %.1f evaluations per "
        "search (max %d); max gap at the returned time %.3f tolerance; max (t_ref - t) "
        "|f'(t_ref)| %.3f tolerance\n",
        name, searches, contacts, found, near_misses, earlier_pass, ambiguous,
        static_cast<double>(evaluations) / searches, max_evaluations, worst_gap_over_tolerance,
        worst_early);
  }
};

// The checks shared by every kind. gap_ref(s) is the reference gap in <d> (long double).
template <class Gap, class GapRef>
::testing::AssertionResult check_case(const Gap& gap, GapRef gap_ref, double s_hi, double tolerance,
                                      std::optional<long double> ref, bool ambiguous,
                                      Tally& tally) {
  RootSearchStats stats;
  const std::optional<double> found = earliest_contact(gap, 0.0, s_hi, tolerance, &stats);
  ++tally.searches;
  tally.evaluations += stats.evaluations;
  tally.max_evaluations = std::max(tally.max_evaluations, stats.evaluations);
  tally.contacts += ref.has_value();
  tally.ambiguous += ambiguous;
  if (!found) {
    if (ref) return ::testing::AssertionFailure() << "missed the contact at s = " << *ref;
    return ::testing::AssertionSuccess();
  }
  ++tally.found;
  const double s = *found;
  if (!(s >= 0.0 && s <= s_hi))
    return ::testing::AssertionFailure() << "returned s = " << s << " outside [0, " << s_hi << "]";
  if (ref && s > *ref)
    return ::testing::AssertionFailure() << "returned s = " << s << " later than the reference "
                                         << *ref << " by " << static_cast<double>(s - *ref);
  const double g = static_cast<double>(gap_ref(s));
  tally.worst_gap_over_tolerance = std::max(tally.worst_gap_over_tolerance, g / tolerance);
  if (!(g <= tolerance + noise))
    return ::testing::AssertionFailure()
           << "gap " << g << " at the returned s = " << s << " exceeds the tolerance " << tolerance
           << (ref ? "" : " (no reference contact)");
  if (!(g >= -noise))
    return ::testing::AssertionFailure()
           << "gap " << g << " at the returned s = " << s << ": through the surface";
  if (!(gap(s).slope < 0.0))
    return ::testing::AssertionFailure()
           << "returned s = " << s << " is not approaching (slope " << gap(s).slope << ")";
  if (!ref) {
    ++tally.near_misses;
  } else {
    // (t_ref - t) |f'(t_ref)| is the time error in gap units, ~ the gap at t for a crossing;
    // far larger only when t is an earlier pass that came within tolerance.
    const double early =
        static_cast<double>(*ref - s) * std::abs(gap(static_cast<double>(*ref)).slope) / tolerance;
    if (early > 2.0)
      ++tally.earlier_pass;
    else
      tally.worst_early = std::max(tally.worst_early, early);
  }
  return ::testing::AssertionSuccess();
}

std::string describe_wall(std::uint64_t seed, double y0, double vy, double a, double A, double w,
                          double phase0, double s_hi, double tol) {
  std::ostringstream o;
  o.precision(17);
  o << "seed " << seed << ": OscillatingPlaneGap(y0 " << y0 << ", vy " << vy << ", a " << a
    << ", A " << A << ", omega " << w << ", phase0 " << phase0 << "), s_hi " << s_hi
    << ", tolerance " << tol;
  return o.str();
}

std::string describe_glued(std::uint64_t seed, const Vec3& r0, const Vec3& v, const Vec3& c0,
                           double W, double sigma, double s_hi, double tol) {
  std::ostringstream o;
  o.precision(17);
  o << "seed " << seed << ": GluedSphereGap(r0 (" << r0.transpose() << "), v (" << v.transpose()
    << "), c0 (" << c0.transpose() << "), omega " << W << ", sigma " << sigma << "), s_hi " << s_hi
    << ", tolerance " << tol;
  return o.str();
}

}  // namespace

// --- Conventions and bounds -----------------------------------------------------------------

TEST(ContactFunctions, RotationAboutYConvention) {
  // A small positive rotation takes x-hat towards -z-hat: the azimuth atan2(z, x) decreases.
  const Vec3 p = rotate_about_y(Vec3(1.0, 0.3, 0.0), 0.1);
  EXPECT_NEAR(p.x(), std::cos(0.1), 1e-15);
  EXPECT_NEAR(p.z(), -std::sin(0.1), 1e-15);
  EXPECT_EQ(p.y(), 0.3);
  // Same as Eigen's right-handed rotation about +y.
  const Vec3 q(2.0, -1.0, 5.0);
  EXPECT_LT((rotate_about_y(q, 0.7) - Eigen::AngleAxisd(0.7, Vec3::UnitY()) * q).norm(), 1e-14);
  // The glued centre moves with the surface velocity omega y-hat x c.
  const GluedSphereGap g(Vec3(1, 2, 3), Vec3(0, 0, 0), Vec3(9.0, 10.0, 3.0), 10.0, 1.0);
  const double h = 1e-6;
  const Vec3 fd = (g.glued_centre(0.2 + h) - g.glued_centre(0.2 - h)) / (2 * h);
  EXPECT_LT((fd - g.glued_velocity(0.2)).norm(), 1e-7);
  EXPECT_LT((g.glued_velocity(0.2) - 10.0 * Vec3::UnitY().cross(g.glued_centre(0.2))).norm(),
            1e-13);
  // Its azimuth decreases at the rate omega.
  const Vec3 c1 = g.glued_centre(0.01);
  EXPECT_NEAR(std::atan2(c1.z(), c1.x()), std::atan2(3.0, 9.0) - 0.1, 1e-14);
}

TEST(ContactFunctions, ReducedPhase) {
  const double w = 230.0, phi = 0.4;
  for (double t : {0.0, 1e-3, 123.456789, 987.654321, -3.0}) {
    const long double exact =
        std::fmod(static_cast<long double>(w) * t + phi, 2.0L * std::numbers::pi_v<long double>);
    const double r = reduced_phase(w, t, phi);
    EXPECT_GE(r, 0.0);
    EXPECT_LT(r, 2 * pi);
    EXPECT_NEAR(std::sin(r), static_cast<double>(std::sin(exact)), 1e-15) << t;
  }
}

TEST(ContactFunctions, DerivativesAndBoundsHold) {
  Rng rng(11);
  for (int i = 0; i < 2000; ++i) {
    const double A = rng.uniform(0, 1.5), w = rng.uniform(50, 400);
    const OscillatingPlaneGap wall(rng.uniform(0, 5), rng.uniform(-300, 300), 0.5, A, w,
                                   rng.uniform(0, 2 * pi));
    const Vec3 c0 = rng.uniform(8.5, 11.5) * Vec3(1, 0, 0) + Vec3(0, 10, 0);
    const GluedSphereGap glued(
        c0 + 1.5 * random_unit(rng),
        Vec3(rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)),
        rotate_about_y(c0, rng.uniform(0, 2 * pi)), rng.uniform(-20, 20), 1.0);
    const double s = rng.uniform(0, 0.02), h = 1e-7;
    for (int kind = 0; kind < 2; ++kind) {
      const auto f = [&](double x) { return kind == 0 ? wall(x) : glued(x); };
      const GapBounds b = kind == 0 ? wall.bounds() : glued.bounds();
      const GapSample m = f(s - h), c = f(s), p = f(s + h);
      if (kind == 1 && c.value < 0.0) continue;  // bounds of the glued gap hold where f >= 0
      EXPECT_NEAR((p.value - m.value) / (2 * h), c.slope, 1e-5 * (1 + std::abs(c.slope))) << kind;
      EXPECT_LE(std::abs(c.slope), b.slope * (1 + 1e-12)) << kind;
      const double curvature = (p.slope - m.slope) / (2 * h);
      EXPECT_GE(curvature, -b.curvature * (1 + 1e-6) - 1e-3) << kind;
      const double upper = kind == 0 ? b.curvature : glued.curvature_upper_bound();
      EXPECT_LE(curvature, upper * (1 + 1e-6) + 1e-3) << kind;
    }
  }
}

// --- Finder contract on small constructed cases ---------------------------------------------

TEST(RootFinder, StartStates) {
  // Overlapping and approaching at t_lo: collide now.
  const OscillatingPlaneGap approaching(0.5 - 1e-13, -1.0, 0.5, 0.0, 230.0, 0.0);
  EXPECT_EQ(earliest_contact(approaching, 0.0, 1.0, 1e-12), 0.0);
  // Just after a collision: in contact, separating; the wall catches up a period later.
  const double w = 230.0, A = 1.0;
  const OscillatingPlaneGap leaving(0.5, 10.0, 0.5, A, w, 0.0);  // wall at 0 moving up at 230
  EXPECT_LT(leaving(0.0).slope, 0.0);  // the wall is faster: this one is approaching
  // Wall falling faster than the particle (psi = 2: wall velocity A w cos 2 = -96 < -10).
  const OscillatingPlaneGap after(0.5 + A * std::sin(2.0), -10.0, 0.5, A, w, 2.0);
  EXPECT_GT(after(0.0).slope, 0.0);
  const auto next = earliest_contact(after, 0.0, 0.1, 1e-12);
  ASSERT_TRUE(next.has_value());
  EXPECT_GT(*next, 1e-3);
  EXPECT_EQ(next, earliest_contact(after, 0.0, 0.1, 1e-12));  // deterministic
  const auto ref = after.reference_earliest_root(0.0L, 0.1L);
  ASSERT_TRUE(ref.has_value());
  EXPECT_LE(*next, *ref);
  EXPECT_NEAR(*next, static_cast<double>(*ref), 1e-12);
  // Overlapping by round-off and separating: left alone.
  const OscillatingPlaneGap overlap_leaving(0.5 + A * std::sin(2.0) - 1e-14, -10.0, 0.5, A, w, 2.0);
  const auto later = earliest_contact(overlap_leaving, 0.0, 0.1, 1e-12);
  ASSERT_TRUE(later.has_value());
  EXPECT_GT(*later, 1e-3);
  // Empty interval and an exactly tangent touch (no normal velocity): no event.
  EXPECT_EQ(earliest_contact(after, 0.3, 0.3, 1e-12), std::nullopt);
  auto touch = [](double t) { return GapSample{(t - 1) * (t - 1), 2 * (t - 1)}; };
  const auto r = earliest_root(touch, 0.0, 2.0, 2.0, 2.0, 1e-12);
  ASSERT_TRUE(r.has_value());  // reached within tolerance while approaching
  EXPECT_LE(*r, 1.0);
  EXPECT_LE(touch(*r).value, 1e-12);
  auto clear = [](double t) { return GapSample{(t - 1) * (t - 1) + 1e-9, 2 * (t - 1)}; };
  EXPECT_EQ(earliest_root(clear, 0.0, 2.0, 2.0, 2.0, 1e-12), std::nullopt);
}

TEST(RootFinder, RejectsBadArguments) {
  auto f = [](double t) { return GapSample{1 - t, -1}; };
  EXPECT_THROW(earliest_root(f, 0.0, -1.0, 1, 0, 1e-12), std::invalid_argument);
  EXPECT_THROW(earliest_root(f, 0.0, 1.0, -1, 0, 1e-12), std::invalid_argument);
  EXPECT_THROW(earliest_root(f, 0.0, 1.0, 1, 0, 0.0), std::invalid_argument);
  EXPECT_THROW(earliest_root(f, 0.0, INFINITY, 1, 0, 1e-12), SimulationError);
  auto nan = [](double) { return GapSample{NAN, 0}; };
  EXPECT_THROW(earliest_root(nan, 0.0, 1.0, 1, 1, 1e-12), SimulationError);
}

// --- Oscillating wall -----------------------------------------------------------------------

TEST(RootFinder, OscillatingWallRandom) {
  constexpr std::uint64_t base = 0x5eed0001;
  Tally tally;
  for (int i = 0; i < cases; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const double A = rng.uniform(0.1, 1.5), w = rng.uniform(50, 400), a = rng.uniform(0.45, 0.55);
    const double phase0 = rng.uniform(0, 2 * pi), vy = rng.uniform(-300, 300);
    const bool just_hit = rng.uniform() < 0.05;
    const double y0 = a + A * std::sin(phase0) + (just_hit ? 0.0 : rng.uniform(0, 3));
    const double s_hi = rng.uniform(0, 3) * 2 * pi / w, tol = random_tolerance(rng);
    const OscillatingPlaneGap gap(y0, vy, a, A, w, phase0);
    if (just_hit && !(gap(0.0).slope > 0.0)) continue;  // only separating starts
    ASSERT_TRUE(check_case(
        gap, [&](long double s) { return gap.reference_gap(s); }, s_hi, tol,
        gap.reference_earliest_root(0.0L, s_hi), false, tally))
        << describe_wall(seed, y0, vy, a, A, w, phase0, s_hi, tol);
  }
  tally.print("oscillating wall, random");
}

TEST(RootFinder, OscillatingWallNearTangent) {
  constexpr std::uint64_t base = 0x5eed0002;
  Tally tally;
  for (int i = 0; i < cases; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const double A = rng.uniform(0.1, 1.5), w = rng.uniform(50, 400), a = rng.uniform(0.45, 0.55);
    const double vy = rng.uniform(-0.98, 0.98) * A * w;
    const double s_hi = rng.uniform(0.5, 3) * 2 * pi / w, s_min = rng.uniform(0.05, 0.95) * s_hi;
    // The gap's minimum: the wall moves with the particle (cos psi = vy / (A w)) and
    // decelerates relative to it (sin psi > 0, f'' = A w^2 sin psi > 0).
    const double psi = std::acos(vy / (A * w));
    const double phase0 = psi - w * s_min;
    const double dip = random_dip(rng), tol = random_tolerance(rng);
    const double y0 = dip + a + A * std::sin(psi) - vy * s_min;
    const OscillatingPlaneGap gap(y0, vy, a, A, w, phase0);
    if (!(gap.reference_gap(0.0L) > 1e-9)) continue;  // starts apart
    ASSERT_TRUE(check_case(
        gap, [&](long double s) { return gap.reference_gap(s); }, s_hi, tol,
        gap.reference_earliest_root(0.0L, s_hi), false, tally))
        << describe_wall(seed, y0, vy, a, A, w, phase0, s_hi, tol) << ", dip " << dip << " at s "
        << s_min;
  }
  tally.print("oscillating wall, near-tangent");
}

TEST(RootFinder, FixedWallExactRoot) {
  constexpr std::uint64_t base = 0x5eed0003;
  Tally tally;
  for (int i = 0; i < cases / 10; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const double a = rng.uniform(0.45, 0.55), y0 = a + rng.uniform(0, 3),
                 vy = rng.uniform(-300, 300);
    const double s_hi = rng.uniform(0, 0.05), tol = random_tolerance(rng);
    const OscillatingPlaneGap gap(y0, vy, a, 0.0, 230.0, 0.0);
    const long double exact = (static_cast<long double>(a) - y0) / vy;
    std::optional<long double> ref;
    if (vy < 0 && exact <= s_hi) ref = exact;
    ASSERT_TRUE(check_case(
        gap, [&](long double s) { return gap.reference_gap(s); }, s_hi, tol, ref, false, tally))
        << describe_wall(seed, y0, vy, a, 0.0, 230.0, 0.0, s_hi, tol);
  }
  tally.print("fixed wall, exact");
}

// --- Glued particle -------------------------------------------------------------------------

TEST(RootFinder, GluedParticleRandom) {
  constexpr std::uint64_t base = 0x5eed0004;
  Tally tally;
  for (int i = 0; i < cases; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const double R = rng.uniform(8.5, 11.5), theta0 = rng.uniform(0, 2 * pi),
                 W = rng.uniform(-20, 20);
    const Vec3 c0(R * std::cos(theta0), 10.0, R * std::sin(theta0));
    const double sigma = rng.uniform(0.9, 1.1);
    const Vec3 n = random_unit(rng);
    const bool just_hit = rng.uniform() < 0.05;
    const Vec3 r0 = c0 + (sigma + (just_hit ? 0.0 : rng.uniform(0, 3))) * n;
    Vec3 v(rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100));
    if (rng.uniform() < 0.5)
      v += rotating_surface_velocity(W, c0) - rng.uniform(0, 150) * n;  // aimed
    if (just_hit) {  // separating: the normal relative velocity points outwards
      const double vn = (v - rotating_surface_velocity(W, c0)).dot(n);
      if (vn < 0) v -= 2 * vn * n;
    }
    const double s_hi = rng.uniform(0, 0.05), tol = random_tolerance(rng);
    const GluedSphereGap gap(r0, v, c0, W, sigma);
    const auto ref = gap.reference_earliest_root(just_hit ? 1e-9L : 0.0L, s_hi);
    if (just_hit && !(gap.reference_gap_squared(1e-9L) > 0)) continue;
    auto gap_ref = [&](long double s) { return gap.reference_gap(s); };
    ASSERT_TRUE(check_case(gap, gap_ref, s_hi, tol, ref.root, ref.ambiguous, tally))
        << describe_glued(seed, r0, v, c0, W, sigma, s_hi, tol);
  }
  tally.print("glued particle, random");
}

TEST(RootFinder, GluedParticleNearTangent) {
  constexpr std::uint64_t base = 0x5eed0005;
  Tally tally;
  for (int i = 0; i < cases; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const double R = rng.uniform(8.5, 11.5), theta = rng.uniform(0, 2 * pi),
                 W = rng.uniform(-20, 20);
    const double sigma = rng.uniform(0.9, 1.1), dip = random_dip(rng), tol = random_tolerance(rng);
    const double s_min = rng.uniform(0.002, 0.02), s_hi = s_min + rng.uniform(0, 0.02);
    // At s_min the free sphere sits at sigma + dip from the glued one, moving tangentially
    // relative to it (n . dv = 0), with the distance at a minimum (f'' > 0).
    const Vec3 c_min(R * std::cos(theta), 10.0, R * std::sin(theta));
    const Vec3 n = random_unit(rng);
    Vec3 dv(rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100));
    dv -= dv.dot(n) * n;
    const double curvature =
        dv.squaredNorm() / (sigma + dip) + W * W * n.dot(Vec3(c_min.x(), 0, c_min.z()));
    if (!(curvature > 0.0)) continue;
    const Vec3 v = dv + rotating_surface_velocity(W, c_min);
    const Vec3 r0 = c_min + (sigma + dip) * n - v * s_min;
    const Vec3 c0 = rotate_about_y(c_min, -W * s_min);
    const GluedSphereGap gap(r0, v, c0, W, sigma);
    if (!(gap.reference_gap_squared(0.0L) > 1e-9)) continue;  // starts apart
    const auto ref = gap.reference_earliest_root(0.0L, s_hi);
    auto gap_ref = [&](long double s) { return gap.reference_gap(s); };
    ASSERT_TRUE(check_case(gap, gap_ref, s_hi, tol, ref.root, ref.ambiguous, tally))
        << describe_glued(seed, r0, v, c0, W, sigma, s_hi, tol) << ", dip " << dip << " at s "
        << s_min;
  }
  tally.print("glued particle, near-tangent");
}

TEST(RootFinder, GluedParticleAtRestExactRoot) {
  // omega = 0: the glued sphere is a fixed sphere and the contact time is the quadratic root.
  constexpr std::uint64_t base = 0x5eed0006;
  Tally tally;
  for (int i = 0; i < cases / 10; ++i) {
    const std::uint64_t seed = base + i;
    Rng rng(seed);
    const Vec3 c0(rng.uniform(8.5, 11.5), 10.0, rng.uniform(-3, 3));
    const double sigma = rng.uniform(0.9, 1.1);
    const Vec3 r0 = c0 + (sigma + rng.uniform(0, 3)) * random_unit(rng);
    const Vec3 v(rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100));
    const double s_hi = rng.uniform(0, 0.05), tol = random_tolerance(rng);
    const GluedSphereGap gap(r0, v, c0, 0.0, sigma);
    // Closed form in long double: |dr + v s|^2 = sigma^2, smaller root.
    const long double dx = static_cast<long double>(r0.x()) - c0.x(),
                      dy = static_cast<long double>(r0.y()) - c0.y(),
                      dz = static_cast<long double>(r0.z()) - c0.z();
    const long double b = dx * v.x() + dy * v.y() + dz * v.z();
    const long double c = dx * dx + dy * dy + dz * dz - static_cast<long double>(sigma) * sigma;
    const long double vv = static_cast<long double>(v.x()) * v.x() +
                           static_cast<long double>(v.y()) * v.y() +
                           static_cast<long double>(v.z()) * v.z();
    std::optional<long double> ref;
    if (b < 0 && b * b - vv * c >= 0) {
      const long double root = c / (-b + std::sqrt(b * b - vv * c));
      if (root <= s_hi) ref = root;
    }
    // The engine's own closed form agrees.
    const double flight = flight::pair_contact(r0 - c0, v, sigma);
    if (ref) {
      EXPECT_NEAR(flight, static_cast<double>(*ref), 1e-12);
    }
    auto gap_ref = [&](long double s) { return gap.reference_gap(s); };
    ASSERT_TRUE(check_case(gap, gap_ref, s_hi, tol, ref, false, tally))
        << describe_glued(seed, r0, v, c0, 0.0, sigma, s_hi, tol);
  }
  tally.print("glued particle at rest, exact");
}

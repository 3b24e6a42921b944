// Exact sphere volumes in slabs, cylindrical shells and their intersections (sphere_volume.hpp):
// closed-form cases, an independent long-double reference (tanh-sinh quadrature of the classic
// acos lens formula, integrated in y instead of in the angle), Monte-Carlo checks of the
// geometry conventions, and the sum over bins that cover a sphere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "core/rng.hpp"
#include "physics/profile_grid.hpp"
#include "physics/sphere_volume.hpp"

using namespace shearcell;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::uint64_t seed = 20240611;

double ball(double a) { return 4.0 / 3.0 * pi * a * a * a; }
double cap(double a, double h) { return pi * h * h * (3.0 * a - h) / 3.0; }

// --- Independent reference ------------------------------------------------------------------

long double lens_ld(long double s, long double R, long double d) {
  if (s <= 0 || R <= 0 || d >= s + R) return 0;
  if (d <= std::fabs(R - s)) {
    const long double m = std::min(s, R);
    return std::numbers::pi_v<long double> * m * m;
  }
  // Half-angles at the two centres from the law of cosines, in the half-angle form
  // alpha = 2 atan(sqrt((1 - cos) / (1 + cos))) with 1 -+ cos factored (acos loses digits near 1).
  auto half_angle = [&](long double r1, long double r2) {
    const long double one_minus = (r2 - d + r1) * (r2 + d - r1);  // (1 - cos) 2 d r1
    const long double one_plus = (d + r1 - r2) * (d + r1 + r2);   // (1 + cos) 2 d r1
    return 2 *
           std::atan2(std::sqrt(std::max(one_minus, 0.0L)), std::sqrt(std::max(one_plus, 0.0L)));
  };
  const long double p = (-d + s + R) * (d + s - R) * (d - s + R) * (d + s + R);
  return s * s * half_angle(s, R) + R * R * half_angle(R, s) - 0.5L * std::sqrt(std::max(p, 0.0L));
}

// Tanh-sinh quadrature of g on [lo, hi] (handles the endpoint singularities of the integrand):
// nodes x_k = tanh(pi/2 sinh(k h)), weights h pi/2 cosh(k h) / cosh^2(pi/2 sinh(k h)).
struct TanhSinh {
  static constexpr long double h = 1.0L / 64;  // converged: 1/32 and 1/128 give the same errors
  std::vector<long double> x, w;
  TanhSinh() {
    const long double pi2 = std::numbers::pi_v<long double> / 2;
    for (long double t = -3.5L; t <= 3.5L; t += h) {
      const long double z = pi2 * std::sinh(t);
      const long double xk = std::tanh(z);
      if (std::fabs(xk) >= 1) continue;
      x.push_back(xk);
      w.push_back(h * pi2 * std::cosh(t) / (std::cosh(z) * std::cosh(z)));
    }
  }
};

template <class G>
long double tanh_sinh(const G& g, long double lo, long double hi) {
  static const TanhSinh rule;
  const long double half = 0.5L * (hi - lo), mid = 0.5L * (hi + lo);
  long double sum = 0;
  for (std::size_t k = 0; k < rule.x.size(); ++k) sum += rule.w[k] * g(mid + half * rule.x[k]);
  return sum * half;
}

// Volume of the sphere inside rho <= R and u0 <= y - cy <= u1, integrated in u with the
// interval split at the poles and at every kink of the lens area.
long double reference_cylinder(long double a, long double d, long double R, long double u0,
                               long double u1) {
  u0 = std::clamp(u0, -a, a);
  u1 = std::clamp(u1, -a, a);
  if (!(u1 > u0)) return 0;
  std::vector<long double> cuts{u0, u1};
  if (u0 < 0 && u1 > 0) cuts.push_back(0);  // tangency just beyond the equator (near the axis)
  for (long double k : {std::fabs(R - d), R + d}) {
    if (k >= a) continue;
    const long double uk = std::sqrt(a * a - k * k);
    for (long double u : {-uk, uk})
      if (u > u0 && u < u1) cuts.push_back(u);
  }
  std::sort(cuts.begin(), cuts.end());
  long double v = 0;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
    v += tanh_sinh(
        [&](long double u) { return lens_ld(std::sqrt(std::max(a * a - u * u, 0.0L)), R, d); },
        cuts[i], cuts[i + 1]);
  return v;
}

long double reference_shell_slab(const Vec3& c, double a, double r0, double r1, double y0,
                                 double y1) {
  const long double d =
      std::hypot(static_cast<long double>(c.x()), static_cast<long double>(c.z()));
  const long double u0 = static_cast<long double>(y0) - c.y(),
                    u1 = static_cast<long double>(y1) - c.y();
  auto cyl = [&](long double R) {
    if (R == inf) R = 1e30L;
    return reference_cylinder(a, d, R, u0, u1);
  };
  return cyl(r1) - cyl(r0);
}

// Uniform point in the ball.
Vec3 point_in_ball(Rng& rng, const Vec3& c, double a) {
  for (;;) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (p.squaredNorm() <= 1.0) return c + a * p;
  }
}

}  // namespace

// --- Closed-form cases -----------------------------------------------------------------------

TEST(SphereVolume, SlabAnalyticCases) {
  const Vec3 c(3.0, 2.0, -1.0);
  const double a = 0.55;
  EXPECT_NEAR(sphere_slab_volume(c, a, -inf, inf), ball(a), 1e-15 * ball(a));
  EXPECT_NEAR(sphere_slab_volume(c, a, 1.0, 3.0), ball(a), 1e-15 * ball(a));      // fully inside
  EXPECT_EQ(sphere_slab_volume(c, a, 3.0, 4.0), 0.0);                             // fully outside
  EXPECT_NEAR(sphere_slab_volume(c, a, 2.0, 9.0), ball(a) / 2, 1e-15 * ball(a));  // hemisphere
  EXPECT_NEAR(sphere_slab_volume(c, a, -9.0, 2.0), ball(a) / 2, 1e-15 * ball(a));
  for (double h : {1e-9, 1e-4, 0.1, 0.3, 0.55, 0.8, 1.1}) {
    SCOPED_TRACE(h);
    // Caps keep their relative accuracy even when tiny (no cancellation in the formula): compare
    // with the cap of the height actually represented by the plane's position.
    const double y_top = c.y() + a - h, y_bottom = c.y() - a + h;
    const double h_top = static_cast<double>(a - (static_cast<long double>(y_top) - c.y()));
    const double h_bottom = static_cast<double>(a + (static_cast<long double>(y_bottom) - c.y()));
    EXPECT_NEAR(sphere_slab_volume(c, a, y_top, inf), cap(a, h_top), 1e-14 * cap(a, h_top));
    EXPECT_NEAR(sphere_slab_volume(c, a, -inf, y_bottom), cap(a, h_bottom),
                1e-14 * cap(a, h_bottom));
  }
  // A thin slab through the middle: pi a^2 t - pi t^3 / 12.
  const double y0 = c.y() - 0.5e-6, y1 = c.y() + 0.5e-6;
  const double t = static_cast<double>(static_cast<long double>(y1) - y0);
  EXPECT_NEAR(sphere_slab_volume(c, a, y0, y1), pi * a * a * t - pi * t * t * t / 12,
              1e-14 * pi * a * a * t);
}

TEST(SphereVolume, DiskOverlapAreaKnownValues) {
  EXPECT_NEAR(disk_overlap_area(1.0, 1.0, 1.0), 2 * pi / 3 - std::sqrt(3.0) / 2, 1e-15);
  EXPECT_NEAR(disk_overlap_area(2.0, 1.0, 0.5), pi, 1e-15);         // R-disk inside
  EXPECT_NEAR(disk_overlap_area(0.5, 2.0, 1.0), pi * 0.25, 1e-15);  // s-disk inside
  EXPECT_EQ(disk_overlap_area(0.5, 1.0, 1.5), 0.0);                 // external tangency
  EXPECT_NEAR(disk_overlap_area(1.0, 1.0, 0.0), pi, 1e-15);
  // Symmetric in (s, R).
  EXPECT_NEAR(disk_overlap_area(0.7, 1.3, 1.1), disk_overlap_area(1.3, 0.7, 1.1), 1e-15);
  // Against the classic acos formula in long double on random lenses, thin ones included.
  Rng rng(seed);
  for (int i = 0; i < 20000; ++i) {
    const double s = rng.uniform(0.01, 1.0), R = rng.uniform(0.5, 15.0);
    const double lo = std::abs(R - s), hi = R + s;
    const double d =
        i % 4 == 0 ? lo + (hi - lo) * std::pow(rng.uniform(), 6.0) : lo + (hi - lo) * rng.uniform();
    const double ref = static_cast<double>(lens_ld(s, R, d));
    ASSERT_NEAR(disk_overlap_area(s, R, d), ref, 1e-14 * pi * s * s + 1e-12 * ref)
        << "seed " << seed << " case " << i << " s=" << s << " R=" << R << " d=" << d;
  }
}

TEST(SphereVolume, CylinderAboutTheSphereAxisIsAnalytic) {
  // Sphere centred on the axis: cross-sections are concentric with rho <= R, area pi min(s, R)^2.
  for (double a : {0.45, 0.5, 0.55}) {
    for (double R : {0.01, 0.2, 0.44, 0.5, 0.549}) {
      if (R >= a) continue;
      SCOPED_TRACE(testing::Message() << "a=" << a << " R=" << R);
      const double w = std::sqrt(a * a - R * R);
      const double exact =
          2 * pi * R * R * w + 2 * pi * (a * a * (a - w) - (a * a * a - w * w * w) / 3);
      const Vec3 c(0.0, 5.0, 0.0);
      EXPECT_NEAR(sphere_cylinder_volume(c, a, R), exact, 1e-14 * ball(a));
      EXPECT_NEAR(sphere_shell_volume(c, a, R, inf), ball(a) - exact, 1e-14 * ball(a));
      // Restricted to the upper half.
      EXPECT_NEAR(sphere_cylinder_volume(c, a, R, 5.0, inf), exact / 2, 1e-14 * ball(a));
    }
  }
}

TEST(SphereVolume, SphereInsideOrOutsideShell) {
  const double a = 0.5;
  const Vec3 c(7.0, 1.0, 7.0);  // rho = 9.899
  const double rho = std::hypot(7.0, 7.0);
  EXPECT_NEAR(sphere_shell_volume(c, a, 8.0, 12.0), ball(a), 1e-15 * ball(a));
  EXPECT_NEAR(sphere_shell_volume(c, a, rho - a, rho + a), ball(a), 1e-15 * ball(a));
  EXPECT_EQ(sphere_shell_volume(c, a, 0.0, rho - a), 0.0);
  EXPECT_EQ(sphere_shell_volume(c, a, rho + a, 20.0), 0.0);
  EXPECT_NEAR(sphere_shell_slab_volume(c, a, 8.0, 12.0, 1.0, 3.0), ball(a) / 2, 1e-15 * ball(a));
  // Exactly tangent from inside and outside: the full sphere and nothing.
  EXPECT_NEAR(sphere_cylinder_volume(c, a, rho + a), ball(a), 1e-15 * ball(a));
  EXPECT_NEAR(sphere_cylinder_volume(c, a, rho - a), 0.0, 1e-15 * ball(a));
}

// --- Against the independent reference ------------------------------------------------------

TEST(SphereVolume, MatchesIndependentReference) {
  Rng rng(seed + 1);
  double worst_abs = 0, worst_rel = 0;
  int worst_case = -1;
  for (int i = 0; i < 3000; ++i) {
    const double a = rng.uniform(0.45, 0.55);
    double d;
    double R = rng.uniform(0.3, 15.0);
    switch (i % 6) {
      case 0:
        d = R + rng.uniform(-a, a);
        break;  // generic cut
      case 1:
        d = R + (rng.uniform() < 0.5 ? -1 : 1) * a * (1 - std::pow(rng.uniform(), 8));
        break;  // barely cut
      case 2:
        d = R + 1e-9 * rng.uniform(-1, 1);
        break;  // centre on the cylinder
      case 3:
        d = rng.uniform(0.0, 0.6);
        R = rng.uniform(0.0, a + 0.6);
        break;  // near the axis
      case 4:
        d = std::abs(R - a) + 1e-10 * rng.uniform(-1, 1);
        break;  // kink at the equator
      default:
        d = rng.uniform(0.0, 15.0);
        break;
    }
    d = std::max(d, 0.0);
    const double phi = rng.uniform(0, 2 * pi);
    const Vec3 c(d * std::cos(phi), rng.uniform(-3, 3), d * std::sin(phi));
    double y0 = -inf, y1 = inf;
    if (i % 3 != 0) {
      y0 = c.y() + rng.uniform(-1.2 * a, 0.8 * a);
      y1 = rng.uniform() < 0.3 ? inf : y0 + rng.uniform(0.0, 1.5 * a);
    }
    const double r0 = rng.uniform() < 0.5 ? 0.0 : R - rng.uniform(0.0, 1.2 * a);
    const double v = sphere_shell_slab_volume(c, a, std::max(r0, 0.0), R, y0, y1);
    const double ref =
        static_cast<double>(reference_shell_slab(c, a, std::max(r0, 0.0), R, y0, y1));
    const double err = std::abs(v - ref);
    if (err / ball(a) > worst_abs) {
      worst_abs = err / ball(a);
      worst_case = i;
    }
    if (ref > 1e-3 * ball(a)) worst_rel = std::max(worst_rel, err / ref);
    ASSERT_LE(err, 1e-13 * ball(a) + 1e-12 * ref)
        << "seed " << seed + 1 << " case " << i << " a=" << a << " c=(" << c.x() << "," << c.y()
        << "," << c.z() << ") r0=" << r0 << " R=" << R << " y0=" << y0 << " y1=" << y1 << " v=" << v
        << " ref=" << ref;
  }
  std::printf(
      "worst error / sphere volume %.2e (case %d), worst relative error of volumes "
      "> 1e-3 of the sphere %.2e\n",
      worst_abs, worst_case, worst_rel);
}

// --- Monte Carlo ----------------------------------------------------------------------------

TEST(SphereVolume, MonteCarloPlanesAndCylinders) {
  // N points uniform in the ball; the volume estimate V_ball * k/N has standard deviation
  // V_ball sqrt(p (1 - p) / N); we require agreement within 5 of them (fixed seed).
  Rng rng(seed + 2);
  const int N = 200000;
  for (int config = 0; config < 24; ++config) {
    const double a = rng.uniform(0.45, 0.55);
    const double R = rng.uniform(4.0, 12.0);
    const double d = R + rng.uniform(-0.8 * a, 0.8 * a);
    const double phi = rng.uniform(0, 2 * pi);
    const Vec3 c(d * std::cos(phi), rng.uniform(0, 5), d * std::sin(phi));
    const double y0 = c.y() + rng.uniform(-0.9 * a, 0.3 * a);
    const double y1 = y0 + rng.uniform(0.1 * a, 1.2 * a);
    const double r0 = R - rng.uniform(0.1 * a, 0.9 * a);
    struct Region {
      const char* name;
      double exact;
      bool (*inside)(const Vec3&, double, double, double, double);
    };
    const Region regions[] = {
        {"one plane", sphere_slab_volume(c, a, y0, inf),
         [](const Vec3& p, double y0, double, double, double) { return p.y() >= y0; }},
        {"two planes", sphere_slab_volume(c, a, y0, y1),
         [](const Vec3& p, double y0, double y1, double, double) {
           return p.y() >= y0 && p.y() <= y1;
         }},
        {"cylinder", sphere_cylinder_volume(c, a, R),
         [](const Vec3& p, double, double, double, double R) {
           return std::hypot(p.x(), p.z()) <= R;
         }},
        {"shell", sphere_shell_volume(c, a, r0, R),
         [](const Vec3& p, double, double, double r0, double R) {
           const double rho = std::hypot(p.x(), p.z());
           return rho >= r0 && rho <= R;
         }},
        {"shell and slab", sphere_shell_slab_volume(c, a, r0, R, y0, y1),
         [](const Vec3& p, double y0, double y1, double r0, double R) {
           const double rho = std::hypot(p.x(), p.z());
           return rho >= r0 && rho <= R && p.y() >= y0 && p.y() <= y1;
         }},
    };
    std::vector<Vec3> points(N);
    for (auto& p : points) p = point_in_ball(rng, c, a);
    for (const Region& region : regions) {
      int k = 0;
      for (const Vec3& p : points) k += region.inside(p, y0, y1, r0, R);
      const double p = static_cast<double>(k) / N;
      const double sd = ball(a) * std::sqrt(std::max(p * (1 - p), 1.0 / N) / N);
      EXPECT_NEAR(region.exact, ball(a) * p, 5 * sd)
          << region.name << ", config " << config << ", seed " << seed + 2;
    }
  }
}

// --- Bins -----------------------------------------------------------------------------------

TEST(SphereVolume, BinsCoveringTheSphereSumToItsVolume) {
  Rng rng(seed + 3);
  std::vector<BinVolume> bins;
  for (int i = 0; i < 5000; ++i) {
    const double a = rng.uniform(0.45, 0.55);
    const double hy = rng.uniform(0.2, 2.0), hr = rng.uniform(0.2, 2.0);
    std::vector<double> y_edges, r_edges;
    for (double y = -0.3 * rng.uniform();; y += hy) {
      y_edges.push_back(y);
      if (y >= 10.0) break;
    }
    for (double r = 0.0;; r += hr) {
      r_edges.push_back(r);
      if (r >= 14.0) break;
    }
    const double rho = rng.uniform(a, 12.5), phi = rng.uniform(0, 2 * pi);
    const Vec3 c(rho * std::cos(phi), rng.uniform(a, 8.5), rho * std::sin(phi));
    sphere_bin_volumes(c, a, y_edges, r_edges, bins);
    double sum = 0;
    for (const BinVolume& b : bins) {
      sum += b.volume;
      ASSERT_GT(b.volume, 0.0);
      // Each bin agrees with the single-bin function.
      const double single = sphere_shell_slab_volume(c, a, r_edges[b.ir], r_edges[b.ir + 1],
                                                     y_edges[b.iy], y_edges[b.iy + 1]);
      ASSERT_NEAR(b.volume, single, 1e-15 * ball(a))
          << "case " << i << " bin " << b.iy << "," << b.ir;
    }
    ASSERT_NEAR(sum, ball(a), 1e-12 * ball(a)) << "seed " << seed + 3 << " case " << i;
    // Only bins the sphere reaches are reported.
    for (const BinVolume& b : bins) {
      ASSERT_LT(y_edges[b.iy], c.y() + a);
      ASSERT_GT(y_edges[b.iy + 1], c.y() - a);
      ASSERT_LT(r_edges[b.ir], rho + a);
      ASSERT_GT(r_edges[b.ir + 1], rho - a);
    }
  }
  // Slab bins alone, and a grid that covers only part of the sphere.
  const Vec3 c(9.0, 1.0, 0.0);
  const std::vector<double> y_edges{0.0, 0.8, 1.1, 1.3, 2.0};
  sphere_slab_bin_volumes(c, 0.5, y_edges, bins);
  double sum = 0;
  for (const BinVolume& b : bins) sum += b.volume;
  EXPECT_NEAR(sum, ball(0.5), 1e-15);
  EXPECT_EQ(bins.size(), 4u);
  const std::vector<double> r_edges{8.0, 9.0};  // the inner half only
  sphere_bin_volumes(c, 0.5, y_edges, r_edges, bins);
  sum = 0;
  for (const BinVolume& b : bins) sum += b.volume;
  EXPECT_NEAR(sum, sphere_cylinder_volume(c, 0.5, 9.0), 1e-15);
}

// The online profiles' slab bins (BinEdges, caps for the bins that hold the sphere's bottom or
// top) against the offline ones (slab differences everywhere), including spheres that stick out
// of the grid at either end and spheres inside one bin (the ball, bit for bit).
TEST(SphereVolume, OnlineSlabBinsMatchTheOfflineOnes) {
  Rng rng(seed + 7);
  std::vector<BinVolume> fast, exact;
  for (int i = 0; i < 20000; ++i) {
    const double a = rng.uniform(0.45, 0.55), h = rng.uniform(0.3, 3.0);
    std::vector<double> e;
    for (int k = 0; k <= 6; ++k) e.push_back(h * k);
    const BinEdges edges(e);
    const double y = rng.uniform(-1.0, e.back() + 1.0);
    sphere_slab_bin_volumes(y, a, edges, fast);
    sphere_slab_bin_volumes(Vec3(3.0, y, 1.0), a, e, exact);
    ASSERT_EQ(fast.size(), exact.size()) << "case " << i;
    for (std::size_t k = 0; k < fast.size(); ++k) {
      ASSERT_EQ(fast[k].iy, exact[k].iy) << "case " << i;
      ASSERT_NEAR(fast[k].volume, exact[k].volume, 2e-15 * ball(a)) << "case " << i << " y " << y << " bin " << k;
      ASSERT_NEAR(fast[k].volume, cap(a, std::min(e[fast[k].iy + 1], y + a) - (y - a)) -
                                      cap(a, std::max(e[fast[k].iy], y - a) - (y - a)),
                  1e-13 * ball(a));
    }
    if (y - a >= e.front() && y + a <= e.back()) {
      double sum = 0.0;
      for (const BinVolume& b : fast) sum += b.volume;
      ASSERT_NEAR(sum, ball(a), 4e-15 * ball(a)) << "case " << i;
    }
    if (fast.size() == 1 && exact.size() == 1 && y - a >= e[fast[0].iy] && y + a <= e[fast[0].iy + 1]) {
      ASSERT_EQ(fast[0].volume, exact[0].volume);
    }
  }
}

// --- ShellVolumes: the profiles' fast radial shells ------------------------------------------

// Against the independent long-double reference, for the Couette cell's shells (edges 8..12),
// spheres cut by an edge anywhere, barely, or centred on it: radii within +-10 % (tables of degree
// 5 in the radius, whose T_j(alpha) each sphere keeps) and within +-50 % (tables of a higher
// degree, whose T_j are computed per cut).
namespace {
void check_shell_tables(double a_min, double a_max) {
  const std::vector<double> edges{8.0, 9.0, 10.0, 11.0, 12.0};
  const ShellVolumes shells(edges, a_min, a_max);
  Rng rng(seed + 4);
  std::vector<BinVolume> bins;
  double worst = 0;
  for (int i = 0; i < 600; ++i) {
    const double a = rng.uniform(a_min, a_max);
    const double R = edges[1 + i % 3];
    double d = R + rng.uniform(-a, a);
    if (i % 5 == 1) d = R + (rng.uniform() < 0.5 ? -1 : 1) * a * (1 - std::pow(rng.uniform(), 8));
    if (i % 5 == 2) d = R + 1e-9 * rng.uniform(-1, 1);
    const double phi = rng.uniform(0, 2 * pi);
    const Vec3 c(d * std::cos(phi), rng.uniform(0, 5), d * std::sin(phi));
    shells.volumes(c, a, bins);
    for (const BinVolume& b : bins) {
      const double ref = static_cast<double>(reference_shell_slab(c, a, edges[b.ir], edges[b.ir + 1], -inf, inf));
      worst = std::max(worst, std::abs(b.volume - ref) / ball(a));
      ASSERT_LE(std::abs(b.volume - ref), 1e-13 * ball(a))
          << "case " << i << " a=" << a << " d=" << d << " shell " << b.ir;
      ASSERT_EQ(b.iy, 0);
    }
  }
  // The cuts went through the tables (every edge cuts some sphere), not the quadrature.
  EXPECT_EQ(shells.tables_in_use(), 5);
  int degree = 0;
  for (std::size_t e = 1; e + 1 < edges.size(); ++e) degree = std::max(degree, shells.table_alpha_degree(e));
  if (a_max - a_min > 0.2) EXPECT_GT(degree, ShellVolumes::kSphereAlphaDegree);
  else EXPECT_LE(degree, ShellVolumes::kSphereAlphaDegree);
  std::printf("radii %.2f..%.2f: worst error of the shell tables / sphere volume %.2e\n", a_min, a_max, worst);
}
}  // namespace

TEST(SphereVolume, ShellTablesMatchIndependentReference) {
  check_shell_tables(0.45, 0.55);
  check_shell_tables(0.25, 0.75);
}

// Equal to sphere_bin_volumes over all y within the tolerance; bit for bit where no edge cuts
// the sphere, where the radius lies outside the tables' range, and where no table passes its
// check (edges about the size of the spheres, near the axis).
TEST(SphereVolume, ShellVolumesAgreeWithBinVolumes) {
  const std::vector<double> all_y{-inf, inf};
  Rng rng(seed + 5);
  std::vector<BinVolume> fast, exact;
  for (const std::vector<double>& edges :
       {std::vector<double>{8.0, 9.0, 10.0, 11.0, 12.0}, std::vector<double>{0.0, 0.3, 0.8, 1.2, 2.0, 7.0},
        std::vector<double>{5.0, 5.4, 6.1, 15.0}}) {
    const ShellVolumes shells(edges, 0.45, 0.5);
    for (int i = 0; i < 400; ++i) {
      const double a = i % 7 == 0 ? rng.uniform(0.51, 0.55) : rng.uniform(0.45, 0.5);
      const double d = rng.uniform(std::max(0.0, edges.front() - 0.6), edges.back() + 0.6);
      const double phi = rng.uniform(0, 2 * pi);
      const Vec3 c(d * std::cos(phi), rng.uniform(-2, 2), d * std::sin(phi));
      shells.volumes(c, a, fast);
      sphere_bin_volumes(c, a, all_y, edges, exact);
      ASSERT_EQ(fast.size(), exact.size()) << "case " << i;
      bool cut = false;
      for (double e : edges) cut = cut || (e > 0.0 && e > d - a && e < d + a);
      for (std::size_t k = 0; k < fast.size(); ++k) {
        ASSERT_EQ(fast[k].ir, exact[k].ir);
        if (!cut || a > 0.5)
          ASSERT_EQ(fast[k].volume, exact[k].volume) << "case " << i << " d=" << d << " a=" << a;
        else
          ASSERT_NEAR(fast[k].volume, exact[k].volume, ShellVolumes::kTolerance * 2 * ball(a)) << "case " << i;
      }
    }
  }
  // Edges 0.3 and 0.8 (and 1.2) are too close to the axis for a table of degree 40: checked and
  // refused (the quadrature serves them, bit for bit above).
  const ShellVolumes near_axis({0.0, 0.3, 0.8}, 0.45, 0.5);
  std::vector<BinVolume> bins;
  near_axis.volumes(Vec3(0.2, 0.0, 0.1), 0.47, bins);
  EXPECT_EQ(near_axis.tables_in_use(), 0);
}

TEST(SphereVolume, EdgeSearchesAreUpperAndLowerBound) {
  Rng rng(seed + 6);
  for (const std::vector<double>& e :
       {std::vector<double>{0.0, 1.0, 2.0, 3.0}, std::vector<double>{8.0, 8.1, 9.5, 9.6, 12.0},
        std::vector<double>{0.0, inf}, std::vector<double>{-inf, inf}, std::vector<double>{2.0}}) {
    std::vector<double> probes{-inf, inf, std::nextafter(e.front(), -inf), std::nextafter(e.back(), inf)};
    for (double x : e) probes.insert(probes.end(), {x, std::nextafter(x, -inf), std::nextafter(x, inf)});
    for (int i = 0; i < 200; ++i) probes.push_back(rng.uniform(-2.0, 14.0));
    probes.push_back(std::nan(""));
    const BinEdges bins(e);
    for (double v : probes) {
      const int upper = static_cast<int>(std::upper_bound(e.begin(), e.end(), v) - e.begin());
      const int lower = static_cast<int>(std::lower_bound(e.begin(), e.end(), v) - e.begin());
      ASSERT_EQ(last_at_or_below(e, v), upper - 1) << "v=" << v;
      ASSERT_EQ(bins.last_at_or_below(v), upper - 1) << "v=" << v;
      ASSERT_EQ(bins.first_at_or_above(v), lower) << "v=" << v;
    }
  }
  EXPECT_EQ(BinEdges({}).last_at_or_below(1.0), -1);
  EXPECT_EQ(BinEdges({}).first_at_or_above(1.0), 0);
  // The profiles' grid, whose guess is exact but for rounding: every edge and its neighbours.
  std::vector<double> grid(11);
  for (int k = 0; k <= 10; ++k) grid[k] = 10.37 * k / 10;
  const BinEdges bins(grid);
  for (double x : grid)
    for (double v : {std::nextafter(x, -inf), x, std::nextafter(x, inf)}) {
      const auto upper = std::upper_bound(grid.begin(), grid.end(), v) - grid.begin();
      const auto lower = std::lower_bound(grid.begin(), grid.end(), v) - grid.begin();
      ASSERT_EQ(bins.last_at_or_below(v), static_cast<int>(upper) - 1);
      ASSERT_EQ(bins.first_at_or_above(v), static_cast<int>(lower));
    }
}

// The profiles' grid (online and re-binned alike) against the exact volumes of
// sphere_bin_volumes, sphere by sphere, on the default cell's bins and on finer ones, with
// spheres reaching past the grid's ends; the centres' bins as std::upper_bound - 1.
TEST(SphereVolume, ProfileGridMatchesTheExactBinVolumes) {
  Rng rng(seed + 8);
  const std::vector<double> all_y{-inf, inf};
  for (const int bins : {4, 10, 33}) {
    std::vector<double> y_edges, r_edges, radii;
    for (int k = 0; k <= bins; ++k) {
      y_edges.push_back(10.4 * k / bins);
      r_edges.push_back(8.0 + 4.0 * k / (bins / 2 + 1));
    }
    for (int i = 0; i < 300; ++i) radii.push_back(rng.uniform(0.45, 0.55));
    const ProfileGrid grid(y_edges, r_edges, radii);
    std::vector<BinVolume> y, r, exact;
    for (std::size_t i = 0; i < radii.size(); ++i) {
      const double a = radii[i], rho = rng.uniform(7.5, r_edges.back() + 0.5), phi = rng.uniform(0, 2 * pi);
      const Vec3 c(rho * std::cos(phi), rng.uniform(-0.5, 10.9), rho * std::sin(phi));
      grid.volumes(i, c, axis_distance(c), y, r);
      sphere_slab_bin_volumes(c, a, y_edges, exact);
      ASSERT_EQ(y.size(), exact.size());
      for (std::size_t k = 0; k < y.size(); ++k) {
        ASSERT_EQ(y[k].iy, exact[k].iy);
        ASSERT_NEAR(y[k].volume, exact[k].volume, 2e-15 * ball(a));
      }
      sphere_bin_volumes(c, a, all_y, r_edges, exact);
      ASSERT_EQ(r.size(), exact.size()) << "bins " << bins << " sphere " << i;
      for (std::size_t k = 0; k < r.size(); ++k) {
        ASSERT_EQ(r[k].ir, exact[k].ir);
        ASSERT_NEAR(r[k].volume, exact[k].volume, 2 * ShellVolumes::kTolerance * ball(a)) << "bins " << bins;
      }
      ASSERT_EQ(grid.y_bin(c.y()), std::upper_bound(y_edges.begin(), y_edges.end(), c.y()) - y_edges.begin() - 1);
      ASSERT_EQ(grid.r_bin(axis_distance(c)),
                std::upper_bound(r_edges.begin(), r_edges.end(), axis_distance(c)) - r_edges.begin() - 1);
    }
  }
}

// The profiles' two-bin shortcut (slab_two_bins, ShellVolumes::two_shells) against the lists it
// stands in for: where it answers, bit for bit the lists' volumes in the same bins (a bin missing
// from a list has volume 0 in the shortcut) and the centre's bin as the edge search gives it;
// where it declines, the list has more than two bins or the sphere reaches beyond the edges.
// Spheres are placed at random, with their extent exactly on an edge and with their centre on one.
TEST(SphereVolume, TwoBinShortcutGivesTheListsNumbers) {
  Rng rng(seed + 9);
  int answered = 0, declined = 0, on_edge = 0;
  for (const int bins : {4, 10, 40}) {
    std::vector<double> y_edges, r_edges;
    for (int k = 0; k <= bins; ++k) {
      y_edges.push_back(10.4 * k / bins);
      r_edges.push_back(8.0 + 4.0 * k / bins);
    }
    const BinEdges ye(y_edges);
    const ShellVolumes shells(r_edges, 0.45, 0.55);
    std::vector<BinVolume> list;
    // The shortcut's entries as one sum per bin, in its order, against the list's.
    const auto check = [&](const TwoBins& two, const std::vector<BinVolume>& l, bool radial, int centre) {
      ASSERT_EQ(two.centre, centre);
      ASSERT_LE(two.bin[0], two.bin[1]);
      ASSERT_LE(two.bin[1] - two.bin[0], 1);
      std::vector<double> sum_two(static_cast<std::size_t>(bins), 0.0), sum_list(static_cast<std::size_t>(bins), 0.0);
      for (int j = 0; j < 2; ++j) sum_two[static_cast<std::size_t>(two.bin[j])] += two.volume[j];
      for (const BinVolume& b : l) sum_list[static_cast<std::size_t>(radial ? b.ir : b.iy)] += b.volume;
      for (int k = 0; k < bins; ++k)
        ASSERT_EQ(sum_two[k], sum_list[k]) << (radial ? "shell " : "slab ") << k << " of " << bins << ", bins "
                                           << two.bin[0] << " " << two.bin[1];
      ASSERT_GE(two.volume[0], 0.0);
      ASSERT_GE(two.volume[1], 0.0);
    };
    for (int i = 0; i < 4000; ++i) {
      const double a = rng.uniform(0.45, 0.55);
      double y = rng.uniform(-0.6, 11.0), d = rng.uniform(7.4, 12.6);
      if (i % 4 == 1) {  // the sphere's top or bottom on an edge
        const double e = y_edges[static_cast<std::size_t>(rng.uniform(0, bins + 0.999))];
        y = i % 8 == 1 ? e - a : e + a;
        const double r = r_edges[static_cast<std::size_t>(rng.uniform(0, bins + 0.999))];
        d = i % 8 == 1 ? r - a : r + a;
        ++on_edge;
      } else if (i % 4 == 2) {  // the centre on an edge
        y = y_edges[static_cast<std::size_t>(rng.uniform(0, bins + 0.999))];
        d = r_edges[static_cast<std::size_t>(rng.uniform(0, bins + 0.999))];
        ++on_edge;
      }
      TwoBins two{};
      sphere_slab_bin_volumes(y, a, ye, list);
      if (slab_two_bins(y, a, ye, two)) {
        ++answered;
        check(two, list, false, ye.last_at_or_below(y));
      } else {
        ++declined;
        ASSERT_TRUE(list.size() > 2 || y - a < y_edges.front() || y + a > y_edges.back()) << y << " " << a;
      }
      const ShellVolumes::Sphere s = shells.sphere(a);
      shells.volumes_at(d, a, s, list);
      SCOPED_TRACE(testing::Message() << "y " << y << " d " << d << " a " << a);
      if (shells.two_shells(d, a, s, two)) {
        ++answered;
        check(two, list, true, BinEdges(r_edges).last_at_or_below(d));
      } else {
        ++declined;
        ASSERT_TRUE(list.size() > 2 || d - a < r_edges.front() || d + a > r_edges.back()) << d << " " << a;
      }
    }
  }
  // Both outcomes and the edge cases were exercised.
  EXPECT_GT(answered, 8000);
  EXPECT_GT(declined, 2000);
  EXPECT_GT(on_edge, 4000);
}

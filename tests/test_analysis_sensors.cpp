// Sensor layouts (docs/analysis.md, "Sensors"): counts, areas, the point -> sensor map against the plain
// bounds test, and points placed exactly on borders.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/sensor_layout.hpp"
#include "core/error.hpp"

using namespace shearcell;
using namespace shearcell::analysis;

namespace {

const CellGeometry typical{8.0, 12.0, 10.54, 10.0, 0.0};

// The number of sensors containing the point, by the reference bounds test.
int containing(const SensorLayout& l, double x, double y, double z, int* which) {
  int n = 0;
  for (int s = 0; s < l.size(); ++s)
    if (l.contains(s, x, y, z)) {
      ++n;
      *which = s;
    }
  return n;
}

void expect_fast_matches_reference(const SensorLayout& l, double x, double y, double z) {
  int which = -1;
  const int n = containing(l, x, y, z, &which);
  ASSERT_LE(n, 1) << l.spec() << " point (" << x << ", " << y << ", " << z << ") is in " << n << " sensors";
  EXPECT_EQ(l.index(x, y, z), n == 1 ? which : -1) << l.spec() << " point (" << x << ", " << y << ", " << z << ")";
}

}  // namespace

TEST(AnalysisSensors, SquareGridOfThePaperHas124Sensors) {
  // The paper: d_s = 1.09 <d>, A_s = 1.19 <d>^2, "the total of 124 sensors" for R_i = 8, R_o = 12.
  const SensorLayout l = SensorLayout::parse("square:1.09", typical, Wall::bottom);
  EXPECT_EQ(l.size(), 124);
  for (int s = 0; s < l.size(); ++s) EXPECT_DOUBLE_EQ(l.area(s), 1.09 * 1.09);
  EXPECT_NEAR(l.area(0), 1.19, 0.005);
  // Every kept square is wholly inside the annulus: all four corners within [R_i, R_o].
  for (const auto& b : l.shapes())
    for (double x : {b.a0, b.a1})
      for (double z : {b.b0, b.b1}) {
        EXPECT_LE(std::hypot(x, z), 12.0);
        EXPECT_GE(std::hypot(x, z), 8.0);
      }
}

TEST(AnalysisSensors, SectorAndRingAreasSumToTheBase) {
  for (int m : {1, 2, 7, 64, 252}) {
    const SensorLayout l = SensorLayout::sectors(m, typical, Wall::top);
    EXPECT_EQ(l.size(), m);
    EXPECT_NEAR(l.total_area(), typical.base_area(), 1e-9 * typical.base_area()) << "sector:" << m;
  }
  for (int k : {1, 3, 10}) {
    const SensorLayout l = SensorLayout::rings(k, typical, Wall::bottom);
    EXPECT_NEAR(l.total_area(), typical.base_area(), 1e-9 * typical.base_area()) << "ring:" << k;
  }
  EXPECT_DOUBLE_EQ(SensorLayout::whole_wall(typical, Wall::bottom).area(0), typical.base_area());
  // The paper's sector areas: 1.0 (m = 252) to 125.6 (m = 2).
  EXPECT_NEAR(SensorLayout::sectors(252, typical, Wall::bottom).area(0), 1.0, 0.005);
  EXPECT_NEAR(SensorLayout::sectors(2, typical, Wall::bottom).area(0), 125.66, 0.01);
  // Side walls: 2 pi R H split evenly.
  const SensorLayout side = SensorLayout::sectors(8, typical, Wall::inner);
  EXPECT_NEAR(side.total_area(), 2.0 * units::pi * 8.0 * 10.54, 1e-9);
}

TEST(AnalysisSensors, FastIndexMatchesBoundsTestOnRandomPoints) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(-13.0, 13.0), uy(-1.0, 12.0);
  for (const char* spec : {"square:1.09", "square:0.7", "sector:7", "sector:252", "ring:5", "wall"}) {
    for (Wall w : {Wall::bottom, Wall::top}) {
      const SensorLayout l = SensorLayout::parse(spec, typical, w);
      for (int i = 0; i < 4000; ++i) expect_fast_matches_reference(l, u(rng), 0.0, u(rng));
    }
  }
  for (const char* spec : {"sector:9", "ring:4", "wall"}) {
    const SensorLayout l = SensorLayout::parse(spec, typical, Wall::outer);
    for (int i = 0; i < 4000; ++i) expect_fast_matches_reference(l, u(rng), uy(rng), u(rng));
  }
}

TEST(AnalysisSensors, PointsOnSquareBordersCountOnce) {
  const double ds = 1.09;
  const SensorLayout l = SensorLayout::square(ds, typical, Wall::bottom);
  int hits = 0;
  for (int i = -12; i <= 12; ++i)
    for (int j = -12; j <= 12; ++j) {
      const double x = i * ds, z = j * ds;
      // Corners, edge midpoints and interior: the corner (i ds, j ds) belongs to square (i, j).
      for (const auto& [px, pz] : {std::pair{x, z}, std::pair{x + 0.5 * ds, z}, std::pair{x, z + 0.5 * ds}}) {
        expect_fast_matches_reference(l, px, 0.0, pz);
        const int s = l.index(px, 0.0, pz);
        if (s >= 0) {
          ++hits;
          EXPECT_DOUBLE_EQ(l.shape(s).a0, x);
          EXPECT_DOUBLE_EQ(l.shape(s).b0, z);
        }
      }
    }
  EXPECT_EQ(hits, 3 * 124);  // each sensor exactly once per kind of border point
}

TEST(AnalysisSensors, PointsOnSectorBordersCountOnce) {
  // Axes for M = 4: theta = 0, pi/2, pi, 3 pi/2 start sectors 0..3; -0.0 is theta = 0.
  const SensorLayout four = SensorLayout::sectors(4, typical, Wall::bottom);
  EXPECT_EQ(four.index(10.0, 0.0, 0.0), 0);
  EXPECT_EQ(four.index(10.0, 0.0, -0.0), 0);
  EXPECT_EQ(four.index(0.0, 0.0, 10.0), 1);
  EXPECT_EQ(four.index(-10.0, 0.0, 0.0), 2);
  EXPECT_EQ(four.index(-10.0, 0.0, -0.0), 2);
  EXPECT_EQ(four.index(0.0, 0.0, -10.0), 3);
  EXPECT_EQ(four.index(10.0, 0.0, -1e-300), 3);  // just below 2 pi: the last sector, not 0
  // Radial borders are closed: R_i and R_o belong to the annulus, beyond does not.
  EXPECT_EQ(four.index(8.0, 0.0, 0.0), 0);
  EXPECT_EQ(four.index(12.0, 0.0, 0.0), 0);
  EXPECT_EQ(four.index(std::nextafter(12.0, 13.0), 0.0, 0.0), -1);
  EXPECT_EQ(four.index(std::nextafter(8.0, 0.0), 0.0, 0.0), -1);
  // Every edge of M = 252 and M = 7: the point counts once, in the sector starting there or the
  // one before (atan2 rounds), never in none or two.
  for (int m : {7, 252}) {
    const SensorLayout l = SensorLayout::sectors(m, typical, Wall::bottom);
    for (int k = 0; k < m; ++k) {
      const double th = 2.0 * units::pi * k / m;
      const double x = 10.0 * std::cos(th), z = 10.0 * std::sin(th);
      expect_fast_matches_reference(l, x, 0.0, z);
      const int s = l.index(x, 0.0, z);
      EXPECT_TRUE(s == k || s == (k + m - 1) % m) << "sector:" << m << " edge " << k << " -> " << s;
    }
  }
}

TEST(AnalysisSensors, PointsOnRingBordersCountOnce) {
  const SensorLayout l = SensorLayout::rings(4, typical, Wall::bottom);
  EXPECT_EQ(l.index(8.0, 0.0, 0.0), 0);
  EXPECT_EQ(l.index(9.0, 0.0, 0.0), 1);
  EXPECT_EQ(l.index(10.0, 0.0, 0.0), 2);
  EXPECT_EQ(l.index(11.0, 0.0, 0.0), 3);
  EXPECT_EQ(l.index(12.0, 0.0, 0.0), 3);
  EXPECT_EQ(l.index(std::nextafter(9.0, 0.0), 0.0, 0.0), 0);
  EXPECT_EQ(l.index(12.5, 0.0, 0.0), -1);
  EXPECT_EQ(l.index(7.5, 0.0, 0.0), -1);
  for (double r : {8.0, 9.0, 10.0, 11.0, 12.0}) expect_fast_matches_reference(l, r, 0.0, 0.0);
  // Bands on a side wall: y in [0, H], 2 bands.
  const SensorLayout b = SensorLayout::rings(2, typical, Wall::inner);
  EXPECT_EQ(b.index(8.0, 0.0, 0.0), 0);
  EXPECT_EQ(b.index(8.0, 5.27, 0.0), 1);
  EXPECT_EQ(b.index(8.0, 10.54, 0.0), 1);
  EXPECT_EQ(b.index(8.0, 10.6, 0.0), -1);
}

TEST(AnalysisSensors, BadLayoutsAreInputErrors) {
  for (const char* spec : {"square:0", "square:-1", "square:abc", "square:", "square:nan", "square:30",
                           "sector:0", "sector:-3", "sector:2.5", "ring:0", "hexagon:3", "", "wall:2"}) {
    EXPECT_THROW(SensorLayout::parse(spec, typical, Wall::bottom), InputError) << spec;
  }
  EXPECT_THROW(SensorLayout::parse("square:1.09", typical, Wall::inner), InputError);
  try {
    SensorLayout::parse("square:30", typical, Wall::bottom);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("square:30"), std::string::npos) << e.what();
  }
}

TEST(AnalysisSensors, FastSectorIndexEqualsTheEdgeComparison) {
  // AngularGrid::index skips the edge table when theta is not within rounding of an edge; it
  // must agree with index_by_edges (the definition) everywhere, including on and next to edges.
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, two_pi);
  std::vector<int> ms;
  for (int m = 1; m <= 300; ++m) ms.push_back(m);
  for (int m : {997, 4096, 65536, 100000}) ms.push_back(m);
  std::size_t checked = 0;
  for (int m : ms) {
    const AngularGrid g(m);
    const auto check = [&](double th) {
      if (!(th >= 0.0 && th < two_pi)) return;
      const int k = g.index(th);
      ASSERT_EQ(k, g.index_by_edges(th)) << "m " << m << " theta " << th;
      // The last sector also holds [edge(m), 2 pi) when the double edge(m) rounds below 2 pi.
      ASSERT_GE(k, 0);
      ASSERT_LT(k, m) << "theta " << th;
      ASSERT_TRUE(g.edge(k) <= th && (th < g.edge(k + 1) || k == m - 1)) << "m " << m << " theta " << th;
      ++checked;
    };
    for (int i = 0; i < 2000; ++i) check(u(rng));
    for (int k = 0; k <= m; k += std::max(1, m / 300)) {
      double e = g.edge(k);
      check(e);
      double up = e, down = e;
      for (int s = 0; s < 4; ++s) {
        up = std::nextafter(up, 10.0);
        down = std::nextafter(down, -1.0);
        check(up);
        check(down);
      }
    }
    check(std::nextafter(two_pi, 0.0));
    check(angle_of(10.0, -1e-300));  // atan2 just below 0 maps to the largest double below 2 pi
  }
  EXPECT_GT(checked, 600000u);
}

TEST(AnalysisSensors, SectorOfAPointWithoutAtan2EqualsTheAtan2Convention) {
  std::mt19937_64 rng(91);
  std::uniform_real_distribution<double> u(-12.0, 12.0), ang(0.0, two_pi);
  double worst = 0.0;
  std::size_t checked = 0;
  const auto point = [&](double x, double z, const AngularGrid& g) {
    ASSERT_EQ(g.index_xz(x, z), g.index(angle_of(x, z))) << "x " << x << " z " << z << " m " << g.size();
    ++checked;
  };
  for (int i = 0; i < 200000; ++i) {
    const double x = u(rng), z = u(rng);
    const double d = std::abs(approx_angle(x, z) - angle_of(x, z));
    worst = std::max(worst, std::min(d, two_pi - d));
  }
  EXPECT_LT(worst, 0.1 * angle_guard);
  for (int m : {1, 2, 3, 7, 11, 15, 64, 251, 252, 1000, 100000}) {
    const AngularGrid g(m);
    for (int i = 0; i < 20000; ++i) point(u(rng), u(rng), g);
    // On and around the edges, at several radii, and on the axes (signed zeros).
    for (int k = 0; k <= m; k += std::max(1, m / 400))
      for (const double r : {1.0, 8.0, 10.3, 12.0}) {
        const double th = g.edge(k);
        const double x = r * std::cos(th), z = r * std::sin(th);
        for (int dx = -2; dx <= 2; ++dx)
          for (int dz = -2; dz <= 2; ++dz) {
            double xx = x, zz = z;
            for (int s = 0; s < std::abs(dx); ++s) xx = std::nextafter(xx, dx > 0 ? 1e9 : -1e9);
            for (int s = 0; s < std::abs(dz); ++s) zz = std::nextafter(zz, dz > 0 ? 1e9 : -1e9);
            point(xx, zz, g);
          }
      }
    for (const double x : {-10.0, -0.0, 0.0, 10.0, 1e-300, -1e-300})
      for (const double z : {-10.0, -0.0, 0.0, 10.0, 1e-300, -1e-300}) point(x, z, g);
  }
  EXPECT_GT(checked, 300000u);
}

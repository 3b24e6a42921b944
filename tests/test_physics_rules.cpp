// The rules written once in physics/ (docs/architecture.md, Where each rule lives): the
// bottom wall's motion in every mode, the glued particles' path, and the layering that keeps
// every user of a rule on the one copy.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/units.hpp"
#include "physics/bottom_motion.hpp"
#include "physics/glued_path.hpp"
#include "physics/particle.hpp"
#include "physics/profile_accumulator.hpp"
#include "physics/oscillating_wall.hpp"
#include "physics/stress_wall.hpp"
#include "tests/support/programs.hpp"

namespace shearcell {
namespace {

namespace fs = std::filesystem;

// y_b(t) = A sin(omega t + phi): the analytic value, and the velocity as its derivative (a
// central difference, error ~ A omega^3 h^2).
TEST(BottomMotion, OscillationIsTheSineAndItsDerivative) {
  const Oscillation o{1.5, 2.0 * units::pi / 0.04, 0.3};
  for (double t : {0.0, 0.0123, 0.5, 7.25}) {
    EXPECT_NEAR(o.position(t), 1.5 * std::sin(o.angular_frequency * t + 0.3), 1e-12) << t;
    const double h = 1e-7;
    EXPECT_NEAR(o.velocity(t), (o.position(t + h) - o.position(t - h)) / (2 * h), 1e-5) << t;
  }
}

// At t of hundreds of seconds the reduced phase keeps the wall where it is at the same phase of
// the first period: y_b(t + k T) = y_b(t) to ~1e-13 <d>.
TEST(BottomMotion, OscillationIsPeriodicAtLongTimes) {
  const double T = 0.04;
  const Oscillation o{1.0, 2.0 * units::pi / T, 0.0};
  for (double t : {0.001, 0.017, 0.033}) EXPECT_NEAR(o.position(t + 12500 * T), o.position(t), 1e-11) << t;
}

// The stress-controlled wall: piecewise linear through its steps, continuous where each step
// continues the previous motion, first row's height before the first step, 0 without steps.
TEST(BottomMotion, ControlledWallFollowsItsSteps) {
  const std::vector<ControllerRow> rows{{0.0, 0.0, 2.0, 0}, {0.5, 1.0, -1.0, 0}, {1.0, 0.5, 0.0, 0}};
  EXPECT_EQ(controller_bottom_at({}, 3.0), 0.0);
  EXPECT_EQ(controller_bottom_at(rows, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(controller_bottom_at(rows, 0.25), 0.5);
  EXPECT_DOUBLE_EQ(controller_bottom_at(rows, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(controller_bottom_at(rows, 0.75), 0.75);
  EXPECT_DOUBLE_EQ(controller_bottom_at(rows, 4.0), 0.5);
  for (double t : {0.499999999, 0.999999999})
    EXPECT_NEAR(controller_bottom_at(rows, t), controller_bottom_at(rows, t + 2e-9), 1e-8) << t;
}

// Every bottom mode through BottomMotion gives what the engine's wall of that mode gives.
TEST(BottomMotion, EveryModeAgreesWithTheEngineWall) {
  const Oscillation o{0.8, 150.0, 1.1};
  const OscillatingBottomWall wall{o, 3.0, 1e-12};
  const BottomMotion oscillating{BottomMode::oscillating, o, {}};
  StressBottomWall stress;
  stress.t_start = 0.2;
  stress.y = 0.4;
  stress.v = -3.0;
  const std::vector<ControllerRow> steps{{0.2, 0.4, -3.0, 0}};
  const BottomMotion controlled{BottomMode::stress, {}, steps};
  const BottomMotion fixed{BottomMode::fixed, o, {}};
  for (double t : {0.2, 0.21, 0.29, 1.7}) {
    EXPECT_EQ(oscillating.position(t), wall.position(t)) << t;
    EXPECT_EQ(controlled.position(t), stress.position(t)) << t;
    EXPECT_EQ(fixed.position(t), 0.0);
  }
}

// The glued path: a rotation about +y (radius and height kept) by Omega t, the azimuth
// decreasing; origin() undoes centre(); following the path from t0 by s reaches centre(t0 + s);
// the velocity is the derivative of the centre.
TEST(GluedPath, IsTheWallsRotation) {
  const GluedPath path{7.5};
  const Vec3 c0(3.0, 10.0, 1.0);
  for (double t : {0.0, 0.01, 0.4, 250.0}) {
    const Vec3 c = path.centre(c0, t);
    EXPECT_NEAR(std::hypot(c.x(), c.z()), std::hypot(c0.x(), c0.z()), 1e-13) << t;
    EXPECT_EQ(c.y(), c0.y());
    EXPECT_NEAR(std::remainder(std::atan2(c0.z(), c0.x()) - std::atan2(c.z(), c.x()) - 7.5 * t, 2 * units::pi), 0.0,
                1e-12)
        << t;
    EXPECT_LT((path.origin(c, t) - c0).norm(), 1e-13) << t;
    EXPECT_LT((path.advance(c, 0.002) - path.centre(c0, t + 0.002)).norm(), 1e-11) << t;
    const double h = 1e-7;
    const Vec3 fd = (path.centre(c0, t + h) - path.centre(c0, t - h)) / (2 * h);
    EXPECT_LT((path.velocity(c) - fd).norm(), 1e-5) << t;
  }
}

// The two conventions for the volume fraction: a sphere wholly inside a bin counts the same in
// both; one across an edge is split by its exact volumes, or counted whole in its centre's bin;
// the solid volume over all bins is the spheres' in both.
TEST(ProfileBinning, CentreCountsWholeSpheresWhereExactSplitsThem) {
  const ProfileCell cell{3.0, 6.0, 4.0, 10.0};
  const std::vector<double> y_edges{0.0, 2.0, 4.0}, r_edges{3.0, 4.5, 6.0};
  const std::vector<Particle> ps{Particle::sphere(1.0, Vec3(4.0, 1.0, 0.0)),   // inside bin (0, 0)
                                 Particle::sphere(1.0, Vec3(0.0, 2.2, 5.2))};  // across y = 2
  ProfileAccumulator exact(y_edges, r_edges, cell, 1.0, ProfileBinning::exact);
  ProfileAccumulator centre(y_edges, r_edges, cell, 1.0, ProfileBinning::centre);
  exact.add(0.0, 0.0, ps);
  centre.add(0.0, 0.0, ps);
  const ProfileWindowMeans e = exact.means(), c = centre.means();
  const double slab = units::annulus_area(3.0, 6.0) * 2.0, sphere = units::sphere_volume(1.0);
  EXPECT_NEAR(c.y.nu[0], sphere / slab, 1e-15);      // only the first sphere
  EXPECT_NEAR(c.y.nu[1], sphere / slab, 1e-15);      // the second whole, its centre above y = 2
  EXPECT_GT(e.y.nu[0], c.y.nu[0] * 1.01);            // exact: part of the second below y = 2
  EXPECT_LT(e.y.nu[1], c.y.nu[1] * 0.99);
  EXPECT_NEAR(e.y.nu[0] + e.y.nu[1], c.y.nu[0] + c.y.nu[1], 1e-12);
  EXPECT_EQ(e.y.count, c.y.count);  // centres are counted alike
  EXPECT_EQ(e.r.count, c.r.count);
}

// The layers hold on the includes, and the check finds an include that breaks them.
TEST(Layers, IncludesFollowTheLayers) {
  const std::string script = testing::source_dir() + "/scripts/check-layers.sh";
  const auto ok = testing::run_command(script + " " + testing::source_dir());
  EXPECT_EQ(ok.status, 0) << ok.output;
  const fs::path root = testing::scratch_path("physics_rules", "layers");
  fs::create_directories(root / "analysis");
  std::ofstream(root / "analysis" / "bad.cpp") << "#include \"engine/simulation/simulation.hpp\"\n";
  const auto bad = testing::run_command(script + " " + root.string());
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("analysis/bad.cpp includes engine/simulation/simulation.hpp"), std::string::npos)
      << bad.output;
}

// The docs (docs/README.md): every link and every citation of a page or section resolves, every
// page is in the index, a reference page has at most 200 lines. The check also catches a
// citation of a section that does not exist, in a scratch tree.
TEST(Docs, LinksCitationsIndexAndLengthsHold) {
  const std::string script = testing::source_dir() + "/scripts/check-docs.sh";
  const auto ok = testing::run_command(script + " " + testing::source_dir());
  EXPECT_EQ(ok.status, 0) << ok.output;
  const fs::path root = testing::scratch_path("physics_rules", "docs");
  fs::create_directories(root / "docs");
  fs::create_directories(root / "core");
  std::ofstream(root / "docs" / "README.md") << "# Docs\n\n[page](page.md)\n";
  std::ofstream(root / "docs" / "page.md") << "# Page\n\n## Present\n\nText.\n";
  // (the citation spelled in pieces: this file is checked too)
  const std::string citation = std::string("docs") + "/page.md, \"Absent\"";
  std::ofstream(root / "core" / "bad.hpp") << "// see " << citation << "\n";
  const auto bad = testing::run_command(script + " " + root.string());
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("core/bad.hpp:1: cites " + citation), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace shearcell

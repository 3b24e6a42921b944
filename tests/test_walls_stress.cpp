// The stress-controlled bottom wall (docs/model.md): at every interval the controller measures the
// stress of the previous interval from the bottom-wall impulses, picks the velocity by its rule,
// and moves the wall linearly; over a long enough run the mean bottom stress settles within the
// dead band of the target.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/wall_checks.hpp"

namespace shearcell {
namespace {

// Records the controller rows and the bottom-wall normal impulses.
class ControllerLog : public Observer {
 public:
  bool wants_wall(WallId w) const override { return w == WallId::bottom; }
  void on_wall_contact(const WallContact& c) override {
    t.push_back(c.t);
    jy.push_back(c.impulse.y());
    vb.push_back(c.vb);
  }
  void on_controller(const ControllerStep& s) override { rows.push_back(s); }
  std::vector<ControllerStep> rows;
  std::vector<double> t, jy, vb;
};

// A small sheared cell that settles within a test-sized run: a fast controller (vmax = dtau x
// 10 <d>/s^2) with intervals long enough (dtau) for tens of bottom contacts each. (With only a
// few contacts per interval the measured stress is strongly skewed and the bang-bang rule
// settles its median, not its mean, on the target.)
std::vector<std::string> small_cell(double target, double dtau) {
  return {"run.seed=4", "particles.n=400", "cell.r_inner=3", "cell.r_outer=7", "cell.nu=0.3", "top.glued=20",
          "bottom.mode=stress", "bottom.dtau=" + std::to_string(dtau), "bottom.vmax=" + std::to_string(10 * dtau),
          "bottom.tolerance=20", "bottom.stress=" + std::to_string(target)};
}

TEST(StressWall, FollowsItsRuleAtEveryInterval) {
  const Config c = parse_config_text("", small_cell(60.0, 0.005));
  Simulation sim(c);
  ControllerLog log;
  testing::ContactChecker check(sim, sim.state().glued);
  sim.add_observer(&log);
  sim.add_observer(&check);
  sim.run_until(1.0);
  const double dtau = c.bottom.dtau, area = sim.scene().annulus_area();
  ASSERT_EQ(log.rows.size(), 201u);  // t = 0, 5 ms, ..., 1 s
  std::size_t next_contact = 0;
  int moves = 0, holds = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const ControllerStep& r = log.rows[k];
    EXPECT_EQ(r.t, static_cast<double>(k) * dtau) << "step " << k;
    // sigma from the contacts of the interval before t_k.
    double j = 0.0;
    while (next_contact < log.t.size() && log.t[next_contact] < r.t) j += log.jy[next_contact++];
    EXPECT_NEAR(r.sigma, j / (area * dtau), 1e-9 * std::max(1.0, r.sigma)) << "step " << k;
    const double expected_v = r.sigma > c.bottom.stress + 0.5 * c.bottom.tolerance   ? -c.bottom.vmax
                              : r.sigma < c.bottom.stress - 0.5 * c.bottom.tolerance ? c.bottom.vmax
                                                                                     : 0.0;
    EXPECT_EQ(r.vb, expected_v) << "step " << k << ", sigma " << r.sigma;
    (r.vb == 0.0 ? holds : moves)++;
    if (k > 0) {
      const ControllerStep& q = log.rows[k - 1];
      EXPECT_NEAR(r.yb, q.yb + q.vb * (r.t - q.t), 1e-12) << "step " << k;
    } else {
      EXPECT_EQ(r.yb, 0.0);
    }
  }
  // Every bottom contact reports the velocity of its interval and lies on the moving wall.
  for (std::size_t n = 0; n < log.t.size(); ++n) {
    std::size_t k = static_cast<std::size_t>(std::upper_bound(log.rows.begin(), log.rows.end(), log.t[n],
                                                              [](double t, const ControllerStep& s) { return t < s.t; }) -
                                             log.rows.begin());
    ASSERT_GT(k, 0u);
    EXPECT_EQ(log.vb[n], log.rows[k - 1].vb);
  }
  std::printf("%zu steps (%d moving, %d holding), %zu bottom contacts, final y_b = %.4f; worst bottom contact %.3g <d>\n",
              log.rows.size(), moves, holds, log.t.size(), log.rows.back().yb, check.worst_wall[1]);
  EXPECT_GT(moves, 10);
  EXPECT_LT(check.worst_wall[1], 1e-9);
}

TEST(StressWall, HoldsTheMeanStressWithinTheBand) {
  for (double target : {60.0, 120.0}) {
    const Config c = parse_config_text("", small_cell(target, 0.05));
    Simulation sim(c);
    ControllerLog log;
    sim.add_observer(&log);
    sim.run_until(16.0);
    // The mean over the last 8 s (after the wall settled).
    double sum = 0.0, y_sum = 0.0;
    int n = 0;
    for (const ControllerStep& r : log.rows)
      if (r.t > 8.0) {
        sum += r.sigma;
        y_sum += r.yb;
        ++n;
      }
    const double mean = sum / n;
    std::printf("target %.0f: mean bottom stress %.2f over %d intervals (band +-%.0f), mean y_b = %.3f <d>\n", target,
                mean, n, 0.5 * c.bottom.tolerance, y_sum / n);
    EXPECT_NEAR(mean, target, c.bottom.tolerance) << "target " << target;
  }
}

}  // namespace
}  // namespace shearcell

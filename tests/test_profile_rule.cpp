// The profiles' one rule (physics/profile_accumulator.hpp): the online observer and the
// re-binning from snapshots, driven by the same particle states at the same sample times, write
// the same windows bit for bit (t_from, t_to, n_samples and every bin of nu, v_theta,
// v_theta/(Omega rho), d and count). The states are made by hand (seeded, each particle stored at
// a local time before the sample's, so the views stream them), at sample times k dt and on the
// windows' edges, exactly and within round-off of them (up to t ~ 5e6 s), under a fixed, an
// oscillating and a stress-controlled bottom wall that cuts the low bins, and at Omega_top = 0,
// where v_theta/(Omega rho) is NaN in both.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/run_input.hpp"
#include "analysis/snapshot_profiles.hpp"
#include "checkpoints/run_file.hpp"
#include "core/rng.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/scene/scene.hpp"
#include "support/scratch.hpp"

using namespace shearcell;
namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kSeed = 2804;
constexpr int kParticles = 300;

struct Case {
  std::string name;
  double window = 0.05;       // s
  double dt = 0.005;          // s: the observer's interval (its end-of-run test)
  std::vector<double> times;  // the sample times, increasing
  double t_start = 0.0, t_end = 0.0;
  BottomMode bottom = BottomMode::fixed;
  double amplitude = 0.0, frequency = 0.0, phase = 0.0;  // oscillating
  double dtau = 0.0;                                     // stress: the controller's interval
  double top_omega = 10.0;
  int ybins = 10, rbins = 4;
};

Scene scene_of(const Case& c) {
  Scene s;
  s.r_inner = 8.0;
  s.r_outer = 12.0;
  s.height = s.y_top = 10.0;
  s.top_omega = c.top_omega;
  s.bottom_mode = c.bottom;
  s.amplitude = c.amplitude;
  s.angular_frequency = c.frequency;
  s.phase = c.phase;
  s.dtau = c.dtau;
  return s;
}

// The same bits, NaN included.
bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

::testing::AssertionResult same_window(const ProfileWindow& online, const ProfileWindow& rebinned) {
  std::ostringstream why;
  why.precision(17);
  if (!same_bits(online.t_from, rebinned.t_from) || !same_bits(online.t_to, rebinned.t_to))
    why << "edges [" << online.t_from << ", " << online.t_to << ") vs [" << rebinned.t_from << ", " << rebinned.t_to
        << "); ";
  if (online.n_samples != rebinned.n_samples)
    why << "n_samples " << online.n_samples << " vs " << rebinned.n_samples << "; ";
  const char* names[] = {"nu", "vtheta", "vtheta_scaled", "d", "count"};
  for (const bool y : {true, false}) {
    const ProfileBins& a = y ? online.y : online.r;
    const ProfileBins& b = y ? rebinned.y : rebinned.r;
    const std::vector<double>* fa[] = {&a.nu, &a.vtheta, &a.vtheta_scaled, &a.d, &a.count};
    const std::vector<double>* fb[] = {&b.nu, &b.vtheta, &b.vtheta_scaled, &b.d, &b.count};
    for (int f = 0; f < 5; ++f) {
      if (fa[f]->size() != fb[f]->size()) {
        why << (y ? "y_" : "r_") << names[f] << ": " << fa[f]->size() << " vs " << fb[f]->size() << " bins; ";
        continue;
      }
      for (std::size_t k = 0; k < fa[f]->size(); ++k)
        if (!same_bits((*fa[f])[k], (*fb[f])[k])) {
          why << (y ? "y_" : "r_") << names[f] << "[" << k << "] " << (*fa[f])[k] << " vs " << (*fb[f])[k] << "; ";
          break;
        }
    }
  }
  if (why.str().empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "online vs re-binned: " << why.str();
}

struct Result {
  std::vector<ProfileWindow> online, rebinned;
  std::vector<double> bottom;  // y_b at each sample
};

// Drives the observers (profiles, snapshots and for a stress-controlled wall the controller) with
// states made at each sample time, then re-bins the run file's snapshots in the same windows.
Result run_case(const Case& c) {
  SCOPED_TRACE(c.name + ", seed " + std::to_string(kSeed));
  const Scene s = scene_of(c);
  const fs::path dir = shearcell::testing::per_test_dir("profile_rule");
  const fs::path file = dir / "run.h5";
  Rng rng(kSeed);
  std::vector<Particle> stored(kParticles);
  RunLayout layout;
  layout.y_edges = profile_y_edges(s, c.ybins);
  layout.r_edges = profile_r_edges(s, c.rbins);
  for (Particle& p : stored) {
    p = Particle::sphere(rng.uniform(0.7, 1.3));
    layout.diameters.push_back(2.0 * p.radius);
  }
  RunHeader h;
  h.geometry = "couette";
  h.n_particles = kParticles;
  h.r_inner = s.r_inner;
  h.r_outer = s.r_outer;
  h.height = s.height;
  h.y_top = s.y_top;
  h.top_omega = s.top_omega;
  h.bottom_mode = std::string(bottom_mode_name(c.bottom));
  h.bottom_amplitude = c.amplitude;
  h.bottom_angular_frequency = c.frequency;
  h.bottom_phase = c.phase;
  h.t_start = c.t_start;
  h.t_end = c.t_start;
  Result out;
  {
    RunFileWriter writer = RunFileWriter::create(file, h, layout);
    ControllerObserver controller(writer);
    // The controller's steps at t_k = t_start + k dtau: a new velocity each, the height carried on.
    double t_step = c.t_start, y_step = 0.8, v_step = 0.0;
    std::int64_t steps = 0;
    if (c.bottom == BottomMode::stress) controller.set_last({c.t_start, y_step, v_step, 0.0});
    const std::function<double(double)> bottom = [&](double t) {
      return c.bottom == BottomMode::stress ? controller.position(t) : s.bottom_at(t);
    };
    ProfileObserver profiles(writer, s, layout.y_edges, layout.r_edges, c.window, c.dt, bottom);
    SnapshotObserver snapshots(writer, c.dt);
    for (const double t : c.times) {
      while (c.bottom == BottomMode::stress && c.t_start + static_cast<double>(steps) * c.dtau <= t) {
        const double tk = c.t_start + static_cast<double>(steps) * c.dtau;
        y_step = steps == 0 ? y_step : y_step + v_step * (tk - t_step);
        v_step = rng.uniform(-20.0, 20.0);
        if (y_step + v_step * c.dtau < 0.2 || y_step + v_step * c.dtau > 1.6) v_step = -v_step;
        t_step = tk;
        controller.on_controller({tk, y_step, v_step, 0.0});
        ++steps;
      }
      const double yb = bottom(t);
      out.bottom.push_back(yb);
      // Every particle inside the cell at t, stored at an earlier local time.
      for (Particle& p : stored) {
        const double rho = rng.uniform(s.r_inner + p.radius, s.r_outer - p.radius);
        const double angle = rng.uniform(0.0, 2.0 * M_PI);
        const double y = rng.uniform(std::max(yb, 0.0) + p.radius, s.y_top - p.radius);
        p.v = Vec3(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        p.t = t - rng.uniform(0.0, 1e-3);
        p.r = Vec3(rho * std::cos(angle), y, rho * std::sin(angle)) - p.v * (t - p.t);
      }
      const SampleView view(t, stored);
      profiles.sample(t, view);
      snapshots.sample(t, view);
    }
    profiles.close_complete_window(c.t_end);
    writer.set_t_end(c.t_end);
    writer.close();
  }
  out.online = RunFileReader(file).profiles().windows;
  analysis::ProfileSpec spec;
  spec.t_from = c.t_start;
  spec.t_to = c.t_end;
  spec.ybins = c.ybins;
  spec.rbins = c.rbins;
  spec.window = c.window;
  out.rebinned = analysis::snapshot_profiles(analysis::RunInput(file.string()), spec).windows;
  return out;
}

void expect_same(const Result& r, std::size_t windows) {
  ASSERT_EQ(r.online.size(), windows);
  ASSERT_EQ(r.rebinned.size(), windows);
  for (std::size_t w = 0; w < windows; ++w) EXPECT_TRUE(same_window(r.online[w], r.rebinned[w])) << "window " << w;
}

// Window j's edges from j T, one ulp below and two above, and its middle: four samples each,
// all of them in window j.
std::vector<double> edge_times(double window, std::int64_t first, int windows) {
  std::vector<double> t;
  for (std::int64_t j = first; j < first + windows; ++j) {
    const double edge = static_cast<double>(j) * window;
    t.push_back(std::nextafter(edge, 0.0));
    t.push_back(edge);
    t.push_back(std::nextafter(std::nextafter(edge, INFINITY), INFINITY));
    t.push_back(edge + 0.5 * window);
  }
  return t;
}

}  // namespace

// Sample times k dt, computed as the engine does (k * dt): with T = 3 dt = 0.3 s, 3 * 0.1 is
// 0.30000000000000004 and 0.3 is 0.29999999999999999; every window holds its three samples.
TEST(ProfileRule, OnlineAndRebinnedAgreeAtSampleTimesKDt) {
  Case c;
  c.name = "k dt";
  c.window = 0.3;
  c.dt = 0.1;
  for (int k = 0; k < 30; ++k) c.times.push_back(static_cast<double>(k) * c.dt);
  c.t_end = 3.0;
  const Result r = run_case(c);
  expect_same(r, 10);
  for (const ProfileWindow& w : r.online) EXPECT_EQ(w.n_samples, 3) << w.t_from;
}

// Samples on the windows' edges, exactly and within round-off of them, near t = 0 and near
// t = 5e6 s (window 1e8), where t / T carries a round-off of ~2e-8: each belongs to the window
// that starts at its edge, online and re-binned.
TEST(ProfileRule, OnlineAndRebinnedAgreeOnWindowEdges) {
  for (const std::int64_t first : {std::int64_t{1}, std::int64_t{100000000}}) {
    SCOPED_TRACE("first window " + std::to_string(first));
    Case c;
    c.name = "edges";
    c.window = 0.05;
    c.dt = 0.0125;
    c.times = edge_times(c.window, first, 6);
    c.t_start = static_cast<double>(first) * c.window;
    c.t_end = static_cast<double>(first + 6) * c.window;
    const Result r = run_case(c);
    expect_same(r, 6);
    for (std::size_t w = 0; w < r.online.size(); ++w) {
      EXPECT_EQ(r.online[w].n_samples, 4) << w;
      EXPECT_EQ(r.online[w].t_from, static_cast<double>(first + static_cast<std::int64_t>(w)) * c.window) << w;
    }
  }
}

// An oscillating bottom (amplitude 1.2 <d>) over y bins of 0.5 <d>: the low bins are cut, and
// at times wholly outside the cell (skipped for their volume fraction).
TEST(ProfileRule, OnlineAndRebinnedAgreeUnderAnOscillatingBottom) {
  Case c;
  c.name = "oscillating";
  c.window = 0.05;
  c.dt = 0.005;
  c.bottom = BottomMode::oscillating;
  c.amplitude = 1.2;
  c.frequency = 230.0;
  c.phase = 0.3;
  c.ybins = 20;
  c.rbins = 5;
  for (int k = 0; k < 60; ++k) c.times.push_back(static_cast<double>(k) * c.dt);
  c.t_end = 0.3;
  const Result r = run_case(c);
  EXPECT_GT(*std::max_element(r.bottom.begin(), r.bottom.end()), 1.0) << "bins 0 and 1 wholly outside at times";
  expect_same(r, 6);
}

// A stress-controlled bottom between 0.2 and 1.6 <d> (controller steps every 0.02 s, some on
// sample times), its height online from the controller's last step, re-binned from /controller.
TEST(ProfileRule, OnlineAndRebinnedAgreeUnderAStressControlledBottom) {
  Case c;
  c.name = "stress";
  c.window = 0.05;
  c.dt = 0.005;
  c.bottom = BottomMode::stress;
  c.dtau = 0.02;
  c.ybins = 20;
  c.rbins = 5;
  for (int k = 0; k < 60; ++k) c.times.push_back(static_cast<double>(k) * c.dt);
  c.t_end = 0.3;
  const Result r = run_case(c);
  const auto [lo, hi] = std::minmax_element(r.bottom.begin(), r.bottom.end());
  EXPECT_LT(*lo, 1.0) << "bin [0.5, 1) cut at times";
  EXPECT_GT(*hi, 1.0) << "and wholly outside at others";
  expect_same(r, 6);
}

// Omega_top = 0: v_theta / (Omega_top rho) is undefined, NaN in every bin of every window, online
// and re-binned (not a silent 0).
TEST(ProfileRule, OnlineAndRebinnedAreNaNForTheScaledVelocityAtZeroOmega) {
  Case c;
  c.name = "omega 0";
  c.window = 0.05;
  c.dt = 0.005;
  c.top_omega = 0.0;
  for (int k = 0; k < 30; ++k) c.times.push_back(static_cast<double>(k) * c.dt);
  c.t_end = 0.15;
  const Result r = run_case(c);
  expect_same(r, 3);
  for (const auto* windows : {&r.online, &r.rebinned})
    for (const ProfileWindow& w : *windows)
      for (const ProfileBins* b : {&w.y, &w.r}) {
        for (const double v : b->vtheta_scaled)
          EXPECT_TRUE(std::isnan(v)) << (windows == &r.online ? "online " : "re-binned ") << w.t_from;
        for (const double v : b->vtheta) EXPECT_TRUE(std::isfinite(v)) << w.t_from;
      }
}

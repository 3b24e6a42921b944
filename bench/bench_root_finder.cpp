// Cost and accuracy of the earliest-root finder on the two non-polynomial contact functions, as a
// function of the tolerance (1e-6 ... 1e-14 <d>). Each benchmark cycles through a fixed pool of
// cases that have a contact (random, or constructed near-tangent passes that cross by at most
// 1e-9 <d>); the counters give, over the whole pool, the evaluations per root, the time error
// against the long-double reference root (t_ref - t >= 0: the finder is never late) and the gap
// at the returned time. Results: docs/root-finder.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include "core/rng.hpp"
#include "physics/contact_functions.hpp"
#include "physics/root_finder.hpp"

using namespace shearcell;

namespace {

constexpr double pi = std::numbers::pi;
constexpr int pool_size = 4096;

template <class Gap>
struct Case {
  Gap gap;
  double s_hi;
  long double root;  // reference
};

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = p.norm();
    if (n > 0.1 && n <= 1.0) return p / n;
  }
}

// Oscillating wall, typical amplitudes and frequencies; near_tangent: the gap's minimum is
// placed within 1e-9 below contact.
std::vector<Case<OscillatingPlaneGap>> wall_pool(bool near_tangent) {
  Rng rng(near_tangent ? 2 : 1);
  std::vector<Case<OscillatingPlaneGap>> pool;
  while (pool.size() < pool_size) {
    const double A = rng.uniform(0.1, 1.5), w = rng.uniform(50, 400), a = rng.uniform(0.45, 0.55);
    double vy, phase0, y0, s_hi;
    if (near_tangent) {
      vy = rng.uniform(-0.98, 0.98) * A * w;
      s_hi = rng.uniform(0.5, 3) * 2 * pi / w;
      const double s_min = rng.uniform(0.05, 0.95) * s_hi, psi = std::acos(vy / (A * w));
      phase0 = psi - w * s_min;
      y0 = -rng.uniform(1e-14, 1e-9) + a + A * std::sin(psi) - vy * s_min;
    } else {
      vy = rng.uniform(-300, 300);
      phase0 = rng.uniform(0, 2 * pi);
      y0 = a + A * std::sin(phase0) + rng.uniform(0, 3);
      s_hi = rng.uniform(0, 3) * 2 * pi / w;
    }
    const OscillatingPlaneGap gap(y0, vy, a, A, w, phase0);
    if (!(gap.reference_gap(0.0L) > 1e-9)) continue;
    if (const auto root = gap.reference_earliest_root(0.0L, s_hi))
      pool.push_back({gap, s_hi, *root});
  }
  return pool;
}

// Free particle against a glued one on the top wall.
std::vector<Case<GluedSphereGap>> glued_pool(bool near_tangent) {
  Rng rng(near_tangent ? 4 : 3);
  std::vector<Case<GluedSphereGap>> pool;
  while (pool.size() < pool_size) {
    const double R = rng.uniform(8.5, 11.5), theta = rng.uniform(0, 2 * pi),
                 W = rng.uniform(-20, 20);
    const double sigma = rng.uniform(0.9, 1.1);
    const Vec3 c(R * std::cos(theta), 10.0, R * std::sin(theta));
    const Vec3 n = random_unit(rng);
    Vec3 v(rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100));
    Vec3 r0, c0 = c;
    double s_hi;
    if (near_tangent) {
      const double s_min = rng.uniform(0.002, 0.02), dip = -rng.uniform(1e-14, 1e-9);
      s_hi = s_min + rng.uniform(0, 0.02);
      v -= v.dot(n) * n;  // relative velocity tangential at s_min
      if (!(v.squaredNorm() / sigma + W * W * n.dot(Vec3(c.x(), 0, c.z())) > 0)) continue;
      v += rotating_surface_velocity(W, c);
      r0 = c + (sigma + dip) * n - v * s_min;
      c0 = rotate_about_y(c, -W * s_min);
    } else {
      v += rotating_surface_velocity(W, c) - rng.uniform(0, 150) * n;  // roughly aimed
      r0 = c + (sigma + rng.uniform(0, 3)) * n;
      s_hi = rng.uniform(0, 0.05);
    }
    const GluedSphereGap gap(r0, v, c0, W, sigma);
    if (!(gap.reference_gap_squared(0.0L) > 1e-9)) continue;
    const auto ref = gap.reference_earliest_root(0.0L, s_hi);
    if (ref.root && !ref.ambiguous) pool.push_back({gap, s_hi, *ref.root});
  }
  return pool;
}

template <class Gap>
void run(benchmark::State& state, const std::vector<Case<Gap>>& pool) {
  const double tolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const Case<Gap>& c = pool[i++ % pool.size()];
    benchmark::DoNotOptimize(earliest_contact(c.gap, 0.0, c.s_hi, tolerance));
  }
  // Accuracy over the whole pool (untimed).
  double evaluations = 0, max_dt = 0, sum_dt = 0, max_gap = 0, misses = 0, late = 0;
  for (const Case<Gap>& c : pool) {
    RootSearchStats stats;
    const auto t = earliest_contact(c.gap, 0.0, c.s_hi, tolerance, &stats);
    evaluations += stats.evaluations;
    if (!t) {
      ++misses;
      continue;
    }
    const double dt = static_cast<double>(c.root - *t);
    if (dt < 0) ++late;
    max_dt = std::max(max_dt, std::abs(dt));
    sum_dt += std::abs(dt);
    max_gap = std::max(max_gap, static_cast<double>(c.gap.reference_gap(*t)));
  }
  const double n = static_cast<double>(pool.size());
  state.counters["evals"] = evaluations / n;
  state.counters["mean_dt_s"] = sum_dt / n;
  state.counters["max_dt_s"] = max_dt;
  state.counters["max_gap_tol"] = max_gap / tolerance;
  state.counters["misses"] = misses;
  state.counters["late"] = late;
}

}  // namespace

int main(int argc, char** argv) {
  const auto wall = wall_pool(false), wall_tangent = wall_pool(true);
  const auto glued = glued_pool(false), glued_tangent = glued_pool(true);
  auto add = [](const char* name, auto* pool) {
    benchmark::RegisterBenchmark(name, [pool](benchmark::State& st) { run(st, *pool); })
        ->DenseRange(6, 14, 2)
        ->ArgName("tol_exp");
  };
  add("wall/random", &wall);
  add("wall/near_tangent", &wall_tangent);
  add("glued/random", &glued);
  add("glued/near_tangent", &glued_tangent);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

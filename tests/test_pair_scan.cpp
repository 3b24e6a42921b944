// The pair kernels (engine/scheduler/pair_scan.hpp): the AVX2 and AVX-512 kernels against the scalar
// reference bit for bit on random and edge-case candidate lists, both against an independent per-pair
// computation with flight::pair_contact, and whole runs with either kernel against each other;
// the shell rebuild's neighbour search (find_shells) AVX-512 against scalar and long double; the
// gathering of runs of grid cells (gather_cell_runs) against the rows read one by one.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <filesystem>
#include <string>
#include <utility>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "physics/free_flight.hpp"
#include "engine/scheduler/pair_scan.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/programs.hpp"

namespace shearcell {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

// Restores the kernel in use when a test ends.
class KernelScope {
 public:
  KernelScope() : saved_(simd()) {}
  ~KernelScope() { set_simd(saved_); }

 private:
  Simd saved_;
};

PairHit scan_with(Simd kernel, bool periodic, const std::vector<Particle>& ps, const Particle& a,
                  const PairCandidates& c) {
  KernelScope scope;
  set_simd(kernel);
  return periodic ? scan_pairs<true>(ps.data(), a, c) : scan_pairs<false>(ps.data(), a, c);
}

// Independent reference: each candidate on its own with flight::pair_contact on the two
// particles streamed to the later local time, the image added to the partner's position, and
// the engine's pair rule (flight::pair_contact with v_scale); the earliest, ties to the smaller id.
PairHit reference(bool periodic, const std::vector<Particle>& ps, const Particle& a, const PairCandidates& c) {
  PairHit best{kNever, -1};
  for (int k = 0; k < c.count; ++k) {
    const std::uint32_t e = c.entry[k];
    const std::int32_t j = static_cast<std::int32_t>(periodic ? e >> kImageBits : e);
    const Particle& b = ps[static_cast<std::size_t>(j)];
    const double t_ref = std::max(a.t, b.t);
    Vec3 rb = b.position_at(t_ref);
    if (periodic)
      for (int axis = 0; axis < 3; ++axis) rb[axis] += (static_cast<int>(e >> (2 * axis) & 3u) - 1) * c.box[axis];
    const Vec3 dr = a.position_at(t_ref) - rb, dv = a.v - b.v;
    const double sigma = a.radius + b.radius;
    const double v_scale = std::max(a.v.cwiseAbs().maxCoeff(), b.v.cwiseAbs().maxCoeff());
    const double dt = flight::pair_contact(dr, dv, sigma, v_scale);
    if (!std::isfinite(dt)) continue;
    const double t = t_ref + dt;
    if (t < best.t || (t == best.t && j < best.partner)) best = PairHit{t, j};
  }
  return best;
}

struct Case {
  std::vector<Particle> particles;
  std::vector<std::uint32_t> entries;
  std::int32_t owner = 0;
  double box[3] = {6.0, 7.0, 8.0};
};

// A random owner and candidates around it: mostly near misses and contacts ahead, some
// overlapping (touching) pairs, slow and resting pairs, duplicates with equal times, the owner
// itself among the candidates.
Case random_case(std::mt19937_64& rng, bool periodic, int count) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Case c;
  const int n = count + 4;
  c.particles.resize(static_cast<std::size_t>(n));
  c.owner = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(n));
  for (int j = 0; j < n; ++j) {
    Particle& p = c.particles[static_cast<std::size_t>(j)];
    p = Particle::sphere(0.8 + 0.4 * (0.5 + 0.5 * u(rng)), Vec3(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng)),
                         Vec3(u(rng), u(rng), u(rng)));
    p.t = 0.25 * (1.0 + u(rng));
    const std::uint64_t kind = rng() % 10;
    if (kind == 0) p.v = Vec3::Zero();
    if (kind == 1) p.v *= 1e-18;
  }
  for (int k = 0; k < count; ++k) {
    std::uint32_t j = static_cast<std::uint32_t>(rng() % static_cast<std::uint64_t>(n));
    if (k > 0 && rng() % 8 == 0) {
      // A copy of the previous candidate under another id: an exactly equal contact time.
      const std::uint32_t prev = periodic ? c.entries.back() >> kImageBits : c.entries.back();
      c.particles[j] = c.particles[prev];
    }
    if (periodic) {
      int s[3];
      for (int& x : s) x = static_cast<int>(rng() % 3) - 1;
      if (rng() % 2 == 0) s[0] = s[1] = s[2] = 0;
      if (static_cast<std::int32_t>(j) == c.owner) s[0] = s[1] = s[2] = 0;  // itself: no image
      c.entries.push_back(j << kImageBits | image_code(s[0], s[1], s[2]));
    } else {
      c.entries.push_back(j);
    }
  }
  return c;
}

void check_kernels(bool periodic) {
  if (!cpu_has(Simd::avx2)) GTEST_SKIP() << "this CPU has no AVX2: only the scalar kernel runs";
  const bool wide = cpu_has(Simd::avx512);
  std::mt19937_64 rng(20261213);
  int found = 0, ties = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int count = trial % 14;
    const Case c = random_case(rng, periodic, count);
    const Particle& a = c.particles[static_cast<std::size_t>(c.owner)];
    const PairCandidates pc{c.entries.data(), count, {c.box[0], c.box[1], c.box[2]}};
    const PairHit s = scan_with(Simd::scalar, periodic, c.particles, a, pc);
    for (const Simd kernel : {Simd::avx2, Simd::avx512}) {
      if (kernel == Simd::avx512 && !wide) continue;
      const PairHit v = scan_with(kernel, periodic, c.particles, a, pc);
      ASSERT_EQ(s.partner, v.partner) << "trial " << trial << " (seed 20261213), kernel " << static_cast<int>(kernel);
      if (s.partner >= 0) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(s.t), std::bit_cast<std::uint64_t>(v.t))
            << "trial " << trial << ", kernel " << static_cast<int>(kernel);
      }
    }
    ASSERT_NE(s.partner, c.owner) << "the particle itself returned as its partner, trial " << trial;
    const PairHit r = reference(periodic, c.particles, a, pc);
    ASSERT_EQ(s.partner >= 0, r.partner >= 0) << "trial " << trial;
    if (r.partner >= 0) {
      EXPECT_NEAR(s.t, r.t, 1e-12 * (1.0 + std::abs(r.t))) << "trial " << trial;
      if (s.t == r.t) {
        EXPECT_EQ(s.partner, r.partner) << "trial " << trial;
      }
      ++found;
    }
    int at_best = 0;
    for (int k = 0; k < count; ++k) {
      const std::int32_t j = static_cast<std::int32_t>(periodic ? c.entries[k] >> kImageBits : c.entries[k]);
      if (s.partner >= 0 && j != s.partner && c.particles[j].r == c.particles[s.partner].r &&
          c.particles[j].v == c.particles[s.partner].v && c.particles[j].t == c.particles[s.partner].t)
        ++at_best;
    }
    ties += at_best > 0;
  }
  // The random cases must exercise contacts and equal-time ties, or the comparison says little.
  EXPECT_GT(found, 3000);
  EXPECT_GT(ties, 100);
}

TEST(PairScan, VectorKernelsMatchScalarBitForBitPeriodic) { check_kernels(true); }
TEST(PairScan, VectorKernelsMatchScalarBitForBitWalls) { check_kernels(false); }

// Equal contact times go to the smaller partner id, whatever the candidates' order and lane.
TEST(PairScan, EqualTimesGoToTheSmallerId) {
  std::vector<Particle> ps(12);
  for (Particle& p : ps) p = Particle::sphere(1.0, Vec3(2.0, 0.0, 0.0), Vec3(-1.0, 0.0, 0.0));
  ps[0] = Particle::sphere(1.0, Vec3::Zero(), Vec3::Zero());
  for (const Simd kernel : {Simd::scalar, Simd::avx2, Simd::avx512}) {
    if (!cpu_has(kernel)) continue;
    for (int first = 1; first < 12; ++first) {
      std::vector<std::uint32_t> e;
      for (int k = 0; k < 11; ++k) e.push_back(static_cast<std::uint32_t>(1 + (first + 10 - 1 + k) % 11));
      e.insert(e.begin() + (first % 5), 0u);  // the owner itself, too
      const PairHit h = scan_with(kernel, false, ps, ps[0], PairCandidates{e.data(), static_cast<int>(e.size()), {0, 0, 0}});
      EXPECT_EQ(h.partner, 1) << "first " << first;
      EXPECT_EQ(h.t, 1.0);
    }
  }
}

// The shell rebuild's neighbour search (find_shells): the AVX-512 kernel returns the scalar
// reference's entries in the same order, also written over its own input; both agree with the
// distances computed in long double wherever the two differ from the reach by more than
// round-off; the particle itself is never found, and with only_above no smaller id.
TEST(PairScan, ShellSearchKernelsAgreeAndMatchTheDistances) {
  KernelScope scope;
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double box[3] = {6.0, 7.0, 8.0};
  std::vector<ShellCentre> centres(64);
  int found = 0, out_of_reach = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    for (ShellCentre& c : centres) c = ShellCentre{{box[0] * u(rng), box[1] * u(rng), box[2] * u(rng)}, 0.4 + 0.2 * u(rng)};
    const std::int32_t self = static_cast<std::int32_t>(rng() % centres.size());
    const int count = trial % 41;
    std::vector<std::uint32_t> entries;
    for (int k = 0; k < count; ++k) {
      const std::uint32_t j = static_cast<std::uint32_t>(rng() % centres.size());
      int img[3];
      for (int& x : img) x = rng() % 2 == 0 ? 0 : static_cast<int>(rng() % 3) - 1;
      entries.push_back(j << kImageBits | image_code(img[0], img[1], img[2]));
      // Most candidates about the searching centre (through their image), so that both
      // outcomes are common and many lie near the reach.
      if (static_cast<std::int32_t>(j) != self && rng() % 4 != 0)
        for (int a = 0; a < 3; ++a) centres[j].c[a] = centres[self].c[a] - img[a] * box[a] + 3.0 * (u(rng) - 0.5);
    }
    const ShellCentre& me = centres[self];
    const ShellCandidates c{entries.data(), count, {me.c[0], me.c[1], me.c[2]}, {box[0], box[1], box[2]},
                            me.radius + 0.5 + 1e-9, self, trial % 3 == 0};
    std::vector<std::uint32_t> reference(entries.size() + 1);
    set_simd(Simd::scalar);
    const int n = find_shells(centres.data(), c, reference.data());
    reference.resize(static_cast<std::size_t>(n));
    if (cpu_has(Simd::avx512)) {
      set_simd(Simd::avx512);
      std::vector<std::uint32_t> in_place = entries;
      ShellCandidates same = c;
      same.entry = in_place.data();
      const int m = find_shells(centres.data(), same, in_place.data());
      ASSERT_EQ(m, n) << "trial " << trial;
      in_place.resize(static_cast<std::size_t>(m));
      ASSERT_EQ(in_place, reference) << "trial " << trial;
    }
    // The centres four ShellCentres apart (as in the engine's 128-byte shell records), the slots
    // between them NaN, which no comparison passes: the same entries from both kernels.
    {
      constexpr int kStride = 4;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      std::vector<ShellCentre> wide(centres.size() * kStride, ShellCentre{{nan, nan, nan}, nan});
      for (std::size_t j = 0; j < centres.size(); ++j) wide[j * kStride] = centres[j];
      ShellCandidates strided = c;
      strided.stride = kStride;
      for (const Simd k : {Simd::scalar, Simd::avx512}) {
        if (!cpu_has(k)) continue;
        set_simd(k);
        std::vector<std::uint32_t> out(entries.size() + 1);
        const int m = find_shells(wide.data(), strided, out.data());
        out.resize(static_cast<std::size_t>(m));
        ASSERT_EQ(out, reference) << "trial " << trial << ", stride " << kStride << ", kernel " << static_cast<int>(k);
      }
    }
    // The reference against long-double distances, entry by entry, in order.
    std::size_t next = 0;
    for (const std::uint32_t e : entries) {
      const std::int32_t j = static_cast<std::int32_t>(e >> kImageBits);
      long double d2 = 0.0L;
      for (int a = 0; a < 3; ++a) {
        const long double s = static_cast<long double>(static_cast<int>(e >> (2 * a) & 3u) - 1);
        const long double d = static_cast<long double>(me.c[a]) - s * box[a] - centres[j].c[a];
        d2 += d * d;
      }
      const long double reach = static_cast<long double>(c.reach0) + centres[j].radius;
      const bool other = c.only_above ? j > self : j != self;
      const bool taken = next < reference.size() && reference[next] == e;
      if (taken) ++next;
      if (std::abs(static_cast<double>(d2 - reach * reach)) < 1e-12) continue;  // round-off decides
      EXPECT_EQ(taken, other && d2 < reach * reach) << "trial " << trial << ", candidate " << j;
      found += taken;
      out_of_reach += other && !taken;
    }
    EXPECT_EQ(next, reference.size()) << "trial " << trial << ": an entry found that is not a candidate";
  }
  // Both outcomes must be common, or the comparison says little.
  EXPECT_GT(found, 5000);
  EXPECT_GT(out_of_reach, 5000);
}

// Runs of three cells gathered at once against the rows read entry by entry: every count from 0
// to the capacity in each of the three rows (random ids, and garbage in the slots past a count),
// up to nine runs anywhere in the rows, with and without image codes; exactly the expected
// entries in order, and nothing written beyond the 16 slots past them.
TEST(PairScan, CellRunsGatherExactlyTheirRowsMembersInOrder) {
  KernelScope scope;
  std::mt19937_64 rng(17);
  for (const Simd kernel : {Simd::scalar, Simd::avx512}) {
    if (!cpu_has(kernel)) continue;
    set_simd(kernel);
    for (const int cap : {4, 8, 16}) {
      ASSERT_TRUE(cell_runs_fit(cap));
      const int cells = 40;
      std::vector<std::int32_t> rows(static_cast<std::size_t>(cells * cap));
      std::vector<std::uint32_t> counts(static_cast<std::size_t>(cells));
      int checked = 0;
      for (int c0 = 0; c0 <= cap; ++c0)
        for (int c1 = 0; c1 <= cap; ++c1)
          for (int c2 = 0; c2 <= cap; ++c2, ++checked) {
            for (auto& id : rows) id = static_cast<std::int32_t>(rng() % (1u << 24));
            for (auto& n : counts) n = static_cast<std::uint32_t>(rng() % static_cast<unsigned>(cap + 1));
            CellRuns runs{rows.data(), counts.data(), cap, 0, static_cast<int>(1 + rng() % 9), {}, {}};
            const bool coded = rng() % 2 == 0;
            if (coded) runs.shift = kImageBits;
            for (int k = 0; k < runs.n; ++k) {
              runs.first[k] = static_cast<std::int32_t>(rng() % static_cast<unsigned>(cells - 2));
              runs.code[k] = coded ? static_cast<std::uint32_t>(rng() % 64) : 0u;
            }
            // The counts under test in the first run.
            counts[static_cast<std::size_t>(runs.first[0])] = static_cast<std::uint32_t>(c0);
            counts[static_cast<std::size_t>(runs.first[0]) + 1] = static_cast<std::uint32_t>(c1);
            counts[static_cast<std::size_t>(runs.first[0]) + 2] = static_cast<std::uint32_t>(c2);
            std::vector<std::uint32_t> expected;
            for (int k = 0; k < runs.n; ++k)
              for (int c = runs.first[k]; c < runs.first[k] + 3; ++c)
                for (std::uint32_t m = 0; m < counts[static_cast<std::size_t>(c)]; ++m)
                  expected.push_back(static_cast<std::uint32_t>(rows[static_cast<std::size_t>(c * cap) + m])
                                         << (coded ? kImageBits : 0) |
                                     runs.code[k]);
            constexpr std::uint32_t kGuard = 0xdeadbeefu;
            std::vector<std::uint32_t> out(expected.size() + 16 + 8, kGuard);
            const int n = gather_cell_runs(runs, out.data());
            ASSERT_EQ(n, static_cast<int>(expected.size())) << cap << " " << c0 << c1 << c2;
            ASSERT_TRUE(std::equal(expected.begin(), expected.end(), out.begin())) << cap << " " << c0 << c1 << c2;
            for (std::size_t k = expected.size() + 16; k < out.size(); ++k) ASSERT_EQ(out[k], kGuard) << k;
            std::vector<std::uint32_t> ref(expected.size() + 1, kGuard);
            ASSERT_EQ(gather_cell_runs_scalar(runs, ref.data()), n);
            ASSERT_TRUE(std::equal(expected.begin(), expected.end(), ref.begin()));
            ASSERT_EQ(ref.back(), kGuard);
          }
      EXPECT_EQ(checked, (cap + 1) * (cap + 1) * (cap + 1));
    }
  }
}

// Whole runs with either kernel: the same trajectory, bit for bit (periodic polydisperse; the
// Couette cell with glued particles and the oscillating bottom; both in boxes beyond the caches;
// the periodic cell lists).
void expect_same_run(const Config& config, std::uint64_t events) {
  if (!cpu_has(Simd::avx2)) GTEST_SKIP() << "this CPU has no AVX2";
  KernelScope scope;
  std::vector<EngineState> end;
  for (const Simd kernel : {Simd::scalar, Simd::avx2, Simd::avx512}) {
    if (!cpu_has(kernel)) continue;
    set_simd(kernel);
    Simulation sim(config);
    sim.run_events(events);
    end.push_back(sim.state());
  }
  for (std::size_t k = 1; k < end.size(); ++k) {
    ASSERT_EQ(end[0].time, end[k].time);
    EXPECT_EQ(end[0].totals.events, end[k].totals.events);
    EXPECT_EQ(end[0].totals.pair_collisions, end[k].totals.pair_collisions);
    EXPECT_EQ(end[0].totals.virial, end[k].totals.virial);
    EXPECT_EQ(end[0].totals.work, end[k].totals.work);
    for (std::size_t i = 0; i < end[0].particles.size(); ++i) {
      ASSERT_EQ(end[0].particles[i].r, end[k].particles[i].r) << i;
      ASSERT_EQ(end[0].particles[i].v, end[k].particles[i].v) << i;
      ASSERT_EQ(end[0].particles[i].w, end[k].particles[i].w) << i;
    }
  }
}

TEST(PairScan, WholeRunsAreTheSameWithEitherKernel) {
  expect_same_run(parse_config_text("", {"cell.geometry=periodic", "particles.n=600", "cell.nu=0.45", "run.seed=5",
                                         "particles.d_min=0.7", "particles.d_max=1.2", "particles.epsilon=1",
                                         "particles.mu=0"}),
                  60000);
  expect_same_run(parse_config_text("", {"run.seed=9", "top.glued=100", "bottom.mode=oscillating",
                                         "bottom.amplitude=0.5"}),
                  60000);
  // Boxes beyond the caches (N > 8192: prefetching, the look-ahead), periodic and Couette.
  expect_same_run(parse_config_text("", {"cell.geometry=periodic", "particles.n=10000", "run.seed=4",
                                         "particles.epsilon=1", "particles.mu=0"}),
                  60000);
  expect_same_run(parse_config_text("", {"run.seed=6", "particles.n=10000", "cell.r_inner=10", "cell.r_outer=22",
                                         "bottom.mode=oscillating", "bottom.amplitude=0.5"}),
                  60000);
  // The periodic cell lists, with images (the AVX-512 kernel gathers runs of cells there).
  set_neighbour_scheme(NeighbourScheme::cells);
  expect_same_run(parse_config_text("", {"cell.geometry=periodic", "particles.n=200", "run.seed=3"}), 40000);
  set_neighbour_scheme(NeighbourScheme::automatic);
}

// The comparison switches are inputs too: an unknown value is one line and exit status 2, not a
// silent fallback to another kernel or scheme.
TEST(PairScan, UnknownSwitchValuesAreRefused) {
  const std::string out = testing::scratch_path("pair-scan", "run").string();
  const std::string config = testing::empty_config_file("pair-scan");
  const std::string run = testing::shearcell_bin() + " run " + config + " --set cell.geometry=periodic" +
                          " --set run.duration=0.01 --out " + out;
  for (const auto& [env, message] :
       {std::pair<std::string, std::string>{"SHEARCELL_PAIR_KERNEL=avx3", "SHEARCELL_PAIR_KERNEL = 'avx3': must be"},
        {"SHEARCELL_NEIGHBOURS=shell", "SHEARCELL_NEIGHBOURS = 'shell': must be cells or shells"}}) {
    const testing::CommandResult r = testing::run_command(env + " " + run);
    EXPECT_EQ(r.status, 2) << env << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(out) / "run.h5")) << env;
  }
}

}  // namespace
}  // namespace shearcell

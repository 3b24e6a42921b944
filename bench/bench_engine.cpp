// Cost of the engine's hot parts and whole-run throughput (the performance issue; results and the
// goals they are measured against: docs/performance.md).
//  - the collision rule: rough Walton pair, lean elastic smooth pair, particle against a surface;
//  - pair prediction: flight::pair_contact on random pairs from neighbouring cells; gathering the
//    27 cells' members in runs of three (gather_cell_runs, AVX-512 and the scalar reference);
//  - the event queue: set/top on N = 2e3, 3e4, 1e6 with random times (a "hold" model: the top
//    particle and one random other particle get new events, as after a pair collision);
//  - whole runs: collisions/s and events/s of the periodic elastic monodisperse hard-sphere scene
//    (N = 2048 at phi = 0.40 and 0.50, N = 32000 at 0.40) and of the typical Couette cell, with and
//    without the wall log, and Couette cells (default, glued, oscillating, both) with the cell
//    lists and with neighbour shells. Every run is equilibrated first (20 collisions per particle,
//    untimed);
//  - observers: one online profile sample of the typical Couette cell, per particle.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include "checkpoints/run_file.hpp"
#include "physics/collision_rule.hpp"
#include "core/rng.hpp"
#include "core/units.hpp"
#include "physics/free_flight.hpp"
#include "engine/scheduler/pair_scan.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/scene/config.hpp"
#include "engine/scheduler/calendar_queue.hpp"
#include "engine/scheduler/event_queue.hpp"
#include "engine/simulation/simulation.hpp"

using namespace shearcell;

namespace {

constexpr int pool_size = 4096;  // a power of two: the pools are indexed with & (pool_size - 1)

Vec3 random_unit(Rng& rng) {
  for (;;) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double n = p.norm();
    if (n > 0.1 && n <= 1.0) return p / n;
  }
}

Vec3 gaussian(Rng& rng, double sigma) { return sigma * Vec3(rng.normal(), rng.normal(), rng.normal()); }

Particle random_particle(Rng& rng) {
  Particle p;
  p.radius = 0.5 * rng.uniform(0.9, 1.1);
  const double d = 2.0 * p.radius;
  p.mass = units::sphere_mass(d);
  p.inertia = p.mass * d * d / 10.0;
  p.v = gaussian(rng, 10.0);
  p.w = gaussian(rng, 10.0);
  return p;
}

// Approaching pairs at contact with their normals: what the engine hands the collision rule.
struct PairCase {
  Particle a, b;
  Vec3 n;
};

std::vector<PairCase> pair_pool() {
  Rng rng(11);
  std::vector<PairCase> pool;
  while (pool.size() < pool_size) {
    PairCase c{random_particle(rng), random_particle(rng), random_unit(rng)};
    if ((c.a.v - c.b.v).dot(c.n) < 0.0) pool.push_back(c);
  }
  return pool;
}

// ---- collision rule -----------------------------------------------------------------------

// Each iteration collides a fresh copy of a pooled pair, so the velocities do not drift; the copy
// (two 128-byte particles) is part of the measured time in all three benchmarks alike.
void BM_CollidePairRough(benchmark::State& state) {
  const auto pool = pair_pool();
  const ContactLaw law(Material{0.6, 0.5, 0.35, 100.0});
  std::size_t k = 0;
  for (auto _ : state) {
    PairCase c = pool[k++ & (pool_size - 1)];
    const CollisionResult r = collide_pair(c.a, c.b, c.n, law);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CollidePairRough);

void BM_CollidePairElasticSmooth(benchmark::State& state) {
  const auto pool = pair_pool();
  std::size_t k = 0;
  for (auto _ : state) {
    PairCase c = pool[k++ & (pool_size - 1)];
    const Vec3 j = collide_pair_elastic_smooth(c.a, c.b, c.n);
    benchmark::DoNotOptimize(j);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CollidePairElasticSmooth);

void BM_CollideWithSurface(benchmark::State& state) {
  const auto pool = pair_pool();
  const ContactLaw law(Material{0.1, 0.9, 0.35, 100.0});  // top/bottom wall material
  std::size_t k = 0;
  for (auto _ : state) {
    PairCase c = pool[k++ & (pool_size - 1)];
    const Vec3 u = c.b.v;  // a moving surface
    const CollisionResult r = collide_with_surface(c.a, c.n, u, law);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CollideWithSurface);

// ---- pair prediction ----------------------------------------------------------------------

// Random pairs as the engine meets them: the partner anywhere in the 27 cells of side 1 around
// the particle (separation up to ~2.6 <d>, so most never touch), thermal relative velocities.
// The counter "hit" is the fraction with a contact ahead.
void BM_PairContact(benchmark::State& state) {
  Rng rng(12);
  struct Case {
    Vec3 dr, dv;
  };
  // A larger pool than the others: the branch predictor must not learn the outcomes.
  constexpr std::size_t contact_pool = 1 << 16;
  std::vector<Case> pool;
  while (pool.size() < contact_pool) {
    const Vec3 dr(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
    if (dr.squaredNorm() < 1.0) continue;  // no overlaps
    pool.push_back({dr, gaussian(rng, 14.0)});
  }
  std::size_t k = 0, hits = 0;
  for (auto _ : state) {
    const Case& c = pool[k++ & (contact_pool - 1)];
    const double t = flight::pair_contact(c.dr, c.dv, 1.0);
    hits += t != flight::never;
    benchmark::DoNotOptimize(t);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["hit"] = static_cast<double>(hits) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PairContact);

// A prediction's candidates from nine runs of three cells (rows of 8, the typical cell's
// capacity; ~1.3 particles per cell, as there), the runs' cells random in a grid of 8192 cells
// (within the caches): Arg(0) the scalar reference, Arg(1) the AVX-512 kernel. Items: runs.
void BM_GatherCellRuns(benchmark::State& state) {
  const Simd kernel = state.range(0) == 0 ? Simd::scalar : Simd::avx512;
  if (!cpu_has(kernel)) {
    state.SkipWithError("this CPU has no AVX-512");
    return;
  }
  const Simd saved = simd();
  set_simd(kernel);
  constexpr int cells = 8192, cap = 8;
  Rng rng(13);
  std::vector<std::int32_t> rows(static_cast<std::size_t>(cells * cap));
  std::vector<std::uint32_t> counts(cells);
  for (auto& id : rows) id = static_cast<std::int32_t>(rng.uniform(0.0, 2000.0));
  // Poisson counts of mean 1.3, at most the capacity.
  for (auto& n : counts) {
    const double limit = std::exp(-1.3);
    double prod = rng.uniform(0.0, 1.0);
    std::uint32_t k = 0;
    while (prod > limit && k < cap) {
      prod *= rng.uniform(0.0, 1.0);
      ++k;
    }
    n = k;
  }
  std::vector<CellRuns> pool(pool_size);
  for (CellRuns& r : pool) {
    r = CellRuns{rows.data(), counts.data(), cap, 0, 9, {}, {}};
    for (int k = 0; k < 9; ++k) r.first[k] = static_cast<std::int32_t>(rng.uniform(0.0, cells - 3.0));
  }
  std::vector<std::uint32_t> out(27 * cap + 16);
  std::size_t k = 0, gathered = 0;
  for (auto _ : state) {
    const int n = gather_cell_runs(pool[k++ & (pool_size - 1)], out.data());
    gathered += static_cast<std::size_t>(n);
    benchmark::DoNotOptimize(out.data());
  }
  set_simd(saved);
  state.SetItemsProcessed(9 * state.iterations());
  state.counters["candidates"] = static_cast<double>(gathered) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_GatherCellRuns)->Arg(0)->Arg(1);

// ---- event queue --------------------------------------------------------------------------

// N particles with random event times; each iteration takes the top event, gives its owner a new
// one a random interval later (the mean interval between events of one particle is N times the
// mean interval between events, scaled to 1 here) and gives a random other particle a new one
// too, as a pair collision does for its two particles: two set() and one top() per iteration.
template <class Queue>
void run_queue(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  Rng rng(13);
  Queue q;
  q.reset(n);
  for (std::size_t i = 0; i < n; ++i)
    q.set(static_cast<std::int32_t>(i), Event{rng.uniform(), EventKind::pair, 0, 0, 0});
  // Pre-drawn intervals and partners: the generator stays out of the measured loop.
  constexpr std::size_t draws = 1 << 16;
  std::vector<double> dt(draws);
  std::vector<std::int32_t> other(draws);
  for (std::size_t k = 0; k < draws; ++k) {
    dt[k] = -std::log(1.0 - rng.uniform());
    other[k] = static_cast<std::int32_t>(rng.next() % n);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const Event& top = q.top();
    const double t = top.t;
    const std::int32_t i = top.owner;
    const std::size_t m = k++ & (draws - 1);
    const std::int32_t j = other[m] == i ? (i + 1) % static_cast<std::int32_t>(n) : other[m];
    q.set(i, Event{t + dt[m], EventKind::pair, i, j, 0});
    q.set(j, Event{t + dt[(m + 1) & (draws - 1)], EventKind::pair, j, i, 0});
  }
  state.SetItemsProcessed(state.iterations());
}
// The indexed 4-ary heap (the calendar's reference) and the calendar queue the engine uses.
void BM_EventQueue(benchmark::State& state) { run_queue<EventQueue>(state); }
void BM_CalendarQueue(benchmark::State& state) { run_queue<CalendarQueue>(state); }
BENCHMARK(BM_EventQueue)->Arg(2000)->Arg(30000)->Arg(1000000);
BENCHMARK(BM_CalendarQueue)->Arg(2000)->Arg(30000)->Arg(1000000);

// ---- the machine's memory latency ---------------------------------------------------------

// One dependent load after another through a random cycle over `range(0)` KiB of 64-byte lines:
// the latency of the level of the memory hierarchy that holds that much (L2, L3, main memory).
// The N = 10^6 run is bound by this: its data (380 MB) are in main memory, and each collision
// waits for several such loads in sequence (docs/journal/performance-rounds.md §9.3).
void BM_MemoryLatency(benchmark::State& state) {
  const std::size_t lines = static_cast<std::size_t>(state.range(0)) * 1024 / 64;
  struct alignas(64) Line {
    std::size_t next;
  };
  std::vector<Line> memory(lines);
  std::vector<std::size_t> order(lines);
  for (std::size_t k = 0; k < lines; ++k) order[k] = k;
  shearcell::Rng rng(7);
  for (std::size_t k = lines - 1; k > 0; --k) std::swap(order[k], order[rng.next() % (k + 1)]);
  for (std::size_t k = 0; k < lines; ++k) memory[order[k]].next = order[(k + 1) % lines];
  std::size_t at = order[0];
  for (auto _ : state) {
    for (int k = 0; k < 256; ++k) at = memory[at].next;
    benchmark::DoNotOptimize(at);
  }
  state.SetItemsProcessed(256 * state.iterations());
}
BENCHMARK(BM_MemoryLatency)->Arg(256)->Arg(4096)->Arg(32768)->Arg(262144)->Unit(benchmark::kNanosecond);

// Loads in a fixed random order over 256 MiB, each one's address depending on the value the one
// before returned (as an event's on its predecessor's), the line range(0) steps ahead requested
// by a prefetch (0: none); range(1) = 1 visits the 64 lines of one 4-KiB page (in random order)
// before moving to another random page. On the VM of docs/journal/performance-rounds.md §10.2 a prefetch saves
// the wait only while fewer than ~1000 other pages were touched in between: with random pages a
// load costs 12 ns 16-256 loads after its prefetch, 23 ns 1024 after, 54 ns 2048 after; with
// page-grouped lines 7-9 ns up to 2048; without a prefetch, 4-KiB locality alone takes it from
// ~210 to ~55 ns (the rest is the page walk).
void BM_PrefetchDistance(benchmark::State& state) {
  const std::size_t ahead = static_cast<std::size_t>(state.range(0));
  const bool paged = state.range(1) != 0;
  const std::size_t lines = (std::size_t{256} << 20) / 64, steps = std::size_t{1} << 20;
  struct alignas(64) Line {
    std::uint64_t value;
  };
  std::vector<Line> memory(lines, Line{0});
  std::vector<std::uint32_t> order(steps + ahead);
  shearcell::Rng rng(11);
  for (std::size_t k = 0; k < order.size(); k += 64) {
    const std::uint32_t page = static_cast<std::uint32_t>(rng.next() % (lines / 64));
    std::uint32_t slot[64];
    for (std::uint32_t q = 0; q < 64; ++q) slot[q] = q;
    for (std::uint32_t q = 63; q > 0; --q) std::swap(slot[q], slot[rng.next() % (q + 1)]);
    for (std::size_t q = 0; q < 64 && k + q < order.size(); ++q)
      order[k + q] = paged ? page * 64 + slot[q] : static_cast<std::uint32_t>(rng.next() % lines);
  }
  for (auto _ : state) {
    std::uint64_t v = 0;
    for (std::size_t k = 0; k < steps; ++k) {
      if (ahead > 0) __builtin_prefetch(memory.data() + order[k + ahead]);
      v = memory[order[k] + (v >> 63)].value;  // the address waits for the previous value
    }
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps) * state.iterations());
}
BENCHMARK(BM_PrefetchDistance)
    ->ArgsProduct({{0, 16, 256, 1024, 2048, 16384}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// ---- whole runs ---------------------------------------------------------------------------

std::vector<std::string> periodic_keys(int n, double nu) {
  return {"cell.geometry=periodic", "particles.n=" + std::to_string(n), "cell.nu=" + std::to_string(nu),
          "particles.d_min=1",      "particles.d_max=1",                "particles.epsilon=1",
          "particles.mu=0"};
}

// An equilibrated simulation per configuration, built once per process (the 32000-particle one
// takes seconds to pack and equilibrate), shared by the benchmarks of that configuration. The
// observers a benchmark adds stay registered, so each configuration has one benchmark only.
// `scheme`: the neighbour finding asked for (the engine is chosen when the simulation is built).
Simulation& equilibrated(const std::vector<std::string>& keys, NeighbourScheme scheme = NeighbourScheme::automatic) {
  static std::map<std::pair<std::vector<std::string>, NeighbourScheme>, std::unique_ptr<Simulation>> cache;
  auto& sim = cache[{keys, scheme}];
  if (!sim) {
    set_neighbour_scheme(scheme);
    sim = std::make_unique<Simulation>(parse_config_text("", keys));
    set_neighbour_scheme(NeighbourScheme::automatic);
    const std::uint64_t target = sim->totals().collisions() + 20 * sim->particles().size();
    while (sim->totals().collisions() < target) sim->run_events(10000);
  }
  return *sim;
}

// Runs `chunk` events per iteration (stale predictions included, so fewer counted events) and
// reports collisions/s and events/s per second of process CPU time, which a shared machine
// disturbs less than the wall clock.
void run_chunks(benchmark::State& state, Simulation& sim, std::uint64_t chunk) {
  const Totals before = sim.totals();
  for (auto _ : state) sim.run_events(chunk);
  const Totals& after = sim.totals();
  const auto c = static_cast<double>(after.collisions() - before.collisions());
  const auto e = static_cast<double>(after.events - before.events);
  state.counters["collisions/s"] = benchmark::Counter(c, benchmark::Counter::kIsRate);
  state.counters["events/s"] = benchmark::Counter(e, benchmark::Counter::kIsRate);
  state.counters["collisions/event"] = c / e;
  state.counters["N"] = static_cast<double>(sim.particles().size());
}

void BM_RunPeriodic(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double nu = static_cast<double>(state.range(1)) / 100.0;
  run_chunks(state, equilibrated(periodic_keys(n, nu)), 200000);
}
BENCHMARK(BM_RunPeriodic)
    ->ArgNames({"N", "phi%"})
    ->Args({2048, 40})
    ->Args({2048, 50})
    ->Args({32000, 40})
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ;

// The typical Couette cell (the default configuration: N = 2000, R_i = 8, R_o = 12, nu = 0.40).
void BM_RunCouette(benchmark::State& state) {
  run_chunks(state, equilibrated({}), 100000);
}
BENCHMARK(BM_RunCouette)->Iterations(10)->Unit(benchmark::kMillisecond);

// Couette cells with the cell lists (scheme 0) and neighbour shells (1), the same trajectory:
// the default cell (scene 0), 100 glued particles (1), an oscillating bottom (2: the default
// scheme there is the cell lists), both (3: the typical cell of the performance issue).
void BM_RunCouetteNeighbours(benchmark::State& state) {
  const std::vector<std::vector<std::string>> scenes = {
      {}, {"top.glued=100"}, {"bottom.mode=oscillating"}, {"top.glued=100", "bottom.mode=oscillating"}};
  const auto scheme = state.range(0) == 0 ? NeighbourScheme::cells : NeighbourScheme::shells;
  run_chunks(state, equilibrated(scenes.at(static_cast<std::size_t>(state.range(1))), scheme), 100000);
}
BENCHMARK(BM_RunCouetteNeighbours)
    ->ArgNames({"shells", "scene"})
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}})
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond);

// A fresh temporary directory for a benchmark's run file (the benchmark removes it), and a run
// file there for the simulation's observers.
std::filesystem::path scratch_dir(const std::string& tag) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("shearcell-bench-" + tag + "-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}
RunFileWriter scratch_run_file(const Simulation& sim, const std::filesystem::path& dir) {
  RunHeader header;
  header.config = to_ini(sim.config());
  header.n_particles = static_cast<int>(sim.particles().size());
  return RunFileWriter::create(dir / "run.h5", header, RunLayout{});
}

// The same cell and trajectory (observing never changes it) with every wall collision logged to
// a run file in a temporary directory: the log's overhead against BM_RunCouette.
void BM_RunCouetteWallLog(benchmark::State& state) {
  // A separate copy of the equilibrated state (the cache key differs by a key that changes
  // nothing in the dynamics), so the wall log stays attached to this one only.
  Simulation& sim = equilibrated({"output.log_walls=all"});
  const std::filesystem::path dir = scratch_dir("log");
  RunFileWriter writer = scratch_run_file(sim, dir);
  WallLogObserver log(writer, sim.config().output.log_walls);
  sim.add_observer(&log);
  const std::uint64_t records0 = writer.lengths().walls;
  run_chunks(state, sim, 100000);
  const std::uint64_t records = writer.lengths().walls - records0;
  writer.close();  // inside the run's share of the cost: the last buffered records are written
  state.counters["records"] = static_cast<double>(records);
  state.counters["file_bytes"] = static_cast<double>(std::filesystem::file_size(dir / "run.h5"));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RunCouetteWallLog)->Iterations(10)->Unit(benchmark::kMillisecond);


// ---- observers ----------------------------------------------------------------------------

// One online profile sample (docs/run-file.md: exact sphere volumes in 10 y bins and 4 radial shells, the
// default bins) of the equilibrated typical Couette cell, per particle: at the default
// profile_dt = T_w/10 the program takes ~4 particle-samples per collision. Every sample is at
// the same instant, inside one window, so nothing is written.
void BM_ProfileSample(benchmark::State& state) {
  Simulation& sim = equilibrated({"output.log_walls=none"});
  const std::filesystem::path dir = scratch_dir("profile");
  {
    RunFileWriter writer = scratch_run_file(sim, dir);
    const Scene& s = sim.scene();
    ProfileObserver profiles(writer, s, profile_y_edges(s, sim.config().output.ybins),
                             profile_r_edges(s, sim.config().output.rbins), sim.config().output.profile_window,
                             1.0, [](double) { return 0.0; });
    const SampleView view(sim.time(), sim.particles());
    for (auto _ : state) profiles.sample(view.time(), view);
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(view.size()));
    writer.close();
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ProfileSample)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

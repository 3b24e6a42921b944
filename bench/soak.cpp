// Long-run soak of the full Couette cell (reliability issue, part 4): the typical cell with glued
// particles on the rotating top and the oscillating bottom (rough inelastic walls, velocity-dependent
// restitution) run for a given number of events in chunks. After every chunk it checks, from the
// particles streamed to the current time and from references that do not go through the engine's
// wall types (tests/support):
//  * the worst pair overlap (all pairs, brute force), relative to <d>;
//  * every particle inside the cell with its radius: between the cylinders, above the bottom wall
//    at its position y_b(t) (long double phase), below the top; off every glued sphere;
//  * every wall and glued contact of the chunk on its wall at its instant (ContactChecker);
//  * no NaN or infinity, simulated time advancing;
//  * the balances of tests/test_walls_balance.cpp: angular momentum about the axis,
//    |L(t) - L(0) - sum of wall and glued angular impulses| / sum of their magnitudes, and energy,
//    |E(t) - E(0) - (work of walls and glued spheres - pair dissipation)| / (|work| + dissipation).
// Half-way it writes a checkpoint through the program's own path (store_engine_state,
// CheckpointStore::save), destroys the simulation, loads the newest valid checkpoint back
// (parse_config_text of the stored INI, load_engine_state) and continues; with --verify-chunks K
// it keeps the original too and checks that both are bit-identical after each of K chunks.
// Prints one line per chunk and a summary; exit 0 when every invariant held, 1 when one was
// violated (the run stops at the first violated chunk), 2/3/4 on InputError/SimulationError/
// FileError.
//
//   soak [--config FILE] [--events N] [--chunk N] [--checkpoint-at N] [--verify-chunks K]
//        [--dir DIR] [--tolerance X] [--no-contact-check] [section.key=value ...]

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench/cpu_clock.hpp"
#include "checkpoints/checkpoint_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"
#include "tests/support/brute_force.hpp"
#include "tests/support/wall_checks.hpp"

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

// VmRSS or VmHWM (peak) of this process in MiB, from /proc/self/status.
double memory_mib(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line))
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':')
      return std::strtod(line.c_str() + n + 1, nullptr) / 1024.0;
  return -1.0;
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
template <std::size_t K>
bool same_bits(const std::array<double, K>& a, const std::array<double, K>& b) {
  for (std::size_t k = 0; k < K; ++k)
    if (!same_bits(a[k], b[k])) return false;
  return true;
}

// Every stored field of two runs, bit for bit; returns what differs ("" if nothing).
std::string compare_runs(const Simulation& a, const Simulation& b) {
  std::string diff;
  auto note = [&diff](bool same, const char* what) {
    if (!same) diff += (diff.empty() ? "" : ", ") + std::string(what);
  };
  note(same_bits(a.time(), b.time()), "time");
  const auto pa = a.particles(), pb = b.particles();
  int differ = pa.size() == pb.size() ? 0 : -1;
  for (std::size_t i = 0; differ >= 0 && i < pa.size(); ++i)
    differ += !(same_bits(pa[i].r, pb[i].r) && same_bits(pa[i].v, pb[i].v) && same_bits(pa[i].w, pb[i].w) &&
                same_bits(pa[i].t, pb[i].t) && same_bits(pa[i].t_collision, pb[i].t_collision) &&
                pa[i].counter == pb[i].counter && pa[i].cell == pb[i].cell);
  if (differ != 0) diff += (diff.empty() ? "" : ", ") + std::to_string(differ) + " particles";
  const Totals &ta = a.totals(), &tb = b.totals();
  note(ta.events == tb.events && ta.pair_collisions == tb.pair_collisions && ta.wall_collisions == tb.wall_collisions &&
           ta.glued_collisions == tb.glued_collisions && ta.cell_crossings == tb.cell_crossings,
       "event counts");
  note(same_bits(ta.work, tb.work) && same_bits(ta.work_glued, tb.work_glued) &&
           same_bits(ta.dissipated_wall, tb.dissipated_wall) && same_bits(ta.dissipated_glued, tb.dissipated_glued) &&
           same_bits(ta.dissipated_pp, tb.dissipated_pp),
       "energy totals");
  note(same_bits(ta.torque, tb.torque) && same_bits(ta.torque_glued, tb.torque_glued), "torque totals");
  note(same_bits(ta.virial, tb.virial), "virial");
  note(a.state().rng_state == b.state().rng_state, "rng state");
  return diff;
}

// What a resumed run does not reproduce by design or by round-off, without changing the
// trajectory: the stale-prediction count (a queue artefact; the resumed queue holds none of the
// old ones) and the kinetic-energy time integral (the engine re-sums its running kinetic energy
// from the particles on construction). Printed, not checked.
std::string compare_diagnostics(const Simulation& a, const Simulation& b) {
  const double ka = a.state().totals.ke_integral, kb = b.state().totals.ke_integral;
  char buf[200];
  std::snprintf(buf, sizeof buf, "stale predictions %llu vs %llu, ke integral relative difference %.2g",
                static_cast<unsigned long long>(a.totals().stale_events),
                static_cast<unsigned long long>(b.totals().stale_events), std::abs(ka - kb) / std::abs(ka));
  return buf;
}

double total_energy(std::span<const Particle> ps) { return translational_energy(ps) + rotational_energy(ps); }

struct Check {
  double pair = -1e300, wall = -1e300, glued = -1e300;  // worst overlaps, <d>
  double rel_L = 0.0, rel_E = 0.0;
  bool finite = true;
};

// The invariants of the state `sim` is in now; L0, E0 at the run's start.
Check inspect(const Simulation& sim, const std::vector<GluedParticle>& glued, const testing::BottomTrack& bottom,
              double d_mean, double L0, double E0) {
  Check c;
  const std::vector<Particle> ps = sim.streamed_particles();
  for (const Particle& p : ps) c.finite = c.finite && p.r.allFinite() && p.v.allFinite() && p.w.allFinite();
  c.pair = testing::worst_pair_overlap(sim.scene(), ps) / d_mean;
  c.wall = testing::worst_wall_overlap(sim.scene(), ps, bottom.at(sim.time())) / d_mean;
  std::vector<Vec3> centres;
  for (const GluedParticle& g : glued) centres.push_back(testing::glued_centre_reference(g, sim.scene().top_omega, sim.time()));
  for (const Particle& p : ps)
    for (std::size_t k = 0; k < glued.size(); ++k)
      c.glued = std::max(c.glued, (p.radius + glued[k].radius - (p.r - centres[k]).norm()) / d_mean);
  const Totals& t = sim.totals();
  double torque = t.torque_glued, work = t.work_glued, torque_abs = std::abs(t.torque_glued);
  for (int w = 0; w < 4; ++w) {
    torque += t.torque[w];
    work += t.work[w];
    torque_abs += std::abs(t.torque[w]);
  }
  const double dL = angular_momentum_y(ps) - L0, dE = total_energy(ps) - E0;
  c.rel_L = torque_abs > 0.0 ? std::abs(dL - torque) / torque_abs : std::abs(dL);
  const double e_scale = std::abs(work) + t.dissipated_pp;
  c.rel_E = e_scale > 0.0 ? std::abs(dE - (work - t.dissipated_pp)) / e_scale : std::abs(dE);
  return c;
}

struct Options {
  std::string config_path;
  std::vector<std::string> overrides{"top.glued=100", "bottom.mode=oscillating"};
  std::uint64_t events = 100'000'000, chunk = 1'000'000;
  std::optional<std::uint64_t> checkpoint_at;
  int verify_chunks = 3;
  std::string dir = "soak-run";
  double tolerance = 1e-9;
  bool contact_check = true;
};

std::uint64_t parse_count(const std::string& flag, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end != '\0' || !(x >= 0.0) || x > 1e18 || x != std::floor(x))
    throw InputError(flag + " " + v + ": expected a non-negative whole number (e.g. 1e8)");
  return static_cast<std::uint64_t>(x);
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&]() -> const char* {
      if (k + 1 >= argc) throw InputError(a + ": missing value");
      return argv[++k];
    };
    if (a == "--config") o.config_path = value();
    else if (a == "--events") o.events = parse_count(a, value());
    else if (a == "--chunk") o.chunk = parse_count(a, value());
    else if (a == "--checkpoint-at") o.checkpoint_at = parse_count(a, value());
    else if (a == "--verify-chunks") o.verify_chunks = static_cast<int>(parse_count(a, value()));
    else if (a == "--dir") o.dir = value();
    else if (a == "--tolerance") {
      const char* v = value();
      char* end = nullptr;
      o.tolerance = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(o.tolerance > 0.0)) throw InputError("--tolerance " + std::string(v) + ": expected a positive number");
    } else if (a == "--no-contact-check") o.contact_check = false;
    else if (a.find('=') != std::string::npos && a[0] != '-') o.overrides.push_back(a);
    else throw InputError("unknown argument " + a + " (see the comment at the top of bench/soak.cpp)");
  }
  if (o.chunk == 0) throw InputError("--chunk 0: must be positive");
  if (o.events == 0) throw InputError("--events 0: must be positive");
  if (!o.checkpoint_at) o.checkpoint_at = o.events / 2 / o.chunk * o.chunk;
  return o;
}

// One simulation with its contact checker.
struct Leg {
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<testing::ContactChecker> contacts;
  Leg(std::unique_ptr<Simulation> s, const std::vector<GluedParticle>& glued, bool check) : sim(std::move(s)) {
    if (check) {
      contacts = std::make_unique<testing::ContactChecker>(*sim, glued);
      sim->add_observer(contacts.get());
    }
  }
  double worst_contact() const {
    if (!contacts) return 0.0;
    return std::max({contacts->worst_wall[0], contacts->worst_wall[1], contacts->worst_wall[2],
                     contacts->worst_wall[3], contacts->worst_glued});
  }
};

int soak(const Options& o) {
  const Config config = load_config(o.config_path, o.overrides);
  std::printf("soak: config %s + %zu overrides; %.4g events in chunks of %.3g, checkpoint at %.4g, %d verify chunks\n",
              o.config_path.empty() ? "(defaults)" : o.config_path.c_str(), o.overrides.size(),
              static_cast<double>(o.events), static_cast<double>(o.chunk), static_cast<double>(*o.checkpoint_at),
              o.verify_chunks);
  for (const std::string& s : o.overrides) std::printf("soak:   %s\n", s.c_str());

  const double cpu_start = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
  auto first = std::make_unique<Simulation>(config);
  const std::vector<GluedParticle> glued = first->state().glued;
  Leg leg(std::move(first), glued, o.contact_check);
  const testing::BottomTrack bottom(config);
  double d_mean = 0.0;
  for (const Particle& p : leg.sim->particles()) d_mean += 2.0 * p.radius;
  d_mean /= static_cast<double>(leg.sim->particles().size());
  const double L0 = angular_momentum_y(leg.sim->particles());
  const double E0 = total_energy(leg.sim->particles());
  std::printf("soak: N = %zu, %zu glued, <d> = %.6f, H = %.4f <d>, t0 = %.17g s, L0 = %.6g, E0 = %.6g; setup %.2f s CPU\n",
              leg.sim->particles().size(), glued.size(), d_mean, leg.sim->scene().height, leg.sim->time(), L0, E0,
              cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - cpu_start);
  std::printf("%6s %11s %10s %10s %10s %10s %10s %9s %9s %9s %8s %7s\n", "chunk", "events", "t/s", "pair", "wall",
              "glued", "contact", "rel_L", "rel_E", "ev/s_cpu", "RSS_MiB", "stale%");

  const fs::path dir(o.dir);
  std::error_code ec;
  fs::remove_all(dir / "checkpoints", ec);
  Check worst;
  double max_contact = 0.0, loop_cpu = 0.0;
  std::uint64_t loop_events = 0;
  bool ok = true, resumed = false;
  std::string resume_report = "no checkpoint (events < checkpoint point)";
  std::unique_ptr<Leg> original;  // the uninterrupted run, while verifying
  int verified = 0, verify_failed = 0;
  double t_prev = leg.sim->time();
  double chunk_duration = 0.0;  // simulated time of the last chunk
  std::uintmax_t ckpt_bytes = 0;
  int chunk_no = 0;
  while (leg.sim->totals().events < o.events) {
    if (!resumed && leg.sim->totals().events >= *o.checkpoint_at) {
      // Checkpoint through the program's path, destroy, load back.
      const double c0 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
      CheckpointStore store(dir, 3);
      CheckpointData data;
      data.t = leg.sim->time();
      data.config = to_ini(config);
      store_engine_state(*leg.sim, data);
      const CheckpointEntry entry = store.save(data);
      ckpt_bytes = fs::file_size(entry.path);
      const double c_write = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - c0;
      const double worst_contact_before = leg.worst_contact();
      if (o.verify_chunks > 0) original = std::make_unique<Leg>(std::move(leg));
      else leg = Leg(nullptr, glued, false);  // destroyed
      const double c1 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
      const LoadedCheckpoint loaded = store.load_newest_valid();
      const Config stored = parse_config_text(loaded.data.config, {});
      if (!(stored == config)) {
        std::printf("VIOLATION: the checkpoint's configuration does not read back equal to the run's\n");
        return 1;
      }
      leg = Leg(std::make_unique<Simulation>(stored, load_engine_state(loaded.data)), glued, o.contact_check);
      max_contact = std::max(max_contact, worst_contact_before);
      resumed = true;
      const std::string diff = original ? compare_runs(*original->sim, *leg.sim) : std::string();
      char buf[512];
      std::snprintf(buf, sizeof buf, "checkpoint %s at event %llu, t = %.17g s: %ju bytes (%.1f B/particle), write %.3f s CPU, "
                    "load %.3f s CPU; loaded state %s",
                    entry.path.filename().c_str(), static_cast<unsigned long long>(leg.sim->totals().events), data.t,
                    ckpt_bytes, static_cast<double>(ckpt_bytes) / leg.sim->particles().size(), c_write,
                    cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - c1, original ? (diff.empty() ? "bit-identical" : ("DIFFERS: " + diff).c_str()) : "(not compared)");
      resume_report = buf;
      std::printf("soak: %s\n", buf);
      if (!diff.empty()) {
        std::printf("VIOLATION: the resumed state differs from the original (%s)\n", diff.c_str());
        return 1;
      }
    }
    const std::uint64_t n = std::min(o.chunk, o.events - leg.sim->totals().events);
    const std::uint64_t e_before = leg.sim->totals().events, stale_before = leg.sim->totals().stale_events;
    const double t_before = leg.sim->time();
    const double t_target = t_before + chunk_duration;  // verify chunks only
    const double c0 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
    const bool original_was = original != nullptr;
    if (original) {
      // Both runs to the same simulated time: run_events counts stale predictions too, and the
      // resumed run's queue holds none of the original's old ones.
      leg.sim->run_until(t_target);
    } else {
      // Exactly n more events of the trajectory (run_events counts stale predictions too).
      const std::uint64_t target = e_before + n;
      while (leg.sim->totals().events < target) {
        const std::uint64_t seen = leg.sim->totals().events + leg.sim->totals().stale_events;
        leg.sim->run_events(target - leg.sim->totals().events);
        if (leg.sim->totals().events + leg.sim->totals().stale_events == seen) break;  // the queue ran dry
      }
    }
    const double dc = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - c0;
    loop_cpu += dc;
    loop_events += leg.sim->totals().events - e_before;
    chunk_duration = leg.sim->time() - t_before;
    if (original) {
      original->sim->run_until(t_target);
      const std::string diff = compare_runs(*original->sim, *leg.sim);
      ++verified;
      if (!diff.empty()) {
        ++verify_failed;
        std::printf("VIOLATION: after verify chunk %d the resumed run differs from the original (%s)\n", verified,
                    diff.c_str());
        ok = false;
      }
      if (verified >= o.verify_chunks) {
        max_contact = std::max(max_contact, original->worst_contact());
        const std::string diagnostics = compare_diagnostics(*original->sim, *leg.sim);
        original.reset();
        char buf[160];
        std::snprintf(buf, sizeof buf, "; original and resumed bit-identical over %d further chunks (%s)", verified,
                      verify_failed ? "FAILED" : "ok");
        resume_report += buf;
        std::printf("soak: original and resumed runs compared over %d chunks: %s; diagnostics: %s\n", verified,
                    verify_failed ? "DIFFER" : "bit-identical", diagnostics.c_str());
      }
    }
    const Check c = inspect(*leg.sim, glued, bottom, d_mean, L0, E0);
    const double contact = leg.worst_contact();
    max_contact = std::max(max_contact, contact);
    worst.pair = std::max(worst.pair, c.pair);
    worst.wall = std::max(worst.wall, c.wall);
    worst.glued = std::max(worst.glued, c.glued);
    worst.rel_L = std::max(worst.rel_L, c.rel_L);
    worst.rel_E = std::max(worst.rel_E, c.rel_E);
    worst.finite = worst.finite && c.finite;
    const bool advanced = leg.sim->time() > t_prev;
    t_prev = leg.sim->time();
    ++chunk_no;
    const std::uint64_t de = leg.sim->totals().events - e_before;
    std::printf("%6d %11llu %10.4f %10.3g %10.3g %10.3g %10.3g %9.2g %9.2g %9.3g %8.1f %7.3f\n", chunk_no,
                static_cast<unsigned long long>(leg.sim->totals().events), leg.sim->time(), c.pair, c.wall, c.glued,
                contact, c.rel_L, c.rel_E, de / std::max(dc, 1e-9), memory_mib("VmRSS"),
                100.0 * (leg.sim->totals().stale_events - stale_before) / std::max<double>(de, 1.0));
    std::fflush(stdout);
    std::string bad;
    if (c.pair > o.tolerance) bad += " pair overlap";
    if (c.wall > o.tolerance) bad += " wall penetration (escape)";
    if (c.glued > o.tolerance) bad += " glued overlap";
    if (contact > o.tolerance) bad += " contact off its wall";
    if (c.rel_L > o.tolerance) bad += " angular-momentum balance";
    if (c.rel_E > o.tolerance) bad += " energy balance";
    if (!c.finite) bad += " non-finite state";
    if (!advanced) bad += " simulated time did not advance";
    if (!original_was && de != n) bad += " the event queue ran dry";
    if (!bad.empty()) {
      std::printf("VIOLATION after chunk %d (event %llu, t = %.17g s):%s\n", chunk_no,
                  static_cast<unsigned long long>(leg.sim->totals().events), leg.sim->time(), bad.c_str());
      ok = false;
    }
    if (!ok) break;
  }
  const Totals& t = leg.sim->totals();
  std::printf("\nsoak summary\n");
  std::printf("  events %llu (pair %llu, wall %llu/%llu/%llu/%llu top/bottom/inner/outer, glued %llu, cell %llu; "
              "stale %llu), simulated t = %.6f s\n",
              static_cast<unsigned long long>(t.events), static_cast<unsigned long long>(t.pair_collisions),
              static_cast<unsigned long long>(t.wall_collisions[0]), static_cast<unsigned long long>(t.wall_collisions[1]),
              static_cast<unsigned long long>(t.wall_collisions[2]), static_cast<unsigned long long>(t.wall_collisions[3]),
              static_cast<unsigned long long>(t.glued_collisions), static_cast<unsigned long long>(t.cell_crossings),
              static_cast<unsigned long long>(t.stale_events), leg.sim->time());
  std::printf("  speed %.4g events/s CPU in the event loop (%.1f s CPU; total process CPU %.1f s incl. checks)\n",
              loop_events / std::max(loop_cpu, 1e-9), loop_cpu, cpu_seconds(CLOCK_PROCESS_CPUTIME_ID) - cpu_start);
  std::printf("  memory: RSS %.1f MiB now, peak %.1f MiB\n", memory_mib("VmRSS"), memory_mib("VmHWM"));
  std::printf("  worst pair overlap %.3g <d>, wall penetration %.3g <d>, glued overlap %.3g <d>, contact off wall %.3g <d>"
              " (tolerance %.3g)\n",
              worst.pair, worst.wall, worst.glued, max_contact, o.tolerance);
  std::printf("  worst balance residuals: angular momentum %.3g, energy %.3g (relative)\n", worst.rel_L, worst.rel_E);
  std::printf("  state finite: %s\n", worst.finite ? "yes" : "NO");
  std::printf("  resume: %s\n", resume_report.c_str());
  std::printf("soak: %s\n", ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return soak(parse_options(argc, argv));
  } catch (const InputError& e) {
    std::fprintf(stderr, "soak: %s\n", e.what());
    return 2;
  } catch (const SimulationError& e) {
    std::fprintf(stdout, "soak: FAIL: simulation error: %s\n", e.what());
    std::fprintf(stderr, "soak: %s\n", e.what());
    return 3;
  } catch (const FileError& e) {
    std::fprintf(stderr, "soak: %s\n", e.what());
    return 4;
  }
}

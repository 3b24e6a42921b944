// The event loop's own rate on a saved state: loads the newest valid checkpoint of a run
// directory (as `shearcell resume` does), then runs the engine in chunks of processed events
// (stale predictions and shell exits included, so ~0.6 collisions each in a periodic box) and prints
// each chunk's collisions per CPU second of this thread, and the mean over the second half of
// the chunks. No observers, no checkpoint writes: the loop alone. A resumed periodic run builds
// its neighbour shells afresh, so it has few shell exits until its particles have had a few
// events each and runs faster meanwhile; the second half is the steady rate when the chunks
// hold enough events per particle (docs/journal/performance-rounds.md §9.1, §11.1: at N = 10^6 chunks of 3e5
// events were all in that transient). The default chunk is therefore 3e5 events or 1.5 per
// particle, whichever is more; each chunk's line gives its events per particle. Run two builds
// side by side on the two cores (taskset), then swapped, to compare them on a shared machine.
//
//   loop_rate RUN_DIR [CHUNKS (default 14)] [EVENTS_PER_CHUNK (default max(300000, 1.5 N))]
//
// Exit status 2 for a bad command line, 3 for a simulation error, 4 for a run directory without
// a readable checkpoint.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/cpu_clock.hpp"
#include "checkpoints/checkpoint_file.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"

using namespace shearcell;

namespace {

long positive(const char* text, const char* what) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < 1)
    throw InputError(std::string(what) + " = '" + text + "': must be a whole number >= 1");
  return v;
}

int run(int argc, char** argv) {
  if (argc < 2 || argc > 4)
    throw InputError("usage: loop_rate RUN_DIR [CHUNKS] [EVENTS_PER_CHUNK]");
  const int chunks = argc > 2 ? static_cast<int>(positive(argv[2], "CHUNKS")) : 14;
  const long events_arg = argc > 3 ? positive(argv[3], "EVENTS_PER_CHUNK") : 0;
  const CheckpointStore store(argv[1], 3);
  const LoadedCheckpoint loaded = store.load_newest_valid();
  const double c0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
  Simulation sim(parse_config_text(loaded.data.config, {}), load_engine_state(loaded.data));
  std::printf("loaded %s, N = %zu, t = %.9g s, setup %.2f CPU s\n", loaded.entry.path.string().c_str(),
              sim.particles().size(), sim.time(), cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - c0);
  const std::size_t n = sim.particles().size();
  const std::uint64_t events = events_arg > 0 ? static_cast<std::uint64_t>(events_arg)
                                              : std::max<std::uint64_t>(300000, 3 * static_cast<std::uint64_t>(n) / 2);
  std::vector<double> rates;
  for (int k = 0; k < chunks; ++k) {
    const std::uint64_t before = sim.totals().collisions();
    const double t0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
    sim.run_events(events);
    const double cpu = cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - t0;
    const std::uint64_t done = sim.totals().collisions() - before;
    rates.push_back(static_cast<double>(done) / cpu);
    std::printf("chunk %d (%.1f events per particle): %llu collisions in %.3f CPU s: %.4g collisions/s\n", k,
                static_cast<double>(events) / static_cast<double>(std::max<std::size_t>(n, 1)),
                static_cast<unsigned long long>(done), cpu, rates.back());
  }
  double sum = 0.0;
  const std::size_t from = rates.size() / 2;
  for (std::size_t k = from; k < rates.size(); ++k) sum += rates[k];
  std::printf("steady (chunks %zu-%zu): %.4g collisions/s\n", from, rates.size() - 1,
              sum / static_cast<double>(rates.size() - from));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const InputError& e) {
    std::fprintf(stderr, "loop_rate: %s\n", e.what());
    return 2;
  } catch (const SimulationError& e) {
    std::fprintf(stderr, "loop_rate: %s\n", e.what());
    return 3;
  } catch (const FileError& e) {
    std::fprintf(stderr, "loop_rate: %s\n", e.what());
    return 4;
  }
}

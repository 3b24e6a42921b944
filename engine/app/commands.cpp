#include "engine/app/commands.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/core/error.hpp"
#include "engine/core/json.hpp"
#include "engine/scene/config.hpp"
#include "engine/simulation/simulation.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

JsonObject summary(const Simulation& sim) {
  const Totals& t = sim.totals();
  JsonObject events;
  events.add("pair", static_cast<unsigned long long>(t.pair_collisions))
      .add("wall_top", static_cast<unsigned long long>(t.wall_collisions[0]))
      .add("wall_bottom", static_cast<unsigned long long>(t.wall_collisions[1]))
      .add("wall_inner", static_cast<unsigned long long>(t.wall_collisions[2]))
      .add("wall_outer", static_cast<unsigned long long>(t.wall_collisions[3]))
      .add("glued", static_cast<unsigned long long>(t.glued_collisions))
      .add("cell", static_cast<unsigned long long>(t.cell_crossings))
      .add("stale", static_cast<unsigned long long>(t.stale_events))
      .add("total", static_cast<unsigned long long>(t.events));
  unsigned long long walls = t.glued_collisions;
  for (auto w : t.wall_collisions) walls += w;
  const auto ps = sim.particles();
  JsonObject o;
  o.add("time", sim.time())
      .add("particles", static_cast<int>(ps.size()))
      .add("events", events)
      .add("collisions", static_cast<unsigned long long>(t.pair_collisions + walls))
      .add("wall_collisions", walls)
      .add("ke_trans", translational_energy(ps))
      .add("ke_rot", rotational_energy(ps));
  if (sim.scene().geometry == Geometry::periodic) {
    o.add("pressure", sim.pressure()).add("compressibility", sim.compressibility());
  } else {
    const double v = sim.scene().characteristic_speed();
    if (v > 0.0)
      o.add("scaled_energy", (translational_energy(ps) + rotational_energy(ps)) / ps.size() /
                                 (0.5 * (3.14159265358979323846 / 6.0) * v * v));
  }
  return o;
}

}  // namespace

int command_keys(std::ostream& out) {
  print_keys(out);
  return 0;
}

int command_run(const RunOptions& o) {
  const Config config = load_config(o.config_path, o.overrides);
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw FileError("cannot create output directory " + o.out_dir + ": " + ec.message());
  Simulation sim(config);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const double t_end = o.until ? *o.until : config.run.start_time + config.run.duration;
  const auto start = std::chrono::steady_clock::now();
  const StopReason why = sim.run_until(t_end, &g_stop);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  JsonObject s = summary(sim);
  s.add("wall_seconds", wall).add("events_per_second", sim.totals().events / std::max(wall, 1e-9));
  const fs::path file = fs::path(o.out_dir) / "summary.json";
  const fs::path tmp = fs::path(o.out_dir) / "summary.json.tmp";
  {
    std::ofstream f(tmp);
    f << s.str() << "\n";
    if (!f) throw FileError("cannot write " + tmp.string());
  }
  fs::rename(tmp, file, ec);
  if (ec) throw FileError("cannot write " + file.string() + ": " + ec.message());
  std::cout << s.str() << "\n";
  return why == StopReason::stop_requested ? kExitStopped : 0;
}

int command_resume(const RunOptions& o) {
  throw InputError("resume " + o.out_dir + ": this build has no checkpoints yet");
}

int command_info(const std::string& path, bool /*json*/, std::ostream& out) {
  fs::path p(path);
  if (fs::is_directory(p)) p /= "summary.json";
  std::ifstream f(p);
  if (!f) throw FileError("cannot read " + p.string());
  std::stringstream ss;
  ss << f.rdbuf();
  out << ss.str();
  return 0;
}

}  // namespace shearcell

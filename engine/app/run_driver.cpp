#include "engine/app/run_driver.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "engine/app/initial_from_run.hpp"
#include "engine/app/state_io.hpp"
#include "engine/core/error.hpp"
#include "engine/core/units.hpp"
#include "engine/dynamics/contact_functions.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/simulation/simulation.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

std::atomic<bool> g_interrupt{false};  // makes run_until return at the next event boundary
std::atomic<bool> g_signal{false};     // SIGINT/SIGTERM received

extern "C" void on_stop_signal(int) {
  g_signal.store(true);
  g_interrupt.store(true);
}

// Wakes the event loop for the progress line (once a second) and wall-clock checkpoints (a quarter
// of a shorter interval).
class Ticker {
 public:
  // Interrupts every `ticks` x 50 ms (the progress line: every second).
  explicit Ticker(int ticks) : thread_([this, ticks] {
      while (!done_.load()) {
        for (int k = 0; k < ticks && !done_.load(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        g_interrupt.store(true);
      }
    }) {}
  ~Ticker() {
    done_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};


RunHeader make_header(const Config& c, const std::string& config_text, const Simulation& sim) {
  const Scene& s = sim.scene();
  RunHeader h;
  h.program_version = SHEARCELL_VERSION;
  h.config = config_text;
  h.geometry = std::string(geometry_name(c.cell.geometry));
  h.n_particles = static_cast<int>(sim.particles().size());
  h.r_inner = s.r_inner;
  h.r_outer = s.r_outer;
  h.height = s.height;
  h.y_top = s.y_top;
  h.box = {s.box.x(), s.box.y(), s.box.z()};
  h.top_omega = s.top_omega;
  h.bottom_omega = s.bottom_omega;
  h.bottom_mode = std::string(bottom_mode_name(c.bottom.mode));
  h.bottom_amplitude = c.bottom.amplitude;
  h.bottom_angular_frequency = c.bottom.angular_frequency;
  h.bottom_phase = c.bottom.phase;
  h.wall_period = c.wall_period();
  h.t_start = sim.time();
  h.t_end = sim.time();
  std::string walls;
  for (int w = 0; w < 4; ++w)
    if (c.output.log_walls[w]) {
      if (!walls.empty()) walls += ',';
      walls += wall_name(static_cast<WallId>(w));
    }
  h.walls_logged = walls;
  return h;
}

// One run in progress: the simulation, the run file and its observers.
class Run {
 public:
  Run(fs::path dir, Config config, std::string config_text, Simulation sim, RunFileWriter writer)
      : dir_(std::move(dir)), config_(std::move(config)), config_text_(std::move(config_text)),
        sim_(std::move(sim)), writer_(std::move(writer)), store_(dir_, config_.run.checkpoint_keep) {
    const Scene& s = sim_.scene();
    if (s.bottom_mode == BottomMode::stress) {
      controller_ = std::make_unique<ControllerObserver>(writer_);
      const ControllerState& st = sim_.controller();
      const double dtau = config_.bottom.dtau;
      controller_->set_last({st.steps > 0 ? st.origin + (st.steps - 1) * dtau : sim_.time(),
                             st.steps > 0 ? st.y : 0.0, st.v, 0.0});
    }
    ControllerObserver* ctl = controller_.get();
    auto bottom = [&s, ctl](double t) { return ctl ? ctl->position(t) : s.bottom_at(t); };
    // Observers are added in a fixed order: a checkpoint stores their sampling indices in it.
    if (s.geometry == Geometry::couette) {
      wall_log_ = std::make_unique<WallLogObserver>(writer_, config_.output.log_walls);
      sim_.add_observer(wall_log_.get());
    }
    series_ = std::make_unique<SeriesObserver>(writer_, s, sim_.totals(), config_.output.series_dt, bottom);
    sim_.add_observer(series_.get());
    if (s.geometry == Geometry::couette) {
      profiles_ = std::make_unique<ProfileObserver>(writer_, s, profile_y_edges(s, config_.output.ybins),
                                                    profile_r_edges(s, config_.output.rbins),
                                                    config_.output.profile_window, config_.output.profile_dt, bottom);
      sim_.add_observer(profiles_.get());
    }
    if (config_.output.snapshot_dt > 0.0) {
      snapshots_ = std::make_unique<SnapshotObserver>(writer_, config_.output.snapshot_dt);
      sim_.add_observer(snapshots_.get());
    }
    if (controller_) sim_.add_observer(controller_.get());
  }

  void restore_observers(const CheckpointData& data) {
    if (profiles_) profiles_->load(data);
  }

  void checkpoint() {
    writer_.set_t_end(sim_.time());
    CheckpointData data;
    data.t = sim_.time();
    data.config = config_text_;
    data.run_lengths = writer_.flush();
    sim_.release_rebuildable();
    store_engine_state(sim_, data);
    if (profiles_) profiles_->save(data);
    store_.save(data);
  }

  int go(double t_end, bool progress) {
    install_stop_handlers();
    const bool tty = progress && isatty(STDERR_FILENO);
    const double every = config_.run.checkpoint_every;
    double next_ckpt = every > 0.0 ? (std::floor(sim_.time() / every) + 1.0) * every : INFINITY;
    const auto start = std::chrono::steady_clock::now();
    auto last_ckpt_wall = start;
    const double t0 = sim_.time();
    const std::uint64_t e0 = sim_.totals().events;
    std::unique_ptr<Ticker> ticker;
    if (tty || config_.run.checkpoint_wall > 0.0) {
      // Every second, or a quarter of a shorter wall-clock checkpoint interval (at least 50 ms).
      const double wall = config_.run.checkpoint_wall > 0.0 ? config_.run.checkpoint_wall : 1.0;
      ticker = std::make_unique<Ticker>(std::clamp(static_cast<int>(wall / 4.0 / 0.05), 1, 20));
    }
    while (true) {
      const double segment_end = std::min(t_end, next_ckpt);
      const StopReason why = sim_.run_until(segment_end, &g_interrupt);
      if (why == StopReason::reached_end) {
        if (sim_.time() >= t_end) break;
        checkpoint();
        next_ckpt += every;
        continue;
      }
      g_interrupt.store(false);
      if (g_signal.load()) {
        ticker.reset();
        checkpoint();
        writer_.close();
        if (tty) std::cerr << "\n";
        std::cerr << "shearcell: stopped by signal at t = " << sim_.time() << " s; checkpoint written, continue with "
                  << "`shearcell resume " << dir_.string() << "`\n";
        return kExitStopped;
      }
      const auto now = std::chrono::steady_clock::now();
      if (config_.run.checkpoint_wall > 0.0 &&
          std::chrono::duration<double>(now - last_ckpt_wall).count() >= config_.run.checkpoint_wall) {
        checkpoint();
        last_ckpt_wall = now;
      }
      if (tty) {
        const double wall = std::chrono::duration<double>(now - start).count();
        const double rate = (sim_.totals().events - e0) / std::max(wall, 1e-9);
        const double speed = (sim_.time() - t0) / std::max(wall, 1e-9);
        const double eta = speed > 0.0 ? (t_end - sim_.time()) / speed : INFINITY;
        std::fprintf(stderr, "\rshearcell: t = %.4g / %.4g s  %.3g events/s  ETA %.0f s   ", sim_.time(), t_end, rate,
                     eta);
      }
    }
    ticker.reset();
    if (profiles_) profiles_->close_complete_window(sim_.time());
    checkpoint();
    writer_.close();
    if (tty) std::fprintf(stderr, "\n");
    return 0;
  }

  const Simulation& sim() const { return sim_; }
  void rename_run_file(const fs::path& to) { writer_.rename(to); }

 private:
  fs::path dir_;
  Config config_;
  std::string config_text_;
  Simulation sim_;
  RunFileWriter writer_;
  CheckpointStore store_;
  std::unique_ptr<WallLogObserver> wall_log_;
  std::unique_ptr<SeriesObserver> series_;
  std::unique_ptr<ProfileObserver> profiles_;
  std::unique_ptr<SnapshotObserver> snapshots_;
  std::unique_ptr<ControllerObserver> controller_;
};

RunLayout make_layout(const Config& c, const Simulation& sim) {
  RunLayout layout;
  const Scene& s = sim.scene();
  if (s.geometry == Geometry::couette) {
    layout.y_edges = profile_y_edges(s, c.output.ybins);
    layout.r_edges = profile_r_edges(s, c.output.rbins);
  }
  for (const Particle& p : sim.particles()) layout.diameters.push_back(2.0 * p.radius);
  for (const GluedParticle& g : sim.glued()) {
    layout.glued.x.push_back(g.c0.x());
    layout.glued.y.push_back(g.c0.y());
    layout.glued.z.push_back(g.c0.z());
    layout.glued.d.push_back(2.0 * g.radius);
  }
  return layout;
}

// Before a resume changes anything in DIR/run.h5: the file must be this run's, with the layout its
// configuration gives (a run.h5 copied from another run, or damaged, would otherwise be cut to the
// checkpoint's lengths and fail at its first profile window or snapshot). `from`: what the
// configuration came from, for the message.
void check_run_file_matches(const fs::path& file, const RunFileWriter& writer, const std::string& config_text,
                            const std::string& from, const Config& c, const Simulation& sim) {
  const auto refuse = [&](const std::string& what) {
    throw FileError(file.string() + ": " + what + " (a run file from another run, or damaged?): not resumed");
  };
  if (writer.header().config != config_text) refuse("its configuration is not the one " + from + " holds");
  const RunLayout layout = make_layout(c, sim);
  const auto bins = [](const std::vector<double>& edges) { return edges.size() >= 2 ? int(edges.size()) - 1 : 0; };
  const auto count = [&](const char* what, int in_file, int expected) {
    if (in_file != expected)
      refuse("it has " + std::to_string(in_file) + " " + what + ", the configuration gives " + std::to_string(expected));
  };
  count("profile y bins", writer.ybins(), bins(layout.y_edges));
  count("profile shells", writer.rbins(), bins(layout.r_edges));
  count("particles per snapshot", writer.snapshot_particles(), static_cast<int>(layout.diameters.size()));
}

double end_time(const Config& c, const RunOptions& o) {
  if (o.until && !std::isfinite(*o.until))
    throw InputError("--until " + std::to_string(*o.until) + ": must be a finite time in s");
  if (o.until && *o.until > c.latest_time()) {
    std::ostringstream msg;
    msg << "--until " << *o.until << ": beyond the " << c.latest_time() << " s this run can reach ("
        << c.latest_time_reason() << ")";
    throw InputError(msg.str());
  }
  return o.until ? *o.until : c.run.start_time + c.run.duration;
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

namespace {

// A packing close to jamming starts the run among clusters of spheres a few 1e-6 <d> apart, whose
// dissipative collisions can all but stop simulated time (in the default cell at nu = 0.55 the
// first packing did not reach 0.02 s in 60 s of CPU). The packing relaxes such a state again with
// wider gaps (initial_particles, and relax_positions for a change of height of init.from); where
// that does not converge (far denser, or N > 40000), or a state read from another run is nearly
// jammed as it stands, this says so once before the run begins, and the run goes on as asked.
void warn_if_nearly_jammed(const Simulation& sim) {
  // The stall is dissipative: elastic, smooth spheres between elastic, smooth walls (or in a
  // periodic box) open such a start themselves (a periodic box of 200 at nu = 0.62, 5.2 near
  // contacts per sphere: 0.01 s in 3.4e4 events).
  const Scene& sc = sim.scene();
  if (!sc.dissipates()) return;
  const double z = near_contacts_per_sphere(sc, sim.particles(), sim.time(), kNearContactGap);
  if (!(z > kNearlyJammed)) return;
  std::ostringstream m;
  m.precision(3);
  // The free particles' volume fraction (cell.nu, or what cell.height or cell.box give).
  double volume = 0.0;
  for (const Particle& p : sim.particles()) volume += 4.0 / 3.0 * units::pi * p.radius * p.radius * p.radius;
  const std::string& from = sim.config().init.from;
  m << "shearcell: warning: the " << (from.empty() ? "packed initial state" : "initial state from init.from = " + from)
    << " at a volume fraction of " << volume / sc.packing_volume()
    << " is nearly jammed (" << z << " neighbours per sphere closer than " << kNearContactGap
    << " <d>): the run may advance very slowly in simulated time"
    << (sc.geometry == Geometry::couette && !(sim.config().run.tc > 0.0)
            ? " (the TC model, run.tc = 1e-6, lets such a start run)"
            : "")
    << "; docs/config.md, Dense packings\n";
  std::cerr << m.str();
}

// A new run's simulation: packed from the seed, or from another run's state (init.from), whose
// configuration then names the file read (what the run file records).
Simulation new_simulation(Config& config) {
  if (config.init.from.empty()) {
    Simulation sim(config);
    warn_if_nearly_jammed(sim);
    return sim;
  }
  StateFromRun start = state_from_run(config);
  config = start.config;
  Simulation sim(config, std::move(start.state));
  warn_if_nearly_jammed(sim);
  return sim;
}

}  // namespace

int start_run(const RunOptions& o) {
  Config config = load_config(o.config_path, o.overrides);
  const fs::path dir(o.out_dir);
  const fs::path file = dir / "run.h5";
  std::error_code ec;
  if (fs::exists(file, ec))
    throw InputError("--out " + o.out_dir + " already holds a run (run.h5): continue it with `shearcell resume " +
                     o.out_dir + "` or choose another directory");
  fs::create_directories(dir, ec);
  if (ec) throw FileError("cannot create output directory " + o.out_dir + ": " + ec.message());
  const double t_end = end_time(config, o);
  if (!(t_end >= config.run.start_time))
    throw InputError("--until " + std::to_string(t_end) + ": must be >= run.start_time (" +
                     std::to_string(config.run.start_time) + " s)");
  Simulation sim = new_simulation(config);
  const std::string text = to_ini(config);
  // The run file takes its name only after the first checkpoint exists, so a run killed while
  // starting leaves no run.h5 and can simply be started again; one that has a run.h5 can always
  // be resumed.
  const fs::path part = dir / "run.h5.part";
  std::optional<Run> run;
  try {
    RunFileWriter writer = RunFileWriter::create(part, make_header(config, text, sim), make_layout(config, sim));
    run.emplace(dir, config, text, std::move(sim), std::move(writer));
    run->checkpoint();
    run->rename_run_file(file);
  } catch (const FileError&) {
    // Nothing of a run that never got going stays behind (disk full, read-only directory).
    run.reset();
    fs::remove(part, ec);
    fs::remove(fs::path(part.string() + ".journal"), ec);
    fs::remove_all(dir / "checkpoints", ec);
    throw;
  }
  return run->go(t_end, o.progress);
}

int resume_run(const RunOptions& o) {
  const fs::path dir(o.out_dir);
  const fs::path file = dir / "run.h5";
  std::error_code ec;
  if (!fs::exists(file, ec)) throw FileError(file.string() + ": no run here (no run.h5)");
  const RunHeader header = RunFileReader(file).header();
  Config stored = parse_config_text(header.config, {});
  CheckpointStore store(dir, stored.run.checkpoint_keep);
  std::optional<LoadedCheckpoint> loaded;
  try {
    loaded = store.load_newest_valid();
  } catch (const FileError& e) {
    std::cerr << "shearcell: no usable checkpoint (" << e.what() << "); starting again from t = "
              << stored.run.start_time << " s with the stored configuration\n";
  }
  if (!loaded) {
    Simulation sim = new_simulation(stored);
    RunFileWriter writer = RunFileWriter::open_append(file);
    check_run_file_matches(file, writer, header.config, "its own header", stored, sim);
    writer.truncate_to(RunLengths{});
    Run run(dir, stored, header.config, std::move(sim), std::move(writer));
    run.checkpoint();
    return run.go(end_time(stored, o), o.progress);
  }
  for (const auto& s : loaded->skipped)
    std::cerr << "shearcell: skipped checkpoint " << s.path.filename().string() << ": " << s.reason << "\n";
  if (!loaded->skipped.empty())
    std::cerr << "shearcell: resuming from " << loaded->entry.path.filename().string() << " (t = " << loaded->data.t
              << " s)\n";
  const Config config = parse_config_text(loaded->data.config, {});
  EngineState state = load_engine_state(loaded->data);
  // The particle arrays are consumed: freed before the engine is built, not held for the run.
  for (const char* name : {"particles.r", "particles.v", "particles.w", "particles.t", "particles.radius",
                           "particles.mass", "particles.inertia", "particles.t_collision"})
    std::vector<double>().swap(loaded->data.f64[name]);
  std::vector<std::uint64_t>().swap(loaded->data.u64["particles.counter"]);
  std::vector<std::int64_t>().swap(loaded->data.i64["particles.cell"]);
  Simulation sim(config, std::move(state));
  RunFileWriter writer = RunFileWriter::open_append(file);
  check_run_file_matches(file, writer, loaded->data.config,
                         "checkpoint " + loaded->entry.path.filename().string(), config, sim);
  writer.truncate_to(loaded->data.run_lengths);
  Run run(dir, config, loaded->data.config, std::move(sim), std::move(writer));
  run.restore_observers(loaded->data);
  loaded.reset();
  const double t_end = end_time(config, o);
  if (!(t_end >= run.sim().time())) {
    std::cerr << "shearcell: the run is already at t = " << run.sim().time() << " s (>= " << t_end << " s)\n";
    return 0;
  }
  return run.go(t_end, o.progress);
}

}  // namespace shearcell

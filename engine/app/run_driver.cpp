#include "engine/app/run_driver.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/run_file.hpp"
#include "checkpoints/h5.hpp"
#include "engine/app/initial_from_run.hpp"
#include "engine/app/run_lock.hpp"
#include "engine/app/run_status.hpp"
#include "engine/app/state_io.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "physics/contact_functions.hpp"
#include "engine/init/initial_state.hpp"
#include "engine/observers/run_observers.hpp"
#include "engine/simulation/simulation.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

std::atomic<bool> g_interrupt{false};   // makes run_until return at the next event boundary
std::atomic<bool> g_signal{false};      // SIGINT, SIGTERM or SIGHUP received: checkpoint and stop
std::atomic<bool> g_checkpoint{false};  // SIGUSR1 received: checkpoint and go on

extern "C" void on_stop_signal(int) {
  g_signal.store(true);
  g_interrupt.store(true);
}

extern "C" void on_checkpoint_signal(int) {
  g_checkpoint.store(true);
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

  // `verb`: "run" or "resume", for the start line.
  int go(double t_end, bool progress, const std::string& verb) {
    install_stop_handlers();
    const bool tty = progress && isatty(STDERR_FILENO);
    const double every = config_.run.checkpoint_every;
    double next_ckpt = every > 0.0 ? (std::floor(sim_.time() / every) + 1.0) * every : INFINITY;
    auto last_ckpt_wall = std::chrono::steady_clock::now();
    // The status lines read the totals, the stored states and the wall log's impulse sums.
    RunStatus::WallImpulse impulse;
    if (wall_log_ && config_.output.log_walls[0] && config_.output.log_walls[1])
      impulse = [log = wall_log_.get()] { return log->normal_impulse(); };
    RunStatus status(dir_, sim_, config_text_, t_end, verb, tty, impulse);
    status.start();
    // Wakes the loop for the status lines and the crawl check (at least once a second) and
    // wall-clock checkpoints (a quarter of their interval); at most every 50 ms.
    double wake = status.tick_interval();
    if (config_.run.checkpoint_wall > 0.0) wake = std::min(wake, config_.run.checkpoint_wall / 4.0);
    auto ticker = std::make_unique<Ticker>(static_cast<int>(std::clamp(wake / 0.05, 1.0, 20.0)));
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
      if (g_checkpoint.exchange(false) && !g_signal.load()) {
        checkpoint();
        status.break_line();
        std::cerr << "shearcell: checkpoint written at t = " << sim_.time() << " s (SIGUSR1); the run goes on\n";
      }
      if (g_signal.load()) {
        ticker.reset();
        checkpoint();
        writer_.close();
        status.break_line();
        std::cerr << "shearcell: stopped by signal at t = " << sim_.time() << " s; checkpoint written, continue with "
                  << "`shearcell resume " << dir_.string() << "`\n";
        status.finish();
        return kExitStopped;
      }
      const auto now = std::chrono::steady_clock::now();
      if (config_.run.checkpoint_wall > 0.0 &&
          std::chrono::duration<double>(now - last_ckpt_wall).count() >= config_.run.checkpoint_wall) {
        checkpoint();
        last_ckpt_wall = now;
      }
      status.tick();
    }
    ticker.reset();
    if (profiles_) profiles_->close_complete_window(sim_.time());
    checkpoint();
    writer_.close();
    status.break_line();
    status.finish();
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
  // A closed terminal or ssh connection (SIGHUP) stops a run as SIGTERM does: checkpoint, exit 75.
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
  // SIGUSR1 (Slurm's --signal=USR1@T): a checkpoint now, and the run goes on.
  struct sigaction usr {};
  usr.sa_handler = on_checkpoint_signal;
  sigemptyset(&usr.sa_mask);
  sigaction(SIGUSR1, &usr, nullptr);
  // Writing to a closed pipe or terminal must not kill the run before it can checkpoint.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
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

// The simulation continuing `state`, read from `source`: a state the engine refuses (StateError)
// is a fault of that file (FileError, exit status 4), named.
Simulation simulation_from(const Config& config, EngineState state, const std::string& source) {
  try {
    return Simulation(config, std::move(state));
  } catch (const StateError& e) {
    throw FileError(source + ": " + e.what());
  }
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
  Simulation sim = simulation_from(config, std::move(start.state), config.init.from);
  warn_if_nearly_jammed(sim);
  return sim;
}

}  // namespace

namespace {

// The files of a run directory (docs/run-file.md, docs/checkpoints.md).
fs::path run_file_of(const fs::path& dir) { return dir / "run.h5"; }
fs::path part_file_of(const fs::path& dir) { return dir / "run.h5.part"; }
fs::path journal_of(const fs::path& file) { return fs::path(file.string() + ".journal"); }

// What `shearcell repair` is for, appended to a message about a run file that cannot be used.
std::string repair_hint(const fs::path& dir) {
  return "; `shearcell repair " + dir.string() + "` restores it to its newest valid checkpoint";
}

// The first free name NAME.aside-K in `dir` for `name` (a run set aside by --from-start).
fs::path aside_name(const fs::path& path) {
  std::error_code ec;
  for (int k = 1;; ++k) {
    fs::path p = path.string() + ".aside-" + std::to_string(k);
    if (!fs::exists(p, ec) && !fs::exists(journal_of(p), ec)) return p;
  }
}

void rename_or_fail(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) throw FileError("cannot rename " + from.string() + " to " + to.string() + ": " + ec.message());
}

// A new run into the locked directory `dir` from `config` (start_run, and resume --from-start):
// packing, the run file (named run.h5 only once its first checkpoint exists, so that a run killed
// while starting can simply be started again), the first checkpoint, then the run. A run that
// fails before its first checkpoint removes what it wrote (disk full, read-only directory,
// infeasible packing) and nothing else.
int begin_run(RunLock& lock, const fs::path& dir, Config config, double t_end, bool progress,
              const std::string& verb) {
  const fs::path part = part_file_of(dir);
  const fs::path ckpt_dir = dir / "checkpoints";
  std::error_code ec;
  const bool made_ckpt_dir = !fs::exists(ckpt_dir, ec);
  std::optional<Run> run;
  try {
    Simulation sim = new_simulation(config);
    const std::string text = to_ini(config);
    RunFileWriter writer = RunFileWriter::create(part, make_header(config, text, sim), make_layout(config, sim));
    run.emplace(dir, config, text, std::move(sim), std::move(writer));
    run->checkpoint();
    run->rename_run_file(run_file_of(dir));
  } catch (...) {
    run.reset();
    fs::remove(part, ec);
    fs::remove(journal_of(part), ec);
    if (made_ckpt_dir) fs::remove_all(ckpt_dir, ec);
    lock.release_and_remove();
    throw;
  }
  return run->go(t_end, progress, verb);
}

// What `read` takes from the checkpoint `file`; its FileError (a section of another version, a
// field of the wrong size, a value no run gives: a file that passed its checksum but that this
// program cannot continue) named with the file, as every other checkpoint error is.
template <class Read> auto state_of_checkpoint(const fs::path& file, Read read) {
  try {
    return read();
  } catch (const FileError& e) {
    std::string m = e.what();
    if (m.starts_with("checkpoint: ")) m.erase(0, std::strlen("checkpoint: "));
    throw FileError(file.string() + ": " + m);
  }
}

// Whether `dir` has checkpoint files (valid or not): then it holds a run, whatever else is there.
bool has_checkpoint_files(const fs::path& dir) { return !CheckpointStore(dir, 1).list().empty(); }

}  // namespace

int start_run(const RunOptions& o) {
  install_stop_handlers();  // a closed terminal during the packing must not kill the run silently
  Config config = load_config(o.config_path, o.overrides);
  if (config.init.from.empty() && config.particles.n < 2)
    throw InputError("particles.n = " + std::to_string(config.particles.n) +
                     ": a run needs >= 2 particles (the initial velocities are drawn about a zero mean, "
                     "which leaves a single particle at rest, with no event to execute)");
  const fs::path dir(o.out_dir);
  const double t_end = end_time(config, o);
  if (!(t_end >= config.run.start_time))
    throw InputError("--until " + std::to_string(t_end) + ": must be >= run.start_time (" +
                     std::to_string(config.run.start_time) + " s)");
  // The directory is this process's from here on: a second run or resume into it is refused.
  RunLock lock(dir, "run", /*create=*/true);
  std::error_code ec;
  if (fs::exists(run_file_of(dir), ec) || has_checkpoint_files(dir))
    throw InputError("--out " + o.out_dir + " already holds a run (" +
                     (fs::exists(run_file_of(dir), ec) ? "run.h5" : "checkpoints") +
                     "): continue it with `shearcell resume " + o.out_dir + "` or choose another directory");
  if (fs::exists(part_file_of(dir), ec))
    std::cerr << "shearcell: replacing " << part_file_of(dir).string()
              << ", left by a run stopped before its first checkpoint\n";
  return begin_run(lock, dir, std::move(config), t_end, o.progress, "run");
}

int resume_run(const RunOptions& o) {
  install_stop_handlers();
  const fs::path dir(o.out_dir);
  RunLock lock(dir, "resume", /*create=*/false);
  const fs::path file = run_file_of(dir);
  CheckpointStore any_store(dir, 1);
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    // Killed between its first checkpoint and the rename of its run file: the run is complete.
    if (fs::exists(part_file_of(dir), ec) && !any_store.list().empty()) {
      rename_or_fail(part_file_of(dir), file);
      if (fs::exists(journal_of(part_file_of(dir)), ec)) rename_or_fail(journal_of(part_file_of(dir)), journal_of(file));
      h5::sync_path(dir);
    } else {
      throw FileError(file.string() + ": no run here (no run.h5)");
    }
  }
  RunHeader header;
  try {
    header = RunFileReader(file).header();
  } catch (const FileError& e) {
    throw FileError(std::string(e.what()) + repair_hint(dir));
  }
  Config stored = parse_config_text(header.config, {});
  CheckpointStore store(dir, stored.run.checkpoint_keep);
  if (o.from_start) {
    // Explicitly asked: the whole run again from its stored configuration, the old one kept aside.
    const fs::path aside = aside_name(file);
    rename_or_fail(file, aside);
    if (fs::exists(journal_of(file), ec)) rename_or_fail(journal_of(file), journal_of(aside));
    fs::path ckpt_aside;
    if (fs::exists(store.dir(), ec)) rename_or_fail(store.dir(), ckpt_aside = aside_name(store.dir()));
    h5::sync_path(dir);
    std::cerr << "shearcell: starting the run again from t = " << stored.run.start_time << " s; the old run is kept as "
              << aside.filename().string()
              << (ckpt_aside.empty() ? std::string() : " and " + ckpt_aside.filename().string()) << "\n";
    const double t_end = end_time(stored, o);
    return begin_run(lock, dir, std::move(stored), t_end, o.progress, "resume --from-start");
  }
  std::optional<LoadedCheckpoint> loaded;
  try {
    loaded = store.load_newest_valid();
  } catch (const FileError& e) {
    // Starting again would cut everything the run file holds: only on request (--from-start).
    std::ostringstream m;
    m << e.what() << ": not resumed; resume with --from-start to run it again from t = " << stored.run.start_time
      << " s, keeping this run.h5 aside";
    throw FileError(m.str());
  }
  for (const auto& s : loaded->skipped)
    std::cerr << "shearcell: skipped checkpoint " << s.path.filename().string() << ": " << s.reason << "\n";
  if (!loaded->skipped.empty())
    std::cerr << "shearcell: resuming from " << loaded->entry.path.filename().string() << " (t = " << loaded->data.t
              << " s)\n";
  const Config config = parse_config_text(loaded->data.config, {});
  const fs::path ckpt = loaded->entry.path;
  EngineState state = state_of_checkpoint(ckpt, [&] {
    loaded->data = checkpoint_in_sections(std::move(loaded->data));  // a 0.1.0 checkpoint converted
    return load_engine_state(loaded->data);
  });
  // The particle arrays are consumed: freed before the engine is built, not held for the run.
  for (const char* name : {"particles.r", "particles.v", "particles.w", "particles.t", "particles.radius",
                           "particles.mass", "particles.inertia", "particles.t_collision"})
    std::vector<double>().swap(loaded->data.f64[name]);
  std::vector<std::uint64_t>().swap(loaded->data.u64["particles.counter"]);
  std::vector<std::int64_t>().swap(loaded->data.i64["particles.cell"]);
  Simulation sim = simulation_from(config, std::move(state), loaded->entry.path.string());
  std::optional<RunFileWriter> writer;
  try {
    writer.emplace(RunFileWriter::open_append(file));
  } catch (const FileError& e) {
    throw FileError(std::string(e.what()) + repair_hint(dir));
  }
  check_run_file_matches(file, *writer, loaded->data.config,
                         "checkpoint " + loaded->entry.path.filename().string(), config, sim);
  try {
    writer->truncate_to(loaded->data.run_lengths);
  } catch (const FileError& e) {
    throw FileError(std::string(e.what()) + repair_hint(dir));
  }
  Run run(dir, config, loaded->data.config, std::move(sim), std::move(*writer));
  state_of_checkpoint(ckpt, [&] {
    run.restore_observers(loaded->data);
    return 0;
  });
  loaded.reset();
  const double t_end = end_time(config, o);
  if (!(t_end >= run.sim().time())) {
    std::cerr << "shearcell: the run is already at t = " << run.sim().time() << " s (>= " << t_end << " s)\n";
    return 0;
  }
  return run.go(t_end, o.progress, "resume");
}

}  // namespace shearcell

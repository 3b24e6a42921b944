#include "engine/app/run_status.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <numeric>
#include <sstream>

#include <sys/resource.h>

#include "core/fnv.hpp"
#include "core/units.hpp"
#include "engine/simulation/simulation.hpp"

namespace fs = std::filesystem;

namespace shearcell {

namespace {

// The crawl check's window: at least this much wall-clock time and 100 collisions per particle.
constexpr double kCrawlWindow = 2.0;       // s
constexpr double kCrawlCollisions = 100.0;  // per particle

std::string printf_string(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// A wall-clock duration for people: s, min, h or days.
std::string duration_text(double s) {
  if (!std::isfinite(s)) return "never";
  if (s < 120.0) return printf_string("%.0f s", s);
  if (s < 7200.0) return printf_string("%.1f min", s / 60.0);
  if (s < 172800.0) return printf_string("%.1f h", s / 3600.0);
  return printf_string("%.3g days", s / 86400.0);
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

double seconds(RunStatus::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

double cpu_seconds(std::clock_t since) { return static_cast<double>(std::clock() - since) / CLOCKS_PER_SEC; }

// The process's peak resident memory so far (bytes; 0 if the system does not say): what a batch
// job running this run must be given (the recipes' cost table, docs/cost.md).
double peak_memory_bytes() {
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return static_cast<double>(ru.ru_maxrss) * 1024.0;  // Linux: kilobytes
}

}  // namespace

double RunStatus::predicted_collision_rate(double nu, double speed) {
  if (!(nu > 0.0 && nu < 1.0) || !(speed > 0.0)) return 0.0;
  const double g0 = (1.0 - 0.5 * nu) / std::pow(1.0 - nu, 3);  // Carnahan-Starling contact value
  return 24.0 * nu * g0 * speed / (std::sqrt(units::pi) * units::mean_diameter);
}

RunStatus::RunStatus(fs::path dir, const Simulation& sim, std::string config_text, double t_end, std::string verb,
                     bool tty, WallImpulse wall_impulse)
    : dir_(std::move(dir)), sim_(sim), config_text_(std::move(config_text)), t_end_(t_end), verb_(std::move(verb)),
      tty_(tty), wall_impulse_(std::move(wall_impulse)) {
  const double every = sim_.config().output.status_wall;
  term_every_ = every > 0.0 ? every : 1.0;
  log_every_ = every > 0.0 ? every : 30.0;
  double volume = 0.0;
  for (const Particle& p : sim_.particles()) volume += units::sphere_volume(2.0 * p.radius);
  nu_ = volume / sim_.scene().packing_volume();
  log_.open(dir_ / "run.log", std::ios::app);
  if (!log_)
    std::cerr << "shearcell: warning: cannot append to " << (dir_ / "run.log").string()
              << "; status lines go to stderr only\n";
}

double RunStatus::tick_interval() const { return std::min({tty_ ? term_every_ : log_every_, log_every_, 1.0}); }

std::uint64_t RunStatus::run_file_bytes() const {
  std::error_code ec;
  const auto n = fs::file_size(dir_ / "run.h5", ec);
  return ec ? 0 : n;
}

void RunStatus::emit(const std::string& line, bool to_stderr) {
  if (to_stderr) {
    break_line();
    std::cerr << line << "\n";
  }
  if (log_) {
    log_ << utc_now() << ' ' << line << '\n';
    log_.flush();
  }
}

void RunStatus::break_line() {
  if (line_open_) std::cerr << "\n";
  line_open_ = false;
}

void RunStatus::start() {
  start_ = last_term_ = last_log_ = crawl_from_ = Clock::now();
  cpu0_ = std::clock();
  const Totals& tot = sim_.totals();
  t0_ = t_last_ = crawl_t_ = sim_.time();
  events0_ = events_last_ = tot.events;
  collisions0_ = tot.collisions();
  crawl_pair_ = tot.pair_collisions;
  crawl_wall_ = tot.surface_collisions() - tot.glued_collisions;
  crawl_glued_ = tot.glued_collisions;
  for (const Particle& p : sim_.particles()) crawl_counters_.push_back(p.counter);
  bytes0_ = run_file_bytes();
  if (wall_impulse_) impulse_last_ = wall_impulse_();

  const Config& c = sim_.config();
  const Scene& s = sim_.scene();
  std::ostringstream m;
  m.precision(4);
  char digest[20];
  std::snprintf(digest, sizeof digest, "%016llx",
                static_cast<unsigned long long>(fnv1a(fnv1a_seed, config_text_.data(), config_text_.size())));
  m << "shearcell: start (" << verb_ << ") shearcell " << SHEARCELL_VERSION << ", configuration " << digest
    << " (FNV-1a), N = " << sim_.particles().size() << ", ";
  if (s.geometry == Geometry::couette) {
    m << "couette R_i = " << s.r_inner << ", R_o = " << s.r_outer << ", H = " << s.height << " <d>, nu = " << nu_
      << ", top " << s.top_omega << " rad/s";
    if (!sim_.glued().empty()) m << " with " << sim_.glued().size() << " glued";
    m << ", bottom " << bottom_mode_name(c.bottom.mode);
    if (c.bottom.mode == BottomMode::oscillating)
      m << " (A = " << c.bottom.amplitude << " <d>, omega = " << c.bottom.angular_frequency << " rad/s)";
    if (c.bottom.mode == BottomMode::stress) m << " (sigma = " << c.bottom.stress << ")";
    if (s.bottom_omega != 0.0) m << " " << s.bottom_omega << " rad/s";
  } else {
    m << "periodic box " << s.box.x() << " x " << s.box.y() << " x " << s.box.z() << " <d>, nu = " << nu_;
  }
  if (c.run.tc > 0.0) m << ", run.tc = " << c.run.tc << " s";
  m << "; t = " << sim_.time() << " -> " << t_end_ << " s";
  start_line_ = m.str();
  emit(start_line_, false);
}

std::string RunStatus::status_line(Clock::time_point now) {
  const Totals& tot = sim_.totals();
  const double t = sim_.time();
  const double wall = std::max(seconds(now - last_log_), 1e-9);
  const double rate = static_cast<double>(tot.events - events_last_) / wall;
  const double speed = (t - t_last_) / wall;  // simulated s per wall s over the last interval
  const double eta = speed > 0.0 ? (t_end_ - t) / speed : INFINITY;
  std::ostringstream m;
  m << "shearcell: t = " << printf_string("%.4g / %.4g s", t, t_end_) << ", " << printf_string("%.3g", rate)
    << " events/s, ETA " << duration_text(eta);
  const std::span<const Particle> ps = sim_.particles();
  const double ke = translational_energy(ps) + rotational_energy(ps);
  const double v = sim_.scene().characteristic_speed();
  const double unit = 0.5 * units::sphere_mass(units::mean_diameter) * v * v;
  if (unit > 0.0 && !ps.empty())
    m << ", E* = " << printf_string("%.4g", ke / static_cast<double>(ps.size()) / unit);
  else if (!ps.empty())
    m << ", E/N = " << printf_string("%.4g", ke / static_cast<double>(ps.size()));
  if (wall_impulse_) {
    const std::array<double, 2> j = wall_impulse_();
    const double dt = t - t_last_;
    const double area = sim_.scene().annulus_area();
    if (dt > 0.0)
      m << ", sigma_n top " << printf_string("%.4g", (j[0] - impulse_last_[0]) / (area * dt)) << " bottom "
        << printf_string("%.4g", (j[1] - impulse_last_[1]) / (area * dt)) << " rho_s<d>^2/s^2";
    impulse_last_ = j;
  }
  m << ", run.h5 " << printf_string("%.1f", static_cast<double>(run_file_bytes()) / 1e6) << " MB";
  t_last_ = t;
  events_last_ = tot.events;
  return m.str();
}

void RunStatus::tick() {
  const auto now = Clock::now();
  check_crawl(now);
  const bool log_due = seconds(now - last_log_) >= log_every_;
  const bool term_due = tty_ && seconds(now - last_term_) >= term_every_;
  if (!log_due && !term_due) return;
  if (!shown_) {  // stderr's first status line comes after the start line
    break_line();
    std::cerr << start_line_ << "\n";
    shown_ = true;
  }
  if (log_due) {
    const std::string line = status_line(now);
    last_log_ = now;
    if (!tty_) {
      emit(line, true);
      return;
    }
    if (log_) log_ << utc_now() << ' ' << line << '\n' << std::flush;
    std::cerr << "\r" << line << "   " << std::flush;
    line_open_ = true;
    last_term_ = now;
    return;
  }
  // A terminal's redraw between two run.log lines: rate and ETA since the last run.log line.
  const double t = sim_.time();
  const double wall = std::max(seconds(now - last_log_), 1e-9);
  const double speed = (t - t_last_) / wall;
  const double eta = speed > 0.0 ? (t_end_ - t) / speed : INFINITY;
  const double rate = static_cast<double>(sim_.totals().events - events_last_) / wall;
  std::cerr << "\rshearcell: t = " << printf_string("%.4g / %.4g s", t, t_end_) << ", "
            << printf_string("%.3g", rate) << " events/s, ETA " << duration_text(eta) << "   " << std::flush;
  line_open_ = true;
  last_term_ = now;
}

void RunStatus::check_crawl(Clock::time_point now) {
  if (warned_) return;
  const Totals& tot = sim_.totals();
  const std::span<const Particle> ps = sim_.particles();
  const double n = static_cast<double>(std::max<std::size_t>(ps.size(), 1));
  const std::uint64_t pair = tot.pair_collisions - crawl_pair_;
  const std::uint64_t wall = tot.surface_collisions() - tot.glued_collisions - crawl_wall_;
  const std::uint64_t glued = tot.glued_collisions - crawl_glued_;
  const double collisions = static_cast<double>(pair + wall + glued);
  const double elapsed = seconds(now - crawl_from_);
  if (elapsed < kCrawlWindow) return;
  const bool enough = collisions >= kCrawlCollisions * n;
  // A sparse window (few collisions) is judged once it has them, or replaced after 30 s.
  if (!enough && elapsed < 15.0 * kCrawlWindow) return;
  const double dt = sim_.time() - crawl_t_;
  const double rate = dt > 0.0 ? collisions / n / dt : INFINITY;
  const double predicted = predicted_collision_rate(nu_, sim_.config().fastest_speed());
  const bool crawls = enough && predicted > 0.0 && rate > kCrawlFactor * predicted;
  if (crawls) {
    // The particles with the most collisions in the window.
    std::vector<std::size_t> ids(ps.size());
    std::iota(ids.begin(), ids.end(), std::size_t{0});
    const auto delta = [&](std::size_t i) { return ps[i].counter - crawl_counters_[i]; };
    const std::size_t k = std::min<std::size_t>(3, ids.size());
    std::partial_sort(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(k), ids.end(),
                      [&](std::size_t a, std::size_t b) { return delta(a) > delta(b) || (delta(a) == delta(b) && a < b); });
    const double speed = dt / std::max(elapsed, 1e-9);
    const double eta = speed > 0.0 ? (t_end_ - sim_.time()) / speed : INFINITY;
    std::ostringstream m;
    m << "shearcell: warning: the run crawls: " << printf_string("%.3g", rate)
      << " collisions per particle per simulated second since t = " << printf_string("%.4g", crawl_t_) << " s, "
      << printf_string("%.3g", rate / predicted) << " times the " << printf_string("%.3g", predicted)
      << " that hard spheres at nu = " << printf_string("%.3g", nu_) << " and the scene's speed "
      << printf_string("%.3g", sim_.config().fastest_speed()) << " <d>/s make; t_end " << printf_string("%.4g", t_end_)
      << " s is " << duration_text(eta) << " away at this pace; contacts "
      << printf_string("%.0f%% pair, %.0f%% wall, %.0f%% glued", 100.0 * pair / collisions, 100.0 * wall / collisions,
                       100.0 * glued / collisions)
      << "; most collisions: particle";
    for (std::size_t j = 0; j < k; ++j) {
      const Particle& p = ps[ids[j]];
      m << (j ? ", " : " ") << ids[j] << " (" << delta(ids[j]) << " at y = "
        << printf_string("%.3g", p.position_at(sim_.time()).y()) << " <d>)";
    }
    m << "; the remedy: the TC model, run.tc = 1e-6 s (docs/config.md, Dense packings)";
    if (!shown_) {  // on stderr the start line comes first, and the end summary with it
      break_line();
      std::cerr << start_line_ << "\n";
      shown_ = true;
    }
    emit(m.str(), true);
    warned_ = true;
    return;
  }
  // A new window from here.
  crawl_from_ = now;
  crawl_t_ = sim_.time();
  crawl_pair_ = tot.pair_collisions;
  crawl_wall_ = tot.surface_collisions() - tot.glued_collisions;
  crawl_glued_ = tot.glued_collisions;
  crawl_counters_.resize(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) crawl_counters_[i] = ps[i].counter;
}

void RunStatus::finish() {
  const auto now = Clock::now();
  const Totals& tot = sim_.totals();
  const double wall = seconds(now - start_);
  const std::uint64_t events = tot.events - events0_;
  const std::uint64_t bytes = run_file_bytes();
  std::ostringstream m;
  m << "shearcell: end at t = " << printf_string("%.6g", sim_.time()) << " s: " << events << " events, "
    << tot.collisions() - collisions0_ << " collisions, wall " << printf_string("%.3g", wall) << " s, CPU "
    << printf_string("%.3g", cpu_seconds(cpu0_)) << " s, " << printf_string("%.3g", events / std::max(wall, 1e-9))
    << " events/s, " << printf_string("%.3g", (static_cast<double>(bytes) - static_cast<double>(bytes0_)) / 1e6)
    << " MB written (run.h5 " << printf_string("%.3g", static_cast<double>(bytes) / 1e6) << " MB), peak memory "
    << printf_string("%.3g", peak_memory_bytes() / 1e6) << " MB";
  emit(m.str(), shown_);
}

}  // namespace shearcell

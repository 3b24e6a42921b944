#pragma once
// What a run says about itself while it runs (docs/run-status.md, "Status, run.log and watch"): a start
// line, a status line every output.status_wall wall-clock seconds, the crawl warning and an end
// summary, on stderr and appended to DIR/run.log. It reads the engine's totals, the particles'
// stored states and the wall log's impulse sums only: observing never changes the trajectory.
#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace shearcell {

class Simulation;

class RunStatus {
 public:
  using Clock = std::chrono::steady_clock;
  // The y impulse the particles put on the top wall (glued spheres included) and on the bottom
  // wall so far, both as positive numbers; empty when the wall log does not see them.
  using WallImpulse = std::function<std::array<double, 2>()>;

  // `verb`: "run" or "resume"; `tty`: stderr is a terminal (the status line redrawn with \r).
  RunStatus(std::filesystem::path dir, const Simulation& sim, std::string config_text, double t_end,
            std::string verb, bool tty, WallImpulse wall_impulse);

  // How often the event loop must come back for tick() (seconds of wall-clock time).
  double tick_interval() const;
  // The start line (run.log at once; stderr with the first status line).
  void start();
  // A status line when one is due, the crawl check; between events only.
  void tick();
  // Before another message on stderr: ends a \r status line on a terminal.
  void break_line();
  // The end summary (run.log; stderr when a status line was shown there).
  void finish();

  // The crawl criterion (docs/run-status.md, "The crawl warning"): collisions per particle per simulated second the scene
  // predicts (the Enskog rate 24 nu g0(nu) V / (sqrt(pi) <d>) of hard spheres at volume fraction
  // nu whose speed is the scene's fastest speed V), and the factor above it that is a crawl.
  static double predicted_collision_rate(double nu, double speed);
  static constexpr double kCrawlFactor = 100.0;

 private:
  std::string status_line(Clock::time_point now);
  void check_crawl(Clock::time_point now);
  void emit(const std::string& line, bool to_stderr);  // one line to run.log (and stderr)
  std::uint64_t run_file_bytes() const;

  std::filesystem::path dir_;
  const Simulation& sim_;
  std::string config_text_;
  double t_end_;
  std::string verb_;
  bool tty_;
  WallImpulse wall_impulse_;
  std::ofstream log_;
  double term_every_, log_every_;  // s
  double nu_ = 0.0;

  Clock::time_point start_, last_term_, last_log_;
  std::clock_t cpu0_ = 0;
  double t0_ = 0.0;
  std::uint64_t events0_ = 0, collisions0_ = 0, bytes0_ = 0;
  // Since the last status line written to run.log.
  double t_last_ = 0.0;
  std::uint64_t events_last_ = 0;
  std::array<double, 2> impulse_last_{};
  // The crawl check's window.
  Clock::time_point crawl_from_;
  double crawl_t_ = 0.0;
  std::uint64_t crawl_pair_ = 0, crawl_wall_ = 0, crawl_glued_ = 0;
  std::vector<std::uint64_t> crawl_counters_;
  bool warned_ = false;
  bool shown_ = false;        // a status line went to stderr
  bool line_open_ = false;    // a \r line is on the terminal
  std::string start_line_;
};

}  // namespace shearcell

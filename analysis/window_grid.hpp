#pragma once
// Averaging windows (docs/analysis.md, "Conventions"): window w covers [t_from + w dt,
// t_from + (w+1) dt), windows start at t_from, and only whole windows inside [t_from, t_to) count.
// The window starts are the doubles t_from + w * dt; the index is corrected against them so each
// time falls in exactly one window.
#include <cstdint>

namespace shearcell::analysis {

class WindowGrid {
 public:
  // InputError for dt <= 0, a non-finite value, t_to <= t_from, or a range shorter than dt.
  WindowGrid(double t_from, double t_to, double dt);
  // A grid of exactly n windows (n >= 1) of width dt from t_from.
  static WindowGrid with_count(double t_from, double dt, std::int64_t n);

  // Whole windows of width dt in [t_from, t_to). A range within a relative 1e-9 of a whole
  // number of windows counts that last window (so --to 20 --dt 0.01 from 10 gives 1000 windows).
  static std::int64_t count(double t_from, double t_to, double dt);

  double t_from() const { return t_from_; }
  double dt() const { return dt_; }
  std::int64_t size() const { return n_; }
  double start(std::int64_t w) const { return t_from_ + static_cast<double>(w) * dt_; }
  double end() const { return start(n_); }
  // Window of time t, or -1 outside [t_from, end()).
  std::int64_t index(double t) const {
    if (!(t >= t_from_)) return -1;
    const double u = (t - t_from_) / dt_;
    if (!(u < static_cast<double>(n_) + 1.0)) return -1;
    auto w = static_cast<std::int64_t>(u);
    if (w > 0 && t < start(w)) {
      --w;
    } else if (t >= start(w + 1)) {
      ++w;
    }
    return w < n_ ? w : -1;
  }

 private:
  WindowGrid(double t_from, double dt, std::int64_t n, int) : t_from_(t_from), dt_(dt), n_(n) {}
  double t_from_;
  double dt_;
  std::int64_t n_;
};

}  // namespace shearcell::analysis

#pragma once
// The widths table (SPEC §8, the paper's fig. rms1): for every sector count m and averaging time
// dt, the width of the sigma~_n distribution, <sigma~>_nz, mean contacts per sensor per window
// and the zero fraction (same definitions as stress_statistics.hpp), the local log-log slope
// d ln(width) / d ln(A_s) along m, and the collapse against dt * A_s.
//
// The log is read ONCE, in time order, chunk by chunk, with memory independent of its length:
//  * Angles: every m bins the records directly by its own sectors (AngularGrid, exactly the
//    sectors of `sector:M`), so the angular binning is exact for every m (2..252 need not divide
//    a common grid).
//  * Time: the smallest dt, and any dt that is not an integer multiple (within 1e-9) of a smaller
//    one, is binned directly from the records ("direct" levels). Every other dt is aggregated
//    from the coarsest smaller dt it is a multiple of: its window w is the union of that level's
//    windows [w r, (w+1) r). This equals direct binning at that dt except for a record within
//    floating-point rounding of a window start (t_from + w r dt0 vs t_from + w (r dt0)); its
//    window count is floor(parent count / r), which equals the direct count.
//  * Only sensor-windows with a contact are touched; the zeros are counted, not stored. The
//    moments of the non-zero values are summed within each window and merged into running
//    (mean, squared deviations) window by window (Chan et al.), then combined with the zeros
//    exactly at the end.
// Each m is independent of the others, so the work is split over threads by m; the result does
// not depend on the thread count.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "analysis/angular_grid.hpp"
#include "analysis/cell_geometry.hpp"
#include "analysis/stress_binner.hpp"
#include "analysis/wall_selection.hpp"
#include "analysis/window_grid.hpp"

namespace shearcell::analysis {

struct WidthsSpec {
  WallSelection wall;
  double t_from = 0.0;          // s
  double t_to = 0.0;            // s
  std::vector<int> sectors;     // m values (sorted and de-duplicated by the builder)
  std::vector<double> dts;      // s (sorted and de-duplicated by the builder)
  int threads = 0;              // 0: std::thread::hardware_concurrency()
};

struct WidthsRow {
  double dt = 0.0;              // s (an aggregated level reports r * its parent's dt)
  int m = 0;
  double area = 0.0;            // A_s = A_base / m
  std::int64_t n_windows = 0;
  bool aggregated = false;      // true: built from a finer dt (see above)
  double mean_sigma_n = 0.0;    // eq. (avs) over this dt's whole windows
  double mean_sigma_t = 0.0;
  double width_n = 0.0, mean_nz_n = 0.0;
  double width_t = 0.0, mean_nz_t = 0.0;
  double zero_fraction = 0.0;
  double mean_contacts = 0.0;
  double slope = 0.0;           // d ln(width_n) / d ln(A_s) along m at this dt
  double dt_area() const { return dt * area; }
};

// Width against dt * A_s: every row sorted by dt * A_s, and a binned curve (4 bins per decade,
// geometric mean of width_n per bin) with the slope between neighbouring bins.
struct Collapse {
  std::vector<double> x, width;                           // all rows, sorted by x = dt A_s
  std::vector<double> bin_x, bin_width, bin_slope;        // binned; slope between bin b and b+1
};

struct WidthsTable {
  std::vector<double> dts;     // as used (ascending)
  std::vector<int> sectors;    // ascending
  std::vector<WidthsRow> rows; // dt-major, then m ascending
  std::uint64_t records = 0;   // selected-wall records inside the range
  const WidthsRow& row(std::size_t dt_index, std::size_t m_index) const {
    return rows[dt_index * sectors.size() + m_index];
  }
  Collapse collapse() const;
};

class WidthsTableBuilder {
 public:
  WidthsTableBuilder(const CellGeometry& cell, const WidthsSpec& spec);
  ~WidthsTableBuilder();
  WidthsTableBuilder(const WidthsTableBuilder&) = delete;
  WidthsTableBuilder& operator=(const WidthsTableBuilder&) = delete;

  // Records must come in non-decreasing time (the run file's order); InputError otherwise.
  template <class R>
  void add(std::span<const R> chunk) {
    for (const R& r : chunk) {
      if (!spec_.wall.accepts(r)) continue;
      buffer_.push_back(Hit{r.t, static_cast<std::uint8_t>(r.wall), static_cast<std::uint8_t>(r.glued), r.x,
                            r.y, r.z, r.jx, r.jy, r.jz});
      if (buffer_.size() >= chunk_size) flush();
    }
  }
  WidthsTable finish();

  static constexpr std::size_t chunk_size = std::size_t{1} << 20;

 private:
  struct Level {
    double dt;
    std::int64_t n_windows;
    int root;            // direct level this one is built from (itself if direct)
    std::int64_t ratio;  // windows of the root per window of this level
    int parent;          // level it is aggregated from (-1: direct)
    std::int64_t parent_ratio;
    std::vector<int> children;
    WindowGrid grid;     // direct levels: the grid records are binned on
  };
  struct Worker;
  void flush();

  CellGeometry cell_;
  WidthsSpec spec_;
  std::vector<Level> levels_;
  std::vector<int> direct_;
  std::vector<Hit> buffer_;
  std::vector<double> total_n_, total_t_;
  std::uint64_t records_ = 0;
  double last_t_ = -1e300;
  std::vector<std::unique_ptr<Worker>> workers_;  // one per m
  int threads_ = 1;
};

}  // namespace shearcell::analysis

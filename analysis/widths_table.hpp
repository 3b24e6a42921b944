#pragma once
// The widths table (docs/analysis.md, the paper's fig. rms1): for every sector count m and averaging time
// dt, the width of the sigma~_n distribution, <sigma~>_nz, mean contacts per sensor per window
// and the zero fraction (same definitions as stress_statistics.hpp), the local log-log slope
// d ln(width) / d ln(A_s) along m, and the collapse against dt * A_s.
//
// The log is read ONCE, in time order, chunk by chunk, with memory independent of its length:
//  * Angles: every m bins the records by its own sectors (AngularGrid, exactly the sectors of
//    `sector:M`: sector k holds theta in [edge_k, edge_k+1) with the same double edges), so the
//    angular binning is exact for every m (2..252 need not divide a common grid).
//    theta = atan2(z, x) is computed once per record.
//  * Time: the smallest dt, and any dt that is not an integer multiple (within 1e-9) of a smaller
//    one, has its windows placed directly on the records ("direct" levels). Every other dt is
//    aggregated from the coarsest smaller dt it is a multiple of: its window w is the union of
//    that level's windows [w r, (w+1) r). This equals direct binning at that dt except for a
//    record within floating-point rounding of a window start (t_from + w r dt0 vs
//    t_from + w (r dt0)); its window count is floor(parent count / r), which equals the direct
//    count.
//  * Every window of every level is gathered (up to window_limit records) and sorted by theta
//    once (bucket sort), with prefix sums of J_n and J_t. A sector's records are then one
//    contiguous stretch of the sorted window, and
//      sum over sectors of s_k^2 = sum_i J_i^2 + sum over pairs p < q in one sector 2 J_p J_q,
//      non-empty sectors       = records - neighbours (p, p + 1) in one sector.
//    - sparse windows (<= sparse_limit records): for m < n/2 one walk per m (sector of each
//      record, stretch boundaries); for larger m only the pairs closer than 2 pi / m can share a
//      sector, so each such pair is tested for the m it could share a sector of (a vectorised
//      floor test with exact fall-back near an edge, see AngularGrid::index);
//    - dense windows: the position of every sector edge of a thread's m among the sorted
//      records (one fill over the merged, sorted edge list), then per m the sector sums as
//      prefix-sum differences at its m + 1 edges;
//    - windows of more than window_limit records: per-sector sums as they stream.
//  * Only sensor-windows with a contact count as non-zero; the zeros are counted, not stored.
//    Per (m, dt) the sum and the sum of squares of the non-zero values are accumulated
//    (compensated, per batch), then combined with the zeros exactly at the end.
// Each m is independent of the others, so the work is split over threads by m; the result does
// not depend on the thread count nor on how the records are fed (bit for bit); the internal
// batch size only changes the rounding.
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
  // Tuning (0: the defaults): records per internal batch (the unit of parallel work; changes
  // only the rounding), and the largest window gathered and sorted (larger ones are binned
  // densely as they stream; bounds the memory).
  std::size_t batch_records = 0;
  std::size_t window_limit = 0;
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
      if (buffer_.size() >= spec_.batch_records) flush();
    }
  }
  WidthsTable finish();

  static constexpr std::size_t default_batch = std::size_t{1} << 18;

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
  // The records of one window of a level, gathered until the window is complete.
  struct Rec {
    double theta, jn, jt;
  };
  struct Pending {
    std::int64_t w = -1;
    bool dense = false;  // more than window_limit records: streamed into dense sums in pieces
    std::vector<Rec> recs;
    std::int64_t root_lo = 0, root_hi = 0;  // root windows [root_lo, root_hi) form window `cached`
    std::int64_t cached = -1;
  };
  enum class Mode : std::uint8_t { sparse, edges, dense };
  // A piece of work for every m: records [begin, end) of the batch, all in window w of `level`;
  // sparse / edges: a whole window sorted by theta, with prefix sums of J_n and J_t from pbegin
  // (end - begin + 1 values); dense: a piece of a large window in time order.
  struct Task {
    int level;
    std::int64_t w;
    std::size_t begin, end, pbegin;
    Mode mode;
    bool closes;                // dense: the window's last piece
    double qn = 0.0, qt = 0.0;  // sorted: sums of J_n^2 and J_t^2 over the window
  };
  struct Batch {
    std::vector<Task> tasks;
    std::vector<double> theta, jn, jt, pn, pt;
    void clear() {
      tasks.clear();
      for (auto* v : {&theta, &jn, &jt, &pn, &pt}) v->clear();
    }
  };
  struct LevelSums;
  struct Worker;
  struct Thread;
  void flush();
  void complete(int level, Batch& batch);
  void emit_piece(int level, Batch& batch, bool closes);
  void process(const Batch& batch);

  CellGeometry cell_;
  WidthsSpec spec_;
  std::vector<Level> levels_;
  std::vector<int> direct_;
  std::vector<Pending> pending_;   // per level
  std::vector<LevelSums> sums_;    // per level
  Batch batch_;
  std::vector<Hit> buffer_;
  std::vector<double> total_n_, total_t_;
  std::uint64_t records_ = 0;
  double last_t_ = -1e300;
  std::vector<std::unique_ptr<Worker>> workers_;  // one per m
  std::vector<std::unique_ptr<Thread>> threads_;  // per thread: its m and their merged edges
  std::vector<std::uint32_t> start_;              // scratch of the bucket sort
  std::vector<Rec> sorted_;

 public:
  // Windows with more records than this are binned densely as they stream (bounded memory).
  static constexpr std::size_t default_window_limit = std::size_t{1} << 16;
  // Windows with at most this many records are sparse: pairs of records closer than a sector.
  static constexpr std::size_t sparse_limit = 128;
};

}  // namespace shearcell::analysis

#include "analysis/widths_table.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "engine/core/error.hpp"

namespace shearcell::analysis {

namespace {
std::string fmt(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}
}  // namespace

// The state of one sector count m: per level, the sums of the open window and the moments.
struct WidthsTableBuilder::Worker {
  // Mean and sum of squared deviations of the non-zero values, merged window by window
  // (Chan et al.): within a window the raw sums are exact enough (few values), and the running
  // moments take one division per window instead of one per value.
  struct Moments {
    double mean = 0.0, m2 = 0.0;
    void merge(double n_a, double n_b, double sum_b, double sq_b) {
      const double mean_b = sum_b / n_b;
      const double m2_b = std::max(0.0, sq_b - sum_b * mean_b);
      const double n = n_a + n_b, d = mean_b - mean;
      mean += d * n_b / n;
      m2 += m2_b + d * d * n_a * n_b / n;
    }
  };
  struct Acc {
    double jn = 0.0, jt = 0.0;
    std::uint64_t cnt = 0;
  };
  struct State {
    std::int64_t cur = -1;
    std::vector<Acc> acc;  // per sector, one cache line per update
    std::vector<int> touched;  // the first n_touched entries (m + 1 slots)
    int n_touched = 0;
    std::uint64_t nonzero = 0;
    std::uint64_t contacts = 0;
    Moments n, t;
  };

  Worker(int m_, std::size_t levels) : m(m_), grid(m_), st(levels) {
    for (auto& s : st) {
      s.acc.assign(m, Acc{});
      s.touched.assign(m + 1, 0);  // +1: walk() writes one slot past the last touched sector
    }
  }

  static void add(State& s, int k, const Acc& a) {
    Acc& t = s.acc[k];
    if (t.cnt == 0) s.touched[s.n_touched++] = k;
    t.jn += a.jn;
    t.jt += a.jt;
    t.cnt += a.cnt;
  }

  // Closes level j's open window: its values enter the moments (if the window is whole) and the
  // windows of the levels aggregated from it.
  void close(const std::vector<Level>& levels, int j) {
    State& s = st[j];
    if (s.cur < 0) return;
    const Level& L = levels[j];
    const bool counted = s.cur < L.n_windows;
    for (int c : L.children) {
      State& cs = st[c];
      const std::int64_t wc = s.cur / levels[c].parent_ratio;
      if (wc != cs.cur) {
        close(levels, c);
        cs.cur = wc;
      }
    }
    double sum_n = 0.0, sq_n = 0.0, sum_t = 0.0, sq_t = 0.0;
    std::uint64_t contacts = 0;
    for (int i = 0; i < s.n_touched; ++i) {
      const Acc& a = s.acc[s.touched[i]];
      sum_n += a.jn;
      sq_n += a.jn * a.jn;
      sum_t += a.jt;
      sq_t += a.jt * a.jt;
      contacts += a.cnt;
    }
    if (counted && s.n_touched > 0) {
      for (int c : L.children) {
        State& cs = st[c];
        if (cs.cur >= levels[c].n_windows) continue;
        for (int i = 0; i < s.n_touched; ++i) add(cs, s.touched[i], s.acc[s.touched[i]]);
      }
      const double na = static_cast<double>(s.nonzero), nb = static_cast<double>(s.n_touched);
      s.n.merge(na, nb, sum_n, sq_n);
      s.t.merge(na, nb, sum_t, sq_t);
      s.nonzero += static_cast<std::uint64_t>(s.n_touched);
      s.contacts += contacts;
    }
    for (int i = 0; i < s.n_touched; ++i) s.acc[s.touched[i]] = Acc{};
    s.n_touched = 0;
    s.cur = -1;
  }

  // The hot loop: records [b0, b1) of a direct level j into its open windows. The state's
  // arrays are held in locals (the compiler cannot prove the stores do not alias them) and the
  // touched list grows without a branch.
  void walk(const std::vector<Level>& levels, int j, const std::int64_t* w, const double* theta, const double* jn,
            const double* jt, std::size_t b0, std::size_t b1) {
    State& s = st[j];
    Acc* const acc = s.acc.data();
    int* const touched = s.touched.data();
    int n_touched = s.n_touched;
    std::int64_t cur = s.cur;
    for (std::size_t i = b0; i < b1; ++i) {
      const std::int64_t wi = w[i];
      if (wi < 0) continue;
      if (wi != cur) {
        s.n_touched = n_touched;
        close(levels, j);
        n_touched = 0;
        cur = s.cur = wi;
      }
      const int k = grid.index(theta[i]);
      Acc& a = acc[k];
      touched[n_touched] = k;
      n_touched += a.cnt == 0;
      a.jn += jn[i];
      a.jt += jt[i];
      ++a.cnt;
    }
    s.n_touched = n_touched;
  }

  int m;
  AngularGrid grid;
  std::vector<State> st;
};

WidthsTableBuilder::WidthsTableBuilder(const CellGeometry& cell, const WidthsSpec& spec) : cell_(cell), spec_(spec) {
  if (spec_.sectors.empty()) throw InputError("widths: the list of sector counts is empty");
  if (spec_.dts.empty()) throw InputError("widths: the list of averaging times is empty");
  std::sort(spec_.sectors.begin(), spec_.sectors.end());
  spec_.sectors.erase(std::unique(spec_.sectors.begin(), spec_.sectors.end()), spec_.sectors.end());
  for (int m : spec_.sectors)
    if (m < 1 || m > 100000)
      throw InputError("widths: sector count " + std::to_string(m) + ": must be in [1, 100000]");
  for (double dt : spec_.dts)
    if (!std::isfinite(dt) || !(dt > 0.0)) throw InputError("--dt = " + fmt(dt) + ": the averaging time must be > 0 (in s)");
  std::sort(spec_.dts.begin(), spec_.dts.end());
  spec_.dts.erase(std::unique(spec_.dts.begin(), spec_.dts.end()), spec_.dts.end());
  if (!(cell_.r_outer > cell_.r_inner) || !(cell_.r_inner >= 0.0))
    throw InputError("cell radii R_i = " + fmt(cell_.r_inner) + ", R_o = " + fmt(cell_.r_outer) + ": need 0 <= R_i < R_o");
  if (!spec_.wall.horizontal() && !(cell_.height > 0.0))
    throw InputError("cell height = " + fmt(cell_.height) + ": side-wall sensors need H > 0");

  for (std::size_t j = 0; j < spec_.dts.size(); ++j) {
    const double dt = spec_.dts[j];
    int parent = -1;
    std::int64_t r = 0;
    for (int i = static_cast<int>(j) - 1; i >= 0 && parent < 0; --i) {
      const double q = dt / levels_[i].dt;
      const double qr = std::round(q);
      if (qr >= 2.0 && std::abs(q - qr) <= 1e-9 * q) {
        parent = i;
        r = static_cast<std::int64_t>(qr);
      }
    }
    if (parent < 0) {
      const WindowGrid g(spec_.t_from, spec_.t_to, dt);
      levels_.push_back(Level{dt, g.size(), static_cast<int>(j), 1, -1, 1, {}, g});
      direct_.push_back(static_cast<int>(j));
    } else {
      const Level& p = levels_[parent];
      const std::int64_t n = p.n_windows / r;
      if (n < 1)
        throw InputError("time range [" + fmt(spec_.t_from) + ", " + fmt(spec_.t_to) + ") is shorter than --dt = " +
                         fmt(dt) + " s: no whole averaging window");
      levels_.push_back(Level{p.dt * static_cast<double>(r), n, p.root, p.ratio * r, parent, r, {}, p.grid});
      levels_[parent].children.push_back(static_cast<int>(j));
    }
  }
  total_n_.assign(levels_.size(), 0.0);
  total_t_.assign(levels_.size(), 0.0);
  for (int m : spec_.sectors) workers_.push_back(std::make_unique<Worker>(m, levels_.size()));
  threads_ = spec_.threads > 0 ? spec_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads_ = std::min<int>(threads_, static_cast<int>(workers_.size()));
  buffer_.reserve(chunk_size);
}

WidthsTableBuilder::~WidthsTableBuilder() = default;

void WidthsTableBuilder::flush() {
  const std::size_t n = buffer_.size();
  if (n == 0) return;
  const bool horizontal = spec_.wall.horizontal();
  const double sign = cell_.tangent_sign();
  const double ri2 = cell_.r_inner * cell_.r_inner, ro2 = cell_.r_outer * cell_.r_outer;
  std::vector<double> theta(n), jn(n), jt(n);
  std::vector<std::vector<std::int64_t>> wd(direct_.size(), std::vector<std::int64_t>(n));
  std::vector<std::int64_t> root_w(levels_.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Hit& r = buffer_[i];
    if (r.t < last_t_)
      throw InputError("wall log not in time order: t = " + fmt(r.t) + " s after t = " + fmt(last_t_) + " s");
    last_t_ = r.t;
    const ImpulseParts p = impulse_parts(horizontal, sign, r.x, r.z, r.jx, r.jy, r.jz);
    bool any = false;
    for (std::size_t d = 0; d < direct_.size(); ++d) {
      wd[d][i] = levels_[direct_[d]].grid.index(r.t);
      root_w[direct_[d]] = wd[d][i];
      any = any || wd[d][i] >= 0;
    }
    if (!any) continue;
    ++records_;
    for (std::size_t j = 0; j < levels_.size(); ++j) {
      const std::int64_t w = root_w[levels_[j].root];
      if (w >= 0 && w / levels_[j].ratio < levels_[j].n_windows) {
        total_n_[j] += p.n;
        total_t_[j] += p.t;
      }
    }
    const double r2 = r.x * r.x + r.z * r.z;
    if (horizontal && !(r2 >= ri2 && r2 <= ro2)) {
      for (auto& w : wd) w[i] = -1;
      continue;
    }
    theta[i] = angle_of(r.x, r.z);
    jn[i] = p.n;
    jt[i] = p.t;
  }
  buffer_.clear();

  // Blocks of records small enough to stay in cache while every m of this thread walks them
  // (walking the whole chunk once per m would stream it from memory ~250 times).
  constexpr std::size_t block = 4096;
  const auto run = [&](std::size_t first, std::size_t stride) {
    for (std::size_t b0 = 0; b0 < n; b0 += block) {
      const std::size_t b1 = std::min(n, b0 + block);
      for (std::size_t q = first; q < workers_.size(); q += stride) {
        Worker& wk = *workers_[q];
        for (std::size_t d = 0; d < direct_.size(); ++d)
          wk.walk(levels_, direct_[d], wd[d].data(), theta.data(), jn.data(), jt.data(), b0, b1);
      }
    }
  };
  if (threads_ <= 1) {
    run(0, 1);
  } else {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads_; ++t) pool.emplace_back(run, static_cast<std::size_t>(t), static_cast<std::size_t>(threads_));
    run(0, static_cast<std::size_t>(threads_));
    for (auto& th : pool) th.join();
  }
}

WidthsTable WidthsTableBuilder::finish() {
  flush();
  for (auto& wk : workers_)
    for (std::size_t j = 0; j < levels_.size(); ++j) wk->close(levels_, static_cast<int>(j));

  WidthsTable t;
  t.sectors = spec_.sectors;
  t.records = records_;
  for (const Level& L : levels_) t.dts.push_back(L.dt);
  const double surface = spec_.wall.surface_area(cell_);
  for (std::size_t j = 0; j < levels_.size(); ++j) {
    const Level& L = levels_[j];
    const double span = static_cast<double>(L.n_windows) * L.dt;
    const double mean_n = total_n_[j] / (surface * span), mean_t = total_t_[j] / (surface * span);
    const std::size_t first = t.rows.size();
    for (const auto& wk : workers_) {
      const Worker::State& s = wk->st[j];
      WidthsRow row;
      row.dt = L.dt;
      row.m = wk->m;
      row.area = surface / wk->m;
      row.n_windows = L.n_windows;
      row.aggregated = L.parent >= 0;
      row.mean_sigma_n = mean_n;
      row.mean_sigma_t = mean_t;
      const double all = static_cast<double>(wk->m) * static_cast<double>(L.n_windows);
      const double nz = static_cast<double>(s.nonzero), zeros = all - nz;
      const double scale = row.area * L.dt;  // J sum -> sigma
      const auto width = [&](double mean, double m2) {
        const double mean_all = nz * mean / all;
        const double m2_all = m2 + mean * mean * nz * zeros / all;
        return std::sqrt(m2_all / all) / mean_all;
      };
      row.width_n = width(s.n.mean, s.n.m2);
      row.width_t = width(s.t.mean, s.t.m2);
      row.mean_nz_n = s.n.mean / scale / mean_n;
      row.mean_nz_t = s.t.mean / scale / mean_t;
      row.zero_fraction = zeros / all;
      row.mean_contacts = static_cast<double>(s.contacts) / all;
      t.rows.push_back(row);
    }
    // Local slopes along m (A_s = surface / m), central differences, one-sided at the ends.
    const std::size_t k = t.rows.size() - first;
    for (std::size_t i = 0; i < k; ++i) {
      if (k < 2) {
        t.rows[first + i].slope = std::nan("");
        continue;
      }
      const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == k ? k - 1 : i + 1;
      const WidthsRow &ra = t.rows[first + a], &rb = t.rows[first + b];
      t.rows[first + i].slope = (std::log(rb.width_n) - std::log(ra.width_n)) / (std::log(rb.area) - std::log(ra.area));
    }
  }
  return t;
}

Collapse WidthsTable::collapse() const {
  Collapse c;
  std::vector<const WidthsRow*> sorted;
  for (const auto& r : rows)
    if (std::isfinite(r.width_n) && r.width_n > 0.0) sorted.push_back(&r);
  std::sort(sorted.begin(), sorted.end(), [](const WidthsRow* a, const WidthsRow* b) { return a->dt_area() < b->dt_area(); });
  for (const WidthsRow* r : sorted) {
    c.x.push_back(r->dt_area());
    c.width.push_back(r->width_n);
  }
  if (sorted.empty()) return c;
  constexpr double per_decade = 4.0;
  std::size_t i = 0;
  while (i < c.x.size()) {
    const double b = std::floor(std::log10(c.x[i]) * per_decade);
    double sx = 0.0, sw = 0.0;
    std::size_t n = 0;
    while (i < c.x.size() && std::floor(std::log10(c.x[i]) * per_decade) == b) {
      sx += std::log(c.x[i]);
      sw += std::log(c.width[i]);
      ++n;
      ++i;
    }
    c.bin_x.push_back(std::exp(sx / n));
    c.bin_width.push_back(std::exp(sw / n));
  }
  for (std::size_t b = 0; b + 1 < c.bin_x.size(); ++b)
    c.bin_slope.push_back((std::log(c.bin_width[b + 1]) - std::log(c.bin_width[b])) /
                          (std::log(c.bin_x[b + 1]) - std::log(c.bin_x[b])));
  return c;
}

}  // namespace shearcell::analysis

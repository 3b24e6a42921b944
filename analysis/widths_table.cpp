#include "analysis/widths_table.hpp"
#include "analysis/format.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>
#include <thread>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/error.hpp"
#include "core/simd.hpp"

namespace shearcell::analysis {

namespace {

// Neumaier-compensated running sum: sums over ~10^7 values stay exact to rounding, so the
// squared deviations m2 = sum s^2 - (sum s)^2 / N lose only what the data's coefficient of
// variation costs (relative error ~1e-16 (1 + mean^2 / variance)).
struct Sum {
  double s = 0.0, c = 0.0;
  void add(double x) {
    const double t = s + x;
    c += std::abs(s) >= std::abs(x) ? (s - t) + x : (x - t) + s;
    s = t;
  }
  double value() const { return s + c; }
};

// x rounded to the nearest integer (|x| < 2^51; ties to even), without a library call, so that
// loops using it vectorise.
inline double round_int(double x) {
  constexpr double c = 6755399441055744.0;  // 1.5 * 2^52
  return (x + c) - c;
}
}  // namespace

// Per level, the m-independent sums (over the records on a sector):
//   records   N, sum of J_n and J_t (the sum of all sector sums), and for the sparse windows
//   their records and sum of J^2 (the sum of squared sector sums if every record were alone).
struct WidthsTableBuilder::LevelSums {
  std::uint64_t records = 0, sparse_records = 0;
  Sum s1n, s1t, q_n, q_t;
};

// The state of one sector count m: per level, its totals (and, for windows too large to be
// gathered, the open window's dense per-sector sums). With the level's sums:
//   non-zero values = sparse_records + nz_delta,
//   sum of squared values = q + x  (x: the squared sector sums of the non-sparse windows, and
//   the cross terms 2 J_p J_q of records sharing a sector in the sparse ones).
struct WidthsTableBuilder::Worker {
  struct Acc {
    double jn = 0.0, jt = 0.0;
    std::uint64_t cnt = 0;
  };
  struct State {
    Sum x_n, x_t;
    std::int64_t nz_delta = 0;
    std::int64_t cur = -1;  // dense: the open window
    std::vector<Acc> acc;   // dense: per sector
  };

  Worker(int m_, std::size_t levels) : m(m_), grid(m_), st(levels) {}

  // A window sorted by theta: the stretch boundaries (a sector's records are one stretch), its
  // number of non-empty sectors and sum of squared sector sums.
  void walk(const double* theta, const double* pn, const double* pt, std::size_t n, std::vector<std::uint32_t>& cut,
            std::uint64_t& nz, double& sq_n, double& sq_t) const {
    if (cut.size() < n + 2) cut.resize(n + 2);
    std::uint32_t* const c = cut.data();
    std::size_t nb = 0;
    int prev = -1;
    for (std::size_t i = 0; i < n; ++i) {
      const int k = grid.index(theta[i]);
      c[nb] = static_cast<std::uint32_t>(i);
      nb += k != prev;
      prev = k;
    }
    c[nb] = static_cast<std::uint32_t>(n);
    sq_n = 0.0;
    sq_t = 0.0;
    for (std::size_t j = 0; j < nb; ++j) {
      const double sn = pn[c[j + 1]] - pn[c[j]], st = pt[c[j + 1]] - pt[c[j]];
      sq_n += sn * sn;
      sq_t += st * st;
    }
    nz = nb;
  }

  // A dense window, from its values at this m's edges k = 0 .. m: pos[k] the number of records
  // below edge k, cn[k] and ct[k] the prefix sums of J_n and J_t there.
  void edges(const std::uint32_t* pos, const double* cn, const double* ct, std::uint64_t& nz, double& sq_n,
             double& sq_t) const {
    std::uint64_t z = 0;
    for (int k = 0; k < m; ++k) z += pos[k + 1] != pos[k];
    int k = 0;
#if defined(__SSE2__)
    __m128d an = _mm_setzero_pd(), at = _mm_setzero_pd();
    for (; k + 2 <= m; k += 2) {
      const __m128d dn = _mm_sub_pd(_mm_loadu_pd(cn + k + 1), _mm_loadu_pd(cn + k));
      const __m128d dt = _mm_sub_pd(_mm_loadu_pd(ct + k + 1), _mm_loadu_pd(ct + k));
      an = _mm_add_pd(an, _mm_mul_pd(dn, dn));
      at = _mm_add_pd(at, _mm_mul_pd(dt, dt));
    }
    double vn[2], vt[2];
    _mm_storeu_pd(vn, an);
    _mm_storeu_pd(vt, at);
    double s_n = vn[0] + vn[1], s_t = vt[0] + vt[1];
#else
    double s_n = 0.0, s_t = 0.0;
#endif
    for (; k < m; ++k) {
      const double dn = cn[k + 1] - cn[k], dt = ct[k + 1] - ct[k];
      s_n += dn * dn;
      s_t += dt * dt;
    }
    nz = z;
    sq_n = s_n;
    sq_t = s_t;
  }

  // A piece of a large window, in time order: binned into the level's dense sums.
  void dense_piece(const Task& task, const double* theta, const double* jn, const double* jt) {
    State& s = st[static_cast<std::size_t>(task.level)];
    if (s.cur != task.w) {
      close(s);
      s.cur = task.w;
    }
    if (s.acc.empty()) s.acc.assign(m, Acc{});
    Acc* const acc = s.acc.data();
    for (std::size_t i = task.begin; i < task.end; ++i) {
      Acc& a = acc[grid.index(theta[i])];
      a.jn += jn[i];
      a.jt += jt[i];
      ++a.cnt;
    }
    if (task.closes) close(s);
  }
  void close(State& s) {
    if (s.cur < 0) return;
    double sq_n = 0.0, sq_t = 0.0;
    std::int64_t nz = 0;
    for (const Acc& a : s.acc) {
      sq_n += a.jn * a.jn;
      sq_t += a.jt * a.jt;
      nz += a.cnt != 0;
    }
    s.x_n.add(sq_n);
    s.x_t.add(sq_t);
    s.nz_delta += nz;
    std::fill(s.acc.begin(), s.acc.end(), Acc{});
    s.cur = -1;
  }

  int m;
  AngularGrid grid;
  std::vector<State> st;
};

// For m of index j in [j0, j1): do theta a and b (a <= b) share a sector of m (the fast test
// of AngularGrid::index without the table: the fraction f of u = theta m / (2 pi) must be at
// least the grid's margin from 0 and 1, |f - 1/2| <= lim[j] = 1/2 - margin)? If so, add wn, wt
// to xn[j], xt[j] and, for neighbours (adj), subtract 1 from zz[j]. Returns whether any m was
// within the margin (the caller then redoes that pair with the edges).
#if defined(__x86_64__) && defined(__GNUC__)
// The same with 4 lanes where the CPU has AVX2 (identical arithmetic per lane, so identical
// results; chosen at run time).
__attribute__((target("avx2"))) bool pair_sweep_avx2(double a, double b, double wn, double wt, bool adj,
                                                     std::size_t& j, std::size_t j1, const double* sc,
                                                     const double* lim, double* xn, double* xt, double* zz) {
  const __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b), half = _mm256_set1_pd(0.5);
  const __m256d big = _mm256_set1_pd(6755399441055744.0), sign = _mm256_set1_pd(-0.0);
  const __m256d vwn = _mm256_set1_pd(wn), vwt = _mm256_set1_pd(wt), one = _mm256_set1_pd(1.0);
  __m256d bad = _mm256_setzero_pd();
  for (; j + 4 <= j1; j += 4) {
    const __m256d s = _mm256_loadu_pd(sc + j), l = _mm256_loadu_pd(lim + j);
    const __m256d ta = _mm256_sub_pd(_mm256_mul_pd(va, s), half), tb = _mm256_sub_pd(_mm256_mul_pd(vb, s), half);
    const __m256d ka = _mm256_sub_pd(_mm256_add_pd(ta, big), big), kb = _mm256_sub_pd(_mm256_add_pd(tb, big), big);
    const __m256d da = _mm256_andnot_pd(sign, _mm256_sub_pd(ta, ka)), db = _mm256_andnot_pd(sign, _mm256_sub_pd(tb, kb));
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(_mm256_max_pd(da, db), l, _CMP_GT_OQ));
    const __m256d same = _mm256_cmp_pd(ka, kb, _CMP_EQ_OQ);
    _mm256_storeu_pd(xn + j, _mm256_add_pd(_mm256_loadu_pd(xn + j), _mm256_and_pd(same, vwn)));
    _mm256_storeu_pd(xt + j, _mm256_add_pd(_mm256_loadu_pd(xt + j), _mm256_and_pd(same, vwt)));
    if (adj) _mm256_storeu_pd(zz + j, _mm256_sub_pd(_mm256_loadu_pd(zz + j), _mm256_and_pd(same, one)));
  }
  return _mm256_movemask_pd(bad) != 0;
}
// The process's one choice of vector instructions (core/simd.hpp), read on first use (a bad
// SHEARCELL_SIMD is then one error line, not a failure before main).
bool use_avx2() {
  static const bool avx2 = simd() != Simd::scalar;
  return avx2;
}
#endif

inline bool pair_sweep(double a, double b, double wn, double wt, bool adj, std::size_t j0, std::size_t j1,
                       const double* sc, const double* lim, double* xn, double* xt, double* zz) {
  std::size_t j = j0;
  bool unsafe = false;
#if defined(__x86_64__) && defined(__GNUC__)
  if (use_avx2()) unsafe = pair_sweep_avx2(a, b, wn, wt, adj, j, j1, sc, lim, xn, xt, zz);
#endif
#if defined(__SSE2__)
  // t = u - 1/2 rounded to an integer is floor(u) = k; |t - k| = |f - 1/2| <= 1/2 - margin.
  const __m128d va = _mm_set1_pd(a), vb = _mm_set1_pd(b), half = _mm_set1_pd(0.5);
  const __m128d big = _mm_set1_pd(6755399441055744.0), sign = _mm_set1_pd(-0.0);
  const __m128d vwn = _mm_set1_pd(wn), vwt = _mm_set1_pd(wt), one = _mm_set1_pd(1.0);
  __m128d bad = _mm_setzero_pd();
  for (; j + 2 <= j1; j += 2) {
    const __m128d s = _mm_loadu_pd(sc + j), l = _mm_loadu_pd(lim + j);
    const __m128d ta = _mm_sub_pd(_mm_mul_pd(va, s), half), tb = _mm_sub_pd(_mm_mul_pd(vb, s), half);
    const __m128d ka = _mm_sub_pd(_mm_add_pd(ta, big), big), kb = _mm_sub_pd(_mm_add_pd(tb, big), big);
    const __m128d da = _mm_andnot_pd(sign, _mm_sub_pd(ta, ka)), db = _mm_andnot_pd(sign, _mm_sub_pd(tb, kb));
    bad = _mm_or_pd(bad, _mm_cmpgt_pd(_mm_max_pd(da, db), l));
    const __m128d same = _mm_cmpeq_pd(ka, kb);
    _mm_storeu_pd(xn + j, _mm_add_pd(_mm_loadu_pd(xn + j), _mm_and_pd(same, vwn)));
    _mm_storeu_pd(xt + j, _mm_add_pd(_mm_loadu_pd(xt + j), _mm_and_pd(same, vwt)));
    if (adj) _mm_storeu_pd(zz + j, _mm_sub_pd(_mm_loadu_pd(zz + j), _mm_and_pd(same, one)));
  }
  unsafe = unsafe || _mm_movemask_pd(bad) != 0;
#endif
  for (; j < j1; ++j) {
    const double ta = a * sc[j] - 0.5, tb = b * sc[j] - 0.5;
    const double ka = round_int(ta), kb = round_int(tb);
    unsafe = unsafe || std::abs(ta - ka) > lim[j] || std::abs(tb - kb) > lim[j];
    if (ka == kb) {
      xn[j] += wn;
      xt[j] += wt;
      if (adj) zz[j] -= 1.0;
    }
  }
  return unsafe;
}

// What one thread needs: its m (ascending), the sorted union of their sector edges with the
// place of each in the per-m layout (the m + 1 edges of each m in a row), a lookup table for
// placing records among the edges, and per level the partial sums of the current batch.
struct WidthsTableBuilder::Thread {
  Thread(std::vector<Worker*> mine, std::size_t levels) : workers(std::move(mine)) {
    const std::size_t nw = workers.size();
    int max_m = 0;
    for (const Worker* w : workers) {
      scale.push_back(w->grid.scale());
      half_lim.push_back(0.5 - w->grid.margin());
      max_m = std::max(max_m, w->m);
    }
    // count_le[M] = number of this thread's m <= M.
    count_le.assign(static_cast<std::size_t>(max_m) + 1, 0);
    for (const Worker* w : workers) ++count_le[static_cast<std::size_t>(w->m)];
    for (std::size_t M = 1; M < count_le.size(); ++M) count_le[M] += count_le[M - 1];
    x_n.assign(levels, std::vector<double>(nw, 0.0));
    x_t.assign(levels, std::vector<double>(nw, 0.0));
    z.assign(levels, std::vector<double>(nw, 0.0));

    std::vector<std::pair<double, std::uint32_t>> all;  // (edge, slot in the per-m layout)
    for (const Worker* w : workers) {
      rank_offset.push_back(static_cast<std::uint32_t>(all.size()));
      // The last edge as 2 pi: the last sector also holds theta in [edge(m), 2 pi) when the
      // double 2 pi m / m rounds below 2 pi (AngularGrid::index does the same).
      for (int k = 0; k <= w->m; ++k)
        all.emplace_back(k == w->m ? two_pi : w->grid.edge(k), static_cast<std::uint32_t>(all.size()));
    }
    std::sort(all.begin(), all.end());
    edges.resize(all.size());
    slot.resize(all.size());
    for (std::size_t j = 0; j < all.size(); ++j) {
      edges[j] = all[j].first;
      slot[j] = all[j].second;
    }
    pos.resize(all.size());
    cum_n.resize(all.size());
    cum_t.resize(all.size());
    // below[g] = number of edges < the lowest theta that maps to cell g (a lower bound for the
    // search, whatever the rounding of theta * cells / 2 pi).
    cells = 1;
    while (cells < 2 * edges.size()) cells *= 2;
    cell_scale = static_cast<double>(cells) / two_pi;
    below.resize(cells + 1);
    std::size_t j = 0;
    for (std::size_t g = 0; g <= cells; ++g) {
      const double lo = (static_cast<double>(g) - 0.5) / cell_scale;
      while (j < edges.size() && edges[j] < lo) ++j;
      below[g] = static_cast<std::uint32_t>(j);
    }
  }

  // Number of this thread's m with m <= M.
  std::size_t m_le(double M) const {
    if (!(M < static_cast<double>(count_le.size() - 1))) return workers.size();
    return M < 0.0 ? 0 : count_le[static_cast<std::size_t>(M)];
  }

  // For every edge of this thread's m (in the per-m layout): the number of the window's sorted
  // records below it and the prefix sums of J_n, J_t there.
  void place(const double* theta, const double* pn, const double* pt, std::size_t n) {
    const std::size_t ne = edges.size();
    const auto put = [&](std::size_t from, std::size_t to, std::size_t i) {
      const std::uint32_t c = static_cast<std::uint32_t>(i);
      const double a = pn[i], b = pt[i];
      for (std::size_t e = from; e < to; ++e) {
        const std::uint32_t q = slot[e];
        pos[q] = c;
        cum_n[q] = a;
        cum_t[q] = b;
      }
    };
    std::size_t j = 0;  // edges [0, j) are <= theta[i - 1]
    for (std::size_t i = 0; i < n; ++i) {
      const double th = theta[i];
      const std::size_t g = std::min(cells, static_cast<std::size_t>(th * cell_scale));
      std::size_t c = std::max<std::size_t>(j, below[g]);
      while (c < ne && edges[c] <= th) ++c;
      put(j, c, i);
      j = c;
    }
    put(j, ne, n);
  }

  // A sparse window (sorted, n records). Small m: a walk per m. Larger m: records p < q share
  // a sector of m only if they are less than 2 pi / m apart, so only such pairs are visited,
  // each for the m it could share a sector for; a shared sector adds 2 J_p J_q to the sum of
  // squares, and a shared sector of neighbours q = p + 1 removes one non-empty sector.
  void sparse(const Task& t, const double* theta, const double* jn, const double* jt, const double* pn, const double* pt) {
    const std::size_t n = t.end - t.begin;
    const std::size_t lvl = static_cast<std::size_t>(t.level);
    double* const xn = x_n[lvl].data();
    double* const xt = x_t[lvl].data();
    double* const zz = z[lvl].data();
    const int m0 = std::max<int>(2, static_cast<int>(n / 2));  // about where pairs get cheaper than walks
    const std::size_t j0 = m_le(m0 - 1);
    for (std::size_t q = 0; q < j0; ++q) {
      std::uint64_t nz;
      double sq_n, sq_t;
      workers[q]->walk(theta, pn, pt, n, cut, nz, sq_n, sq_t);
      xn[q] += sq_n - t.qn;
      xt[q] += sq_t - t.qt;
      zz[q] += static_cast<double>(nz) - static_cast<double>(n);
    }
    if (j0 == workers.size()) return;
    const double slack = 1.0 + 1e-9;  // the edges and the gap are rounded
    const double reach = two_pi / m0 * slack;
    const double* const sc = scale.data();
    const double* const hl = half_lim.data();
    for (std::size_t p = 0; p + 1 < n; ++p) {
      for (std::size_t q = p + 1; q < n; ++q) {
        const double gap = theta[q] - theta[p];
        if (!(gap < reach)) break;
        const std::size_t j1 = gap > 0.0 ? m_le(std::floor(two_pi * slack / gap)) : workers.size();
        if (j1 <= j0) continue;
        const double wn = 2.0 * jn[p] * jn[q], wt = 2.0 * jt[p] * jt[q];
        const bool adj = q == p + 1;
        const double ta = theta[p], tb = theta[q];
        const bool unsafe = pair_sweep(ta, tb, wn, wt, adj, j0, j1, sc, hl, xn, xt, zz);
        if (unsafe) {
          // Within rounding of an edge for some m: redo those m by the edges themselves.
          for (std::size_t j = j0; j < j1; ++j) {
            const double ua = ta * sc[j], ub = tb * sc[j];
            const double fast = round_int(ua - 0.5) == round_int(ub - 0.5) ? 1.0 : 0.0;
            const Worker& w = *workers[j];
            const double exact = w.grid.index_by_edges(ta) == w.grid.index_by_edges(tb) ? 1.0 : 0.0;
            if (fast != exact) {
              xn[j] += (exact - fast) * wn;
              xt[j] += (exact - fast) * wt;
              if (adj) zz[j] -= exact - fast;
            }
          }
        }
      }
    }
  }

  void run(const Batch& batch) {
    for (const Task& t : batch.tasks) {
      const std::size_t lvl = static_cast<std::size_t>(t.level);
      const double* const th = batch.theta.data() + t.begin;
      const double* const pn = batch.pn.data() + t.pbegin;
      const double* const pt = batch.pt.data() + t.pbegin;
      switch (t.mode) {
        case Mode::sparse:
          sparse(t, th, batch.jn.data() + t.begin, batch.jt.data() + t.begin, pn, pt);
          break;
        case Mode::edges:
          place(th, pn, pt, t.end - t.begin);
          for (std::size_t q = 0; q < workers.size(); ++q) {
            std::uint64_t nz;
            double sq_n, sq_t;
            const std::size_t o = rank_offset[q];
            workers[q]->edges(pos.data() + o, cum_n.data() + o, cum_t.data() + o, nz, sq_n, sq_t);
            x_n[lvl][q] += sq_n;
            x_t[lvl][q] += sq_t;
            z[lvl][q] += static_cast<double>(nz);
          }
          break;
        case Mode::dense:
          for (Worker* w : workers) w->dense_piece(t, batch.theta.data(), batch.jn.data(), batch.jt.data());
          break;
      }
    }
    // The batch's partial sums into the totals.
    for (std::size_t lvl = 0; lvl < x_n.size(); ++lvl)
      for (std::size_t q = 0; q < workers.size(); ++q) {
        Worker::State& s = workers[q]->st[lvl];
        s.x_n.add(x_n[lvl][q]);
        s.x_t.add(x_t[lvl][q]);
        s.nz_delta += static_cast<std::int64_t>(z[lvl][q]);
        x_n[lvl][q] = x_t[lvl][q] = z[lvl][q] = 0.0;
      }
  }

  std::vector<Worker*> workers;
  std::vector<double> scale, half_lim;  // per worker: its grid's m / (2 pi), 1/2 - its margin
  std::vector<std::size_t> count_le;
  std::vector<std::vector<double>> x_n, x_t, z;  // [level][worker]: this batch's partial sums
  std::vector<std::uint32_t> rank_offset;  // per worker: its m + 1 edges start here in the per-m layout
  std::vector<double> edges;               // sorted
  std::vector<std::uint32_t> slot;         // per sorted edge: its index in the per-m layout
  std::vector<std::uint32_t> pos, below;   // per-m layout / per lookup cell
  std::vector<double> cum_n, cum_t;        // per-m layout
  std::size_t cells = 1;
  double cell_scale = 1.0;
  std::vector<std::uint32_t> cut;  // scratch of Worker::walk
};

WidthsTableBuilder::WidthsTableBuilder(const CellGeometry& cell, const WidthsSpec& spec) : cell_(cell), spec_(spec) {
  (void)simd();  // the choice made here, in this thread: a bad SHEARCELL_SIMD is an error line, not a worker's throw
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
  pending_.assign(levels_.size(), Pending{});
  sums_.assign(levels_.size(), LevelSums{});
  total_n_.assign(levels_.size(), 0.0);
  total_t_.assign(levels_.size(), 0.0);
  for (int m : spec_.sectors) {
    workers_.push_back(std::make_unique<Worker>(m, levels_.size()));
  }
  int threads = spec_.threads > 0 ? spec_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min<int>(threads, static_cast<int>(workers_.size()));
  // Thread t takes the m of index t, t + threads, ... (balanced over the sorted list).
  for (int t = 0; t < threads; ++t) {
    std::vector<Worker*> mine;
    for (std::size_t q = static_cast<std::size_t>(t); q < workers_.size(); q += static_cast<std::size_t>(threads))
      mine.push_back(workers_[q].get());
    threads_.push_back(std::make_unique<Thread>(std::move(mine), levels_.size()));
  }
  if (spec_.batch_records == 0) spec_.batch_records = default_batch;
  if (spec_.window_limit == 0) spec_.window_limit = default_window_limit;
  buffer_.reserve(spec_.batch_records);
}

WidthsTableBuilder::~WidthsTableBuilder() = default;

// Level j's pending window is complete: sorted by theta (bucket sort, stable), with prefix sums,
// it becomes one task; a dense window gets its last piece.
void WidthsTableBuilder::complete(int j, Batch& batch) {
  Pending& p = pending_[static_cast<std::size_t>(j)];
  if (p.w < 0) return;
  if (p.dense) {
    emit_piece(j, batch, true);
  } else if (!p.recs.empty()) {
    const std::size_t n = p.recs.size();
    const Rec* in = p.recs.data();
    if (n > 16) {
      // Bucket sort (stable): buckets are in theta order, the map being monotone.
      std::size_t buckets = 16;
      while (buckets < n) buckets *= 2;
      const double scale = static_cast<double>(buckets) / two_pi;
      start_.assign(buckets + 1, 0);
      sorted_.resize(n);
      std::uint32_t* const start = start_.data();
      const auto bucket = [&](double th) { return std::min(buckets - 1, static_cast<std::size_t>(th * scale)); };
      for (std::size_t i = 0; i < n; ++i) ++start[bucket(in[i].theta) + 1];
      for (std::size_t b = 0; b < buckets; ++b) start[b + 1] += start[b];
      for (std::size_t i = 0; i < n; ++i) sorted_[start[bucket(in[i].theta)]++] = in[i];
    } else {
      sorted_.assign(p.recs.begin(), p.recs.end());
    }
    // Insertion sort finishes the buckets (stable; nearly sorted input).
    Rec* const r = sorted_.data();
    for (std::size_t i = 1; i < n; ++i) {
      const Rec v = r[i];
      std::size_t q = i;
      while (q > 0 && r[q - 1].theta > v.theta) {
        r[q] = r[q - 1];
        --q;
      }
      r[q] = v;
    }
    const Mode mode = n <= sparse_limit ? Mode::sparse : Mode::edges;
    Task t{j, p.w, batch.theta.size(), batch.theta.size() + n, batch.pn.size(), mode, true};
    batch.theta.resize(t.end);
    batch.jn.resize(t.end);
    batch.jt.resize(t.end);
    batch.pn.resize(t.pbegin + n + 1);
    batch.pt.resize(t.pbegin + n + 1);
    double* const th = batch.theta.data() + t.begin;
    double* const jn = batch.jn.data() + t.begin;
    double* const jt = batch.jt.data() + t.begin;
    double* const pn = batch.pn.data() + t.pbegin;
    double* const pt = batch.pt.data() + t.pbegin;
    double sn = 0.0, st = 0.0, qn = 0.0, qt = 0.0;
    pn[0] = pt[0] = 0.0;
    for (std::size_t q = 0; q < n; ++q) {
      th[q] = r[q].theta;
      jn[q] = r[q].jn;
      jt[q] = r[q].jt;
      sn += r[q].jn;
      st += r[q].jt;
      qn += r[q].jn * r[q].jn;
      qt += r[q].jt * r[q].jt;
      pn[q + 1] = sn;
      pt[q + 1] = st;
    }
    t.qn = qn;
    t.qt = qt;
    LevelSums& ls = sums_[static_cast<std::size_t>(j)];
    if (mode == Mode::sparse) {
      ls.sparse_records += n;
      ls.q_n.add(qn);
      ls.q_t.add(qt);
    }
    batch.tasks.push_back(t);
  }
  p.recs.clear();
  p.w = -1;
  p.dense = false;
}

// The records gathered so far of a large window, in time order.
void WidthsTableBuilder::emit_piece(int j, Batch& batch, bool closes) {
  Pending& p = pending_[static_cast<std::size_t>(j)];
  Task t{j, p.w, batch.theta.size(), batch.theta.size() + p.recs.size(), 0, Mode::dense, closes};
  for (const Rec& r : p.recs) {
    batch.theta.push_back(r.theta);
    batch.jn.push_back(r.jn);
    batch.jt.push_back(r.jt);
  }
  batch.tasks.push_back(t);
  p.recs.clear();
}

void WidthsTableBuilder::flush() {
  const std::size_t n = buffer_.size();
  if (n == 0) return;
  const bool horizontal = spec_.wall.horizontal();
  const double sign = cell_.tangent_sign();
  const double ri2 = cell_.r_inner * cell_.r_inner, ro2 = cell_.r_outer * cell_.r_outer;
  std::vector<std::int64_t> root_w(levels_.size());
  Batch& batch = batch_;
  batch.clear();
  // Per level, the window sums of J before they enter the compensated totals.
  std::vector<double> s1n(levels_.size(), 0.0), s1t(levels_.size(), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Hit& r = buffer_[i];
    if (r.t < last_t_)
      throw InputError("wall log not in time order: t = " + fmt(r.t) + " s after t = " + fmt(last_t_) + " s");
    last_t_ = r.t;
    bool any = false;
    for (int d : direct_) {
      root_w[static_cast<std::size_t>(d)] = levels_[static_cast<std::size_t>(d)].grid.index(r.t);
      any = any || root_w[static_cast<std::size_t>(d)] >= 0;
    }
    if (!any) continue;
    const ImpulseParts p = impulse_parts(horizontal, sign, r.x, r.z, r.jx, r.jy, r.jz);
    ++records_;
    const double r2 = r.x * r.x + r.z * r.z;
    const bool on_sector = !horizontal || (r2 >= ri2 && r2 <= ro2);
    const double theta = on_sector ? angle_of(r.x, r.z) : 0.0;
    for (std::size_t j = 0; j < levels_.size(); ++j) {
      const Level& L = levels_[j];
      const std::int64_t rw = root_w[static_cast<std::size_t>(L.root)];
      if (rw < 0) continue;
      Pending& q = pending_[j];
      if (rw < q.root_lo || rw >= q.root_hi) {
        q.cached = rw / L.ratio;
        q.root_lo = q.cached * L.ratio;
        q.root_hi = q.root_lo + L.ratio;
      }
      const std::int64_t w = q.cached;
      if (w >= L.n_windows) continue;
      total_n_[j] += p.n;
      total_t_[j] += p.t;
      if (!on_sector) continue;
      ++sums_[j].records;
      s1n[j] += p.n;
      s1t[j] += p.t;
      if (w != q.w) {
        complete(static_cast<int>(j), batch);
        q.w = w;
      }
      q.recs.push_back(Rec{theta, p.n, p.t});
      if (q.recs.size() > spec_.window_limit) {
        q.dense = true;
        emit_piece(static_cast<int>(j), batch, false);
      }
    }
  }
  for (std::size_t j = 0; j < levels_.size(); ++j) {
    sums_[j].s1n.add(s1n[j]);
    sums_[j].s1t.add(s1t[j]);
  }
  buffer_.clear();
  process(batch);
}

void WidthsTableBuilder::process(const Batch& batch) {
  if (batch.tasks.empty()) return;
  if (threads_.size() <= 1) {
    threads_.front()->run(batch);
    return;
  }
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads_.size(); ++t) pool.emplace_back([&, t] { threads_[t]->run(batch); });
  threads_.front()->run(batch);
  for (auto& th : pool) th.join();
}

WidthsTable WidthsTableBuilder::finish() {
  flush();
  Batch& last = batch_;
  last.clear();
  for (std::size_t j = 0; j < levels_.size(); ++j) complete(static_cast<int>(j), last);
  process(last);

  WidthsTable t;
  t.sectors = spec_.sectors;
  t.records = records_;
  for (const Level& L : levels_) t.dts.push_back(L.dt);
  const double surface = spec_.wall.surface_area(cell_);
  for (std::size_t j = 0; j < levels_.size(); ++j) {
    const Level& L = levels_[j];
    const LevelSums& ls = sums_[j];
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
      const std::int64_t nonzero = static_cast<std::int64_t>(ls.sparse_records) + s.nz_delta;
      const double nz = static_cast<double>(nonzero), zeros = all - nz;
      const double scale = row.area * L.dt;  // J sum -> sigma
      // Mean and squared deviations of the non-zero values, then with the zeros.
      const auto width = [&](const Sum& s1, const Sum& q, const Sum& x, double* mean_nz) {
        const double sum = s1.value(), mean = nonzero > 0 ? sum / nz : std::nan("");
        const double m2 = std::max(0.0, (q.value() + x.value()) - sum * mean);
        *mean_nz = mean;
        const double mean_all = nz * mean / all;
        const double m2_all = m2 + mean * mean * nz * zeros / all;
        return std::sqrt(m2_all / all) / mean_all;
      };
      double mnz_n, mnz_t;
      row.width_n = width(ls.s1n, ls.q_n, s.x_n, &mnz_n);
      row.width_t = width(ls.s1t, ls.q_t, s.x_t, &mnz_t);
      row.mean_nz_n = mnz_n / scale / mean_n;
      row.mean_nz_t = mnz_t / scale / mean_t;
      row.zero_fraction = zeros / all;
      row.mean_contacts = static_cast<double>(ls.records) / all;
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

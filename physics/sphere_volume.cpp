#include "physics/sphere_volume.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>

namespace shearcell {

namespace {

constexpr double pi = std::numbers::pi;
// Gauss–Legendre rule of order N, nodes by Newton iteration on P_N.
template <int N>
struct GaussLegendre {
  std::array<double, N> x{}, w{};
  GaussLegendre() {
    for (int i = 0; i < N; ++i) {
      double z = std::cos(pi * (i + 0.75) / (N + 0.5));
      double dp = 0.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = z;
        for (int k = 2; k <= N; ++k) {
          const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = N * (z * p1 - p0) / (z * z - 1.0);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};

template <int N>
const GaussLegendre<N>& gauss() {
  static const GaussLegendre<N> g;
  return g;
}

// Area of the circular segment of a circle of radius r beyond a chord of half-length h at
// signed distance x from the centre: r^2 alpha - h x with alpha = atan2(h, x). For a thin
// segment (small alpha) that difference cancels; there r^2 (2 alpha - sin 2 alpha) / 2 is summed
// as its series (terms through y^17 leave a relative error below 1e-16 for y = 2 alpha < 1).
double segment_area(double r, double h, double x) {
  const double alpha = std::atan2(h, x);
  if (alpha >= 0.5) return r * r * alpha - h * x;
  const double y = 2.0 * alpha, y2 = y * y;
  double p = 1.0 / 355687428096000.0;  // 1/17!
  for (double f : {1.0 / 1307674368000.0, 1.0 / 6227020800.0, 1.0 / 39916800.0, 1.0 / 362880.0,
                   1.0 / 5040.0, 1.0 / 120.0, 1.0 / 6.0})
    p = f - y2 * p;
  return 0.5 * r * r * y * y2 * p;
}

// m = a^2 - u0 u1 for -a <= u0 <= u1 <= a, as a sum of non-negative terms.
double a2_minus_product(double a, double u0, double u1) {
  if (u0 >= 0.0) return a * (a - u0) + u0 * (a - u1);
  if (u1 <= 0.0) return a * (a + u1) - u1 * (a + u0);
  return a * a - u0 * u1;
}

// Volume of the ball |x| <= a between the planes u0 <= u <= u1 (clamped to [-a, a]):
// pi (u1 - u0) (a^2 - (u1^2 + u1 u0 + u0^2)/3), every term non-negative.
double slab_part(double a, double u0, double u1) {
  u0 = std::clamp(u0, -a, a);
  u1 = std::clamp(u1, -a, a);
  if (!(u1 > u0)) return 0.0;
  const double m = (a - u1) * (a + u1) + (a - u0) * (a + u0) + a2_minus_product(a, u0, u1);
  return pi * (u1 - u0) * m / 3.0;
}

// Point of the theta parametrisation u = a sin(theta), s = a cos(theta).
struct Cut {
  double theta;
  double u;
  bool kink;  // a tangency of the cross-section with the circle rho = R
};
Cut cut_at_u(double a, double u) { return {std::atan2(u, std::sqrt((a - u) * (a + u))), u, false}; }

// Integral over theta in [t0, t1] of disk_overlap_area(a cos(theta), R, d) a cos(theta), a piece
// lying between kinks. An end that is a kink carries an (s - k)^{3/2} singularity; the map
// x = -1 + (1 + t)^2 / 2 (or its mirror) makes it analytic, and Gauss–Legendre converges fast
// again. A piece with kinks at both ends is halved first so that each half has one (measured:
// the two-sided map converges much more slowly).
template <int N>
double lens_rule(double a, double d, double R, double mid, double half, int kink_end) {
  const GaussLegendre<N>& g = gauss<N>();
  double sum = 0.0;
  for (int j = 0; j < N; ++j) {
    const double t = g.x[j];
    double x = t, dx = 1.0;
    if (kink_end < 0) {
      x = -1.0 + 0.5 * (1.0 + t) * (1.0 + t);
      dx = 1.0 + t;
    } else if (kink_end > 0) {
      x = 1.0 - 0.5 * (1.0 - t) * (1.0 - t);
      dx = 1.0 - t;
    }
    const double s = a * std::cos(mid + half * x);
    sum += g.w[j] * dx * disk_overlap_area(s, R, d) * s;
  }
  return half * sum;
}

// Order 16, checked against order 8: Gauss rules square their error when the order doubles,
// so |G16 - G8| <= 1e-7 a^3 leaves G16 within ~1e-14 a^3; otherwise the piece is halved (a
// singularity close to it, e.g. near the axis or near a degenerate tangency).
double lens_piece(double a, double d, double R, double t0, double t1, bool kink_lo, bool kink_hi,
                  int depth) {
  const double mid = 0.5 * (t0 + t1), half = 0.5 * (t1 - t0);
  if (kink_lo && kink_hi) {
    // The integrand is even in theta: a piece symmetric about the equator is twice its half.
    if (t0 == -t1) return 2.0 * lens_piece(a, d, R, 0.0, t1, false, true, depth);
    return lens_piece(a, d, R, t0, mid, true, false, depth) +
           lens_piece(a, d, R, mid, t1, false, true, depth);
  }
  const int kink_end = kink_lo ? -1 : (kink_hi ? 1 : 0);
  const double fine = lens_rule<16>(a, d, R, mid, half, kink_end);
  const double coarse = lens_rule<8>(a, d, R, mid, half, kink_end);
  if (depth >= 24 || std::abs(fine - coarse) <= 1e-7 * a * a * a) return fine;
  return lens_piece(a, d, R, t0, mid, kink_lo, false, depth + 1) +
         lens_piece(a, d, R, mid, t1, false, kink_hi, depth + 1);
}

// Integral of the lens integrand over [p, q], part of the lens regime [lo, hi] (consecutive
// kinks). A slab plane p or q close to a kink outside [p, q] would leave a singularity just
// beyond a regular end, where no map helps; such a piece is written as a difference of pieces
// anchored at the kinks, each of which ends at a kink and keeps the other kink at least its own
// length away.
double lens_between(double a, double d, double R, const Cut& lo, const Cut& hi, double p,
                    double q) {
  auto piece = [&](const Cut& from, const Cut& to) {
    return lens_piece(a, d, R, from.theta, to.theta, from.kink, to.kink, 0);
  };
  auto at = [&](double u) { return u == lo.u ? lo : (u == hi.u ? hi : cut_at_u(a, u)); };
  const double width = q - p;
  if ((p == lo.u || p - lo.u >= width) && (q == hi.u || hi.u - q >= width))
    return piece(at(p), at(q));
  double full = -1.0;
  auto anchored = [&](double u) {  // integral over [lo, u]
    if (u == lo.u) return 0.0;
    if (u - lo.u <= hi.u - u) return piece(lo, at(u));
    if (full < 0.0) full = piece(lo, hi);
    return full - piece(at(u), hi);
  };
  return anchored(q) - anchored(p);
}

// Volume of the ball (radius a, centre at distance d from the axis) with rho <= R and
// u0 <= u <= u1 (u relative to the centre), for d - a < R < d + a (R cuts the sphere).
double cut_volume(double a, double d, double R, double u0, double u1) {
  u0 = std::clamp(u0, -a, a);
  u1 = std::clamp(u1, -a, a);
  if (!(u1 > u0)) return 0.0;
  // Regimes of the cross-section (outside, lens, inside or around the disk) between the poles and
  // the kinks.
  std::array<Cut, 7> cuts;
  int n = 0;
  cuts[n++] = {-0.5 * pi, -a, false};
  for (double k : {std::abs(R - d), R + d}) {
    if (!(k < a)) continue;
    const double uk = std::sqrt((a - k) * (a + k));
    const double tk = std::atan2(uk, k);
    cuts[n++] = {-tk, -uk, true};
    cuts[n++] = {tk, uk, true};
  }
  // Near the axis, a tangency s = R + d just beyond the equator (a <= R + d < 3a) puts a
  // singularity of the lens area close to theta = 0, off the real axis; cutting there moves it
  // to a piece's end, where the endpoint map absorbs it.
  if (R + d >= a && R + d < 3.0 * a) cuts[n++] = {0.0, 0.0, true};
  cuts[n++] = {0.5 * pi, a, false};
  for (int i = 2; i < n - 1; ++i)  // insertion sort of the (at most five) interior cuts
    for (int j = i; j > 1 && cuts[j].u < cuts[j - 1].u; --j) std::swap(cuts[j], cuts[j - 1]);

  double volume = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const Cut& lo = cuts[i];
    const Cut& hi = cuts[i + 1];
    const double p = std::max(lo.u, u0), q = std::min(hi.u, u1);
    if (!(q > p)) continue;
    const double s_mid = a * std::cos(0.5 * (hi.theta + lo.theta));
    if (d >= s_mid + R) continue;  // cross-section outside the disk
    if (s_mid + d <= R) {          // cross-section inside the disk
      volume += slab_part(a, p, q);
    } else if (s_mid >= R + d) {  // cross-section covers the disk
      volume += pi * R * R * (q - p);
    } else {
      volume += lens_between(a, d, R, lo, hi, p, q);
    }
  }
  return volume;
}

// Volume of the ball inside rho <= R, u0 <= u <= u1, any R.
double cylinder_part(double a, double d, double R, double u0, double u1) {
  if (!(R > 0.0) || R <= d - a) return 0.0;
  if (R >= d + a) return slab_part(a, u0, u1);
  return cut_volume(a, d, R, u0, u1);
}

}  // namespace

BinEdges::BinEdges(std::vector<double> edges) : e_(std::move(edges)) {
  if (e_.size() < 2) return;
  const double span = e_.back() - e_.front();
  if (span > 0.0 && std::isfinite(span)) {
    origin_ = e_.front();
    scale_ = static_cast<double>(e_.size() - 1) / span;
  }
}

namespace {

// The edge range of the bins (lo, hi) overlaps, on edges given as a span (the general functions
// below; the profiles' grids search with BinEdges).
std::pair<int, int> touched(std::span<const double> e, double lo, double hi) {
  const auto n = static_cast<int>(e.size());
  const auto first = static_cast<int>(std::lower_bound(e.begin(), e.end(), hi) - e.begin());
  return {std::max(last_at_or_below(e, lo), 0), std::min(first, n - 1)};
}

}  // namespace

int last_at_or_below(std::span<const double> e, double v) {
  return static_cast<int>(std::upper_bound(e.begin(), e.end(), v) - e.begin()) - 1;
}

double disk_overlap_area(double s, double R, double d) {
  if (!(s > 0.0) || !(R > 0.0) || d >= s + R) return 0.0;
  if (d <= std::abs(R - s)) {
    const double m = std::min(s, R);
    return pi * m * m;
  }
  // Lens: the chord is at signed distances x1 from the s-disk's centre and x2 from the origin,
  // with half-length h; each disk contributes the segment on its side of the chord.
  const double q = (s - R) * (s + R) / d;
  const double product = (s + R + d) * (s + R - d) * (d + s - R) * (d - s + R);
  const double h = 0.5 * std::sqrt(std::max(product, 0.0)) / d;
  return segment_area(s, h, 0.5 * (d + q)) + segment_area(R, h, 0.5 * (d - q));
}

double sphere_slab_volume(const Vec3& c, double a, double y0, double y1) {
  return slab_part(a, y0 - c.y(), y1 - c.y());
}

double sphere_cylinder_volume(const Vec3& c, double a, double R, double y0, double y1) {
  return cylinder_part(a, axis_distance(c), R, y0 - c.y(), y1 - c.y());
}

double sphere_shell_volume(const Vec3& c, double a, double r0, double r1) {
  return sphere_shell_slab_volume(c, a, r0, r1, -std::numeric_limits<double>::infinity(),
                                  std::numeric_limits<double>::infinity());
}

double sphere_shell_slab_volume(const Vec3& c, double a, double r0, double r1, double y0,
                                double y1) {
  if (!(r1 > r0)) return 0.0;
  const double d = axis_distance(c);
  const double u0 = y0 - c.y(), u1 = y1 - c.y();
  return std::max(0.0, cylinder_part(a, d, r1, u0, u1) - cylinder_part(a, d, r0, u0, u1));
}

void sphere_bin_volumes(const Vec3& c, double a, std::span<const double> y_edges,
                        std::span<const double> r_edges, std::vector<BinVolume>& out) {
  out.clear();
  if (y_edges.size() < 2 || r_edges.size() < 2) return;
  const double d = axis_distance(c);
  const auto [iy0, iy1] = touched(y_edges, c.y() - a, c.y() + a);
  const auto [ir0, ir1] = touched(r_edges, std::max(0.0, d - a), d + a);
  for (int iy = iy0; iy < iy1; ++iy) {
    const double u0 = y_edges[iy] - c.y(), u1 = y_edges[iy + 1] - c.y();
    double inner = cylinder_part(a, d, r_edges[ir0], u0, u1);
    for (int ir = ir0; ir < ir1; ++ir) {
      const double outer = cylinder_part(a, d, r_edges[ir + 1], u0, u1);
      const double v = outer - inner;
      if (v > 0.0) out.push_back({iy, ir, v});
      inner = outer;
    }
  }
}

void sphere_slab_bin_volumes(const Vec3& c, double a, std::span<const double> y_edges,
                             std::vector<BinVolume>& out) {
  // sphere_bin_volumes with r_edges = {0, inf} without its radial work: there every bin's volume
  // is slab_part - 0, the same number.
  out.clear();
  if (y_edges.size() < 2) return;
  const auto [iy0, iy1] = touched(y_edges, c.y() - a, c.y() + a);
  for (int iy = iy0; iy < iy1; ++iy) {
    const double v = slab_part(a, y_edges[iy] - c.y(), y_edges[iy + 1] - c.y());
    if (v > 0.0) out.push_back({iy, 0, v});
  }
}

double slab_bin_volume(double a, double u0, double u1) {
  // A bin that holds the sphere's bottom or top holds a cap of it, pi h^2 (3a - h) / 3 with h the
  // cap's height: the slab's volume with fewer operations and no branch on the planes' sides of
  // the centre (which is unpredictable from sphere to sphere).
  const auto cap = [a](double h) {
    h = std::clamp(h, 0.0, 2.0 * a);
    return pi * h * h * (3.0 * a - h) / 3.0;
  };
  const bool bottom = u0 <= -a, top = u1 >= a;
  return bottom == top ? slab_part(a, u0, u1) : (bottom ? cap(a + u1) : cap(a - u0));
}

void sphere_slab_bin_volumes(double y, double a, const BinEdges& y_edges, std::vector<BinVolume>& out) {
  out.clear();
  if (y_edges.size() < 2) return;
  const auto [iy0, iy1] = y_edges.touched(y - a, y + a);
  for (int iy = iy0; iy < iy1; ++iy) {
    const double v = slab_bin_volume(a, y_edges[iy] - y, y_edges[iy + 1] - y);
    if (v > 0.0) out.push_back({iy, 0, v});
  }
}

bool slab_two_bins(double y, double a, const BinEdges& e, TwoBins& out) {
  // The bins of the sphere's bottom (i0) and top (i1 = i0 or i0 + 1), both inside the grid:
  // e[i0] <= y - a < e[i0 + 1] and y + a <= e[i1 + 1] <= e.back().
  const int last = static_cast<int>(e.size()) - 1;
  const int i0 = e.last_at_or_below(y - a);
  if (i0 < 0 || i0 >= last) return false;
  const int i1 = i0 + (e[i0 + 1] < y + a ? 1 : 0);
  if (i1 >= last || !(y + a <= e[i1 + 1])) return false;
  // sphere_slab_bin_volumes visits the bins [i0, i1] with these numbers.
  out.bin[0] = i0;
  out.bin[1] = i1;
  out.volume[0] = slab_bin_volume(a, e[i0] - y, e[i0 + 1] - y);
  out.volume[1] = i1 > i0 ? slab_bin_volume(a, e[i1] - y, e[i1 + 1] - y) : 0.0;
  out.centre = i0 + (e[i0 + 1] <= y ? 1 : 0);
  return true;
}

// --- ShellVolumes ----------------------------------------------------------------------------

// f(x, alpha) = V_R(a, R - a x) / a^3 with a = mid + half alpha, as sum c_ij T_i(x) T_j(alpha).
struct ShellVolumes::Table {
  bool ok = false;
  int nx = 0, na = 0;
  std::vector<double> c;

  double eval(double x, std::span<const double> ta) const {
    // The degree pairs tried in ShellVolumes::build_table, with the sums unrolled.
    switch (nx * 100 + na) {
      case 1201: return eval_n<12, 1>(x, ta);
      case 1205: return eval_n<12, 5>(x, ta);
      case 1601: return eval_n<16, 1>(x, ta);
      case 1606: return eval_n<16, 6>(x, ta);
      case 2401: return eval_n<24, 1>(x, ta);
      case 2410: return eval_n<24, 10>(x, ta);
      case 4001: return eval_n<40, 1>(x, ta);
      default: return eval_n<40, ShellVolumes::kMaxAlphaDegree>(x, ta);
    }
  }
  // Where c_ij is kept: degrees 2k and 2k + 1 of x side by side for each j, so that the sums
  // below run on both at once (nx is even).
  std::size_t at(int i, int j) const { return static_cast<std::size_t>((i / 2) * 2 * na + 2 * j + i % 2); }

  // sum_i T_i(x) b_i with b_i = sum_j c_ij T_j(alpha). Unlike Clenshaw's recurrence, whose every
  // step waits for the one before, the b_i are independent of one another; T_i(x) comes from
  // T_{i+2} = 2 T_2 T_i - T_{i-2} (the Chebyshev recurrence in T_2, |T_i| <= 1 on [-1, 1]).
  // Even and odd degrees are the two lanes of one vector: the same operations on each as one at a
  // time would do, in half the instructions.
  template <int NX, int NA>
  double eval_n(double x, std::span<const double> ta) const {
    static_assert(NX % 2 == 0 && NX >= 4);
    using v2 = double __attribute__((vector_size(16)));
    v2 t[NA];
    for (int j = 0; j < NA; ++j) t[j] = v2{ta[j], ta[j]};
    const double* cp = c.data();
    auto b = [&](int pair) {  // {b_2pair, b_2pair+1}
      v2 sum = {0.0, 0.0};
      for (int j = 0; j < NA; ++j) {
        v2 cij;
        std::memcpy(&cij, cp + 2 * (pair * NA + j), sizeof cij);
        sum += cij * t[j];
      }
      return sum;
    };
    const double t2 = 2.0 * x * x - 1.0;
    const v2 m = {2.0 * t2, 2.0 * t2};
    v2 before = {1.0, x}, last = {t2, 2.0 * x * t2 - x};  // {T_2k-2, T_2k-1}, {T_2k, T_2k+1}
    v2 sum = before * b(0) + last * b(1);
#pragma GCC unroll 20
    for (int pair = 2; pair < NX / 2; ++pair) {
      const v2 next = m * last - before;
      before = last;
      last = next;
      sum += next * b(pair);
    }
    return sum[0] + sum[1];
  }
};

namespace {

// T_0 .. T_{n-1} at alpha.
void chebyshev_values(double alpha, int n, std::array<double, ShellVolumes::kMaxAlphaDegree>& t) {
  // The last two values in registers (through the array, each step would wait for a store).
  double before = 1.0, last = alpha;
  t[0] = before;
  if (n > 1) t[1] = last;
  for (int j = 2; j < n; ++j) {
    const double next = 2.0 * alpha * last - before;
    t[j] = next;
    before = last;
    last = next;
  }
}

}  // namespace

ShellVolumes::ShellVolumes(std::vector<double> r_edges, double a_min, double a_max)
    : edges_(std::move(r_edges)),
      a_min_(a_min),
      a_max_(a_max),
      monodisperse_(!(a_max > a_min)),
      mid_(0.5 * (a_min + a_max)),
      half_(0.5 * (a_max - a_min)),
      tables_(edges_.size()) {}
ShellVolumes::~ShellVolumes() = default;
ShellVolumes::ShellVolumes(ShellVolumes&&) noexcept = default;
ShellVolumes& ShellVolumes::operator=(ShellVolumes&&) noexcept = default;

int ShellVolumes::tables_in_use() const {
  int n = 0;
  for (const auto& t : tables_) n += t && t->ok ? 1 : 0;
  return n;
}

int ShellVolumes::table_alpha_degree(std::size_t edge) const {
  const auto& t = tables_.at(edge);
  return t && t->ok ? t->na : 0;
}

const ShellVolumes::Table& ShellVolumes::build_table(std::size_t edge) const {
  auto& table = tables_[edge];
  table = std::make_unique<Table>();
  const double R = edges_[edge];
  // Degrees: measured, the coefficients of the Couette cell's edges (R / a >= 16, radii within
  // +-10 %) fall below 1e-15 by degree 12 in x and 5 in a (error 4e-15 of the sphere at R = 9);
  // the larger pairs are for edges closer to the spheres' size or wider radius ranges.
  for (const auto& [nx, na] :
       {std::pair{12, 5}, std::pair{16, 6}, std::pair{24, 10}, std::pair{40, kMaxAlphaDegree}}) {
    Table t;
    t.nx = nx;
    t.na = monodisperse_ ? 1 : na;
    std::vector<double> f(static_cast<std::size_t>(t.nx) * t.na);
    auto node = [](int i, int n) { return std::cos(pi * (i + 0.5) / n); };
    auto radius = [&](double alpha) { return monodisperse_ ? a_min_ : mid_ + half_ * alpha; };
    auto exact = [&](double x, double ar) { return cylinder_part(ar, R - ar * x, R, -ar, ar) / (ar * ar * ar); };
    for (int i = 0; i < t.nx; ++i)
      for (int j = 0; j < t.na; ++j)
        f[static_cast<std::size_t>(i) * t.na + j] = exact(node(i, t.nx), radius(node(j, t.na)));
    t.c.assign(f.size(), 0.0);
    for (int p = 0; p < t.nx; ++p)
      for (int q = 0; q < t.na; ++q) {
        double sum = 0.0;
        for (int i = 0; i < t.nx; ++i)
          for (int j = 0; j < t.na; ++j)
            sum += f[static_cast<std::size_t>(i) * t.na + j] * std::cos(pi * p * (i + 0.5) / t.nx) *
                   std::cos(pi * q * (j + 0.5) / t.na);
        t.c[t.at(p, q)] = sum * (p ? 2.0 : 1.0) / t.nx * (q ? 2.0 : 1.0) / t.na;
      }
    // Check on a uniform grid (ends included) between and beyond the nodes.
    bool ok = true;
    const int mx = 2 * t.nx + 1, ma = t.na > 1 ? 2 * t.na + 1 : 1;
    std::array<double, ShellVolumes::kMaxAlphaDegree> ta{};
    for (int j = 0; j < ma && ok; ++j) {
      const double alpha = ma > 1 ? -1.0 + 2.0 * j / (ma - 1) : 0.0;
      chebyshev_values(alpha, t.na, ta);
      for (int i = 0; i < mx && ok; ++i) {
        const double x = -1.0 + 2.0 * i / (mx - 1);
        const double err = t.eval(x, ta) - exact(x, radius(alpha));
        ok = std::abs(err) <= kTolerance * (4.0 * pi / 3.0);
      }
    }
    if (ok) {
      t.ok = true;
      *table = std::move(t);
      break;
    }
  }
  return *table;
}

double ShellVolumes::alpha(double a) const { return half_ > 0.0 ? std::clamp((a - mid_) / half_, -1.0, 1.0) : 0.0; }

ShellVolumes::Sphere ShellVolumes::sphere(double a) const {
  Sphere s;
  s.ball = slab_part(a, -a, a);  // as sphere_bin_volumes for a sphere inside rho <= R
  s.inverse = 1.0 / a;
  std::array<double, kMaxAlphaDegree> t;
  chebyshev_values(alpha(a), kSphereAlphaDegree, t);
  std::copy_n(t.begin(), kSphereAlphaDegree, s.t.begin());
  return s;
}

double ShellVolumes::inside(std::size_t edge, double a, double d, const Sphere& s) const {
  const double R = edges_[edge];
  if (!(R > 0.0) || R <= d - a) return 0.0;
  if (R >= d + a) return s.ball;
  const Table& t = table(edge);
  if (!t.ok || a < a_min_ || a > a_max_) return cylinder_part(a, d, R, -a, a);
  const double x = std::clamp((R - d) * s.inverse, -1.0, 1.0);
  double f;
  if (t.na <= kSphereAlphaDegree) {
    f = t.eval(x, s.t);
  } else {
    std::array<double, kMaxAlphaDegree> ta;
    chebyshev_values(alpha(a), t.na, ta);
    f = t.eval(x, ta);
  }
  return std::clamp(a * a * a * f, 0.0, s.ball);
}

bool ShellVolumes::two_shells(double d, double a, const Sphere& s, TwoBins& out) const {
  // As slab_two_bins: the shells of the sphere's inner (i0) and outer (i1) extent, both inside
  // the grid. volumes_at would take inside(i0) = 0 (e[i0] <= d - a) and inside(i1 + 1) = s.ball
  // (e[i1 + 1] >= d + a); so the shells' volumes are inside(i1) - 0 and s.ball - inside(i1), or
  // s.ball alone for one shell (here 0 - 0 and s.ball - 0 in the same shell).
  const int last = static_cast<int>(edges_.size()) - 1;
  if (!(d >= a)) return false;
  const int i0 = edges_.last_at_or_below(d - a);
  if (i0 < 0 || i0 >= last) return false;
  const int i1 = i0 + (edges_[static_cast<std::size_t>(i0) + 1] < d + a ? 1 : 0);
  if (i1 >= last || !(d + a <= edges_[static_cast<std::size_t>(i1) + 1])) return false;
  const double middle = i1 > i0 ? inside(static_cast<std::size_t>(i1), a, d, s) : 0.0;
  out.bin[0] = i0;
  out.bin[1] = i1;
  out.volume[0] = middle - 0.0;
  out.volume[1] = s.ball - middle;
  out.centre = i0 + (edges_[static_cast<std::size_t>(i0) + 1] <= d ? 1 : 0);
  return true;
}

void ShellVolumes::volumes(const Vec3& c, double a, std::vector<BinVolume>& out) const {
  volumes_at(axis_distance(c), a, out);
}

void ShellVolumes::volumes_at(double d, double a, const Sphere& s, std::vector<BinVolume>& out) const {
  out.clear();
  if (edges_.size() < 2) return;
  const auto [ir0, ir1] = edges_.touched(std::max(0.0, d - a), d + a);
  double inner = inside(static_cast<std::size_t>(ir0), a, d, s);
  for (int ir = ir0; ir < ir1; ++ir) {
    const double outer = inside(static_cast<std::size_t>(ir) + 1, a, d, s);
    const double v = outer - inner;
    if (v > 0.0) out.push_back({0, ir, v});
    inner = outer;
  }
}

}  // namespace shearcell

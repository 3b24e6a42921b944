#include "engine/scheduler/pair_scan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "physics/free_flight.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

// GCC 12's AVX-512 intrinsics pass _mm512_undefined_pd() as the unused merge operand, which its
// own -Wmaybe-uninitialized then reports at every inlined use (GCC bug 105593, fixed in 13).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

namespace shearcell {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

// Smaller time first, then the smaller partner id.
inline bool better(double t, std::int32_t j, const PairHit& best) {
  return t < best.t || (t == best.t && j < best.partner);
}

#if defined(__x86_64__)
// Four candidates' first cache lines [r_x r_y r_z t | v_x v_y v_z radius], transposed to one
// register per field.
struct Lanes {
  __m256d rx, ry, rz, t, vx, vy, vz, radius;
};

__attribute__((target("avx2"))) inline Lanes load_lanes(const Particle* p0, const Particle* p1,
                                                         const Particle* p2, const Particle* p3) {
  const __m256d l0 = _mm256_load_pd(&p0->r[0]), l1 = _mm256_load_pd(&p1->r[0]);
  const __m256d l2 = _mm256_load_pd(&p2->r[0]), l3 = _mm256_load_pd(&p3->r[0]);
  const __m256d h0 = _mm256_load_pd(&p0->v[0]), h1 = _mm256_load_pd(&p1->v[0]);
  const __m256d h2 = _mm256_load_pd(&p2->v[0]), h3 = _mm256_load_pd(&p3->v[0]);
  Lanes s;
  // unpacklo(l0, l1) = [x0 x1 z0 z1], unpackhi(l0, l1) = [y0 y1 t0 t1].
  const __m256d a0 = _mm256_unpacklo_pd(l0, l1), a1 = _mm256_unpackhi_pd(l0, l1);
  const __m256d a2 = _mm256_unpacklo_pd(l2, l3), a3 = _mm256_unpackhi_pd(l2, l3);
  s.rx = _mm256_permute2f128_pd(a0, a2, 0x20);
  s.rz = _mm256_permute2f128_pd(a0, a2, 0x31);
  s.ry = _mm256_permute2f128_pd(a1, a3, 0x20);
  s.t = _mm256_permute2f128_pd(a1, a3, 0x31);
  const __m256d b0 = _mm256_unpacklo_pd(h0, h1), b1 = _mm256_unpackhi_pd(h0, h1);
  const __m256d b2 = _mm256_unpacklo_pd(h2, h3), b3 = _mm256_unpackhi_pd(h2, h3);
  s.vx = _mm256_permute2f128_pd(b0, b2, 0x20);
  s.vz = _mm256_permute2f128_pd(b0, b2, 0x31);
  s.vy = _mm256_permute2f128_pd(b1, b3, 0x20);
  s.radius = _mm256_permute2f128_pd(b1, b3, 0x31);
  return s;
}

// The least of four lanes, in every lane.
__attribute__((target("avx2"))) inline __m256d min_of_lanes4(__m256d x) {
  const __m256d halves = _mm256_min_pd(x, _mm256_permute2f128_pd(x, x, 1));
  return _mm256_min_pd(halves, _mm256_permute_pd(halves, 5));
}

template <bool Periodic>
__attribute__((target("avx2"))) PairHit scan_avx2(const Particle* ps, const Particle& a,
                                                   const PairCandidates& c) {
  static_assert(offsetof(Particle, r) == 0 && offsetof(Particle, t) == 24 && offsetof(Particle, v) == 32 &&
                    offsetof(Particle, radius) == 56,
                "the AVX2 kernel loads [r t] and [v radius] as 32-byte halves of the first cache line");
  const __m256d arx = _mm256_set1_pd(a.r[0]), ary = _mm256_set1_pd(a.r[1]), arz = _mm256_set1_pd(a.r[2]);
  const __m256d avx = _mm256_set1_pd(a.v[0]), avy = _mm256_set1_pd(a.v[1]), avz = _mm256_set1_pd(a.v[2]);
  const __m256d at = _mm256_set1_pd(a.t), arad = _mm256_set1_pd(a.radius);
  const __m256d avmax = _mm256_set1_pd(std::max(std::max(std::abs(a.v[0]), std::abs(a.v[1])), std::abs(a.v[2])));
  const __m256d zero = _mm256_setzero_pd(), never = _mm256_set1_pd(kNever);
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d neg_res = _mm256_set1_pd(-flight::resolution);
  const __m128i lane = _mm_set_epi32(3, 2, 1, 0);
  const __m256d box_x = _mm256_set1_pd(c.box[0]), box_y = _mm256_set1_pd(c.box[1]), box_z = _mm256_set1_pd(c.box[2]);
  __m256d best_t = never, best_j = never;
  for (int k = 0; k < c.count; k += 4) {
    const int left = c.count - k;
    // Lanes past the end read the owner itself and are masked out.
    const __m128i live = _mm_cmplt_epi32(lane, _mm_set1_epi32(left));
    const __m256d in_range = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(live));
    const __m128i e = _mm_maskload_epi32(reinterpret_cast<const int*>(c.entry + k), live);
    const __m128i id = Periodic ? _mm_srli_epi32(e, kImageBits) : e;
    alignas(16) std::int32_t ids[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(ids), id);
    const Particle* p0 = ps + ids[0];
    const Particle* p1 = left > 1 ? ps + ids[1] : &a;
    const Particle* p2 = left > 2 ? ps + ids[2] : &a;
    const Particle* p3 = left > 3 ? ps + ids[3] : &a;
    const Lanes b = load_lanes(p0, p1, p2, p3);
    const __m256d jv = _mm256_cvtepi32_pd(id);
    // t_ref = max(t_a, t_j) (std::max(t_a, t_j) = t_j > t_a ? t_j : t_a, as _mm256_max_pd(t_j, t_a)).
    const __m256d t_ref = _mm256_max_pd(b.t, at);
    const __m256d sa = _mm256_sub_pd(t_ref, at), sb = _mm256_sub_pd(t_ref, b.t);
    __m256d dx = _mm256_sub_pd(_mm256_add_pd(arx, _mm256_mul_pd(avx, sa)), _mm256_add_pd(b.rx, _mm256_mul_pd(b.vx, sb)));
    __m256d dy = _mm256_sub_pd(_mm256_add_pd(ary, _mm256_mul_pd(avy, sa)), _mm256_add_pd(b.ry, _mm256_mul_pd(b.vy, sb)));
    __m256d dz = _mm256_sub_pd(_mm256_add_pd(arz, _mm256_mul_pd(avz, sa)), _mm256_add_pd(b.rz, _mm256_mul_pd(b.vz, sb)));
    if constexpr (Periodic) {
      // image_a = s_a * box_a, s_a = ((e >> 2a) & 3) - 1: exact, as in the scalar kernel.
      const __m128i three = _mm_set1_epi32(3), one = _mm_set1_epi32(1);
      const __m128i sx = _mm_sub_epi32(_mm_and_si128(e, three), one);
      const __m128i sy = _mm_sub_epi32(_mm_and_si128(_mm_srli_epi32(e, 2), three), one);
      const __m128i sz = _mm_sub_epi32(_mm_and_si128(_mm_srli_epi32(e, 4), three), one);
      dx = _mm256_sub_pd(dx, _mm256_mul_pd(_mm256_cvtepi32_pd(sx), box_x));
      dy = _mm256_sub_pd(dy, _mm256_mul_pd(_mm256_cvtepi32_pd(sy), box_y));
      dz = _mm256_sub_pd(dz, _mm256_mul_pd(_mm256_cvtepi32_pd(sz), box_z));
    }
    const __m256d dvx = _mm256_sub_pd(avx, b.vx), dvy = _mm256_sub_pd(avy, b.vy), dvz = _mm256_sub_pd(avz, b.vz);
    const __m256d bd = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dvx), _mm256_mul_pd(dy, dvy)), _mm256_mul_pd(dz, dvz));
    const __m256d sigma = _mm256_add_pd(arad, b.radius);
    const __m256d c2 = _mm256_sub_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz)),
        _mm256_mul_pd(sigma, sigma));
    const __m256d a2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dvx, dvx), _mm256_mul_pd(dvy, dvy)), _mm256_mul_pd(dvz, dvz));
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bd, bd), _mm256_mul_pd(a2, c2));
    // v_scale = max(|v_a|_inf, |v_j|_inf); the slowest approach a collision can reverse.
    const __m256d vmax_b = _mm256_max_pd(_mm256_max_pd(_mm256_andnot_pd(sign, b.vx), _mm256_andnot_pd(sign, b.vy)),
                                         _mm256_andnot_pd(sign, b.vz));
    const __m256d v_scale = _mm256_max_pd(vmax_b, avmax);
    const __m256d threshold = _mm256_mul_pd(_mm256_mul_pd(neg_res, sigma), v_scale);
    const __m256d touching = _mm256_cmp_pd(c2, zero, _CMP_LE_OQ);
    // Approaching (b < 0 and faster than round-off) and either touching or not passing by.
    __m256d valid = _mm256_and_pd(in_range, _mm256_cmp_pd(bd, threshold, _CMP_LT_OQ));
    valid = _mm256_and_pd(valid, _mm256_cmp_pd(bd, zero, _CMP_LT_OQ));
    valid = _mm256_and_pd(valid, _mm256_or_pd(touching, _mm256_cmp_pd(disc, zero, _CMP_GE_OQ)));
    if (_mm256_movemask_pd(valid) == 0) continue;
    // dt = c / (-b + sqrt(disc)), or 0 when touching.
    const __m256d root = _mm256_sqrt_pd(_mm256_max_pd(disc, zero));
    const __m256d dt = _mm256_blendv_pd(_mm256_div_pd(c2, _mm256_add_pd(_mm256_xor_pd(bd, sign), root)), zero, touching);
    const __m256d t = _mm256_blendv_pd(never, _mm256_add_pd(t_ref, dt), valid);
    const __m256d earlier = _mm256_or_pd(
        _mm256_cmp_pd(t, best_t, _CMP_LT_OQ),
        _mm256_and_pd(_mm256_cmp_pd(t, best_t, _CMP_EQ_OQ), _mm256_cmp_pd(jv, best_j, _CMP_LT_OQ)));
    best_t = _mm256_blendv_pd(best_t, t, earlier);
    best_j = _mm256_blendv_pd(best_j, jv, earlier);
  }
  // The lanes' earliest (time, then id), without a branch per lane: the least time, the least id
  // among the lanes at that time (== counts -0 and +0 alike, as better() does), the first such
  // lane. best_t never holds a NaN (a lane takes only times below its current one).
  const __m256d t_min = min_of_lanes4(best_t);
  const double t = _mm256_cvtsd_f64(t_min);
  if (!(t < kNever)) return PairHit{kNever, -1};
  const __m256d at_t = _mm256_cmp_pd(best_t, t_min, _CMP_EQ_OQ);
  const __m256d j_min = min_of_lanes4(_mm256_blendv_pd(_mm256_set1_pd(kNever), best_j, at_t));
  const int first = __builtin_ctz(static_cast<unsigned>(
      _mm256_movemask_pd(_mm256_and_pd(at_t, _mm256_cmp_pd(best_j, j_min, _CMP_EQ_OQ)))));
  alignas(32) double ts[4];
  _mm256_store_pd(ts, best_t);
  return PairHit{ts[first], static_cast<std::int32_t>(_mm256_cvtsd_f64(j_min))};
}

// The least of eight lanes.
__attribute__((target("avx512f,avx512vl"))) inline double min_of_lanes8(__m512d x) {
  const __m256d halves = _mm256_min_pd(_mm512_castpd512_pd256(x), _mm512_extractf64x4_pd(x, 1));
  return _mm256_cvtsd_f64(min_of_lanes4(halves));
}

// Eight candidates' first cache lines, one 64-byte load each, transposed to one register per
// field (three rounds of unpack and 128-bit shuffles).
struct Lanes8 {
  __m512d rx, ry, rz, t, vx, vy, vz, radius;
};

__attribute__((target("avx512f,avx512vl"))) inline Lanes8 load_lanes8(const Particle* const p[8]) {
  __m512d r[8];
  for (int k = 0; k < 8; ++k) r[k] = _mm512_load_pd(&p[k]->r[0]);
  __m512d t[8], u[8];
  for (int k = 0; k < 4; ++k) {
    t[2 * k] = _mm512_unpacklo_pd(r[2 * k], r[2 * k + 1]);
    t[2 * k + 1] = _mm512_unpackhi_pd(r[2 * k], r[2 * k + 1]);
  }
  // u[0] = fields 0/4 of rows 0-3, u[1] = 2/6, u[2] = 1/5, u[3] = 3/7; u[4..7] the same of rows 4-7.
  for (int h = 0; h < 2; ++h) {
    u[4 * h + 0] = _mm512_shuffle_f64x2(t[4 * h + 0], t[4 * h + 2], 0x88);
    u[4 * h + 1] = _mm512_shuffle_f64x2(t[4 * h + 0], t[4 * h + 2], 0xDD);
    u[4 * h + 2] = _mm512_shuffle_f64x2(t[4 * h + 1], t[4 * h + 3], 0x88);
    u[4 * h + 3] = _mm512_shuffle_f64x2(t[4 * h + 1], t[4 * h + 3], 0xDD);
  }
  Lanes8 s;
  s.rx = _mm512_shuffle_f64x2(u[0], u[4], 0x88);
  s.vx = _mm512_shuffle_f64x2(u[0], u[4], 0xDD);
  s.rz = _mm512_shuffle_f64x2(u[1], u[5], 0x88);
  s.vz = _mm512_shuffle_f64x2(u[1], u[5], 0xDD);
  s.ry = _mm512_shuffle_f64x2(u[2], u[6], 0x88);
  s.vy = _mm512_shuffle_f64x2(u[2], u[6], 0xDD);
  s.t = _mm512_shuffle_f64x2(u[3], u[7], 0x88);
  s.radius = _mm512_shuffle_f64x2(u[3], u[7], 0xDD);
  return s;
}

template <bool Periodic>
__attribute__((target("avx512f,avx512vl"))) PairHit scan_avx512(const Particle* ps, const Particle& a,
                                                                 const PairCandidates& c) {
  const __m512d arx = _mm512_set1_pd(a.r[0]), ary = _mm512_set1_pd(a.r[1]), arz = _mm512_set1_pd(a.r[2]);
  const __m512d avx = _mm512_set1_pd(a.v[0]), avy = _mm512_set1_pd(a.v[1]), avz = _mm512_set1_pd(a.v[2]);
  const __m512d at = _mm512_set1_pd(a.t), arad = _mm512_set1_pd(a.radius);
  const __m512d avmax = _mm512_set1_pd(std::max(std::max(std::abs(a.v[0]), std::abs(a.v[1])), std::abs(a.v[2])));
  const __m512d zero = _mm512_setzero_pd(), never = _mm512_set1_pd(kNever);
  const __m512i sign = _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ull));
  const __m512d neg_res = _mm512_set1_pd(-flight::resolution);
  const __m512d box_x = _mm512_set1_pd(c.box[0]), box_y = _mm512_set1_pd(c.box[1]), box_z = _mm512_set1_pd(c.box[2]);
  __m512d best_t = never, best_j = never;
  for (int k = 0; k < c.count; k += 8) {
    const int left = c.count - k;
    const __mmask8 live = left >= 8 ? static_cast<__mmask8>(0xFF) : static_cast<__mmask8>((1u << left) - 1u);
    const __m256i e = _mm256_maskz_loadu_epi32(live, c.entry + k);
    const __m256i id = Periodic ? _mm256_srli_epi32(e, kImageBits) : e;
    alignas(32) std::int32_t ids[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ids), id);
    // Lanes past the end read the owner itself and are masked out.
    const Particle* p[8];
    for (int l = 0; l < 8; ++l) p[l] = l < left ? ps + ids[l] : &a;
    const Lanes8 b = load_lanes8(p);
    const __m512d jv = _mm512_cvtepi32_pd(id);
    const __m512d t_ref = _mm512_max_pd(b.t, at);
    const __m512d sa = _mm512_sub_pd(t_ref, at), sb = _mm512_sub_pd(t_ref, b.t);
    __m512d dx = _mm512_sub_pd(_mm512_add_pd(arx, _mm512_mul_pd(avx, sa)), _mm512_add_pd(b.rx, _mm512_mul_pd(b.vx, sb)));
    __m512d dy = _mm512_sub_pd(_mm512_add_pd(ary, _mm512_mul_pd(avy, sa)), _mm512_add_pd(b.ry, _mm512_mul_pd(b.vy, sb)));
    __m512d dz = _mm512_sub_pd(_mm512_add_pd(arz, _mm512_mul_pd(avz, sa)), _mm512_add_pd(b.rz, _mm512_mul_pd(b.vz, sb)));
    if constexpr (Periodic) {
      const __m256i three = _mm256_set1_epi32(3), one = _mm256_set1_epi32(1);
      const __m256i sx = _mm256_sub_epi32(_mm256_and_si256(e, three), one);
      const __m256i sy = _mm256_sub_epi32(_mm256_and_si256(_mm256_srli_epi32(e, 2), three), one);
      const __m256i sz = _mm256_sub_epi32(_mm256_and_si256(_mm256_srli_epi32(e, 4), three), one);
      dx = _mm512_sub_pd(dx, _mm512_mul_pd(_mm512_cvtepi32_pd(sx), box_x));
      dy = _mm512_sub_pd(dy, _mm512_mul_pd(_mm512_cvtepi32_pd(sy), box_y));
      dz = _mm512_sub_pd(dz, _mm512_mul_pd(_mm512_cvtepi32_pd(sz), box_z));
    }
    const __m512d dvx = _mm512_sub_pd(avx, b.vx), dvy = _mm512_sub_pd(avy, b.vy), dvz = _mm512_sub_pd(avz, b.vz);
    const __m512d bd = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dvx), _mm512_mul_pd(dy, dvy)), _mm512_mul_pd(dz, dvz));
    const __m512d sigma = _mm512_add_pd(arad, b.radius);
    const __m512d c2 = _mm512_sub_pd(
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz)),
        _mm512_mul_pd(sigma, sigma));
    const __m512d a2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dvx, dvx), _mm512_mul_pd(dvy, dvy)), _mm512_mul_pd(dvz, dvz));
    const __m512d disc = _mm512_sub_pd(_mm512_mul_pd(bd, bd), _mm512_mul_pd(a2, c2));
    const __m512d vmax_b = _mm512_max_pd(_mm512_max_pd(_mm512_abs_pd(b.vx), _mm512_abs_pd(b.vy)), _mm512_abs_pd(b.vz));
    const __m512d v_scale = _mm512_max_pd(vmax_b, avmax);
    const __m512d threshold = _mm512_mul_pd(_mm512_mul_pd(neg_res, sigma), v_scale);
    const __mmask8 touching = _mm512_cmp_pd_mask(c2, zero, _CMP_LE_OQ);
    __mmask8 valid = live & _mm512_cmp_pd_mask(bd, threshold, _CMP_LT_OQ) & _mm512_cmp_pd_mask(bd, zero, _CMP_LT_OQ);
    valid &= touching | _mm512_cmp_pd_mask(disc, zero, _CMP_GE_OQ);
    if (valid == 0) continue;
    const __m512d root = _mm512_sqrt_pd(_mm512_max_pd(disc, zero));
    const __m512d neg_b = _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(bd), sign));
    const __m512d dt = _mm512_mask_blend_pd(touching, _mm512_div_pd(c2, _mm512_add_pd(neg_b, root)), zero);
    const __m512d t = _mm512_mask_blend_pd(valid, never, _mm512_add_pd(t_ref, dt));
    const __mmask8 earlier = _mm512_cmp_pd_mask(t, best_t, _CMP_LT_OQ) |
                             (_mm512_cmp_pd_mask(t, best_t, _CMP_EQ_OQ) & _mm512_cmp_pd_mask(jv, best_j, _CMP_LT_OQ));
    best_t = _mm512_mask_blend_pd(earlier, best_t, t);
    best_j = _mm512_mask_blend_pd(earlier, best_j, jv);
  }
  // The lanes' earliest, as in scan_avx2.
  const double t = min_of_lanes8(best_t);
  if (!(t < kNever)) return PairHit{kNever, -1};
  const __mmask8 at_t = _mm512_cmp_pd_mask(best_t, _mm512_set1_pd(t), _CMP_EQ_OQ);
  const double j = min_of_lanes8(_mm512_mask_blend_pd(at_t, _mm512_set1_pd(kNever), best_j));
  const int first = __builtin_ctz(static_cast<unsigned>(at_t & _mm512_cmp_pd_mask(best_j, _mm512_set1_pd(j), _CMP_EQ_OQ)));
  alignas(64) double ts[8];
  _mm512_store_pd(ts, best_t);
  return PairHit{ts[first], static_cast<std::int32_t>(j)};
}

// find_shells, eight candidates at a time: two centres per 512-bit register (32-byte loads),
// transposed to one register per field; the passing entries compress-stored in order.
__attribute__((target("avx512f,avx512vl"))) int find_shells_avx512(const ShellCentre* centres,
                                                                   const ShellCandidates& c, std::uint32_t* out) {
  const __m512d cx = _mm512_set1_pd(c.centre[0]), cy = _mm512_set1_pd(c.centre[1]), cz = _mm512_set1_pd(c.centre[2]);
  const __m512d box_x = _mm512_set1_pd(c.box[0]), box_y = _mm512_set1_pd(c.box[1]), box_z = _mm512_set1_pd(c.box[2]);
  const __m512d reach0 = _mm512_set1_pd(c.reach0);
  const __m256i self = _mm256_set1_epi32(c.self);
  const __m256i three = _mm256_set1_epi32(3), one = _mm256_set1_epi32(1);
  int n = 0;
  for (int k = 0; k < c.count; k += 8) {
    const int left = std::min(8, c.count - k);
    const __mmask8 valid = static_cast<__mmask8>((1u << left) - 1u);
    const __m256i e = _mm256_maskz_loadu_epi32(valid, c.entry + k);
    alignas(32) std::uint32_t ids[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ids), _mm256_srli_epi32(e, kImageBits));
    const double* q[8];
    for (int l = 0; l < 8; ++l) q[l] = centres[static_cast<std::size_t>(l < left ? ids[l] : ids[0]) * static_cast<std::size_t>(c.stride)].c;
    // Lanes in order 0..7 after the transpose: [q0 | q2], [q1 | q3], [q4 | q6], [q5 | q7].
    const __m512d z0 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(q[0])), _mm256_load_pd(q[2]), 1);
    const __m512d z1 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(q[1])), _mm256_load_pd(q[3]), 1);
    const __m512d z2 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(q[4])), _mm256_load_pd(q[6]), 1);
    const __m512d z3 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_load_pd(q[5])), _mm256_load_pd(q[7]), 1);
    const __m512d t0 = _mm512_unpacklo_pd(z0, z1), t1 = _mm512_unpackhi_pd(z0, z1);
    const __m512d t2 = _mm512_unpacklo_pd(z2, z3), t3 = _mm512_unpackhi_pd(z2, z3);
    const __m512d jx = _mm512_shuffle_f64x2(t0, t2, _MM_SHUFFLE(2, 0, 2, 0));
    const __m512d jz = _mm512_shuffle_f64x2(t0, t2, _MM_SHUFFLE(3, 1, 3, 1));
    const __m512d jy = _mm512_shuffle_f64x2(t1, t3, _MM_SHUFFLE(2, 0, 2, 0));
    const __m512d jr = _mm512_shuffle_f64x2(t1, t3, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256i sx = _mm256_sub_epi32(_mm256_and_si256(e, three), one);
    const __m256i sy = _mm256_sub_epi32(_mm256_and_si256(_mm256_srli_epi32(e, 2), three), one);
    const __m256i sz = _mm256_sub_epi32(_mm256_and_si256(_mm256_srli_epi32(e, 4), three), one);
    const __m512d dx = _mm512_sub_pd(_mm512_sub_pd(cx, _mm512_mul_pd(_mm512_cvtepi32_pd(sx), box_x)), jx);
    const __m512d dy = _mm512_sub_pd(_mm512_sub_pd(cy, _mm512_mul_pd(_mm512_cvtepi32_pd(sy), box_y)), jy);
    const __m512d dz = _mm512_sub_pd(_mm512_sub_pd(cz, _mm512_mul_pd(_mm512_cvtepi32_pd(sz), box_z)), jz);
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d reach = _mm512_add_pd(reach0, jr);
    const __m256i j = _mm256_srli_epi32(e, kImageBits);
    const __mmask8 other = c.only_above ? _mm256_cmpgt_epi32_mask(j, self) : _mm256_cmpneq_epi32_mask(j, self);
    const __mmask8 in = _mm512_cmp_pd_mask(d2, _mm512_mul_pd(reach, reach), _CMP_LT_OQ) & other & valid;
    _mm256_mask_compressstoreu_epi32(out + n, in, e);
    n += __builtin_popcount(static_cast<unsigned>(in));
  }
  return n;
}

// Rows of 4 (a run is 12 entries, one masked load), 8 (16 + 8) or 16 (three loads): the real
// entries of each row picked by a mask from the counts, compressed to the front of a register,
// stored whole.
// Coded: entries (id << shift | code), else the ids as they are (shift and codes 0).
template <int Cap, bool Coded>
__attribute__((target("avx512f,avx512vl"))) int gather_cell_runs_avx512(const CellRuns& r, std::uint32_t* out) {
  const __m128i shift = _mm_cvtsi32_si128(r.shift);
  int n = 0;
  for (int k = 0; k < r.n; ++k) {
    const std::int32_t* rows = r.rows + static_cast<std::ptrdiff_t>(r.first[k]) * Cap;
    const std::uint32_t* counts = r.counts + r.first[k];
    const unsigned c0 = counts[0], c1 = counts[1], c2 = counts[2];
    const __m512i code = _mm512_set1_epi32(static_cast<int>(r.code[k]));
    if constexpr (Cap == 4) {
      const __m512i a = _mm512_maskz_loadu_epi32(0x0FFF, rows);
      const auto m = static_cast<__mmask16>(((1u << c0) - 1u) | ((1u << c1) - 1u) << 4 | ((1u << c2) - 1u) << 8);
      const __m512i e = _mm512_maskz_compress_epi32(m, a);
      _mm512_storeu_si512(out + n, Coded ? _mm512_or_si512(_mm512_sll_epi32(e, shift), code) : e);
    } else if constexpr (Cap == 16) {
      int at = n;
      for (int row = 0; row < 3; ++row) {
        const unsigned c = counts[row];
        const __m512i e = _mm512_maskz_compress_epi32(static_cast<__mmask16>((1u << c) - 1u),
                                                      _mm512_loadu_si512(rows + 16 * row));
        _mm512_storeu_si512(out + at, Coded ? _mm512_or_si512(_mm512_sll_epi32(e, shift), code) : e);
        at += static_cast<int>(c);
      }
    } else {
      const __m512i a = _mm512_loadu_si512(rows);
      const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rows + 16));
      const auto ma = static_cast<__mmask16>(((1u << c0) - 1u) | ((1u << c1) - 1u) << 8);
      const auto mb = static_cast<__mmask8>((1u << c2) - 1u);
      const __m512i ea = _mm512_maskz_compress_epi32(ma, a);
      const __m256i eb = _mm256_maskz_compress_epi32(mb, b);
      _mm512_storeu_si512(out + n, Coded ? _mm512_or_si512(_mm512_sll_epi32(ea, shift), code) : ea);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + n + c0 + c1),
                          Coded ? _mm256_or_si256(_mm256_sll_epi32(eb, shift), _mm512_castsi512_si256(code)) : eb);
    }
    n += static_cast<int>(c0 + c1 + c2);
  }
  return n;
}
#endif

}  // namespace

template <bool Periodic>
PairHit scan_pairs_scalar(const Particle* ps, const Particle& a, const PairCandidates& c) {
  const double a_vmax = std::max(std::max(std::abs(a.v[0]), std::abs(a.v[1])), std::abs(a.v[2]));
  PairHit hit{kNever, -1};
  for (int k = 0; k < c.count; ++k) {
    const std::uint32_t e = c.entry[k];
    const std::int32_t j = static_cast<std::int32_t>(Periodic ? e >> kImageBits : e);
    const Particle& b = ps[j];
    const double t_ref = std::max(a.t, b.t);
    const double sa = t_ref - a.t, sb = t_ref - b.t;
    double dx = (a.r[0] + a.v[0] * sa) - (b.r[0] + b.v[0] * sb);
    double dy = (a.r[1] + a.v[1] * sa) - (b.r[1] + b.v[1] * sb);
    double dz = (a.r[2] + a.v[2] * sa) - (b.r[2] + b.v[2] * sb);
    if constexpr (Periodic) {
      dx -= image_shift(e, 0) * c.box[0];
      dy -= image_shift(e, 1) * c.box[1];
      dz -= image_shift(e, 2) * c.box[2];
    }
    const double v_scale = std::max(a_vmax, std::max(std::max(std::abs(b.v[0]), std::abs(b.v[1])), std::abs(b.v[2])));
    const double dt = flight::pair_contact(Vec3(dx, dy, dz), a.v - b.v, a.radius + b.radius, v_scale);
    if (dt == flight::never) continue;
    const double t = t_ref + dt;
    if (better(t, j, hit)) hit = PairHit{t, j};
  }
  return hit;
}

template <bool Periodic>
PairHit scan_pairs(const Particle* ps, const Particle& a, const PairCandidates& c) {
#if defined(__x86_64__)
  switch (simd()) {
    case Simd::avx512: return scan_avx512<Periodic>(ps, a, c);
    case Simd::avx2: return scan_avx2<Periodic>(ps, a, c);
    case Simd::scalar: break;
  }
#endif
  return scan_pairs_scalar<Periodic>(ps, a, c);
}

int find_shells_scalar(const ShellCentre* centres, const ShellCandidates& c, std::uint32_t* out) {
  int n = 0;
  for (int k = 0; k < c.count; ++k) {
    const std::uint32_t e = c.entry[k];
    const std::int32_t j = static_cast<std::int32_t>(e >> kImageBits);
    const ShellCentre& cj = centres[static_cast<std::size_t>(j) * static_cast<std::size_t>(c.stride)];
    const double dx = (c.centre[0] - image_shift(e, 0) * c.box[0]) - cj.c[0];
    const double dy = (c.centre[1] - image_shift(e, 1) * c.box[1]) - cj.c[1];
    const double dz = (c.centre[2] - image_shift(e, 2) * c.box[2]) - cj.c[2];
    const double reach = c.reach0 + cj.radius;
    const bool in = (dx * dx + dy * dy) + dz * dz < reach * reach && (c.only_above ? j > c.self : j != c.self);
    out[n] = e;  // kept or overwritten: no branch
    n += in;
  }
  return n;
}

int find_shells(const ShellCentre* centres, const ShellCandidates& c, std::uint32_t* out) {
#if defined(__x86_64__)
  if (simd() == Simd::avx512) return find_shells_avx512(centres, c, out);
#endif
  return find_shells_scalar(centres, c, out);
}

int gather_cell_runs_scalar(const CellRuns& r, std::uint32_t* out) {
  int n = 0;
  for (int k = 0; k < r.n; ++k)
    for (std::int32_t c = r.first[k]; c < r.first[k] + 3; ++c) {
      const std::int32_t* row = r.rows + static_cast<std::ptrdiff_t>(c) * r.cap;
      for (std::uint32_t m = 0; m < r.counts[c]; ++m) out[n++] = static_cast<std::uint32_t>(row[m]) << r.shift | r.code[k];
    }
  return n;
}

int gather_cell_runs(const CellRuns& r, std::uint32_t* out) {
#if defined(__x86_64__)
  if (simd() == Simd::avx512) {
    const bool coded = r.shift != 0;
    if (r.cap == 4) return coded ? gather_cell_runs_avx512<4, true>(r, out) : gather_cell_runs_avx512<4, false>(r, out);
    if (r.cap == 8) return coded ? gather_cell_runs_avx512<8, true>(r, out) : gather_cell_runs_avx512<8, false>(r, out);
    if (r.cap == 16) return coded ? gather_cell_runs_avx512<16, true>(r, out) : gather_cell_runs_avx512<16, false>(r, out);
  }
#endif
  return gather_cell_runs_scalar(r, out);
}

template PairHit scan_pairs<true>(const Particle*, const Particle&, const PairCandidates&);
template PairHit scan_pairs<false>(const Particle*, const Particle&, const PairCandidates&);
template PairHit scan_pairs_scalar<true>(const Particle*, const Particle&, const PairCandidates&);
template PairHit scan_pairs_scalar<false>(const Particle*, const Particle&, const PairCandidates&);

}  // namespace shearcell

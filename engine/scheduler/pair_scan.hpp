#pragma once
// The earliest pair contact among the candidates of one prediction: the inner loop of the event
// engine (docs/event-loop.md, "Pair kernels"). One particle `a` against a list of candidate partners (ids
// into the particle array, and in the periodic box the image shift to subtract from each
// candidate's separation; PairCandidates). The result is the earliest contact under the engine's total order:
// the smallest time, and among equal times the smallest partner id (for a fixed owner the order
// of event.hpp by lower then higher id is the order of the partner's id).
//
// Each candidate's contact time is the canonical one of docs/checkpoints.md, computed from the predicting
// side: t_ref = max(t_a, t_j), d = (r_a + v_a (t_ref - t_a)) - (r_j + v_j (t_ref - t_j)) - image,
// dv = v_a - v_j, b = (d_x dv_x + d_y dv_y) + d_z dv_z, c = ((d_x^2 + d_y^2) + d_z^2) - sigma^2;
// IEEE subtraction is antisymmetric, so the pair's time is the same bit for bit from either side.
//
// Three kernels compute it: a plain scalar one (the reference, and the path on CPUs without
// AVX2) and branch-free AVX2 and AVX-512 ones, four and eight candidates at a time. Every lane performs the IEEE operations
// of the scalar expression in the same order, with no fused multiply-add, so both return the same
// time and partner bit for bit; tests/test_pair_scan.cpp checks them against each other and
// against a brute-force prediction, and whole runs with each kernel against each other.
#include <cstdint>

#include "core/simd.hpp"
#include "physics/particle.hpp"

namespace shearcell {

// The candidates of one prediction, one 32-bit entry each. For the Couette cell's cell lists an
// entry is the partner's id (scan_pairs<false>). Otherwise it is id << 6 | image code: bits
// 2a..2a+1 hold the partner's periodic image along axis a plus one (0, 1, 2 for -1, 0, +1 box
// lengths), the image being subtracted from the separation as s_a * box_a (scan_pairs<true>;
// the Couette cell's neighbour lists hold image 0 and a zero box). Ids are below 2^26 there.
struct PairCandidates {
  const std::uint32_t* entry;
  int count;
  double box[3];
};
inline constexpr int kImageBits = 6;
inline constexpr std::uint32_t image_code(int sx, int sy, int sz) {
  return static_cast<std::uint32_t>((sx + 1) | (sy + 1) << 2 | (sz + 1) << 4);
}

// The image s_a (-1, 0, +1) an entry holds for axis a.
inline constexpr int image_shift(std::uint32_t entry, int axis) { return static_cast<int>(entry >> (2 * axis) & 3u) - 1; }

// The earliest contact found: partner id (-1 for none) and its time (+inf for none).
struct PairHit {
  double t;
  std::int32_t partner;
};

// The kernels follow the process's one choice of vector instructions (core/simd.hpp).

template <bool Periodic>
PairHit scan_pairs(const Particle* particles, const Particle& a, const PairCandidates& c);

// The neighbour search of a shell rebuild (the engine's neighbour shells): a shell's centre,
// folded into the box (as it is in the Couette cell), and its particle's radius.
struct alignas(32) ShellCentre {
  double c[3];
  double radius;
};
// Candidates for a rebuild: entries j << 6 | image code (of the grid cell j was found in, about
// the searching shell's centre; j's centre is centres[j * stride]) and the searching shell: j's
// shell overlaps it when
// |centre - s * box - c_j|^2 < (reach0 + radius_j)^2, computed as ((dx^2 + dy^2) + dz^2) with
// dx = (centre_x - s_x box_x) - c_jx, and j != self (or j > self with only_above).
struct ShellCandidates {
  const std::uint32_t* entry;
  int count;
  double centre[3];
  double box[3];
  double reach0;
  std::int32_t self;
  bool only_above;
  int stride = 1;
};
// The entries that pass, in their order, written to out[0, n) (out may be c.entry itself: entry
// k is read before out[n <= k] is written); returns n. Scalar, or AVX-512 eight at a time (the
// same IEEE operations, so the same entries), as simd() says (AVX2 takes the scalar path).
int find_shells(const ShellCentre* centres, const ShellCandidates& c, std::uint32_t* out);
// The reference, whatever simd() says.
int find_shells_scalar(const ShellCentre* centres, const ShellCandidates& c, std::uint32_t* out);

// Runs of three consecutive grid cells along x, whose members a prediction or a shell rebuild
// gathers as entries (id << shift | code): pair_scan's entries, each run's code its image. Cell
// c's row (CellMembers: `cap` entries, the first counts[c] its particles) starts at rows + c * cap.
struct CellRuns {
  const std::int32_t* rows;
  const std::uint32_t* counts;
  int cap;
  int shift;
  int n;                     // runs, at most 9
  std::int32_t first[9];     // each run's first cell
  std::uint32_t code[9];
};
// The runs' entries appended to out in order (run by run, cell by cell, row order); returns how
// many. With shift 0 the entries are the ids (the codes must be 0). Writes up to 16 entries past
// them (out needs that room). For the AVX-512 kernel (simd() == avx512) and rows of
// cell_runs_fit entries: the real entries of a row picked by a mask from its count and compressed
// in a register (otherwise as the reference).
int gather_cell_runs(const CellRuns& runs, std::uint32_t* out);
inline bool cell_runs_fit(int cap) { return cap == 4 || cap == 8 || cap == 16; }
// The reference (writes only the entries it appends).
int gather_cell_runs_scalar(const CellRuns& runs, std::uint32_t* out);

// The reference kernel, whatever simd() says.
template <bool Periodic>
PairHit scan_pairs_scalar(const Particle* particles, const Particle& a, const PairCandidates& c);

}  // namespace shearcell

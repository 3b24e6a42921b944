#pragma once
// Uniform cell grid for neighbour finding. Cells are at least the largest contact distance wide,
// so every contact partner of a particle is in its cell or one of the 26 around it. Membership
// changes only at cell-crossing events (never recomputed from positions), which keeps it exact.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/vec.hpp"

namespace shearcell {

class CellGrid {
 public:
  CellGrid() = default;
  // lo/hi: the box covered; min_size: smallest allowed cell width; periodic: wrap flags. A cell's
  // neighbour cells are computed from its coordinates (neighbour_axis), which needs no per-cell
  // memory beyond the list heads.
  CellGrid(const Vec3& lo, const Vec3& hi, double min_size, std::array<bool, 3> periodic)
      : lo_(lo), periodic_(periodic) {
    for (int a = 0; a < 3; ++a) {
      const double extent = hi[a] - lo[a];
      int n = static_cast<int>(std::floor(extent / min_size));
      if (n < 1) n = 1;
      if (periodic[a] && n < 3)
        throw InputError("periodic box side " + std::to_string(extent) +
                         " is too small: must be >= 3 contact distances (" +
                         std::to_string(3 * min_size) + " <d>)");
      dims_[a] = n;
      size_[a] = extent / n;
      extent_[a] = extent;
    }
    const std::size_t ncell = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    head_.assign(ncell, -1);
  }

  int dim(int axis) const { return dims_[axis]; }
  double size(int axis) const { return size_[axis]; }
  double extent(int axis) const { return extent_[axis]; }
  std::size_t count() const { return head_.size(); }
  bool periodic(int axis) const { return periodic_[axis]; }

  std::array<int, 3> coords(std::int32_t cell) const {
    return {cell % dims_[0], (cell / dims_[0]) % dims_[1], cell / (dims_[0] * dims_[1])};
  }
  std::int32_t index(int ix, int iy, int iz) const { return ix + dims_[0] * (iy + dims_[1] * iz); }
  // Cell containing a position (clamped into the grid).
  std::int32_t cell_of(const Vec3& r) const {
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a) {
      // Clamped before the cast: a position far outside (or not finite) stays defined.
      const double q = std::floor((r[a] - lo_[a]) / size_[a]);
      c[a] = q >= 0.0 ? (q < dims_[a] ? static_cast<int>(q) : dims_[a] - 1) : 0;
    }
    return index(c[0], c[1], c[2]);
  }
  double lower(int axis, int i) const { return lo_[axis] + i * size_[axis]; }
  double upper(int axis, int i) const { return lo_[axis] + (i + 1) * size_[axis]; }

  // The neighbour cell coordinates along one axis of cell coordinate c: the up to three
  // coordinates c - 1, c, c + 1 (wrapped on a periodic axis, dropped beyond a closed one) in
  // q[0..n), and for each the periodic image in box lengths (-1, 0, +1) to add to the position of
  // a particle there. On a periodic axis (>= 3 cells) the three are distinct, so the product of
  // the three axes is the set of the table's neighbour cells, each once, with the same shifts.
  [[gnu::always_inline]] int neighbour_axis(int axis, int c, int q[3], int shift[3]) const {
    int n = 0;
    for (int d = -1; d <= 1; ++d) {
      int k = c + d, s = 0;
      if (k < 0 || k >= dims_[axis]) {
        if (!periodic_[axis]) continue;
        s = k < 0 ? -1 : 1;
        k = (k + dims_[axis]) % dims_[axis];
      }
      q[n] = k;
      shift[n] = s;
      ++n;
    }
    return n;
  }

  // Intrusive doubly linked lists of particle ids per cell.
  void resize_particles(std::size_t n) {
    next_.assign(n, -1);
    prev_.assign(n, -1);
  }
  void insert(std::int32_t id, std::int32_t cell) {
    prev_[id] = -1;
    next_[id] = head_[cell];
    if (head_[cell] >= 0) prev_[head_[cell]] = id;
    head_[cell] = id;
  }
  void remove(std::int32_t id, std::int32_t cell) {
    if (prev_[id] >= 0) next_[prev_[id]] = next_[id];
    else head_[cell] = next_[id];
    if (next_[id] >= 0) prev_[next_[id]] = prev_[id];
    next_[id] = prev_[id] = -1;
  }
  void clear() {
    std::fill(head_.begin(), head_.end(), -1);
    std::fill(next_.begin(), next_.end(), -1);
    std::fill(prev_.begin(), prev_.end(), -1);
  }
  std::int32_t head(std::int32_t cell) const { return head_[cell]; }
  std::int32_t next(std::int32_t id) const { return next_[id]; }

 private:
  Vec3 lo_ = Vec3::Zero();
  std::array<int, 3> dims_{1, 1, 1};
  std::array<double, 3> size_{1, 1, 1};
  std::array<double, 3> extent_{1, 1, 1};
  std::array<bool, 3> periodic_{false, false, false};
  std::vector<std::int32_t> head_, next_, prev_;
};

}  // namespace shearcell

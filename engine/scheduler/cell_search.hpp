#pragma once
// What both neighbour schemes do with a grid of cells (neighbours_cells.hpp,
// neighbours_shells.hpp): a particle's crossing of its cell, with the flight window inside it
// that root searches are bounded by, and the members of the 27 cells about a cell.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "engine/scheduler/pair_scan.hpp"
#include "physics/particle.hpp"
#include "engine/scheduler/cell_grid.hpp"
#include "engine/scheduler/cell_members.hpp"
#include "engine/scheduler/event.hpp"

namespace shearcell {

// A box whose particle array exceeds what the caches hold (N > 8192): the neighbour schemes
// prefetch there, and the shells look ahead through the queue.
inline bool large_box(std::size_t particles) { return particles * sizeof(Particle) > (std::size_t{1} << 20); }

// A state (from a damaged checkpoint with a valid checksum) whose particle i is in a cell outside
// a grid of `cells`: a StateError.
[[noreturn]] void outside_grid(std::size_t i, std::int64_t cell, std::size_t cells);

// best becomes candidate if candidate is earlier under the total order.
[[gnu::always_inline]] inline void consider(Event& best, const Event& candidate) {
  if (earlier(candidate, best)) best = candidate;
}

// The crossing of a's current cell of `cells` (particle i), and with a flight window (Window) the
// stretch [t_in, t_out] of its flight inside that cell (t_in from a.t, t_out from +inf).
// (Inlined: the cell lists' prediction is the loop's hottest code.)
template <bool Window>
[[gnu::always_inline]] inline void predict_cell_exit(const CellGrid& cells, const Particle& a, std::int32_t i, Event& best, double& t_in,
                       double& t_out) {
  const auto c = cells.coords(a.cell);
  for (int axis = 0; axis < 3; ++axis) {
    const double v = a.v[axis];
    if (v > 0.0) {
      const double t = a.t + (cells.upper(axis, c[axis]) - a.r[axis]) / v;
      consider(best, Event{t, EventKind::cell, i, 2 * axis + 1, 0});
      if constexpr (Window) {
        t_out = std::min(t_out, t);
        t_in = std::max(t_in, a.t + (cells.lower(axis, c[axis]) - a.r[axis]) / v);
      }
    } else if (v < 0.0) {
      const double t = a.t + (cells.lower(axis, c[axis]) - a.r[axis]) / v;
      consider(best, Event{t, EventKind::cell, i, 2 * axis, 0});
      if constexpr (Window) {
        t_out = std::min(t_out, t);
        t_in = std::max(t_in, a.t + (cells.upper(axis, c[axis]) - a.r[axis]) / v);
      }
    }
  }
}

// f(c) for the 27 grid cells c about `cell` (what a shell rebuild there reads first).
template <class F>
void for_cells_about(const CellGrid& grid, std::int32_t cell, F&& f) {
  const auto c = grid.coords(cell);
  int qx[3], qy[3], qz[3], sx[3], sy[3], sz[3];
  const int nx = grid.neighbour_axis(0, c[0], qx, sx);
  const int ny = grid.neighbour_axis(1, c[1], qy, sy);
  const int nz = grid.neighbour_axis(2, c[2], qz, sz);
  for (int kz = 0; kz < nz; ++kz)
    for (int ky = 0; ky < ny; ++ky)
      for (int kx = 0; kx < nx; ++kx) f(grid.index(qx[kx], qy[ky], qz[kz]));
}

// The members of the 27 grid cells about the cell at coordinates c (neighbour_axis's cells and
// images) appended to out as pair_scan entries (id << shift | the cell's image code; shift 0:
// the ids), in the cells' order; returns how many. Three cells in a row along x in one image
// go at once where gather_cell_runs can (`runs`: the AVX-512 kernel, rows of 4, 8 or 16
// entries); otherwise cell by cell, four entries whatever the count (every row has at least four
// slots; the next cell's entries overwrite the surplus: no loop exit to mispredict per cell,
// which holds one to three particles), the rest for a fuller cell. out needs
// 27 * capacity + 16 slots.
[[gnu::always_inline]] inline int gather_cells_about(const CellGrid& grid, const CellMembers& members, bool runs, const std::array<int, 3>& c,
                              int shift, std::uint32_t* out) {
  int qx[3], qy[3], qz[3], sx[3], sy[3], sz[3];
  const int nx = grid.neighbour_axis(0, c[0], qx, sx);
  const int ny = grid.neighbour_axis(1, c[1], qy, sy);
  const int nz = grid.neighbour_axis(2, c[2], qz, sz);
  // Three consecutive cells along x, in one image, are one run.
  const bool consecutive = nx == 3 && qx[1] == qx[0] + 1 && qx[2] == qx[1] + 1 && sx[0] == sx[1] && sx[1] == sx[2];
  if (runs && cell_runs_fit(members.capacity()) && consecutive) {
    CellRuns r{members.row(0), members.counts(0), members.capacity(), shift, ny * nz, {}, {}};
    for (int kz = 0, k = 0; kz < nz; ++kz)
      for (int ky = 0; ky < ny; ++ky, ++k) {
        r.first[k] = grid.index(qx[0], qy[ky], qz[kz]);
        r.code[k] = shift ? image_code(sx[0], sy[ky], sz[kz]) : 0u;
      }
    return gather_cell_runs(r, out);
  }
  int n = 0;
  for (int kz = 0; kz < nz; ++kz)
    for (int ky = 0; ky < ny; ++ky)
      for (int kx = 0; kx < nx; ++kx) {
        const std::int32_t cell = grid.index(qx[kx], qy[ky], qz[kz]);
        const std::int32_t* row = members.row(cell);
        const int count = members.count(cell);
        const std::uint32_t code = shift ? image_code(sx[kx], sy[ky], sz[kz]) : 0u;
        for (int k = 0; k < 4; ++k) out[n + k] = static_cast<std::uint32_t>(row[k]) << shift | code;
        for (int k = 4; k < count; ++k) out[n + k] = static_cast<std::uint32_t>(row[k]) << shift | code;
        n += count;
      }
  return n;
}

// f(j) for every member of the grid layers from the one holding y_from up to the last whose lower
// edge lies within `margin` of `reach` (the stress-controlled bottom's controller step: the
// particles the wall can reach in its new interval).
template <class F>
void for_each_in_layers(const CellGrid& grid, const CellMembers& members, double y_from, double margin, double reach,
                        F&& f) {
  int iy = static_cast<int>(std::floor((y_from - grid.lower(1, 0)) / grid.size(1)));
  iy = std::max(iy, 0);
  for (; iy < grid.dim(1) && grid.lower(1, iy) - margin <= reach; ++iy)
    for (int iz = 0; iz < grid.dim(2); ++iz)
      for (int ix = 0; ix < grid.dim(0); ++ix) {
        const std::int32_t cell = grid.index(ix, iy, iz);
        for (int k = 0; k < members.count(cell); ++k) f(members.row(cell)[k]);
      }
}

}  // namespace shearcell

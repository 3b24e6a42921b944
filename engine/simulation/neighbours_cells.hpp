#pragma once
// Cell lists: a grid of cells at least d_max wide (every partner of a particle is in the 27 cells
// about its own), each cell's members in a fixed-capacity row. A particle's crossing into the next
// cell is an event; in the periodic box one across a face of the box wraps its stored position.
// An event loop's Neighbours (event_loop.hpp); docs/architecture.md.
#include <cstdint>
#include <vector>

#include "core/simd.hpp"
#include "physics/free_flight.hpp"
#include "engine/scheduler/pair_scan.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/cell_grid.hpp"
#include "engine/scheduler/cell_members.hpp"
#include "engine/scheduler/cell_search.hpp"

namespace shearcell {

template <class Boundary>
class CellLists {
 public:
  static constexpr bool shells = false;

  // The grid over the boundary's space, and every particle in its cell (a state from a damaged
  // checkpoint, with a valid checksum, must not index outside the grid).
  CellLists(const Scene& scene, const Boundary& boundary, std::vector<Particle>& particles, double time)
      : gather_(large_box(particles.size())) {
    if constexpr (Boundary::periodic)
      grid_ = CellGrid(Vec3::Zero(), boundary.box(), scene.d_max, {true, true, true});
    else
      grid_ = CellGrid(boundary.grid_lo(), boundary.grid_hi(), scene.d_max, {false, false, false});
    members_.reset(grid_.count(), particles.size());
    for (std::size_t i = 0; i < particles.size(); ++i) {
      Particle& p = particles[i];
      if (p.cell < 0) p.cell = grid_.cell_of(p.position_at(time));
      if (static_cast<std::size_t>(p.cell) >= grid_.count()) outside_grid(i, p.cell, grid_.count());
      members_.insert(static_cast<std::int32_t>(i), p.cell);
    }
  }

  const CellGrid& grid() const { return grid_; }
  bool looks_ahead() const { return false; }
  static constexpr std::size_t kLead = 0;
  std::uint64_t rebuilds() const { return 0; }
  template <class Loop> void before_event(Loop&, const Event&) {}
  void release() {}
  template <class Loop> void rebuild_if_released(Loop&) {}

  // The cell crossing, the surfaces (in the flight window of the cell) and the pairs in the 27
  // cells about particle i's.
  template <class Loop>
  void predict(Loop& loop, std::int32_t i) {
    Event best;
    best.owner = i;
    const Particle& a = loop.particles[i];
    double t_in = a.t, t_out = flight::never;
    predict_cell_exit<Boundary::needs_window>(grid_, a, i, best, t_in, t_out);
    if constexpr (!Boundary::periodic) loop.boundary().predict(loop, a, i, t_in, t_out, best);
    const auto c = grid_.coords(a.cell);
    // In the periodic box the image of a neighbour cell comes from the cell coordinates (with >= 3
    // cells per axis two neighbour cells touch through one image only), not from the minimum
    // image at t_ref, which may be long before the contact. The candidates are gathered from the
    // cells first (then each one's first cache line requested when the particles exceed the
    // caches), then scanned by the pair kernel (pair_scan.hpp: canonical contact times, the
    // earliest under the total order, whatever the order of the scan).
    const Particle* const ps = loop.particles.data();
    const std::size_t need = static_cast<std::size_t>(27 * members_.capacity() + 16);
    if (cand_.size() < need) cand_.resize(need);
    std::uint32_t* const out = cand_.data();
    constexpr bool periodic = Boundary::periodic;
    const int n_cand = gather_cells_about(grid_, members_, runs_, c, periodic ? kImageBits : 0, out);
    if (gather_)
      for (int k = 0; k < n_cand; ++k) __builtin_prefetch(ps + (periodic ? out[k] >> kImageBits : out[k]));
    // The particle itself is among them (its own cell, no image): a pair at zero separation and
    // zero relative velocity is no approach, so the kernel never returns it.
    const Vec3 box = loop.boundary().box();
    const PairHit hit = scan_pairs<periodic>(ps, a, PairCandidates{out, n_cand, {box[0], box[1], box[2]}});
    if (hit.partner >= 0) consider(best, Event{hit.t, EventKind::pair, i, hit.partner, ps[hit.partner].counter});
    if (best.kind == EventKind::none) [[unlikely]]
      loop.no_event_found(i);
    loop.queue().set(i, best);
  }

  // Particle i crosses into the next cell along an axis (code 2 axis + (v > 0)).
  template <class Loop>
  void cross(Loop& loop, std::int32_t i, int code, double t) {
    Particle& p = loop.particles[i];
    loop.time = std::max(loop.time, t);
    const int axis = code / 2;
    const int dir = (code % 2) ? 1 : -1;
    auto c = grid_.coords(p.cell);
    int q = c[axis] + dir;
    if (q < 0 || q >= grid_.dim(axis)) {
      if constexpr (Boundary::periodic) {
        // Wrap the stored position by one box length: a change of the stored state, so
        // predictions made with the old coordinates are invalidated.
        q = (q + grid_.dim(axis)) % grid_.dim(axis);
        p.r[axis] -= dir * loop.boundary().box()[axis];
        ++p.counter;
      } else {
        Boundary::escaped(i, p, t, loop.totals.events);
      }
    }
    c[axis] = q;
    members_.remove(i, p.cell);
    p.cell = grid_.index(c[0], c[1], c[2]);
    members_.insert(i, p.cell);
    ++loop.totals.cell_crossings;
    loop.predict(i);
  }

  // f(j) for every particle in the grid layers that reach down to `reach` (the stress-controlled
  // bottom's controller step): from the layer of y_floor - d_max up.
  template <class F>
  void for_each_near_floor(double y_floor, double reach, double d_max, F&& f) const {
    for_each_in_layers(grid_, members_, y_floor - d_max, 0.5 * d_max, reach, f);
  }

 private:
  // The pair loop's candidates (pair_scan.hpp entries).
  std::vector<std::uint32_t> cand_;
  // Runs of three cells gathered at once (gather_cell_runs: the AVX-512 kernel; the others copy
  // cell by cell as before). The candidates and their order are the same either way.
  bool runs_ = simd() == Simd::avx512;
  // Prefetch while gathering: the particle array exceeds what the caches hold.
  bool gather_ = false;
  CellGrid grid_;
  CellMembers members_;
};

}  // namespace shearcell

#pragma once
// Neighbour shells (as Smallenburg 2022's EDMD; docs/architecture.md): every particle has a shell,
// a sphere of radius w about its centre (its position when the shell was built), and a list of
// the particles whose shells overlap its own. Until it leaves its shell (the shell event) a
// particle stays within w of its centre, so two particles can only touch while both are in their
// shells if the shells overlap: the list holds every possible partner, and the prediction scans
// only it. Shell events and new lists change no particle's state, so the trajectory is that of the
// all-pairs prediction, and a resumed run, which builds its shells afresh, follows it bit for bit.
// In the periodic box the stored positions wrap when a particle crosses a face of the box (a cell
// event), as with the cell lists; the centres move with them, and the image codes of the lists
// follow. In the Couette cell there are no images; where a root search needs a flight window (an
// oscillating bottom, glued particles) the window is that of a grid cell of d_max (window_, with
// no members), whose crossings are events as with the cell lists: a shell's window would depend
// on when the shell was built, which a resumed run does not reproduce. An event loop's Neighbours
// (event_loop.hpp).
//
// A box whose particle array exceeds what the caches hold (large_box) prefetches what each event
// reads and looks ahead through the queue (docs/journal/performance-rounds.md §10-§12).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/prefetch.hpp"
#include "physics/free_flight.hpp"
#include "engine/scheduler/pair_scan.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/cell_grid.hpp"
#include "engine/scheduler/cell_members.hpp"
#include "engine/scheduler/cell_search.hpp"
#include "engine/scheduler/neighbour_lists.hpp"

namespace shearcell {

// The neighbour shells' radius where the grid has room for it, and so always in the Couette cell
// (its grid has no images): a quarter of the largest diameter (neighbour distance 1.5 d_max,
// Smallenburg 2022's alpha = 0.5; docs/journal/performance-rounds.md §8.2 measures 0.2 to 0.35, §14.1 0.2 to 0.35
// in the Couette cell) in a box whose particles fit the caches, 0.3 d_max in a large one
// (`large`), where a shell rebuild's many pages cost more than the longer lists' candidates
// (docs/journal/performance-rounds.md §11.2: N = 10^6 and 32000 1.06-1.2x, N = 2048 0.99 with 0.3).
inline double couette_shell_width(const Scene& scene, bool large = false) { return (large ? 0.3 : 0.25) * scene.d_max; }
// In the periodic box: that, smaller where the box is too small for three grid cells of
// d_max + 2 w per side; 0 when it would be below 1e-3 d_max (the cell lists serve such a box;
// whether it is 0 does not depend on `large`).
inline double neighbour_shell_width(const Scene& scene, bool large = false) {
  const double side = std::min(std::min(scene.box[0], scene.box[1]), scene.box[2]);
  const double room = 0.5 * (side / 3.0 - scene.d_max) * (1.0 - 1e-9);
  const double w = std::min(couette_shell_width(scene, large), room);
  return w >= 1e-3 * scene.d_max ? w : 0.0;
}

template <class Boundary>
class NeighbourShells {
  // The Couette cell's root searches keep the cell lists' flight windows.
  static constexpr bool kWindowCells = !Boundary::periodic && Boundary::needs_window;

 public:
  static constexpr bool shells = true;

  NeighbourShells(const Scene& scene, const Boundary& boundary, std::vector<Particle>& particles, double time)
      : gather_(large_box(particles.size())), box_(boundary.box()) {
    if constexpr (Boundary::periodic) {
      shell_ = shell_width(scene, gather_);
      grid_ = CellGrid(Vec3::Zero(), box_, scene.d_max + 2.0 * shell_, {true, true, true});
      // The upper faces where the cell lists' grid has them (dims * (box / dims), not always
      // box itself): the wraps, and with them the trajectory, are the cell lists' bit for bit.
      const CellGrid cells(Vec3::Zero(), box_, scene.d_max, {true, true, true});
      for (int a = 0; a < 3; ++a) face_[a] = cells.upper(a, cells.dim(a) - 1);
    } else {
      // The grid holds the shells' centres, in cells of d_max + 2 w.
      const Vec3 lo = boundary.grid_lo(), hi = boundary.grid_hi();
      shell_ = couette_shell_width(scene, gather_);
      if constexpr (kWindowCells) window_ = CellGrid(lo, hi, scene.d_max, {false, false, false});
      grid_ = CellGrid(lo, hi, scene.d_max + 2.0 * shell_, {false, false, false});
    }
    members_.reset(grid_.count(), particles.size());
    build_shells(particles, time);
    if constexpr (kWindowCells)
      for (std::size_t i = 0; i < particles.size(); ++i) {
        Particle& p = particles[i];
        if (p.cell < 0) p.cell = window_.cell_of(p.position_at(time));
        if (static_cast<std::size_t>(p.cell) >= window_.count()) outside_grid(i, p.cell, window_.count());
      }
  }

  const CellGrid& grid() const { return grid_; }
  // A large box: the queue keeps the next ~kLead events in its heap for look_ahead.
  bool looks_ahead() const { return gather_; }
  static constexpr std::size_t kLead = 24;
  std::uint64_t rebuilds() const { return rebuilds_; }

  // A large box: what the predictions after event e read first, requested together.
  template <class Loop>
  void before_event(Loop& loop, const Event& e) {
    if (!gather_) return;
    look_ahead(loop);
    lists_.prefetch(e.owner);
    if (e.kind == EventKind::pair) lists_.prefetch(e.partner);
  }

  // Frees the shells and lists (a checkpoint's buffers take their memory), until
  // rebuild_if_released builds them afresh.
  void release() {
    if (released_) return;
    released_ = true;
    lists_ = NeighbourLists{};
    members_ = CellMembers{};
    found_ = {};
  }
  // Shells built afresh at the loop's time after release, and every particle predicted again
  // (its shell event has changed; its pair and wrap events are the same).
  template <class Loop>
  void rebuild_if_released(Loop& loop) {
    if (!released_) return;
    released_ = false;
    members_.reset(grid_.count(), loop.particles.size());
    build_shells(loop.particles, loop.time);
    for (std::size_t i = 0; i < loop.particles.size(); ++i) loop.predict(static_cast<std::int32_t>(i));
  }

  // Face crossings (wraps) or window-cell crossings, the surfaces, the shell exit, and the pairs
  // of the neighbour list.
  template <class Loop>
  void predict(Loop& loop, std::int32_t i) {
    Event best;
    best.owner = i;
    const std::size_t ui = static_cast<std::size_t>(i);
    const Particle& a = loop.particles[ui];
    // The centre in the particle's coordinates.
    const ShellCentre& sc = lists_.centre(i);
    const auto img = lists_.image(i);
    Vec3 centre, d;
    for (int k = 0; k < 3; ++k) {
      centre[k] = img[k] == 0 ? sc.c[k] : sc.c[k] + img[k] * box_[k];
      d[k] = a.r[k] - centre[k];
    }
    if constexpr (Boundary::periodic) {
      // Face crossings (wraps): only a face within the shell can be crossed before the shell is
      // left (the shell event comes first otherwise, and the next shell looks again).
      const double near = shell_ + 1e-9;
      for (int axis = 0; axis < 3; ++axis) {
        const double v = a.v[axis];
        if (v > 0.0 && face_[axis] - centre[axis] <= near)
          consider(best, Event{a.t + (face_[axis] - a.r[axis]) / v, EventKind::cell, i, 2 * axis + 1, 0});
        else if (v < 0.0 && centre[axis] <= near)
          consider(best, Event{a.t + (0.0 - a.r[axis]) / v, EventKind::cell, i, 2 * axis, 0});
      }
    } else {
      // The walls and glued spheres as with the cell lists, in the flight window of window_'s
      // cell (whose crossing is an event as there); without a window no cell events.
      double t_in = a.t, t_out = flight::never;
      if constexpr (kWindowCells) predict_cell_exit<true>(window_, a, i, best, t_in, t_out);
      loop.boundary().predict(loop, a, i, t_in, t_out, best);
    }
    // |r + v s - centre| = w: the later root (cancellation-free form for b > 0).
    const double a2 = a.v.squaredNorm();
    if (a2 > 0.0) {
      const double b = d.dot(a.v), c = d.squaredNorm() - shell_ * shell_;
      const double root = std::sqrt(std::max(b * b - a2 * c, 0.0));
      const double s = b > 0.0 ? (c < 0.0 ? -c / (b + root) : 0.0) : (root - b) / a2;
      consider(best, Event{a.t + s, EventKind::shell, i, 0, 0});
    }
    const std::uint32_t* list = lists_.row(i);
    const int n = lists_.count(i);
    const Particle* const ps = loop.particles.data();
    // A large box: both lines of every candidate (the kernel reads the first, the winner's
    // counter is in the second).
    if (gather_)
      for (int k = 0; k < n; ++k) prefetch_particle(loop, static_cast<std::int32_t>(list[k] >> kImageBits));
    // The Couette cell's entries carry image code (0, 0, 0) and its box is zero: the kernel
    // subtracts 0 * 0 = +0.0 from each separation, which leaves it as it is, bit for bit.
    const PairHit hit = scan_pairs<true>(ps, a, PairCandidates{list, n, {box_[0], box_[1], box_[2]}});
    if (hit.partner >= 0) consider(best, Event{hit.t, EventKind::pair, i, hit.partner, ps[hit.partner].counter});
    if (best.kind == EventKind::none) [[unlikely]]
      loop.no_event_found(i);
    loop.queue().set(i, best);
  }

  // A new shell about particle i's position at t, and its new neighbour list.
  template <class Loop>
  void rebuild(Loop& loop, std::int32_t i, double t) {
    if (gather_) rebuild_shell<true>(loop, i, t);
    else rebuild_shell<false>(loop, i, t);
  }

  // A cell event: a wrap at a face of the periodic box, or the crossing of a window cell.
  template <class Loop>
  void cross(Loop& loop, std::int32_t i, int code, double t) {
    if constexpr (Boundary::periodic) {
      wrap(loop, i, code, t);
    } else {
      Particle& p = loop.particles[i];
      loop.time = std::max(loop.time, t);
      const int axis = code / 2;
      const int dir = (code % 2) ? 1 : -1;
      auto c = window_.coords(p.cell);
      const int q = c[axis] + dir;
      if (q < 0 || q >= window_.dim(axis)) Boundary::escaped(i, p, t, loop.totals.events);
      c[axis] = q;
      p.cell = window_.index(c[0], c[1], c[2]);
      ++loop.totals.cell_crossings;
      loop.predict(i);
    }
  }

  // f(j) for every particle whose shell centre lies in the grid layers that reach down to
  // `reach` (the stress-controlled bottom's controller step): a particle stays within w of its
  // centre until its next event.
  template <class F>
  void for_each_near_floor(double y_floor, double reach, double d_max, F&& f) const {
    for_each_in_layers(grid_, members_, y_floor - d_max - shell_, 0.5 * d_max + shell_, reach, f);
  }

 private:
  static double shell_width(const Scene& scene, bool large) {
    const double w = neighbour_shell_width(scene, large);
    if (!(w > 0.0))
      throw InputError("cell.box = " + std::to_string(scene.box[0]) + "," + std::to_string(scene.box[1]) + "," +
                       std::to_string(scene.box[2]) + ": too small for neighbour shells (each side must exceed 3.006 " +
                       "particles.d_max = " + std::to_string(3.006 * scene.d_max) + " <d>; the cell lists serve smaller boxes)");
    return w;
  }

  // The grid cell along axis a of coordinate x folded into the box, and the image (-1, 0, 1)
  // folded away; a cell outside [0, dim) for a coordinate more than a box outside (a damaged
  // state; never in a run), which must not reach the cast.
  int fold_cell(double x, int a, int& img) const {
    const double kd = std::floor(x / grid_.size(a));
    int k = kd >= -grid_.dim(a) && kd < 2.0 * grid_.dim(a) ? static_cast<int>(kd) : -grid_.dim(a) - 1;
    img = 0;
    if (k < 0) {
      k += grid_.dim(a);
      img = -1;
    } else if (k >= grid_.dim(a)) {
      k -= grid_.dim(a);
      img = 1;
    }
    return k;
  }
  // Places i's shell about the (unwrapped) point c: its grid cell, the centre folded into the
  // box (kept with the radius for the neighbour search) and the image between the two,
  // c = folded + image * box per axis (centres follow their particles slightly out of the box
  // until the wrap).
  void place_shell(std::int32_t i, double radius, const Vec3& c, double time) {
    int q[3];
    ShellCentre& sc = lists_.centre(i);
    if constexpr (!Boundary::periodic) {
      // The Couette cell: no images; the grid reaches d_max beyond every wall.
      for (int a = 0; a < 3; ++a) {
        const double k = std::floor((c[a] - grid_.lower(a, 0)) / grid_.size(a));
        if (!(k >= 0.0 && k < grid_.dim(a))) {
          std::ostringstream msg;
          msg.precision(17);
          msg << "particle " << i << " left the cell at t = " << time << " s (shell centre " << c.x() << ", "
              << c.y() << ", " << c.z() << ")";
          throw SimulationError(msg.str());
        }
        q[a] = static_cast<int>(k);
        sc.c[a] = c[a];
      }
      lists_.image(i) = {0, 0, 0};
      sc.radius = radius;
      lists_.cell(i) = grid_.index(q[0], q[1], q[2]);
      return;
    }
    for (int a = 0; a < 3; ++a) {
      int img = 0;
      const int k = fold_cell(c[a], a, img);
      if (k < 0 || k >= grid_.dim(a)) {
        std::ostringstream msg;
        msg.precision(17);
        msg << "particle " << i << " is outside the periodic box at t = " << time << " (shell centre " << c.x()
            << ", " << c.y() << ", " << c.z() << ")";
        throw SimulationError(msg.str());
      }
      q[a] = k;
      sc.c[a] = img == 0 ? c[a] : c[a] - img * box_[a];
      lists_.image(i)[a] = static_cast<std::int8_t>(img);
    }
    sc.radius = radius;
    lists_.cell(i) = grid_.index(q[0], q[1], q[2]);
  }

  // The particles whose shells overlap i's, from the 27 cells about its centre's cell, each with
  // the image s (box lengths) that brings it next to i in the particles' own coordinates:
  // appended to i's list as (j, s) and to j's as (i, -s). `only_above`: only j > i (building all
  // lists at once). The candidates are gathered from the cells first and tested by find_shells
  // (pair_scan.hpp: scalar, or eight at a time): about one in four is in.
  // Gather: prefetch (a large box; a separate instance keeps the small boxes' code as it was).
  template <bool Gather>
  void collect_neighbours(std::int32_t i, bool only_above) {
    const ShellCentre ci = lists_.centre(i);
    const auto ii = lists_.image(i);
    const auto c = grid_.coords(lists_.cell(i));
    const double reach0 = ci.radius + 2.0 * shell_ + 1e-9;  // a margin of 1e-9 <d> for round-off
    const std::size_t need = static_cast<std::size_t>(27 * members_.capacity() + 16);
    if (found_.size() < need) found_.resize(need);
    if constexpr (Gather) for_cells_about(grid_, lists_.cell(i), [this](std::int32_t cell) { members_.prefetch(cell); });
    // The candidates: the 27 cells' members, each entry with its cell's image code.
    std::uint32_t* cand = found_.data();
    const int m = gather_cells_about(grid_, members_, runs_, c, kImageBits, cand);
    if constexpr (Gather)
      for (int k = 0; k < m; ++k) lists_.prefetch_centre(static_cast<std::int32_t>(cand[k] >> kImageBits));
    const ShellCandidates sc{cand, m, {ci.c[0], ci.c[1], ci.c[2]}, {box_[0], box_[1], box_[2]}, reach0, i, only_above,
                             NeighbourLists::stride()};
    const int n = find_shells(lists_.centres(), sc, cand);
    if constexpr (Gather)
      for (int k = 0; k < n; ++k) {
        const std::int32_t j = static_cast<std::int32_t>(found_[static_cast<std::size_t>(k)] >> kImageBits);
        lists_.prefetch(j);
      }
    for (int k = 0; k < n; ++k) {
      const std::uint32_t e = found_[static_cast<std::size_t>(k)];
      const std::int32_t j = static_cast<std::int32_t>(e >> kImageBits);
      const auto ij = lists_.image(j);
      int s[3];
      for (int a = 0; a < 3; ++a) s[a] = image_shift(e, a) + ii[a] - ij[a];
      if (std::abs(s[0]) > 1 || std::abs(s[1]) > 1 || std::abs(s[2]) > 1)
        throw SimulationError("neighbour shells: particles " + std::to_string(i) + " and " + std::to_string(j) +
                              " overlap through an image beyond the next box");
      lists_.append(i, static_cast<std::uint32_t>(j) << kImageBits | image_code(s[0], s[1], s[2]));
      lists_.append(j, static_cast<std::uint32_t>(i) << kImageBits | image_code(-s[0], -s[1], -s[2]));
    }
  }

  void build_shells(std::vector<Particle>& particles, double time) {
    const std::size_t n = particles.size();
    lists_.reset(n);
    for (std::size_t i = 0; i < n; ++i) {
      if constexpr (!kWindowCells) particles[i].cell = -1;  // no cell lists (nor window cells) here
      place_shell(static_cast<std::int32_t>(i), particles[i].radius, particles[i].position_at(time), time);
      members_.insert(static_cast<std::int32_t>(i), lists_.cell(static_cast<std::int32_t>(i)));
    }
    for (std::size_t i = 0; i < n; ++i) collect_neighbours<false>(static_cast<std::int32_t>(i), true);
  }

  template <bool Gather, class Loop>
  void rebuild_shell(Loop& loop, std::int32_t i, double t) {
    const std::size_t ui = static_cast<std::size_t>(i);
    ++rebuilds_;
    const std::uint32_t* old = lists_.row(i);
    if constexpr (Gather)
      for (int k = 0, n = lists_.count(i); k < n; ++k) lists_.prefetch(static_cast<std::int32_t>(old[k] >> kImageBits));
    for (int k = 0, n = lists_.count(i); k < n; ++k) {
      const std::int32_t j = static_cast<std::int32_t>(old[k] >> kImageBits);
      lists_.remove_at(j, lists_.position(j, i));
    }
    lists_.clear(i);
    members_.remove(i, lists_.cell(i));
    place_shell(i, loop.particles[ui].radius, loop.particles[ui].position_at(t), loop.time);
    members_.insert(i, lists_.cell(i));
    collect_neighbours<Gather>(i, false);
  }

  // The stored position crosses a face of the box: wrap it (a change of the stored state, so
  // predictions made with the old coordinates are invalidated). The shell stays where it is
  // in the box, its image against the particle's coordinates shifts by -dir; so do the images
  // of i's partners seen from i, and i's seen from them by +dir.
  template <class Loop>
  void wrap(Loop& loop, std::int32_t i, int code, double t) {
    const std::size_t ui = static_cast<std::size_t>(i);
    Particle& p = loop.particles[ui];
    loop.time = std::max(loop.time, t);
    const int axis = code / 2;
    const int dir = (code % 2) ? 1 : -1;
    p.r[axis] -= dir * box_[axis];
    ++p.counter;
    lists_.image(i)[axis] = static_cast<std::int8_t>(lists_.image(i)[axis] - dir);
    const std::uint32_t step = 1u << (2 * axis);
    std::uint32_t* mine = lists_.row(i);
    for (int k = 0, n = lists_.count(i); k < n; ++k) {
      const std::int32_t j = static_cast<std::int32_t>(mine[k] >> kImageBits);
      mine[k] = dir > 0 ? mine[k] - step : mine[k] + step;
      std::uint32_t& theirs = lists_.row(j)[lists_.position(j, i)];
      theirs = dir > 0 ? theirs + step : theirs - step;
    }
    ++loop.totals.cell_crossings;
    loop.predict(i);
  }

  // ---- look-ahead (a large box; docs/journal/performance-rounds.md §10-§12) ----------------
  //
  // The queue keeps about kLead events in its heap; when an event enters it, its particle, shell
  // record and queue place are requested; kStage events later (they have arrived,
  // look_ahead_arrived) both lines of each candidate in its list, and for a pair its partner's
  // particle, shell record and queue place, for a shell exit its old neighbours' records, its
  // place in its old grid cell and the rows of the 27 cells about the new centre (its position at
  // the exit); kStage events later still (push_arrived) the partner's neighbours in the queue's
  // lists, or the shell centres of those cells' particles. A prediction requests both lines of its
  // candidates again when it starts. Requesting the partner's candidates too (kStage events later)
  // cost more than it saved at N = 32000: an event touches ~40 pages, and a page's translation
  // lasts only ~1000 pages on these machines. Only hints: what is processed, and in which order,
  // is unchanged.
  static constexpr std::size_t kStage = 8;
  // Holds at most kStage + 1 ids (each push is followed by pops down to kStage).
  struct IdRing {
    std::array<std::int32_t, 16> id{};
    std::uint32_t head = 0, tail = 0;
    std::size_t size() const { return tail - head; }
    void push(std::int32_t i) { id[tail++ & 15u] = i; }
    std::int32_t pop() { return id[head++ & 15u]; }
  };
  static_assert(kStage + 1 <= 16, "IdRing holds 16 ids");

  template <class Loop>
  static void prefetch_particle(const Loop& loop, std::int32_t i) {
    prefetch_object(loop.particles.data() + i, sizeof(Particle));
  }
  template <class Loop>
  void look_ahead(Loop& loop) {
    loop.queue().prefetch_bins();
    loop.queue().take_entered([this, &loop](std::int32_t i) {
      prefetch_particle(loop, i);
      lists_.prefetch(i);
      loop.queue().prefetch(i);
      ahead_[0].push(i);
      while (ahead_[0].size() > kStage) look_ahead_arrived(loop, ahead_[0].pop());
    });
  }
  template <class Loop>
  void look_ahead_arrived(Loop& loop, std::int32_t i) {
    const std::uint32_t* list = lists_.row(i);
    const int n = lists_.count(i);
    for (int k = 0; k < n; ++k) prefetch_particle(loop, static_cast<std::int32_t>(list[k] >> kImageBits));
    const Event& e = loop.queue().of(i);
    if (e.kind == EventKind::pair) {
      const std::int32_t j = e.partner;
      prefetch_particle(loop, j);
      lists_.prefetch(j);
      loop.queue().prefetch(j);
      push_arrived(loop, j);
    } else if (e.kind == EventKind::shell) {
      for (int k = 0; k < n; ++k) lists_.prefetch(static_cast<std::int32_t>(list[k] >> kImageBits));
      members_.prefetch_place(i, lists_.cell(i));
      for_cells_about(grid_, hint_cell(loop, i, e.t), [this](std::int32_t cell) { members_.prefetch(cell); });
      push_arrived(loop, ~i);
    }
  }
  // The third stage: `code` is a partner j (>= 0) or a particle i leaving its shell (~i).
  template <class Loop>
  void push_arrived(Loop& loop, std::int32_t code) {
    ahead_[1].push(code);
    while (ahead_[1].size() > kStage) {
      const std::int32_t m = ahead_[1].pop();
      if (m >= 0) {
        loop.queue().prefetch_links(m);
        continue;
      }
      const std::int32_t i = ~m;
      for_cells_about(grid_, hint_cell(loop, i, loop.queue().of(i).t), [this](std::int32_t cell) {
        const std::int32_t* row = members_.row(cell);
        for (int k = 0, count = members_.count(cell); k < count; ++k) lists_.prefetch_centre(row[k]);
      });
    }
  }
  // The grid cell of i's position at t, as place_shell finds it (a hint: clamped to the grid,
  // never an error).
  template <class Loop>
  std::int32_t hint_cell(const Loop& loop, std::int32_t i, double t) const {
    const Vec3 c = loop.particles[static_cast<std::size_t>(i)].position_at(t);
    if constexpr (!Boundary::periodic) return grid_.cell_of(c);
    int q[3];
    for (int a = 0, img = 0; a < 3; ++a) q[a] = std::clamp(fold_cell(c[a], a, img), 0, grid_.dim(a) - 1);
    return grid_.index(q[0], q[1], q[2]);
  }

  // Runs of three cells gathered at once (gather_cell_runs: the AVX-512 kernel).
  bool runs_ = simd() == Simd::avx512;
  // Prefetch and look ahead: the particle array exceeds what the caches hold.
  bool gather_ = false;
  Vec3 box_ = Vec3::Zero();
  CellGrid grid_;
  CellGrid window_;  // kWindowCells: the cells of the flight windows
  CellMembers members_;
  double shell_ = 0.0;
  double face_[3] = {0.0, 0.0, 0.0};
  std::vector<std::uint32_t> found_;
  NeighbourLists lists_;
  std::array<IdRing, 2> ahead_;
  bool released_ = false;
  std::uint64_t rebuilds_ = 0;
};

}  // namespace shearcell

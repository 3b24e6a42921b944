#pragma once
// Neighbour shells and lists of the engine (docs/event-loop.md, "Neighbour finding"):
// particle i's list holds an entry (pair_scan.hpp: id << 6 | image code) for every particle whose
// shell overlaps i's. Lists are symmetric (j in i's list with image s exactly when i is in j's
// with -s). The order of a list never matters to the dynamics. Each particle's shell (its centre
// folded into the box, radius, grid cell and image) and list are one 128-byte record: what a
// prediction or a shell rebuild reads of a particle's shell is on one page, which in a large box
// is one page walk instead of four (docs/journal/performance-rounds.md §12).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "core/prefetch.hpp"
#include "engine/scheduler/pair_scan.hpp"

namespace shearcell {

class NeighbourLists {
 public:
  // Entries held in place per particle (80 B); a longer list spills into a vector of its own
  // until it is short again. A list holds on average the number density times the volume of a
  // sphere of radius d + 2 w: at φ = 0.40 ~11 entries with w = 0.25 d, ~13 with 0.3; at 0.50
  // ~13 and ~16.
  static constexpr int kInline = 20;

  void reset(std::size_t particles) {
    rec_.assign(particles, Record{});
    spills_.clear();
    free_spills_.clear();
  }
  // i's shell: its centre folded into the box and its particle's radius (find_shells reads
  // these, `stride` ShellCentres apart), its grid cell, and the image between the folded centre
  // and the centre in the particle's coordinates.
  ShellCentre& centre(std::int32_t i) { return rec_[static_cast<std::size_t>(i)].centre; }
  const ShellCentre& centre(std::int32_t i) const { return rec_[static_cast<std::size_t>(i)].centre; }
  const ShellCentre* centres() const { return rec_.empty() ? nullptr : &rec_.front().centre; }
  static constexpr int stride() { return static_cast<int>(sizeof(Record) / sizeof(ShellCentre)); }
  std::int32_t& cell(std::int32_t i) { return rec_[static_cast<std::size_t>(i)].cell; }
  std::int32_t cell(std::int32_t i) const { return rec_[static_cast<std::size_t>(i)].cell; }
  std::array<std::int8_t, 3>& image(std::int32_t i) { return rec_[static_cast<std::size_t>(i)].image; }
  const std::array<std::int8_t, 3>& image(std::int32_t i) const { return rec_[static_cast<std::size_t>(i)].image; }

  int count(std::int32_t i) const { return static_cast<int>(rec_[static_cast<std::size_t>(i)].count); }
  const std::uint32_t* row(std::int32_t i) const {
    const Record& r = rec_[static_cast<std::size_t>(i)];
    return r.spill < 0 ? r.entry : spills_[static_cast<std::size_t>(r.spill)].data();
  }
  std::uint32_t* row(std::int32_t i) {
    Record& r = rec_[static_cast<std::size_t>(i)];
    return r.spill < 0 ? r.entry : spills_[static_cast<std::size_t>(r.spill)].data();
  }
  // Prefetch hint: i's record (both lines: shell, count, spill, and the list when not spilled).
  void prefetch(std::int32_t i) const { prefetch_object(rec_.data() + i, sizeof(Record)); }
  // Prefetch hint: what find_shells reads of i (its shell centre and radius).
  void prefetch_centre(std::int32_t i) const { __builtin_prefetch(rec_.data() + i); }
  // Particles whose lists are spilled now (diagnostics, benchmarks).
  std::size_t spilled() const { return spills_.size() - free_spills_.size(); }

  void clear(std::int32_t i) {
    Record& m = rec_[static_cast<std::size_t>(i)];
    m.count = 0;
    if (m.spill >= 0) {
      free_spills_.push_back(m.spill);
      m.spill = -1;
    }
  }
  void append(std::int32_t i, std::uint32_t entry) {
    Record& m = rec_[static_cast<std::size_t>(i)];
    const std::uint32_t n = m.count;
    if (m.spill < 0 && n < static_cast<std::uint32_t>(kInline)) {
      m.entry[n] = entry;
      m.count = n + 1;
      return;
    }
    append_spilled(i, entry);
  }
  // append past the record's inline entries (rare: out of line, so that append is inlined).
  __attribute__((noinline)) void append_spilled(std::int32_t i, std::uint32_t entry) {
    Record& m = rec_[static_cast<std::size_t>(i)];
    const std::uint32_t n = m.count;
    if (m.spill < 0) spill(i);
    std::vector<std::uint32_t>& v = spills_[static_cast<std::size_t>(m.spill)];
    if (v.size() <= n) v.resize(2 * static_cast<std::size_t>(n));
    v[n] = entry;
    m.count = n + 1;
  }
  // The position of partner j in i's list, which holds it exactly once (the lists are
  // symmetric): a sum over the list, which compiles to vector compares without a branch.
  int position(std::int32_t i, std::int32_t j) const {
    const std::uint32_t* r = row(i);
    const int n = count(i);
    const std::uint32_t id = static_cast<std::uint32_t>(j);
    int k_found = 0;
    for (int k = 0; k < n; ++k) k_found += (r[k] >> kImageBits) == id ? k : 0;
    return k_found;
  }
  void remove_at(std::int32_t i, int k) {
    std::uint32_t* r = row(i);
    r[k] = r[--rec_[static_cast<std::size_t>(i)].count];
  }

 private:
  void spill(std::int32_t i) {
    std::int32_t s;
    if (!free_spills_.empty()) {
      s = free_spills_.back();
      free_spills_.pop_back();
    } else {
      s = static_cast<std::int32_t>(spills_.size());
      spills_.emplace_back();
    }
    std::vector<std::uint32_t>& v = spills_[static_cast<std::size_t>(s)];
    if (v.size() < 2 * static_cast<std::size_t>(kInline)) v.resize(2 * static_cast<std::size_t>(kInline));
    std::copy_n(rec_[static_cast<std::size_t>(i)].entry, kInline, v.data());
    rec_[static_cast<std::size_t>(i)].spill = s;
  }

  // The first line holds the shell and the list's length and spill (its vector in spills_ when
  // spilled), and the first entries; the second line the rest of the entries held in place.
  struct alignas(128) Record {
    ShellCentre centre{};
    std::int32_t cell = -1;
    std::array<std::int8_t, 3> image{};
    std::uint32_t count = 0;
    std::int32_t spill = -1;
    std::uint32_t entry[kInline] = {};
  };
  static_assert(sizeof(Record) == 128, "NeighbourLists::Record: two cache lines");
  static_assert(sizeof(Record) % sizeof(ShellCentre) == 0, "records hold whole ShellCentre strides");
  std::vector<Record> rec_;
  std::vector<std::vector<std::uint32_t>> spills_;
  std::vector<std::int32_t> free_spills_;
};

}  // namespace shearcell

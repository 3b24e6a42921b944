#pragma once
// Neighbour lists of the periodic engine's shells (docs/architecture.md, "neighbour shells"):
// particle i's list holds an entry (pair_scan.hpp: id << 6 | image code) for every particle whose
// shell overlaps i's. Lists are symmetric (j in i's list with image s exactly when i is in j's
// with -s). The order of a list never matters to the dynamics.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/dynamics/pair_scan.hpp"

namespace shearcell {

class NeighbourLists {
 public:
  // Entries held in place per particle (64 B); a longer list spills into a vector of its own
  // until it is short again (memory: 72 B per particle instead of rows as long as the longest).
  static constexpr int kInline = 16;

  void reset(std::size_t particles) {
    inline_.assign(particles * static_cast<std::size_t>(kInline), 0);
    meta_.assign(particles, Meta{});
    spills_.clear();
    free_spills_.clear();
  }
  int count(std::int32_t i) const { return static_cast<int>(meta_[static_cast<std::size_t>(i)].count); }
  const std::uint32_t* row(std::int32_t i) const {
    const std::int32_t s = meta_[static_cast<std::size_t>(i)].spill;
    return s < 0 ? inline_.data() + offset(i) : spills_[static_cast<std::size_t>(s)].data();
  }
  std::uint32_t* row(std::int32_t i) {
    const std::int32_t s = meta_[static_cast<std::size_t>(i)].spill;
    return s < 0 ? inline_.data() + offset(i) : spills_[static_cast<std::size_t>(s)].data();
  }
  // Prefetch hint: i's count and spill, and where its list lives when not spilled.
  void prefetch(std::int32_t i) const {
    __builtin_prefetch(inline_.data() + offset(i));
    __builtin_prefetch(meta_.data() + i);
  }
  // Particles whose lists are spilled now (diagnostics, benchmarks).
  std::size_t spilled() const { return spills_.size() - free_spills_.size(); }

  void clear(std::int32_t i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    Meta& m = meta_[ui];
    m.count = 0;
    if (m.spill >= 0) {
      free_spills_.push_back(m.spill);
      m.spill = -1;
    }
  }
  void append(std::int32_t i, std::uint32_t entry) {
    Meta& m = meta_[static_cast<std::size_t>(i)];
    const std::uint32_t n = m.count;
    if (m.spill < 0) {
      if (n < static_cast<std::uint32_t>(kInline)) {
        inline_[offset(i) + n] = entry;
        m.count = n + 1;
        return;
      }
      spill(i);
    }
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
    r[k] = r[--meta_[static_cast<std::size_t>(i)].count];
  }

 private:
  std::size_t offset(std::int32_t i) const { return static_cast<std::size_t>(i) * static_cast<std::size_t>(kInline); }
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
    std::copy_n(inline_.data() + offset(i), kInline, v.data());
    meta_[static_cast<std::size_t>(i)].spill = s;
  }

  std::vector<std::uint32_t> inline_;
  // A list's length and, when it is spilled, its vector in spills_ (together: one cache line to
  // wait for, not two).
  struct Meta {
    std::uint32_t count = 0;
    std::int32_t spill = -1;
  };
  std::vector<Meta> meta_;
  std::vector<std::vector<std::uint32_t>> spills_;
  std::vector<std::int32_t> free_spills_;
};

}  // namespace shearcell

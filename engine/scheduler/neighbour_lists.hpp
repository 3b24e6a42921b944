#pragma once
// Neighbour lists of the periodic engine's shells (docs/architecture.md, "neighbour shells"):
// particle i's list holds an entry (pair_scan.hpp: id << 6 | image code) for every particle whose
// shell overlaps i's. Lists are symmetric (j in i's list with image s exactly when i is in j's
// with -s), kept in fixed-capacity rows that double when one fills up. The order of a list never
// matters to the dynamics.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/dynamics/pair_scan.hpp"

namespace shearcell {

class NeighbourLists {
 public:
  static constexpr int kInitialCapacity = 16;

  void reset(std::size_t particles) {
    capacity_ = kInitialCapacity;
    slots_.assign(particles * static_cast<std::size_t>(capacity_), 0);
    count_.assign(particles, 0);
  }
  int capacity() const { return capacity_; }
  int count(std::int32_t i) const { return static_cast<int>(count_[static_cast<std::size_t>(i)]); }
  const std::uint32_t* row(std::int32_t i) const { return slots_.data() + offset(i); }
  std::uint32_t* row(std::int32_t i) { return slots_.data() + offset(i); }

  void clear(std::int32_t i) { count_[static_cast<std::size_t>(i)] = 0; }
  void append(std::int32_t i, std::uint32_t entry) {
    if (count_[static_cast<std::size_t>(i)] == static_cast<std::uint32_t>(capacity_)) grow();
    slots_[offset(i) + count_[static_cast<std::size_t>(i)]++] = entry;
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
    r[k] = r[--count_[static_cast<std::size_t>(i)]];
  }

 private:
  std::size_t offset(std::int32_t i) const {
    return static_cast<std::size_t>(i) * static_cast<std::size_t>(capacity_);
  }
  void grow() {
    const int wider = 2 * capacity_;
    std::vector<std::uint32_t> slots(count_.size() * static_cast<std::size_t>(wider), 0);
    for (std::size_t i = 0; i < count_.size(); ++i)
      std::copy_n(slots_.data() + i * static_cast<std::size_t>(capacity_), count_[i],
                  slots.data() + i * static_cast<std::size_t>(wider));
    slots_.swap(slots);
    capacity_ = wider;
  }

  int capacity_ = kInitialCapacity;
  std::vector<std::uint32_t> slots_;
  std::vector<std::uint32_t> count_;
};

}  // namespace shearcell

#pragma once
// The particles of each grid cell, in fixed-capacity rows: cell c owns the slots
// [c * capacity, (c + 1) * capacity), its first count(c) hold its particles in no particular
// order. The event engine copies whole rows into its candidate list without a branch per
// particle (a linked list costs a mispredicted loop exit per cell, ~one particle each); a row
// that fills up doubles every row's capacity. Which slot a particle has never matters to the
// dynamics: the earliest event of a prediction is the same in any candidate order.
#include <algorithm>
#include <cstdint>
#include <vector>

namespace shearcell {

class CellMembers {
 public:
  // Rows' capacity is a multiple of 4 (the engine copies rows four ids at a time).
  static constexpr int kInitialCapacity = 4;

  void reset(std::size_t cells, std::size_t particles) {
    capacity_ = kInitialCapacity;
    slots_.assign(cells * static_cast<std::size_t>(capacity_), 0);
    count_.assign(cells, 0);
    where_.assign(particles, 0);
  }
  int capacity() const { return capacity_; }
  int count(std::int32_t cell) const { return static_cast<int>(count_[static_cast<std::size_t>(cell)]); }
  // The counts of `cell` and the cells after it.
  const std::uint32_t* counts(std::int32_t cell) const { return count_.data() + cell; }
  // The row of a cell: capacity() readable entries, the first count(cell) its particles.
  const std::int32_t* row(std::int32_t cell) const {
    return slots_.data() + static_cast<std::size_t>(cell) * static_cast<std::size_t>(capacity_);
  }

  // Prefetch hint: a cell's count and row.
  void prefetch(std::int32_t cell) const {
    __builtin_prefetch(count_.data() + cell);
    __builtin_prefetch(row(cell));
  }
  // Prefetch hint: what removing particle id from its cell reads first.
  void prefetch_place(std::int32_t id, std::int32_t cell) const {
    __builtin_prefetch(where_.data() + id);
    prefetch(cell);
  }

  void insert(std::int32_t id, std::int32_t cell) {
    const std::size_t c = static_cast<std::size_t>(cell);
    if (count_[c] == static_cast<std::uint32_t>(capacity_)) grow();
    const std::uint32_t k = count_[c]++;
    slots_[c * static_cast<std::size_t>(capacity_) + k] = id;
    where_[static_cast<std::size_t>(id)] = k;
  }
  void remove(std::int32_t id, std::int32_t cell) {
    const std::size_t c = static_cast<std::size_t>(cell);
    std::int32_t* r = slots_.data() + c * static_cast<std::size_t>(capacity_);
    const std::uint32_t k = where_[static_cast<std::size_t>(id)];
    const std::int32_t last = r[--count_[c]];
    r[k] = last;
    where_[static_cast<std::size_t>(last)] = k;
  }

 private:
  void grow() {
    const int wider = 2 * capacity_;
    std::vector<std::int32_t> slots(count_.size() * static_cast<std::size_t>(wider), 0);
    for (std::size_t c = 0; c < count_.size(); ++c)
      std::copy_n(slots_.data() + c * static_cast<std::size_t>(capacity_), count_[c],
                  slots.data() + c * static_cast<std::size_t>(wider));
    slots_.swap(slots);
    capacity_ = wider;
  }

  int capacity_ = kInitialCapacity;
  std::vector<std::int32_t> slots_;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> where_;
};

}  // namespace shearcell

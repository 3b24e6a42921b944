#pragma once
// One event per particle in an indexed binary heap: O(log N) update of any particle's event.
#include <cstdint>
#include <vector>

#include "engine/scheduler/event.hpp"

namespace shearcell {

class EventQueue {
 public:
  void reset(std::size_t n) {
    events_.assign(n, Event{});
    heap_.resize(n);
    pos_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      heap_[i] = static_cast<std::int32_t>(i);
      pos_[i] = static_cast<std::int32_t>(i);
      events_[i].owner = static_cast<std::int32_t>(i);
    }
  }
  std::size_t size() const { return events_.size(); }
  const Event& top() const { return events_[heap_[0]]; }
  const Event& of(std::int32_t i) const { return events_[i]; }

  void set(std::int32_t i, const Event& e) {
    const bool up = earlier(e, events_[i]);
    events_[i] = e;
    events_[i].owner = i;
    if (up) sift_up(pos_[i]);
    else sift_down(pos_[i]);
  }

 private:
  bool less(std::int32_t a, std::int32_t b) const { return earlier(events_[a], events_[b]); }
  void place(std::size_t slot, std::int32_t id) {
    heap_[slot] = id;
    pos_[id] = static_cast<std::int32_t>(slot);
  }
  void sift_up(std::size_t slot) {
    const std::int32_t id = heap_[slot];
    while (slot > 0) {
      const std::size_t parent = (slot - 1) / 2;
      if (!less(id, heap_[parent])) break;
      place(slot, heap_[parent]);
      slot = parent;
    }
    place(slot, id);
  }
  void sift_down(std::size_t slot) {
    const std::int32_t id = heap_[slot];
    const std::size_t n = heap_.size();
    while (true) {
      std::size_t child = 2 * slot + 1;
      if (child >= n) break;
      if (child + 1 < n && less(heap_[child + 1], heap_[child])) ++child;
      if (!less(heap_[child], id)) break;
      place(slot, heap_[child]);
      slot = child;
    }
    place(slot, id);
  }

  std::vector<Event> events_;
  std::vector<std::int32_t> heap_;
  std::vector<std::int32_t> pos_;
};

}  // namespace shearcell

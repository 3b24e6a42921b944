#pragma once
// One event per particle in an indexed 4-ary heap: O(log N) update of any particle's event.
// The heap nodes carry the event time inline (16 B: four children in one cache line), so a sift
// compares times without touching the events; only equal times fall back to the full total order
// of event.hpp. The minimum under that strict order is unique up to events that are the same
// event (a pair predicted by both particles), so the heap's shape never changes which event runs.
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
      heap_[i] = Node{events_[i].t, static_cast<std::int32_t>(i)};
      pos_[i] = static_cast<std::int32_t>(i);
      events_[i].owner = static_cast<std::int32_t>(i);
    }
  }
  std::size_t size() const { return events_.size(); }
  const Event& top() const { return events_[heap_[0].id]; }
  const Event& of(std::int32_t i) const { return events_[i]; }

  void set(std::int32_t i, const Event& e) {
    const bool up = earlier(e, events_[i]);
    events_[i] = e;
    events_[i].owner = i;
    const std::size_t slot = static_cast<std::size_t>(pos_[i]);
    heap_[slot].t = e.t;
    if (up) sift_up(slot);
    else sift_down(slot);
  }

 private:
  static constexpr std::size_t arity = 4;
  struct Node {
    double t;
    std::int32_t id;
  };

  bool less(const Node& a, const Node& b) const {
    return a.t < b.t || (a.t == b.t && earlier(events_[a.id], events_[b.id]));
  }
  void place(std::size_t slot, const Node& node) {
    heap_[slot] = node;
    pos_[node.id] = static_cast<std::int32_t>(slot);
  }
  void sift_up(std::size_t slot) {
    const Node node = heap_[slot];
    while (slot > 0) {
      const std::size_t parent = (slot - 1) / arity;
      if (!less(node, heap_[parent])) break;
      place(slot, heap_[parent]);
      slot = parent;
    }
    place(slot, node);
  }
  void sift_down(std::size_t slot) {
    const Node node = heap_[slot];
    const std::size_t n = heap_.size();
    while (true) {
      const std::size_t first = arity * slot + 1;
      if (first >= n) break;
      std::size_t child = first;
      const std::size_t last = first + arity < n ? first + arity : n;
      for (std::size_t k = first + 1; k < last; ++k)
        if (less(heap_[k], heap_[child])) child = k;
      if (!less(heap_[child], node)) break;
      place(slot, heap_[child]);
      slot = child;
    }
    place(slot, node);
  }

  std::vector<Event> events_;
  std::vector<Node> heap_;
  std::vector<std::int32_t> pos_;
};

}  // namespace shearcell

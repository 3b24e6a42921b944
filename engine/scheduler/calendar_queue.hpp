#pragma once
// One event per particle in a calendar queue (Paul 2007, J. Comput. Phys. 221, 615): O(1) per
// update on average, where the indexed heap (event_queue.hpp) costs O(log N) and, at large N, a
// cache miss per level. Time is cut into bins of equal width; the next `bins` bins after the
// current one hold their events in doubly linked lists, later events wait in an overflow list
// (moved in once per "year" of `bins` bins), and the current bin's events sit in a small binary
// heap. The minimum is taken under the strict total order of event.hpp, and two events in
// different bins have different times, so the queue returns exactly the event the heap returns:
// the bin width only changes the cost, never the order (tests/test_calendar_queue.cpp compares
// them on random sequences). A look-ahead (set_lead, for a caller that prefetches) keeps more bins
// in the heap and links new events into their bins one step late; it too changes only the cost.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/prefetch.hpp"
#include "engine/scheduler/event.hpp"

namespace shearcell {

class CalendarQueue {
 public:
  void reset(std::size_t n) {
    rec_.assign(n, Record{});
    for (std::size_t i = 0; i < n; ++i) rec_[i].event.owner = static_cast<std::int32_t>(i);
    heap_.clear();
    entered_.clear();
    n_pending_ = 0;
    std::size_t bins = 16;
    while (bins < n) bins *= 2;
    head_.assign(bins, -1);
    mask_ = static_cast<std::int64_t>(bins) - 1;
    in_bins_ = 0;
    overflow_ = -1;
    overflow_size_ = 0;
    for (std::size_t i = n; i-- > 0;) push_list(overflow_, static_cast<std::int32_t>(i));
    overflow_size_ = n;
    calibrated_ = false;
  }
  std::size_t size() const { return rec_.size(); }
  // How often the bins were sized (diagnostics and tests).
  std::uint64_t calibrations() const { return calibrations_; }
  const Event& of(std::int32_t i) const { return rec_[static_cast<std::size_t>(i)].event; }

  const Event& top() {
    // With a look-ahead, bins move into the heap until it holds `lead` events (or no bin holds
    // any); otherwise only when it is empty.
    while (heap_.empty() || (heap_.size() < lead_ && in_bins_ > 0)) {
      if (in_bins_ == 0) {
        if (!recalibrate()) return earliest_of_all();  // no finite event at all
        continue;
      }
      advance();
    }
    return rec_[static_cast<std::size_t>(heap_.front().id)].event;
  }

  // Look-ahead for a caller that prefetches what the next events will read (the periodic engine
  // in a large box): top() keeps about `lead` events in the heap, the next ones in time, and
  // take_entered() hands out the particles whose events moved from the bins into the heap since
  // its last call. Only the cost changes: the heap holds exactly the events of the bins up to the
  // current one, whichever that is, so the order of the events is the same.
  void set_lead(std::size_t lead) {
    link_pending();
    lead_ = lead;
    entered_.clear();
  }
  template <class F>
  void take_entered(F&& f) {
    for (const std::int32_t i : entered_) f(i);
    entered_.clear();
  }
  // Prefetch hint along the bins ahead of the current one (a look-ahead queue): two walkers, one
  // on the even bins and one on the odd, each take one link per call (the link it requested the
  // call before, so no call waits for its own request) and request the next link and its event,
  // which advance() reads when the bin becomes current. Lists that change meanwhile only
  // misdirect a hint.
  void prefetch_bins() {
    for (int w = 0; w < 2; ++w) {
      std::int64_t& bin = walk_bin_[w];
      std::int32_t& at = walk_at_[w];
      if (bin <= current_) {  // the first bin after the current one of the walker's parity
        bin = current_ + 1 + ((current_ + 1 + w) & 1);
        at = -1;
      }
      std::int32_t next = at < 0 ? -1 : rec_[static_cast<std::size_t>(at)].link.next;
      if (next < 0 && at >= 0) bin += 2;
      while (next < 0 && bin - current_ <= kWalkBins) {
        next = head_[static_cast<std::size_t>(bin & mask_)];
        if (next < 0) bin += 2;
      }
      at = next;
      if (next < 0) continue;
      prefetch(next);
    }
  }
  // Prefetch hints: i's record (its event and place: what removing the event reads first; 48
  // bytes at a multiple of 16, so two cache lines at most), then (once that has arrived) the
  // records of its neighbours in its list.
  void prefetch(std::int32_t i) const { prefetch_object(rec_.data() + i, sizeof(Record)); }
  void prefetch_links(std::int32_t i) const {
    const std::size_t u = static_cast<std::size_t>(i);
    if (rec_[u].link.where == kHeap) return;
    if (rec_[u].link.prev >= 0) prefetch(rec_[u].link.prev);
    if (rec_[u].link.next >= 0) prefetch(rec_[u].link.next);
  }

  void set(std::int32_t i, const Event& e) {
    remove(i);
    Event& slot = rec_[static_cast<std::size_t>(i)].event;
    slot = e;
    slot.owner = i;
    insert(i);
  }

 private:
  static constexpr std::int32_t kOverflow = -2;
  static constexpr std::int32_t kHeap = -1;
  static constexpr std::int32_t kPending = -3;
  // Per particle: its event; the event's place (a bin, the heap, the overflow, or deferred), its
  // neighbours in its bin's list and its slot in the heap. Together (48 bytes): in a large box
  // every access to a particle's part of the queue costs one page walk, not two.
  struct Link {
    std::int32_t where = kOverflow, next = -1, prev = -1, hpos = -1;
  };
  struct Record {
    Event event;
    Link link;
  };
  struct Node {
    double t;
    std::int32_t id;
  };

  // ---- bins ----
  std::int64_t bin_of(double t) const {
    const double b = std::floor((t - t0_) * inv_width_);
    // Far beyond the window (or before the origin by more than any window): clamped, which
    // keeps them in the overflow (or the heap) where they belong.
    if (b > 4e18) return std::numeric_limits<std::int64_t>::max() / 2;
    if (b < -4e18) return std::numeric_limits<std::int64_t>::min() / 2;
    return static_cast<std::int64_t>(b);
  }
  Link& link_of(std::int32_t i) { return rec_[static_cast<std::size_t>(i)].link; }
  void push_list(std::int32_t& head, std::int32_t i) {
    link_of(i).prev = -1;
    link_of(i).next = head;
    if (head >= 0) link_of(head).prev = i;
    head = i;
  }
  void unlink(std::int32_t& head, std::int32_t i) {
    const Link& l = link_of(i);
    if (l.prev >= 0) link_of(l.prev).next = l.next;
    else head = l.next;
    if (l.next >= 0) link_of(l.next).prev = l.prev;
  }

  void insert(std::int32_t i) {
    const std::size_t u = static_cast<std::size_t>(i);
    const double t = rec_[u].event.t;
    if (!calibrated_ || !(t < std::numeric_limits<double>::infinity())) {
      rec_[u].link.where = kOverflow;
      push_list(overflow_, i);
      ++overflow_size_;
      return;
    }
    const std::int64_t b = bin_of(t);
    if (b <= current_) {
      rec_[u].link.where = kHeap;
      heap_push(i);
    } else if (b - current_ <= mask_) {
      const std::int32_t slot = static_cast<std::int32_t>(b & mask_);
      ++in_bins_;
      if (lead_ > 0) {
        // Linked in later (link_pending), when the bin's head, requested now, has arrived.
        if (n_pending_ == pending_.size()) link_pending();
        rec_[u].link.where = kPending;
        pending_[n_pending_++] = Pending{slot, i};
        __builtin_prefetch(head_.data() + slot);
        return;
      }
      rec_[u].link.where = slot;
      push_list(head_[static_cast<std::size_t>(slot)], i);
    } else {
      rec_[u].link.where = kOverflow;
      push_list(overflow_, i);
      ++overflow_size_;
    }
  }

  void remove(std::int32_t i) {
    const std::size_t u = static_cast<std::size_t>(i);
    const std::int32_t w = rec_[u].link.where;
    if (w == kHeap) {
      heap_erase(i);
    } else if (w == kPending) {
      std::size_t k = 0;
      while (pending_[k].id != i) ++k;
      pending_[k] = pending_[--n_pending_];
      --in_bins_;
    } else if (w == kOverflow) {
      unlink(overflow_, i);
      --overflow_size_;
    } else {
      unlink(head_[static_cast<std::size_t>(w)], i);
      --in_bins_;
    }
  }

  // The events waiting to be linked into their bins (a look-ahead queue), linked now.
  void link_pending() {
    for (std::size_t k = 0; k < n_pending_; ++k) {
      rec_[static_cast<std::size_t>(pending_[k].id)].link.where = pending_[k].slot;
      push_list(head_[static_cast<std::size_t>(pending_[k].slot)], pending_[k].id);
    }
    n_pending_ = 0;
  }

  // The next bin becomes the current one: its events go into the heap. After every `bins`
  // bins (a year) the overflow events that now fall inside the window move into the bins; and
  // if the year's bins held on average fewer than 1/16 or more than 8 events each (the events'
  // spacing has changed, as in a cooling granular gas), the bins are sized anew.
  void advance() {
    link_pending();
    ++current_;
    if (current_ >= year_end_) {
      const std::uint64_t bins = static_cast<std::uint64_t>(mask_ + 1);
      const bool resize = pushes_ < bins / 16 || pushes_ > 8 * bins;
      pushes_ = 0;
      if (resize && recalibrate()) return;
      year_end_ = current_ + mask_ + 1;
      std::int32_t i = overflow_;
      overflow_ = -1;
      overflow_size_ = 0;
      while (i >= 0) {
        const std::int32_t next = rec_[static_cast<std::size_t>(i)].link.next;
        insert(i);
        i = next;
      }
    }
    std::int32_t& head = head_[static_cast<std::size_t>(current_ & mask_)];
    for (std::int32_t i = head; i >= 0;) {
      const std::int32_t next = rec_[static_cast<std::size_t>(i)].link.next;
      rec_[static_cast<std::size_t>(i)].link.where = kHeap;
      heap_push(i);
      if (lead_ > 0) entered_.push_back(i);
      --in_bins_;
      i = next;
    }
    head = -1;
  }

  // Bins sized from the events themselves: the window of `bins` bins spans six times the mean look-
  // ahead of the finite events, starting at the earliest one. Returns false if none is finite.
  bool recalibrate() {
    link_pending();
    double t_min = std::numeric_limits<double>::infinity(), sum = 0.0;
    std::size_t finite = 0;
    for (std::size_t u = 0; u < rec_.size(); ++u) {
      const double t = rec_[u].event.t;
      if (t < std::numeric_limits<double>::infinity()) {
        t_min = std::min(t_min, t);
        sum += t;
        ++finite;
      }
    }
    if (finite == 0) return false;
    const double ahead = sum / static_cast<double>(finite) - t_min;
    const double bins = static_cast<double>(mask_ + 1);
    double width = 6.0 * ahead / bins;
    if (!(width > 0.0) || !std::isfinite(width)) width = 1.0;
    // Widths far below the times' own resolution would make empty bins of a single time.
    width = std::max(width, 1e-12 * std::max(1.0, std::abs(t_min)));
    t0_ = t_min;
    inv_width_ = 1.0 / width;
    calibrated_ = true;
    ++calibrations_;
    // Everything back in: the heap (the bin of t_min and any earlier), bins, overflow.
    std::vector<std::int32_t> all;
    all.reserve(rec_.size());
    for (const Node& n : heap_) all.push_back(n.id);
    heap_.clear();
    for (std::int32_t i = overflow_; i >= 0; i = rec_[static_cast<std::size_t>(i)].link.next) all.push_back(i);
    overflow_ = -1;
    overflow_size_ = 0;
    for (std::size_t s = 0; s < head_.size(); ++s) {
      for (std::int32_t i = head_[s]; i >= 0; i = rec_[static_cast<std::size_t>(i)].link.next) all.push_back(i);
      head_[s] = -1;
    }
    in_bins_ = 0;
    current_ = 0;
    walk_bin_[0] = walk_bin_[1] = 0;
    year_end_ = mask_ + 1;
    pushes_ = 0;
    for (std::int32_t i : all) insert(i);
    return true;
  }

  // Only events at t = +inf are left (all in the overflow): the earliest under the total order.
  const Event& earliest_of_all() const {
    std::size_t best = 0;
    for (std::size_t u = 1; u < rec_.size(); ++u)
      if (earlier(rec_[u].event, rec_[best].event)) best = u;
    return rec_[best].event;
  }

  // ---- the current bin's binary heap ----
  bool less(const Node& a, const Node& b) const {
    return a.t < b.t ||
           (a.t == b.t && earlier(rec_[static_cast<std::size_t>(a.id)].event, rec_[static_cast<std::size_t>(b.id)].event));
  }
  void place(std::size_t slot, const Node& node) {
    heap_[slot] = node;
    rec_[static_cast<std::size_t>(node.id)].link.hpos = static_cast<std::int32_t>(slot);
  }
  void heap_push(std::int32_t i) {
    ++pushes_;
    heap_.push_back(Node{rec_[static_cast<std::size_t>(i)].event.t, i});
    sift_up(heap_.size() - 1);
  }
  void heap_erase(std::int32_t i) {
    const std::size_t slot = static_cast<std::size_t>(rec_[static_cast<std::size_t>(i)].link.hpos);
    const Node last = heap_.back();
    heap_.pop_back();
    rec_[static_cast<std::size_t>(i)].link.hpos = -1;
    if (slot == heap_.size()) return;
    place(slot, last);
    sift_up(slot);
    sift_down(static_cast<std::size_t>(rec_[static_cast<std::size_t>(last.id)].link.hpos));
  }
  void sift_up(std::size_t slot) {
    const Node node = heap_[slot];
    while (slot > 0) {
      const std::size_t parent = (slot - 1) / 2;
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
      std::size_t child = 2 * slot + 1;
      if (child >= n) break;
      if (child + 1 < n && less(heap_[child + 1], heap_[child])) ++child;
      if (!less(heap_[child], node)) break;
      place(slot, heap_[child]);
      slot = child;
    }
    place(slot, node);
  }


  std::vector<Record> rec_;
  std::vector<std::int32_t> head_;
  std::vector<Node> heap_;
  std::size_t lead_ = 0;
  std::vector<std::int32_t> entered_;
  struct Pending {
    std::int32_t slot, id;
  };
  std::array<Pending, 32> pending_{};  // the events not yet linked into their bins
  std::size_t n_pending_ = 0;
  static constexpr std::int64_t kWalkBins = 8;  // prefetch_bins' reach
  std::int64_t walk_bin_[2] = {0, 0};
  std::int32_t walk_at_[2] = {-1, -1};
  std::int32_t overflow_ = -1;
  std::size_t overflow_size_ = 0;
  std::size_t in_bins_ = 0;
  std::int64_t mask_ = 15;
  std::int64_t current_ = 0, year_end_ = 16;
  double t0_ = 0.0, inv_width_ = 1.0;
  bool calibrated_ = false;
  std::uint64_t pushes_ = 0;  // events that entered the heap this year
  std::uint64_t calibrations_ = 0;
};

}  // namespace shearcell

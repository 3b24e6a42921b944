#pragma once
// A particle's next event. Events are totally ordered by (time, kind, lower id, higher id), so
// the execution order never depends on the queue's history (docs/checkpoints.md).
#include <cstdint>
#include <limits>

namespace shearcell {

enum class EventKind : std::uint8_t {
  pair = 0,       // collision with another free particle (partner = its id)
  wall = 1,       // collision with a wall (partner = WallId)
  glued = 2,      // collision with a glued particle (partner = glued index)
  cell = 3,       // crossing into a neighbouring cell (partner = 2*axis + (v > 0))
  horizon = 4,    // end of a bounded search window: predict again (no state change)
  shell = 5,      // the particle leaves its neighbour shell (periodic box): new neighbour list
  none = 6,       // nothing will ever happen to this particle
};

struct Event {
  double t = std::numeric_limits<double>::infinity();
  EventKind kind = EventKind::none;
  std::int32_t owner = -1;
  std::int32_t partner = -1;
  std::uint64_t partner_counter = 0;  // the partner's counter when predicted (pair events)

  std::int32_t lo() const { return kind == EventKind::pair && partner < owner ? partner : owner; }
  std::int32_t hi() const { return kind == EventKind::pair && partner < owner ? owner : partner; }
};

// Strict total order of events.
[[gnu::always_inline]] inline bool earlier(const Event& a, const Event& b) {
  if (a.t != b.t) return a.t < b.t;
  if (a.kind != b.kind) return a.kind < b.kind;
  if (a.lo() != b.lo()) return a.lo() < b.lo();
  return a.hi() < b.hi();
}

}  // namespace shearcell

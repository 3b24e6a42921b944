// The calendar queue (engine/scheduler/calendar_queue.hpp) against the indexed heap
// (event_queue.hpp) on random update sequences shaped like an event loop's: after every update
// both must return the same earliest event under the total order of event.hpp, including equal
// times, events in the past, far-future events beyond the calendar's window, events at +inf,
// and long quiet stretches (sudden jumps of time); and with a look-ahead (set_lead: more bins in
// the heap, bin links deferred), which must change nothing but the cost.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "engine/scheduler/calendar_queue.hpp"
#include "engine/scheduler/event_queue.hpp"

namespace shearcell {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void expect_same_top(EventQueue& heap, CalendarQueue& calendar, int step, std::uint64_t seed) {
  const Event& a = heap.top();
  const Event& b = calendar.top();
  ASSERT_EQ(a.t, b.t) << "step " << step << ", seed " << seed;
  ASSERT_EQ(a.kind, b.kind) << "step " << step;
  // The same event, or one the total order cannot tell from it: the same pair predicted by
  // both of its particles.
  if (a.owner != b.owner) {
    ASSERT_EQ(a.kind, EventKind::pair) << "step " << step << ", seed " << seed;
    ASSERT_EQ(a.lo(), b.lo()) << "step " << step;
    ASSERT_EQ(a.hi(), b.hi()) << "step " << step;
  } else {
    ASSERT_EQ(a.partner, b.partner) << "step " << step;
  }
}

// cooling: the events' spacing grows 10^4-fold over the sequence (a cooling granular gas),
// which makes the calendar size its bins anew.
// lead: the look-ahead (0: none); its prefetch hints are taken every step, as the engine does.
std::uint64_t run_sequence(std::size_t n, std::uint64_t seed, int steps, bool cooling = false, std::size_t lead = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  EventQueue heap;
  CalendarQueue calendar;
  heap.reset(n);
  calendar.reset(n);
  calendar.set_lead(lead);
  double now = 0.0, scale = 1.0;
  const auto draw = [&](double now, std::int32_t owner) {
    Event e;
    const double r = u(rng);
    if (r < 0.02) e.t = kInf;
    else if (r < 0.04) e.t = now + 1e6 * u(rng);  // far beyond the window
    else if (r < 0.06) e.t = now - 0.01 * u(rng);  // "collide now" from an earlier reference
    else if (r < 0.10) e.t = heap.of(static_cast<std::int32_t>(rng() % n)).t;  // an equal time
    else e.t = now - std::log(1.0 - u(rng)) * static_cast<double>(n) * 1e-3 * scale;
    const int k = static_cast<int>(rng() % 5);
    e.kind = static_cast<EventKind>(k);
    if (!(e.t < kInf)) e.kind = EventKind::none;
    e.owner = owner;
    e.partner = static_cast<std::int32_t>(rng() % n);
    return e;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Event e = draw(now, static_cast<std::int32_t>(i));
    heap.set(static_cast<std::int32_t>(i), e);
    calendar.set(static_cast<std::int32_t>(i), e);
  }
  for (int step = 0; step < steps; ++step) {
    expect_same_top(heap, calendar, step, seed);
    if (::testing::Test::HasFatalFailure()) return calendar.calibrations();
    if (cooling) scale = std::pow(1e4, static_cast<double>(step) / steps);
    calendar.prefetch_bins();
    std::size_t entered = 0;
    calendar.take_entered([&](std::int32_t i) {
      ++entered;
      ASSERT_TRUE(i >= 0 && static_cast<std::size_t>(i) < n) << "step " << step << ": entered id " << i;
    });
    if (::testing::Test::HasFatalFailure()) return calendar.calibrations();
    if (lead == 0 && entered != 0) {
      ADD_FAILURE() << "step " << step << ": " << entered << " ids handed out without a look-ahead";
      return calendar.calibrations();
    }
    const Event top = heap.top();
    if (top.t < kInf) now = std::max(now, top.t);
    // The top event's owner gets a new event, now and then a few others too, and every 1000
    // steps a hundred (more than the deferred links the look-ahead holds).
    int updates = 1 + (rng() % 4 == 0 ? static_cast<int>(rng() % 3) : 0);
    if (step % 1000 == 999) updates = 100;
    for (int k = 0; k < updates; ++k) {
      const std::int32_t i = k == 0 ? top.owner : static_cast<std::int32_t>(rng() % n);
      Event e = draw(now, i);
      if (step % 5000 == 4999) e.t = now + 50.0 * static_cast<double>(n);  // a quiet stretch
      heap.set(i, e);
      calendar.set(i, e);
    }
  }
  return calendar.calibrations();
}

TEST(CalendarQueue, SameEarliestEventAsTheHeap) {
  for (const std::size_t n : {std::size_t{1}, std::size_t{3}, std::size_t{64}, std::size_t{1000}, std::size_t{5000}})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE("n = " + std::to_string(n));
      run_sequence(n, seed, 40000);
      if (HasFatalFailure()) return;
    }
}

TEST(CalendarQueue, SameEarliestEventWhileTheSpacingChanges) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const std::uint64_t calibrations = run_sequence(2000, seed, 200000, true);
    if (HasFatalFailure()) return;
    EXPECT_GE(calibrations, 2u) << "the bins were never sized anew: the test misses its point";
  }
}

TEST(CalendarQueue, SameEarliestEventWithALookAhead) {
  for (const std::size_t lead : {std::size_t{1}, std::size_t{24}, std::size_t{200}})
    for (const std::size_t n : {std::size_t{3}, std::size_t{1000}, std::size_t{5000}}) {
      SCOPED_TRACE("lead = " + std::to_string(lead) + ", n = " + std::to_string(n));
      run_sequence(n, 7, 40000, false, lead);
      if (HasFatalFailure()) return;
    }
  const std::uint64_t calibrations = run_sequence(2000, 8, 200000, true, 24);
  if (HasFatalFailure()) return;
  EXPECT_GE(calibrations, 2u) << "the bins were never sized anew: the test misses its point";
}

TEST(CalendarQueue, AllEventsAtInfinity) {
  CalendarQueue calendar;
  EventQueue heap;
  calendar.reset(7);
  heap.reset(7);
  EXPECT_EQ(calendar.top().owner, heap.top().owner);
  EXPECT_EQ(calendar.top().t, kInf);
  Event e;
  e.t = 2.5;
  e.kind = EventKind::pair;
  e.partner = 1;
  calendar.set(4, e);
  heap.set(4, e);
  EXPECT_EQ(calendar.top().owner, 4);
  e.t = kInf;
  e.kind = EventKind::none;
  calendar.set(4, e);
  heap.set(4, e);
  EXPECT_EQ(calendar.top().owner, heap.top().owner);
  EXPECT_EQ(calendar.top().t, kInf);
}

}  // namespace
}  // namespace shearcell

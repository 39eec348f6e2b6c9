// The controller path is RT: this binary replaces malloc/new (limit_malloc) and asserts that a
// steady-state cycle of StopLatch + Watchdogs + ApproachController (+ the RtLoop around them)
// makes zero heap allocations and zero minor page faults.
#include <gtest/gtest.h>

#include <cstdio>

#include "harness.hpp"
#include "limit_malloc.hpp"
#include "proxbase/control/rt_loop.hpp"

namespace proxbase::control::test {
namespace {

TEST(ControllerAllocations, update_makes_zero_allocations_over_10000_cycles) {
  Harness h = make_harness(0.7, 0.9, 2.0);
  h.approach();
  for (int i = 0; i < 100; ++i) h.cycle();  // warm-up
  proxbase::testing::AllocationCounts counts;
  {
    proxbase::testing::AllocationGuard guard;
    for (int i = 0; i < 10000; ++i) {
      h.cycle();
      if (i % 1500 == 0) {  // exercise stops, resets and new approaches inside the guard
        h.signals.stop_sequence++;
      } else if (i % 1500 == 400) {
        h.signals.reset_sequence++;
      } else if (i % 1500 == 600) {
        h.approach();
      }
    }
    counts = guard.counts();
  }
  EXPECT_EQ(counts.allocations, 0);
  EXPECT_EQ(counts.minor_page_faults, 0);
  EXPECT_GT(h.events, 3);
}

struct HarnessBody : RtLoopBody {
  explicit HarnessBody(Harness& harness) : h(harness) {}
  void cycle(const CycleInfo& info) noexcept override {
    if (info.index == 200) guard_start = proxbase::testing::thread_allocation_count();
    h.cycle();
    if (info.index == 1199) guard_end = proxbase::testing::thread_allocation_count();
  }
  Harness& h;
  std::int64_t guard_start = -1;
  std::int64_t guard_end = -1;
};

TEST(ControllerAllocations, rt_loop_with_controller_makes_zero_allocations) {
  Harness h = make_harness(0.0, 0.0, 2.0);
  h.approach();
  RtLoop loop({1000.0, 80, false, 64 * 1024});
  HarnessBody body(h);
  loop.run(body, 1200);
  EXPECT_EQ(body.guard_end - body.guard_start, 0);
}

}  // namespace
}  // namespace proxbase::control::test

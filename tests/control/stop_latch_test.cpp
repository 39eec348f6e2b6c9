#include "proxbase/control/stop_latch.hpp"

#include <gtest/gtest.h>

namespace proxbase::control {
namespace {

constexpr TimeNs kMs = 1'000'000;

TEST(StopLatch, latches_at_once_on_a_stop_edge_even_if_brief) {
  StopLatch latch({0.1});
  StopSignals s;
  latch.update(0, s, true);
  EXPECT_FALSE(latch.latched());
  s.stop_sequence = 1;  // a stop sample, level already cleared again
  EXPECT_TRUE(latch.update(5 * kMs, s, true));
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
  EXPECT_EQ(latch.latched_at(), 5 * kMs);
}

TEST(StopLatch, level_at_start_latches_but_old_sequences_do_not) {
  StopLatch a({0.1});
  a.update(0, {true, 7, 3}, true);
  EXPECT_TRUE(a.latched());
  StopLatch b({0.1});
  b.update(0, {false, 7, 3}, true);
  EXPECT_FALSE(b.latched());
}

TEST(StopLatch, stays_latched_without_reset_after_the_stop_clears) {
  StopLatch latch({0.1});
  latch.update(0, {true, 1, 0}, true);
  for (TimeNs t = 0; t < 2000 * kMs; t += 5 * kMs) latch.update(t, {false, 1, 0}, true);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
}

TEST(StopLatch, reset_while_stop_asserted_is_refused) {
  StopLatch latch({0.1});
  latch.update(0, {true, 1, 0}, true);
  latch.update(10 * kMs, {true, 1, 1}, true);
  EXPECT_EQ(latch.rejected_resets(), 1u);
  for (TimeNs t = 20 * kMs; t < 1000 * kMs; t += 5 * kMs) latch.update(t, {false, 1, 1}, true);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);  // must be sent again
}

TEST(StopLatch, reset_during_the_release_debounce_is_refused_with_its_reason) {
  StopLatch latch({0.1});
  latch.update(0, {true, 1, 0}, true);
  latch.update(10 * kMs, {false, 1, 0}, true);  // stop released at 10 ms
  latch.update(50 * kMs, {false, 1, 1}, true);  // reset 40 ms later: refused, not deferred
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
  EXPECT_EQ(latch.last_refusal(), ResetRefusal::kStopNotReleased);
  for (TimeNs t = 55 * kMs; t < 500 * kMs; t += 5 * kMs) latch.update(t, {false, 1, 1}, true);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);  // the refused reset never comes back
}

TEST(StopLatch, momentary_stop_sample_releases_only_debounce_after_it_arrived) {
  StopLatch latch({0.1});
  latch.update(0, {}, true);
  StopSignals s;
  s.stop_sequence = 1;
  s.last_stop_at = 10 * kMs;  // a DDS Stop: an edge, no level
  latch.update(10 * kMs, s, true);
  ASSERT_TRUE(latch.latched());
  s.reset_sequence = 1;  // Reset 40 ms after the Stop (the case that once got through)
  latch.update(50 * kMs, s, true);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
  EXPECT_EQ(latch.rejected_resets(), 1u);
  s.reset_sequence = 2;  // sent again after the debounce
  latch.update(115 * kMs, s, false);
  EXPECT_EQ(latch.state(), StopLatchState::kResetPending);
  EXPECT_EQ(latch.last_refusal(), ResetRefusal::kNone);
  latch.update(120 * kMs, s, false);  // leftover target: not yet
  EXPECT_EQ(latch.state(), StopLatchState::kResetPending);
  latch.update(125 * kMs, s, true);
  EXPECT_EQ(latch.state(), StopLatchState::kClear);
}

TEST(StopLatch, new_stop_during_pending_reset_latches_again) {
  StopLatch latch({0.0});
  latch.update(0, {true, 1, 0}, true);
  latch.update(5 * kMs, {false, 1, 1}, false);
  EXPECT_EQ(latch.state(), StopLatchState::kResetPending);
  latch.update(10 * kMs, {false, 2, 1}, true);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
}

TEST(StopLatch, internal_trigger_latches) {
  StopLatch latch({0.1});
  latch.update(0, {}, true);
  latch.trigger(3 * kMs);
  EXPECT_TRUE(latch.latched());
}

}  // namespace
}  // namespace proxbase::control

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

TEST(StopLatch, reset_after_debounce_then_zero_target_clears) {
  StopLatch latch({0.1});
  latch.update(0, {true, 1, 0}, true);
  latch.update(10 * kMs, {false, 1, 0}, true);  // stop released at 10 ms
  latch.update(20 * kMs, {false, 1, 1}, true);  // reset during the debounce: held
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
  latch.update(105 * kMs, {false, 1, 1}, false);
  EXPECT_EQ(latch.state(), StopLatchState::kLatched);
  latch.update(115 * kMs, {false, 1, 1}, false);  // debounce over
  EXPECT_EQ(latch.state(), StopLatchState::kResetPending);
  latch.update(120 * kMs, {false, 1, 1}, false);  // leftover target: not yet
  EXPECT_EQ(latch.state(), StopLatchState::kResetPending);
  latch.update(125 * kMs, {false, 1, 1}, true);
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

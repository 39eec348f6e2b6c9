#include "proxbase/control/stop_latch.hpp"

namespace proxbase::control {

const char* to_string(StopLatchState state) noexcept {
  switch (state) {
    case StopLatchState::kClear: return "clear";
    case StopLatchState::kLatched: return "latched";
    case StopLatchState::kResetPending: return "reset pending";
  }
  return "unknown";
}

void StopLatch::trigger(TimeNs now) noexcept {  // RT
  if (state_ == StopLatchState::kClear) latched_at_ = now;
  state_ = StopLatchState::kLatched;  // a stop during a pending reset cancels the reset
  reset_requested_ = false;
}

bool StopLatch::update(TimeNs now, const StopSignals& signals,
                       bool zero_target_written) noexcept {  // RT
  if (!initialised_) {
    // Sequences seen at start are history (transient-local); the level still counts.
    last_stop_sequence_ = signals.stop_sequence;
    last_reset_sequence_ = signals.reset_sequence;
    initialised_ = true;
  }
  const bool was_clear = state_ == StopLatchState::kClear;
  const bool new_stop = signals.stop_sequence != last_stop_sequence_;
  last_stop_sequence_ = signals.stop_sequence;
  // A stop acts at once, with no debounce (DESIGN §4).
  if (signals.stop_asserted || new_stop) trigger(now);

  if (signals.stop_asserted) {
    was_asserted_ = true;
  } else if (was_asserted_) {
    was_asserted_ = false;
    clear_since_ = now;
  }

  if (signals.reset_sequence != last_reset_sequence_) {
    last_reset_sequence_ = signals.reset_sequence;
    if (state_ == StopLatchState::kLatched) {
      // A reset while the stop is still asserted is refused: it must be sent again once clear.
      if (signals.stop_asserted || new_stop) {
        ++rejected_resets_;
      } else {
        reset_requested_ = true;
      }
    }
  }

  const bool debounced =
      !signals.stop_asserted && now - clear_since_ >= s_to_ns(params_.release_debounce_s);
  if (state_ == StopLatchState::kLatched && reset_requested_ && debounced) {
    reset_requested_ = false;
    state_ = StopLatchState::kResetPending;
  } else if (state_ == StopLatchState::kResetPending && zero_target_written) {
    state_ = StopLatchState::kClear;
  }
  return was_clear && state_ != StopLatchState::kClear;
}

}  // namespace proxbase::control

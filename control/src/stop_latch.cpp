#include "proxbase/control/stop_latch.hpp"

#include <algorithm>

namespace proxbase::control {

const char* to_string(StopLatchState state) noexcept {
  switch (state) {
    case StopLatchState::kClear: return "clear";
    case StopLatchState::kLatched: return "latched";
    case StopLatchState::kResetPending: return "reset pending";
  }
  return "unknown";
}

const char* to_string(ResetRefusal refusal) noexcept {
  switch (refusal) {
    case ResetRefusal::kNone: return "none";
    case ResetRefusal::kStopNotReleased: return "stop not released for the debounce time";
    case ResetRefusal::kFaultPersists: return "a drive stayed in fault through the fault reset";
  }
  return "unknown";
}

void StopLatch::trigger(TimeNs now) noexcept {  // RT
  if (state_ == StopLatchState::kClear) latched_at_ = now;
  state_ = StopLatchState::kLatched;  // a stop during a pending reset cancels the reset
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
  // A stop acts at once, with no debounce (docs/design.md §4).
  if (signals.stop_asserted || new_stop) trigger(now);

  if (signals.stop_asserted) {
    was_asserted_ = true;
  } else if (was_asserted_) {
    was_asserted_ = false;
    clear_since_ = now;
  }
  const TimeNs released_at = std::max(clear_since_, signals.last_stop_at);
  const bool released = !signals.stop_asserted && !new_stop && !was_asserted_ &&
                        now - released_at >= s_to_ns(params_.release_debounce_s);

  // A pending reset completes on a later cycle than the one that accepted it: the zero target
  // must have gone out after the acceptance.
  if (state_ == StopLatchState::kResetPending && zero_target_written) {
    state_ = StopLatchState::kClear;
  }
  if (signals.reset_sequence != last_reset_sequence_) {
    last_reset_sequence_ = signals.reset_sequence;
    if (state_ == StopLatchState::kLatched) {
      if (released) {
        last_refusal_ = ResetRefusal::kNone;
        state_ = StopLatchState::kResetPending;
      } else {
        ++rejected_resets_;
        last_refusal_ = ResetRefusal::kStopNotReleased;
      }
    }
  }
  return was_clear && state_ != StopLatchState::kClear;
}

}  // namespace proxbase::control

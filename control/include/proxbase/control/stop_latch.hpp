// The category 1 stop latch (docs/design.md §4): a DDS Stop latches at once; only an explicit Reset,
// with the stop signal cleared (debounced) and a zero target already written, releases it.
//
// Release debounce: the stop source counts as released release_debounce_s after its level
// cleared and after its latest Stop sample (a momentary Stop message "releases" when it
// arrives). A Reset that arrives before that is REFUSED, not deferred (last_refusal() says
// why): the person must send it again once the stop has really been let go.
#pragma once

#include <cstdint>

#include "proxbase/control/types.hpp"

namespace proxbase::control {

struct StopLatchParams {
  double release_debounce_s = 0.1;  // s the stop signal must stay clear before a Reset counts
};

// What the comms side last delivered (latest values, taken from the mailboxes each cycle).
struct StopSignals {
  bool stop_asserted = false;      // a stop source currently asserts stop (level)
  std::uint32_t stop_sequence = 0; // increments on every Stop sample (edge, even if brief)
  std::uint32_t reset_sequence = 0;// increments on every Reset sample
  TimeNs last_stop_at = 0;         // own receive time of the latest Stop sample (0 = none)
};

// Why the latest Reset was not honoured (stable values: they go out in BaseState).
enum class ResetRefusal : std::uint8_t {
  kNone = 0,
  kStopNotReleased = 1,  // the stop is asserted, or released less than the debounce time ago
  kFaultPersists = 2,    // a drive stayed in Fault through the fault reset (set by the daemon)
};
const char* to_string(ResetRefusal refusal) noexcept;

enum class StopLatchState : std::uint8_t {
  kClear = 0,         // no stop: motion allowed
  kLatched = 1,       // stopped; waiting for the stop to clear and a Reset
  kResetPending = 2,  // Reset accepted; waiting for a zero target to have been written
};

const char* to_string(StopLatchState state) noexcept;

class StopLatch {
 public:
  explicit StopLatch(StopLatchParams params) noexcept : params_(params) {}

  // zero_target_written: the previous cycle wrote a zero target velocity to every drive. RT.
  // Returns true when this call latched a new stop (for the stop event / latency stamp).
  bool update(TimeNs now, const StopSignals& signals, bool zero_target_written) noexcept;

  // Latches from inside the process (e.g. the dead-man). RT.
  void trigger(TimeNs now) noexcept;

  StopLatchState state() const noexcept { return state_; }
  bool latched() const noexcept { return state_ != StopLatchState::kClear; }
  TimeNs latched_at() const noexcept { return latched_at_; }
  std::uint32_t rejected_resets() const noexcept { return rejected_resets_; }
  ResetRefusal last_refusal() const noexcept { return last_refusal_; }

 private:
  StopLatchParams params_;
  StopLatchState state_ = StopLatchState::kClear;
  bool initialised_ = false;
  std::uint32_t last_stop_sequence_ = 0;
  std::uint32_t last_reset_sequence_ = 0;
  TimeNs clear_since_ = 0;
  bool was_asserted_ = false;
  TimeNs latched_at_ = 0;
  std::uint32_t rejected_resets_ = 0;
  ResetRefusal last_refusal_ = ResetRefusal::kNone;
};

}  // namespace proxbase::control

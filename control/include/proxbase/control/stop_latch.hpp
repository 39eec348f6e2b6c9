// The category 1 stop latch (DESIGN §4): a DDS Stop latches at once; only an explicit Reset,
// with the stop signal cleared (debounced) and a zero target already written, releases it.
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
};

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

 private:
  StopLatchParams params_;
  StopLatchState state_ = StopLatchState::kClear;
  bool initialised_ = false;
  std::uint32_t last_stop_sequence_ = 0;
  std::uint32_t last_reset_sequence_ = 0;
  bool reset_requested_ = false;
  TimeNs clear_since_ = 0;
  bool was_asserted_ = false;
  TimeNs latched_at_ = 0;
  std::uint32_t rejected_resets_ = 0;
};

}  // namespace proxbase::control

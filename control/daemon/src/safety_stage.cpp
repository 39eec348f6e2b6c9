#include "proxbase/daemon/safety_stage.hpp"

namespace proxbase::daemon {

using control::TimeNs;

void SafetyStage::begin(const StopSample& stop) noexcept {  // RT
  handled_resets_ = stop.reset_sequence;
  latch_resets_ = handled_resets_;
}

control::StopSignals SafetyStage::signals(const StopSample& stop) const noexcept {  // RT
  control::StopSignals s;
  s.stop_sequence = stop.stop_sequence;
  s.reset_sequence = latch_resets_;
  s.last_stop_at = stop.stop_received;
  return s;
}

void SafetyStage::handle_reset(TimeNs now, const StopSample& stop,
                               control::WatchdogInputs& wd) noexcept {  // RT
  if (stop.reset_sequence != handled_resets_) {
    // Operator reset. A faulted drive first gets its fault-reset edge; the watchdogs, the EMCYs
    // and the stop latch are reset only once no drive reports a fault any more. Resetting them
    // at once would let the still-present fault re-trip and re-latch in the same cycle, and the
    // fault-reset edge (sent by the latch's reset step) would never go out.
    handled_resets_ = stop.reset_sequence;
    link_.begin_fault_reset();
    reset_pending_ = true;
    reset_deadline_ = now + control::s_to_ns(kFaultResetTimeoutS);
  }
  if (!reset_pending_) return;
  if (!link_.any_fault()) {
    reset_pending_ = false;
    watchdogs_.reset();
    link_.acknowledge_emergencies();
    // wd was filled before the acknowledgement: left stale, it would re-trip this very cycle.
    wd.drive_emergency.fill(false);
    latch_resets_ = handled_resets_;
  } else if (now > reset_deadline_) {
    reset_pending_ = false;  // the fault persists: the reset is refused, the stop stays latched
    reset_refusal_ = control::ResetRefusal::kFaultPersists;
  }
}

void SafetyStage::supervise(TimeNs now, const StopSample& stop, bool stop_publisher_seen,
                            std::uint32_t overruns, control::WatchdogInputs& wd,
                            control::ControllerInputs& in) noexcept {  // RT
  handle_reset(now, stop, wd);
  wd.consecutive_overruns = static_cast<int>(overruns);
  control::WatchdogStatus status = watchdogs_.update(now, wd);
  if (status.ok() && params_.dead_man && !stop_publisher_seen) {
    // Dead-man on, stop source never seen yet: "no data yet" means don't move (a halt, like no
    // pose yet), but it is not a loss, so nothing latches; a loss after it was seen does.
    status.reason = control::StopReason::kStopLivelinessLost;
    status.category = control::StopCategory::kCategory2;
  }
  const std::uint32_t refused_before = latch_.rejected_resets();
  const bool resetting = latch_resets_ != latch_seen_resets_;
  latch_seen_resets_ = latch_resets_;
  latch_.update(now, signals(stop), link_.zero_target_written());
  if (latch_.rejected_resets() != refused_before) {
    reset_refusal_ = latch_.last_refusal();
  } else if (resetting && latch_.state() != control::StopLatchState::kLatched) {
    reset_refusal_ = control::ResetRefusal::kNone;
  }
  if (!status.ok() && status.category == control::StopCategory::kCategory1) latch_.trigger(now);
  in.watchdog = status;
  in.latch = latch_.state();
}

void SafetyStage::gate(const control::ControllerInputs& in,
                       control::ControllerOutputs& out) noexcept {  // RT
  // The controller decides the stop's bookkeeping (mode, reason, event); the gate makes the
  // drive command itself independent of it.
  using control::DriveCommand;
  if (control::quick_stop_required(in)) {
    if (out.command != DriveCommand::kQuickStop) ++gated_cycles_;
    out.command = DriveCommand::kQuickStop;
    out.left_velocity = out.right_velocity = 0.0;
  } else if (in.latch == control::StopLatchState::kResetPending) {
    if (out.command == DriveCommand::kEnable) out.command = DriveCommand::kHold;
    out.left_velocity = out.right_velocity = 0.0;
  }
}

bool SafetyStage::fast_stop(TimeNs now, const StopSample& stop,
                            const control::ControllerOutputs& last,
                            control::ControllerOutputs& quick) noexcept {  // RT
  // Resets stay the periodic cycle's: latch_resets_ moves only there (fault reset first).
  latch_.update(now, signals(stop), link_.zero_target_written());
  if (!latch_.latched()) return false;
  quick = last;
  quick.command = control::DriveCommand::kQuickStop;
  quick.left_velocity = quick.right_velocity = 0.0;
  return true;
}

}  // namespace proxbase::daemon

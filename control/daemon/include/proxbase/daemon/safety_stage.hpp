// SafetyStage: the stop path's own unit in the loop body (RT throughout). It owns the watchdogs
// and the category 1 stop latch, and runs in two places of the cycle:
//   supervise()  before the controller (step 5): the operator Reset (fault reset of the drives
//                first, then watchdogs, EMCYs and latch), the watchdogs (+ the dead-man's "not
//                seen yet" halt), the latch; every category 1 trip latches it. The controller
//                reads the result (in.watchdog, in.latch) to plan and to report the stop.
//   gate()       after the controller (step 6a): the drive command no longer depends on the
//                controller. Whenever the latch is latched or a category 1 trip is active, the
//                quick stop goes to both drives this cycle whatever the controller decided; while
//                a Reset is pending only zero targets go out.
// and between cycles:
//   fast_stop()  a Stop sample the stop thread just delivered: the latch sees it at once, and
//                when it is latched the caller puts the quick stop on the bus now instead of at
//                the next period (same latch, same writer of the bus).
// shutdown_command() is the loop's shutdown mode: halt, then disable, after the gate (a latched
// stop stays a quick stop).
#pragma once

#include <cstdint>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/stop_latch.hpp"
#include "proxbase/control/watchdogs.hpp"
#include "proxbase/daemon/drive_link.hpp"
#include "proxbase/daemon/ports.hpp"

namespace proxbase::daemon {

class SafetyStage {
 public:
  // A Reset waits this long for faulted drives to leave Fault before it is refused.
  static constexpr double kFaultResetTimeoutS = 1.0;

  SafetyStage(const control::WatchdogParams& watchdog, const control::StopLatchParams& latch,
              DriveLink& link) noexcept
      : params_(watchdog), watchdogs_(watchdog), latch_(latch), link_(link) {}

  // The first cycle: resets delivered before start are history. // RT
  void begin(const StopSample& stop) noexcept;
  // Step 5. `stop` is the latest stop mailbox sample; wd the watchdog inputs filled by the
  // cycle so far; fills in.watchdog and in.latch. // RT
  void supervise(control::TimeNs now, const StopSample& stop, bool stop_publisher_seen,
                 std::uint32_t overruns, control::WatchdogInputs& wd,
                 control::ControllerInputs& in) noexcept;
  // Step 6a. // RT
  void gate(const control::ControllerInputs& in, control::ControllerOutputs& out) noexcept;
  // Between cycles: true when `stop` (new) leaves the latch latched: `quick` is then the quick
  // stop to put on the bus at once. // RT
  bool fast_stop(control::TimeNs now, const StopSample& stop, const control::ControllerOutputs& last,
                 control::ControllerOutputs& quick) noexcept;

  control::ResetRefusal reset_refusal() const noexcept { return reset_refusal_; }
  control::StopLatchState latch_state() const noexcept { return latch_.state(); }
  std::uint64_t gated_cycles() const noexcept { return gated_cycles_; }

 private:
  void handle_reset(control::TimeNs now, const StopSample& stop,
                    control::WatchdogInputs& wd) noexcept;
  control::StopSignals signals(const StopSample& stop) const noexcept;

  control::WatchdogParams params_;
  control::Watchdogs watchdogs_;
  control::StopLatch latch_;
  DriveLink& link_;
  control::ResetRefusal reset_refusal_ = control::ResetRefusal::kNone;
  std::uint64_t gated_cycles_ = 0;     // cycles in which the gate overrode the controller
  std::uint32_t handled_resets_ = 0;   // Reset samples seen
  std::uint32_t latch_resets_ = 0;     // Reset samples passed on to the latch (fault reset done)
  std::uint32_t latch_seen_resets_ = 0;  // latch_resets_ as of the previous supervise()
  bool reset_pending_ = false;
  control::TimeNs reset_deadline_ = 0;
};

}  // namespace proxbase::daemon

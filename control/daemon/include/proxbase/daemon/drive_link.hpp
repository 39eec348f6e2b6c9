// DriveLink: the RT adapter between the controller's per-cycle decision (DriveCommand + wheel
// targets) and the two CiA 402 drivers of firmware_if, and back (DriveFeedback, watchdog flags,
// wheel positions for odometry). Part of the daemon's loop body; RT throughout.
//
// Drive supervision (CiA 301 / 402), every cycle, per drive:
//  * NMT: the state in the drive's latest heartbeat must be Operational; in any other state its
//    PDOs are dead (it neither takes the RPDO nor sends TPDOs) and the RPDO quick stop cannot
//    reach it.
//  * Freshness: its latest TPDO1 (statusword + velocity) must be younger than
//    feedback_max_age_periods loop periods, by the master's own receive clock.
//  * Consistency: its reported velocity must stay within feedback_mismatch_mps of a model of
//    what it was commanded (the target ramped at the drive's own 0x6083/0x6084/0x6085, plus the
//    pipeline's lag) for no longer than feedback_mismatch_s.
//  Any of them is a category 1 fault with its own reason. While a quick stop is commanded and one
//  of them fails for a drive (so its RPDO may not be reaching it), write() also sends what may
//  still reach it, every kSafetyResendNs: an expedited SDO write of the quick-stop controlword
//  (served in Operational and Pre-operational), and, when its heartbeat says it is not
//  Operational, NMT Start for that node (so that, from Stopped, the quick-stop RPDO of the next
//  SYNC reaches it).
#pragma once

#include <span>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/firmware_if/can_bus.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"

namespace proxbase::daemon {

struct DriveSupervisionParams {
  double period_s = 0.005;                // s, loop (= SYNC) period
  double feedback_max_age_periods = 10.0; // SYNC periods
  double mismatch_mps = 0.05;             // m/s
  double mismatch_s = 0.2;                // s
};

class DriveLink {
 public:
  static constexpr control::TimeNs kSafetyResendNs = 20'000'000;  // SDO/NMT safety frames
  static constexpr double kMotorLagS = 0.03;  // s, velocity lag the consistency model allows for

  DriveLink(firmware_if::Cia402Drive& left, firmware_if::Cia402Drive& right,
            const DriveSupervisionParams& params = {}) noexcept
      : drives_{&left, &right}, params_(params) {}

  // Every received frame goes to both drivers (each ignores other nodes). Error frames and a
  // failed receive mark a CAN error for this cycle. // RT
  void handle_frames(std::span<const firmware_if::CanFrame> frames, int receive_result,
                     control::TimeNs now) noexcept;

  // Fills the controller's drive feedback and the drive/CAN watchdog flags. A drive whose
  // heartbeat is lost reports velocity 0 only once its own heartbeat consumer must have
  // quick-stopped it (presumed_stopped_ns): its last TPDO velocity is frozen, and without
  // this the base would never be judged at rest and the halt's StopEvent never published. // RT
  void feedback(control::TimeNs now, const firmware_if::BusStatus& bus,
                control::ControllerInputs& in, control::WatchdogInputs& wd) noexcept;

  // Feedback of drive i younger than the freshness bound (false before the first TPDO1), as
  // judged by the latest feedback(). // RT
  bool feedback_fresh(int i) const noexcept { return fresh_[i]; }
  // Oldest feedback age of the two drives beyond one period, s (0 when both are current). // RT
  double feedback_lateness_s(control::TimeNs now) const noexcept;

  // Time after a drive's last feedback by which it has stopped on its own: its master
  // heartbeat consumer timeout plus a quick-stop ramp from the last reported velocity. // RT
  static control::TimeNs presumed_stopped_ns(const firmware_if::Cia402Drive& d) noexcept;

  double left_position() const noexcept { return drives_[0]->position_m(); }   // m at the rim
  double right_position() const noexcept { return drives_[1]->position_m(); }  // m

  // Turns the decision into driver requests (docs/design.md §4 mapping). // RT
  void apply(const control::ControllerOutputs& out) noexcept;

  // Operator reset: EMCYs seen so far no longer trip the watchdog. // RT
  void acknowledge_emergencies() noexcept {
    for (int i = 0; i < 2; ++i) emcy_acknowledged_[i] = emergencies_[i];
  }

  // Operator reset, first step: every faulted drive gets its fault-reset sequence (zero target,
  // then the controlword 0x80 edge). True if any drive was faulted. // RT
  bool begin_fault_reset() noexcept;
  bool any_fault() const noexcept;  // RT

  // RPDO1 of both drives onto the bus, and the safety frames of a quick stop to drives that
  // are not Operational; false if a frame could not be queued. // RT
  bool write(firmware_if::CanBus& bus, control::TimeNs now) noexcept;
  std::uint64_t safety_frames_sent() const noexcept { return safety_frames_; }

  // The last RPDOs carried a zero target on both drives (StopLatch re-enable rule). // RT
  bool zero_target_written() const noexcept { return zero_written_; }

 private:
  void supervise(int i, control::TimeNs now) noexcept;  // consistency model of drive i
  bool fresh_now(int i, control::TimeNs now) const noexcept;

  firmware_if::Cia402Drive* drives_[2];
  DriveSupervisionParams params_;
  double expected_[2] = {0.0, 0.0};              // m/s, modelled velocity of each drive
  control::TimeNs mismatch_since_[2] = {0, 0};   // 0 = consistent
  control::TimeNs last_supervised_ = 0;
  control::TimeNs first_write_ns_ = 0;           // the loop's first RPDOs + SYNC
  control::TimeNs safety_sent_[2] = {0, 0};
  bool pdo_doubtful_[2] = {false, false};       // a supervision check of this drive fails
  bool fresh_[2] = {false, false};              // fresh_now() as of the latest feedback()
  std::uint64_t safety_frames_ = 0;
  bool can_error_ = false;
  bool zero_written_ = true;
  std::uint32_t emergencies_[2] = {0, 0};        // EMCYs with a non-zero error code
  std::uint32_t emcy_acknowledged_[2] = {0, 0};
  bool fault_reset_requested_[2] = {false, false};  // until the drive leaves Fault
};

}  // namespace proxbase::daemon

// DriveLink: the RT adapter between the controller's per-cycle decision (DriveCommand + wheel
// targets) and the two CiA 402 drivers of firmware_if, and back (DriveFeedback, watchdog flags,
// wheel positions for odometry). Part of the daemon's loop body; RT throughout.
#pragma once

#include <span>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/firmware_if/can_bus.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"

namespace proxbase::daemon {

class DriveLink {
 public:
  DriveLink(firmware_if::Cia402Drive& left, firmware_if::Cia402Drive& right) noexcept
      : drives_{&left, &right} {}

  // Every received frame goes to both drivers (each ignores other nodes). Error frames and a
  // failed receive mark a CAN error for this cycle. // RT
  void handle_frames(std::span<const firmware_if::CanFrame> frames, int receive_result,
                     control::TimeNs now) noexcept;

  // Fills the controller's drive feedback and the drive/CAN watchdog flags. A drive whose
  // heartbeat is lost reports velocity 0 only once its own heartbeat consumer must have
  // quick-stopped it (presumed_stopped_ns): its last TPDO velocity is frozen, and without
  // this the base would never be judged at rest and the halt's StopEvent never published. // RT
  void feedback(control::TimeNs now, const firmware_if::BusStatus& bus,
                control::ControllerInputs& in, control::WatchdogInputs& wd) const noexcept;

  // Time after a drive's last feedback by which it has stopped on its own: its master
  // heartbeat consumer timeout plus a quick-stop ramp from the last reported velocity. // RT
  static control::TimeNs presumed_stopped_ns(const firmware_if::Cia402Drive& d) noexcept;

  double left_position() const noexcept { return drives_[0]->position_m(); }   // m at the rim
  double right_position() const noexcept { return drives_[1]->position_m(); }  // m

  // Turns the decision into driver requests (DESIGN §4 mapping). // RT
  void apply(const control::ControllerOutputs& out) noexcept;

  // Operator reset: EMCYs seen so far no longer trip the watchdog. // RT
  void acknowledge_emergencies() noexcept {
    for (int i = 0; i < 2; ++i) emcy_acknowledged_[i] = emergencies_[i];
  }

  // Operator reset, first step: every faulted drive gets its fault-reset sequence (zero target,
  // then the controlword 0x80 edge). True if any drive was faulted. // RT
  bool begin_fault_reset() noexcept;
  bool any_fault() const noexcept;  // RT

  // RPDO1 of both drives onto the bus; false if a frame could not be queued. // RT
  bool write(firmware_if::CanBus& bus) noexcept;

  // The last RPDOs carried a zero target on both drives (StopLatch re-enable rule). // RT
  bool zero_target_written() const noexcept { return zero_written_; }

 private:
  firmware_if::Cia402Drive* drives_[2];
  bool can_error_ = false;
  bool zero_written_ = true;
  std::uint32_t emergencies_[2] = {0, 0};        // EMCYs with a non-zero error code
  std::uint32_t emcy_acknowledged_[2] = {0, 0};
  bool fault_reset_requested_[2] = {false, false};  // until the drive leaves Fault
};

}  // namespace proxbase::daemon

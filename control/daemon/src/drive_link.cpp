#include "proxbase/daemon/drive_link.hpp"

#include <chrono>
#include <cmath>

namespace proxbase::daemon {

using control::DriveCommand;

void DriveLink::handle_frames(std::span<const firmware_if::CanFrame> frames, int receive_result,
                              control::TimeNs now) noexcept {  // RT
  can_error_ = receive_result < 0;
  for (const auto& f : frames) {
    if (f.is_error_frame) {
      can_error_ = true;
      continue;
    }
    for (int i = 0; i < 2; ++i) {
      auto& d = *drives_[i];
      const std::uint32_t before = d.emcy_count();
      d.handle_frame(f, now);
      // EMCY 0x0000 ("error reset / no error", sent when a fault clears) is not an emergency:
      // counting it would re-trip the watchdog right after every successful fault reset.
      if (d.emcy_count() != before && d.last_emcy_code() != 0) ++emergencies_[i];
    }
    for (int i = 0; i < 2; ++i) {
      if (!drives_[i]->has_fault()) fault_reset_requested_[i] = false;
    }
  }
}

bool DriveLink::begin_fault_reset() noexcept {  // RT
  bool any = false;
  for (int i = 0; i < 2; ++i) {
    if (!drives_[i]->has_fault()) continue;
    drives_[i]->request_fault_reset();  // zero target, then the 0x80 edge
    fault_reset_requested_[i] = true;
    any = true;
  }
  return any;
}

bool DriveLink::any_fault() const noexcept {  // RT
  return drives_[0]->has_fault() || drives_[1]->has_fault();
}

control::TimeNs DriveLink::presumed_stopped_ns(const firmware_if::Cia402Drive& d) noexcept {  // RT
  const auto& c = d.config();
  const double ramp_s = c.quick_stop_deceleration_mps2 > 0.0
                            ? std::abs(d.velocity_mps()) / c.quick_stop_deceleration_mps2
                            : 0.0;
  const auto timeout_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(c.master_heartbeat_timeout).count();
  return timeout_ns + static_cast<control::TimeNs>((ramp_s + 0.1) * 1e9);  // +0.1 s motor lag
}

void DriveLink::feedback(control::TimeNs now, const firmware_if::BusStatus& bus,
                         control::ControllerInputs& in,
                         control::WatchdogInputs& wd) const noexcept {  // RT
  for (int i = 0; i < 2; ++i) {
    const auto& d = *drives_[i];
    in.drives[i].operation_enabled = d.state() == firmware_if::Cia402State::kOperationEnabled;
    in.drives[i].fault = d.has_fault();
    in.drives[i].quick_stop_active = d.state() == firmware_if::Cia402State::kQuickStopActive;
    const bool lost = d.heartbeat_lost(now);
    const bool presumed_stopped = lost && d.feedback_age_ns(now) > presumed_stopped_ns(d);
    in.drives[i].velocity = presumed_stopped ? 0.0 : d.velocity_mps();
    wd.drive_heartbeat_ok[i] = !lost;
    wd.drive_fault[i] = d.has_fault();
    wd.drive_emergency[i] = emergencies_[i] != emcy_acknowledged_[i];
  }
  wd.can_error = can_error_;
  wd.can_bus_off = bus.state == firmware_if::BusState::kBusOff ||
                   bus.state == firmware_if::BusState::kDown;
}

void DriveLink::apply(const control::ControllerOutputs& out) noexcept {  // RT
  const double targets[2] = {out.left_velocity, out.right_velocity};
  for (int i = 0; i < 2; ++i) {
    auto& d = *drives_[i];
    switch (out.command) {
      case DriveCommand::kEnable:
      case DriveCommand::kHold:
      case DriveCommand::kHalt:
        if (!d.enable_requested() && !d.has_fault()) d.request_enable();  // zeroes the target
        d.request_halt(out.command == DriveCommand::kHalt);
        d.set_target_velocity(out.command == DriveCommand::kEnable ? targets[i] : 0.0);
        break;
      case DriveCommand::kQuickStop:
        if (!d.quick_stop_latched()) d.request_quick_stop();
        d.set_target_velocity(0.0);
        break;
      case DriveCommand::kDisable:
        // Reset accepted: a faulted drive gets its fault-reset edge (zero target first).
        // Requested once per fault: re-requesting every cycle would restart the sequence at its
        // zero cycle and the 0x80 edge would never go out.
        if (d.has_fault()) {
          if (!fault_reset_requested_[i]) d.request_fault_reset();
          fault_reset_requested_[i] = true;
        } else if (d.enable_requested() || d.quick_stop_latched()) {
          d.request_disable();
        }
        d.set_target_velocity(0.0);
        break;
    }
  }
}

bool DriveLink::write(firmware_if::CanBus& bus) noexcept {  // RT
  bool ok = true;
  zero_written_ = true;
  for (auto* d : drives_) {
    firmware_if::CanFrame frame{};
    d->make_rpdo(frame);
    ok = bus.send(frame) && ok;
    zero_written_ = zero_written_ && d->commanded_velocity_mps() == 0.0;
  }
  zero_written_ = zero_written_ && ok;
  return ok;
}

}  // namespace proxbase::daemon

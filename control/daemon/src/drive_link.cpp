#include "proxbase/daemon/drive_link.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "proxbase/firmware_if/cia402.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::daemon {

using control::DriveCommand;

void DriveLink::handle_frames(std::span<const firmware_if::CanFrame> frames, int receive_result,
                              control::TimeNs now) noexcept {  // RT
  // Accumulates over the cycle's receive rounds; feedback() hands it on and clears it.
  if (receive_result < 0) can_error_ = true;
  for (const auto& f : frames) {
    if (f.is_error_frame) {
      can_error_ = true;
      continue;
    }
    for (int i = 0; i < 2; ++i) {
      auto& d = *drives_[i];
      const std::uint32_t before = d.emcy_count();
      const std::uint32_t malformed_before = d.malformed_frames();
      d.handle_frame(f, now);
      // A frame on a drive's COB-ID that no CiA 402 drive sends (wrong length): another node
      // is transmitting on its identifiers - the bus can no longer be trusted.
      if (d.malformed_frames() != malformed_before) can_error_ = true;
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

bool DriveLink::fresh_now(int i, control::TimeNs now) const noexcept {  // RT
  // Until the loop's own first SYNC, the feedback of the start-up sequence stands: the age
  // counts from whichever is later, so the gap between enabling and the first cycle is no fault.
  const double max_age_s = params_.feedback_max_age_periods * params_.period_s;
  if (!drives_[i]->has_feedback()) return false;
  const control::TimeNs age = drives_[i]->feedback_age_ns(now);
  const control::TimeNs since_start = first_write_ns_ == 0 ? 0 : now - first_write_ns_;
  return control::ns_to_s(std::min(age, since_start)) <= max_age_s;
}

double DriveLink::feedback_lateness_s(control::TimeNs now) const noexcept {  // RT
  double worst = 0.0;
  for (const auto* d : drives_) {
    if (!d->has_feedback()) continue;
    worst = std::max(worst, control::ns_to_s(d->feedback_age_ns(now)) - params_.period_s);
  }
  return std::clamp(worst, 0.0, 1.0);
}

void DriveLink::supervise(int i, control::TimeNs now) noexcept {  // RT
  using firmware_if::Cia402State;
  const auto& d = *drives_[i];
  const auto& c = d.config();
  const double measured = d.velocity_mps();
  const bool driving = d.state() == Cia402State::kOperationEnabled ||
                       d.state() == Cia402State::kQuickStopActive;
  if (!driving || !d.has_feedback() || last_supervised_ == 0) {
    // No drive function (or nothing seen yet): nothing to contradict; the model restarts from
    // what the drive reports.
    expected_[i] = measured;
    mismatch_since_[i] = 0;
    return;
  }
  const double dt = std::clamp(control::ns_to_s(now - last_supervised_), 0.0, 0.1);
  const bool quick = d.quick_stop_latched() || d.state() == Cia402State::kQuickStopActive;
  const double target = quick || d.halt_requested() ? 0.0 : d.commanded_velocity_mps();
  const bool growing = std::abs(target) > std::abs(expected_[i]) && target * expected_[i] >= 0.0;
  const double rate = quick     ? c.quick_stop_deceleration_mps2
                      : growing ? c.profile_acceleration_mps2
                                : c.profile_deceleration_mps2;
  expected_[i] = std::clamp(target, expected_[i] - rate * dt, expected_[i] + rate * dt);
  // What the pipeline explains: a command acts one SYNC later, the motor lags, the feedback is
  // as old as its age; the drive may ramp at the fastest of its rates meanwhile.
  const double fastest = std::max({c.profile_acceleration_mps2, c.profile_deceleration_mps2,
                                   c.quick_stop_deceleration_mps2});
  const double delay_s = kMotorLagS + 2.0 * params_.period_s +
                         control::ns_to_s(std::min<std::int64_t>(d.feedback_age_ns(now), 1'000'000'000));
  const double allowed = params_.mismatch_mps + fastest * delay_s;
  if (std::abs(measured - expected_[i]) <= allowed) {
    mismatch_since_[i] = 0;
  } else if (mismatch_since_[i] == 0) {
    mismatch_since_[i] = now;
  }
}

void DriveLink::feedback(control::TimeNs now, const firmware_if::BusStatus& bus,
                         control::ControllerInputs& in,
                         control::WatchdogInputs& wd) noexcept {  // RT
  for (int i = 0; i < 2; ++i) {
    const auto& d = *drives_[i];
    supervise(i, now);
    in.drives[i].operation_enabled = d.state() == firmware_if::Cia402State::kOperationEnabled;
    in.drives[i].fault = d.has_fault();
    in.drives[i].quick_stop_active = d.state() == firmware_if::Cia402State::kQuickStopActive;
    const bool lost = d.heartbeat_lost(now);
    const bool presumed_stopped = lost && d.feedback_age_ns(now) > presumed_stopped_ns(d);
    in.drives[i].velocity = presumed_stopped ? 0.0 : d.velocity_mps();
    // A drive that lost its heartbeat has, by now, been stopped by its own heartbeat consumer
    // (0x6007 configured at start); any other silence leaves its motion unknown.
    fresh_[i] = fresh_now(i, now);
    in.drives[i].fresh = fresh_[i] || presumed_stopped;
    wd.drive_heartbeat_ok[i] = !lost;
    // "No heartbeat yet" is the heartbeat watchdog's; a heartbeat that says anything but
    // Operational is this one's.
    wd.drive_nmt_operational[i] =
        !d.heartbeat_seen() || d.nmt_state() == firmware_if::NmtState::kOperational;
    wd.drive_feedback_fresh[i] = in.drives[i].fresh;
    wd.drive_feedback_consistent[i] =
        mismatch_since_[i] == 0 ||
        control::ns_to_s(now - mismatch_since_[i]) <= params_.mismatch_s;
    wd.drive_fault[i] = d.has_fault();
    wd.drive_emergency[i] = emergencies_[i] != emcy_acknowledged_[i];
    // The RPDO may not be reaching it: its quick stop also goes by SDO (see write()).
    pdo_doubtful_[i] = !wd.drive_nmt_operational[i] || !wd.drive_feedback_fresh[i] ||
                       !wd.drive_feedback_consistent[i];
  }
  last_supervised_ = now;
  wd.can_error = can_error_;
  can_error_ = false;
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
        d.request_halt(false);  // the plain quick-stop controlword (0x0002), no leftover Halt bit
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

bool DriveLink::write(firmware_if::CanBus& bus, control::TimeNs now) noexcept {  // RT
  namespace fw = firmware_if;
  bool ok = true;
  zero_written_ = true;
  if (first_write_ns_ == 0) first_write_ns_ = now;
  for (int i = 0; i < 2; ++i) {
    auto* d = drives_[i];
    fw::CanFrame frame{};
    d->make_rpdo(frame);
    ok = bus.send(frame) && ok;
    zero_written_ = zero_written_ && d->commanded_velocity_mps() == 0.0;
    if (d->quick_stop_latched() && pdo_doubtful_[i] && now - safety_sent_[i] >= kSafetyResendNs) {
      safety_sent_[i] = now;
      const std::uint8_t node = d->config().node_id;
      ok = bus.send(fw::encode_sdo_download_request(node, fw::od::kControlword, 0,
                                                    fw::SdoValue::u16(fw::controlword::kCmdQuickStop))) &&
           ok;
      ++safety_frames_;
      const bool pdo_dead = d->heartbeat_seen() && d->nmt_state() != fw::NmtState::kOperational;
      if (pdo_dead) {
        ok = bus.send(fw::encode_nmt({fw::NmtCommand::kStart, node})) && ok;
        ++safety_frames_;
      }
    }
  }
  zero_written_ = zero_written_ && ok;
  return ok;
}

}  // namespace proxbase::daemon

#include "proxbase/control/approach_controller.hpp"

#include <algorithm>
#include <cmath>

namespace proxbase::control {
namespace {

double slew(double current, double target, double up, double down, double dt) noexcept {
  // `up` bounds growth of |value|, `down` its shrinking, so accel and decel differ by sign.
  const bool growing = std::abs(target) > std::abs(current) && target * current >= 0.0;
  const double step = (growing ? up : down) * dt;
  return std::clamp(target, current - step, current + step);
}

}  // namespace

void ApproachController::fill_geometry(const ControllerInputs& in,
                                       ControllerOutputs& out) noexcept {
  if (!in.person.valid) {
    distance_ = 0.0;
    bearing_error_ = 0.0;
  } else {
    const double dx = in.person.pose.x - in.base_pose.x;
    const double dy = in.person.pose.y - in.base_pose.y;
    distance_ = std::hypot(dx, dy);
    bearing_error_ = wrap_angle(std::atan2(dy, dx) - in.base_pose.yaw);
  }
  out.distance_to_person = distance_;
  out.bearing_error = bearing_error_;
  const bool at_comfort = !approach_active_ || halt_at_comfort_;
  // The target distance never undercuts the floor, whatever the model or the command says.
  const double wanted = !at_comfort         ? min_distance_
                        : in.comfort.valid  ? in.comfort.distance + params_.stop_margin
                                            : 0.0;
  target_is_floor_ = wanted < params_.min_person_distance;
  const double target = std::max(wanted, params_.min_person_distance);
  out.distance_error = !in.person.valid || (at_comfort && !in.comfort.valid) ? 0.0
                                                                              : distance_ - target;
  slow_now_ = approach_active_ && !halt_at_comfort_ && slow_zone_ > 0.0 && slow_speed_ > 0.0 &&
              in.person.valid && in.comfort.valid && distance_ <= in.comfort.distance + slow_zone_;
}

double ApproachController::floor_speed_cap(double lead_s) const noexcept {
  // Largest v with v * lead_s + v^2 / (2 a) <= distance - floor: a quick stop decided now, acting
  // after the pipeline and the measured lateness, ends before the floor.
  const double a = params_.quick_stop_decel;
  const double room = std::max(0.0, distance_ - params_.min_person_distance);
  const double at = a * lead_s;
  return -at + std::sqrt(at * at + 2.0 * a * room);
}

ApproachController::Halt ApproachController::pending_halt(
    const ControllerInputs& in) const noexcept {
  // A category 1 watchdog trip also latches the stop (the daemon triggers the latch): report
  // the watchdog's reason, not "stop signal".
  if (!in.watchdog.ok() && in.watchdog.category == StopCategory::kCategory1) {
    return {in.watchdog.reason, in.watchdog.category};
  }
  if (in.latch != StopLatchState::kClear) {
    return {StopReason::kStopSignal, StopCategory::kCategory1};
  }
  if (!in.watchdog.ok()) return {in.watchdog.reason, in.watchdog.category};
  return {};
}

bool ApproachController::drives_enabled(const ControllerInputs& in) const noexcept {
  return std::all_of(in.drives.begin(), in.drives.end(),
                     [](const DriveFeedback& d) { return d.operation_enabled && !d.fault; });
}

bool ApproachController::at_rest(const ControllerInputs& in) const noexcept {
  // At rest only when fresh feedback says so: a frozen TPDO proves nothing.
  return std::all_of(in.drives.begin(), in.drives.end(), [this](const DriveFeedback& d) {
    return d.fresh && std::abs(d.velocity) < params_.standstill_speed;
  });
}

double ApproachController::measured_speed(const ControllerInputs& in) const noexcept {
  return 0.5 * (in.drives[0].velocity + in.drives[1].velocity);
}

void ApproachController::write_wheels(double v, double w, ControllerOutputs& out) const noexcept {
  double left = v - 0.5 * w * params_.track_width;
  double right = v + 0.5 * w * params_.track_width;
  const double peak = std::max(std::abs(left), std::abs(right));
  if (peak > params_.max_wheel_speed) {
    const double scale = params_.max_wheel_speed / peak;  // keeps the curvature
    left *= scale;
    right *= scale;
  }
  out.left_velocity = left;
  out.right_velocity = right;
}

void ApproachController::begin_stop(TimeNs now, const ControllerInputs& in, Halt halt) noexcept {
  approach_active_ = false;
  turning_ = false;
  last_halt_ = halt;
  stopping_ = true;
  event_ = StopEvent{};
  event_.approach_sequence = consumed_approach_;
  event_.reason = halt.reason;
  event_.category = halt.category;
  event_.triggered_at = now;
  event_.distance_at_trigger = distance_;
  event_.comfort_distance = in.comfort.valid ? in.comfort.distance : 0.0;
}

void ApproachController::run_stopping(TimeNs now, const ControllerInputs& in,
                                      ControllerOutputs& out) noexcept {
  if (!stopping_ || !at_rest(in)) return;
  stopping_ = false;
  event_.sequence = ++event_sequence_;
  event_.at_rest_at = now;
  event_.stop_distance = distance_;
  event_.base_pose = in.base_pose;
  event_.person_pose = in.person.pose;
  event_.bearing = std::atan2(in.base_pose.y - in.person.pose.y,
                              in.base_pose.x - in.person.pose.x);
  out.stop_event_ready = true;
  out.stop_event = event_;
}

void ApproachController::run_approach(double period_s, double ahead,
                                      ControllerOutputs& out) noexcept {
  const double abs_bearing = std::abs(bearing_error_);
  if (!turning_ && abs_bearing > params_.turn_in_place_enter_rad) turning_ = true;
  if (turning_ && abs_bearing < params_.turn_in_place_exit_rad) turning_ = false;

  const double allowed = std::sqrt(2.0 * params_.decel * std::max(0.0, ahead));
  out.allowed_speed = allowed;

  double v_des = 0.0;
  if (!turning_) {
    const double limit = slow_now_ ? slow_speed_ : speed_limit_;
    v_des = std::min({limit, allowed, speed_cap_}) * std::max(0.0, std::cos(bearing_error_));
    if (v_des < params_.creep_speed && ahead > params_.arrive_tolerance) {
      v_des = std::min(params_.creep_speed, speed_limit_);
    }
  }
  const double w_des = std::clamp(params_.heading_gain * bearing_error_,
                                  -params_.max_angular_speed, params_.max_angular_speed);
  v_cmd_ = slew(v_cmd_, v_des, params_.accel, params_.max_decel, period_s);
  w_cmd_ = slew(w_cmd_, w_des, params_.angular_accel, params_.angular_accel, period_s);
  write_wheels(v_cmd_, w_cmd_, out);
  out.command = DriveCommand::kEnable;
  mode_ = turning_ ? ControllerMode::kTurning : ControllerMode::kApproaching;
}

void ApproachController::update(TimeNs now, double period_s, const ControllerInputs& in,
                                ControllerOutputs& out) noexcept {  // RT
  out.stop_event_ready = false;
  out.allowed_speed = 0.0;
  fill_geometry(in, out);
  Halt halt = pending_halt(in);

  if (in.approach.sequence != consumed_approach_) {
    // Every command is consumed once: commands that arrive during a stop are discarded, so the
    // base never moves off a stale request after a reset.
    consumed_approach_ = in.approach.sequence;
    if (in.approach.active && halt.reason == StopReason::kNone) {
      approach_active_ = true;
      stopping_ = false;
      turning_ = false;
      speed_limit_ = std::clamp(in.approach.speed_limit, 0.0, params_.max_speed);
      halt_at_comfort_ = in.approach.halt_at_comfort;
      min_distance_ = std::max(0.0, in.approach.min_distance);
      slow_zone_ = std::max(0.0, in.approach.slow_zone);
      slow_speed_ = std::clamp(in.approach.slow_speed, 0.0, speed_limit_);
      last_halt_ = {};
      fill_geometry(in, out);  // the error now refers to this approach's target
    } else if (!in.approach.active && approach_active_) {
      halt = {StopReason::kApproachCancelled, StopCategory::kCategory2};
    }
  }

  const double lead_s = params_.lag_compensation_s + params_.lookahead_periods * period_s +
                       std::max(0.0, in.reaction_lateness_s);
  const double ahead = out.distance_error - std::max(0.0, measured_speed(in)) * lead_s;
  speed_cap_ = floor_speed_cap(lead_s);
  if (approach_active_ && halt.reason == StopReason::kNone) {
    if (!in.person.valid || (halt_at_comfort_ && !in.comfort.valid)) {
      halt = {StopReason::kNoComfortPrediction, StopCategory::kCategory2};
    } else if (drives_enabled(in) && ahead <= params_.arrive_tolerance) {
      // Also a person already inside the target distance: the base never backs away.
      halt = {target_is_floor_   ? StopReason::kSafetyFloorReached
              : halt_at_comfort_ ? StopReason::kComfortDistanceReached
                                 : StopReason::kMinDistanceReached,
              StopCategory::kCategory2};
    }
  }
  if (approach_active_ && halt.reason != StopReason::kNone) begin_stop(now, in, halt);
  if (stopping_ && halt.category == StopCategory::kCategory1) {
    event_.category = StopCategory::kCategory1;  // a halt in progress escalates
  }

  if (approach_active_) {
    if (drives_enabled(in)) {
      run_approach(period_s, ahead, out);
    } else {
      v_cmd_ = w_cmd_ = 0.0;
      write_wheels(0.0, 0.0, out);
      out.command = DriveCommand::kEnable;
      mode_ = ControllerMode::kEnabling;
    }
  }
  if (!approach_active_) run_idle(in, out);
  run_stopping(now, in, out);

  const Halt shown = halt.reason != StopReason::kNone ? halt : last_halt_;
  out.stop_reason = shown.reason;
  out.stop_category = shown.category;
  out.mode = mode_;
}

void ApproachController::run_idle(const ControllerInputs& in, ControllerOutputs& out) noexcept {
  v_cmd_ = w_cmd_ = 0.0;
  write_wheels(0.0, 0.0, out);
  if (quick_stop_required(in)) {
    out.command = DriveCommand::kQuickStop;
    mode_ = ControllerMode::kQuickStopping;
  } else if (in.latch == StopLatchState::kResetPending) {
    out.command = DriveCommand::kDisable;  // the zero target goes out before re-enabling
    mode_ = ControllerMode::kQuickStopping;
  } else if (stopping_ || !in.watchdog.ok() || last_halt_.category == StopCategory::kCategory2) {
    out.command = DriveCommand::kHalt;
    mode_ = stopping_ ? ControllerMode::kHalting : ControllerMode::kHalted;
  } else if (last_halt_.category == StopCategory::kCategory1 || !drives_enabled(in)) {
    // After a released cat 1 stop the drives are in Switch On Disabled: enable, zero target.
    out.command = DriveCommand::kEnable;
    mode_ = drives_enabled(in) ? ControllerMode::kIdle : ControllerMode::kEnabling;
    if (drives_enabled(in)) last_halt_ = {};
  } else {
    out.command = DriveCommand::kHold;
    mode_ = ControllerMode::kIdle;
  }
}

}  // namespace proxbase::control

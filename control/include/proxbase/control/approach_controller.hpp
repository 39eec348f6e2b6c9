// ApproachController: drives the base toward a person and halts it AT the predicted comfort
// distance (category 2), or stops it at once on a latched stop / watchdog trip (category 1).
//
// Design (why the halt error stays below 2 cm with real drive ramps and motor lag):
//  * Distances are centre to centre (base origin to person), the same `hr_dist` the predictor
//    uses, so the comfort distance needs no conversion.
//  * Deceleration is PLANNED on the remaining error e = d - d_comfort - margin: the allowed speed
//    is v_allowed = sqrt(2 * decel * max(0, e_ahead)), where e_ahead subtracts what the base will
//    still travel before a new command bites: the measured speed times (lag_compensation_s +
//    lookahead_periods * period). The RPDO written now acts at the next SYNC and odometry is one
//    TPDO old, so one period of lookahead covers the pipeline; lag_compensation_s covers the
//    drive's first-order velocity lag (the extra travel of a first-order lag with time constant
//    tau, started at speed v, is exactly tau * v).
//  * The profile is replanned every cycle from the measured distance, so a comfort distance that
//    changes with the geometry is followed, and errors of the lag model are corrected in closed
//    loop. Planning uses `decel`; the slew limiter allows up to `max_decel` (written to the drives
//    as 0x6084), so replanning has headroom and the drives' own ramp never binds first.
//  * Final creep: below creep_speed the profile would crawl; while e_ahead > arrive_tolerance
//    the base keeps creep_speed (its residual travel is ~ creep * (lag + period), < 1 mm), and
//    once e_ahead <= arrive_tolerance the controller writes a zero target with the Halt bit
//    (category 2: drives stay enabled) and waits for standstill, then emits the StopEvent.
//  * Heading: a proportional controller on the bearing error to the person; above
//    turn_in_place_enter_rad the base turns in place (no translation) until the error is below
//    turn_in_place_exit_rad (hysteresis). While translating, speed is scaled by cos(bearing error).
//  * The base never backs away: a person already inside the comfort distance halts it at once.
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/control/stop_latch.hpp"
#include "proxbase/control/types.hpp"
#include "proxbase/control/watchdogs.hpp"

namespace proxbase::control {

struct ApproachControllerParams {
  double track_width = 0.30;              // m
  double max_speed = 0.33;                // m/s, linear speed limit (an approach may ask less)
  double max_wheel_speed = 0.5;           // m/s, per-wheel limit (turning adds to it)
  double accel = 0.5;                     // m/s^2, speed-up limit
  double decel = 0.5;                     // m/s^2, planned deceleration
  double max_decel = 0.8;                 // m/s^2, slew-limiter bound (drives' 0x6084)
  double max_angular_speed = 1.2;         // rad/s
  double angular_accel = 3.0;             // rad/s^2
  double heading_gain = 2.5;              // 1/s, angular speed per rad of bearing error
  double turn_in_place_enter_rad = 0.35;  // rad
  double turn_in_place_exit_rad = 0.08;   // rad
  double stop_margin = 0.0;               // m, halt this much beyond the comfort distance
  double lag_compensation_s = 0.03;       // s, drive velocity lag time constant
  double lookahead_periods = 1.0;         // periods of command pipeline delay
  double arrive_tolerance = 0.002;        // m, e_ahead below this => halt
  double creep_speed = 0.02;              // m/s, minimum speed while still short of the target
  double standstill_speed = 0.002;        // m/s, |wheel speed| below this on all wheels = at rest
  // The hard envelope (safety.*): no comfort distance, min_distance or margin brings the target
  // closer than min_person_distance, and the speed is capped so that a quick stop on
  // quick_stop_decel, begun after the measured reaction time, ends before it.
  double min_person_distance = 0.35;      // m, centre to centre
  double quick_stop_decel = 1.5;          // m/s^2
};

struct PersonInput {
  bool valid = false;    // a pose has been received
  Pose2d pose{};         // m / rad, world frame
  TimeNs received = 0;   // own monotonic receive time
};

struct ComfortInput {
  bool valid = false;     // the predictor produced a distance for the current geometry
  double distance = 0.0;  // m, centre to centre
};

struct ApproachRequest {
  std::uint32_t sequence = 0;  // increments per ApproachCommand; 0 = none yet
  bool active = false;         // false withdraws the current approach (cat 2 halt)
  double speed_limit = 0.33;   // m/s, clamped to max_speed
  // false: the person stops the base (preference trial); it then drives on past the comfort
  // distance and halts by itself only at min_distance (cat 2, kMinDistanceReached).
  bool halt_at_comfort = true;
  double min_distance = 0.25;  // m, centre to centre
  // Preference trials (halt_at_comfort false): within slow_zone of the comfort distance, at
  // most slow_speed (0 = none); never faster than speed_limit.
  double slow_zone = 0.0;   // m
  double slow_speed = 0.0;  // m/s
};

struct ControllerInputs {
  Pose2d base_pose{};                          // odometry, world frame
  PersonInput person{};
  ComfortInput comfort{};                      // refreshed every cycle by the caller
  ApproachRequest approach{};
  // Measured lateness of the loop (recent worst wake-up latency) and of the drives' feedback
  // beyond one period: both add to the time before a command bites. s, >= 0.
  double reaction_lateness_s = 0.0;
  StopLatchState latch = StopLatchState::kClear;
  WatchdogStatus watchdog{};
  std::array<DriveFeedback, kMaxDrives> drives{};  // [0] left, [1] right
};

// A category 1 stop is in force: the latch is latched, or a category 1 watchdog trip is active
// (it latches in the same cycle). The controller and the daemon's safety gate both ask this. RT.
inline bool quick_stop_required(const ControllerInputs& in) noexcept {
  return in.latch == StopLatchState::kLatched ||
         (!in.watchdog.ok() && in.watchdog.category == StopCategory::kCategory1);
}

// The controller drives the base (turning in place or approaching). RT.
inline bool is_moving(ControllerMode mode) noexcept {
  return mode == ControllerMode::kApproaching || mode == ControllerMode::kTurning;
}

struct StopEvent {
  std::uint32_t sequence = 0;           // increments per event
  std::uint32_t approach_sequence = 0;  // the approach it ended
  StopReason reason = StopReason::kNone;
  StopCategory category = StopCategory::kNone;
  TimeNs triggered_at = 0;              // when the halt/stop was decided
  TimeNs at_rest_at = 0;                // when all wheels were at rest
  double distance_at_trigger = 0.0;     // m, centre to centre
  double stop_distance = 0.0;           // m, centre to centre at rest (odometry)
  double comfort_distance = 0.0;        // m, prediction at trigger (0 if none)
  double bearing = 0.0;                 // rad, direction person -> base in the world frame
  Pose2d base_pose{};                   // at rest
  Pose2d person_pose{};                 // at rest
};

struct ControllerOutputs {
  double left_velocity = 0.0;   // m/s at the rim, + forward
  double right_velocity = 0.0;  // m/s
  DriveCommand command = DriveCommand::kHalt;
  ControllerMode mode = ControllerMode::kIdle;
  StopReason stop_reason = StopReason::kNone;  // current/last stop reason
  StopCategory stop_category = StopCategory::kNone;
  double distance_to_person = 0.0;  // m (0 when no pose)
  double distance_error = 0.0;      // m, d - comfort - margin (0 when unknown)
  double bearing_error = 0.0;       // rad, person bearing relative to base heading
  double allowed_speed = 0.0;       // m/s, planned profile speed
  bool stop_event_ready = false;    // `stop_event` is new this cycle
  StopEvent stop_event{};
};

class ApproachController {
 public:
  explicit ApproachController(ApproachControllerParams params) noexcept : params_(params) {}

  // One control cycle, ros2_control style. period_s is the nominal loop period. RT.
  void update(TimeNs now, double period_s, const ControllerInputs& in,
              ControllerOutputs& out) noexcept;

  const ApproachControllerParams& params() const noexcept { return params_; }
  ControllerMode mode() const noexcept { return mode_; }

 private:
  struct Halt {
    StopReason reason = StopReason::kNone;
    StopCategory category = StopCategory::kNone;
  };

  Halt pending_halt(const ControllerInputs& in) const noexcept;
  void begin_stop(TimeNs now, const ControllerInputs& in, Halt halt) noexcept;
  void run_stopping(TimeNs now, const ControllerInputs& in, ControllerOutputs& out) noexcept;
  void run_approach(double period_s, double ahead, ControllerOutputs& out) noexcept;
  void run_idle(const ControllerInputs& in, ControllerOutputs& out) noexcept;
  void write_wheels(double v, double w, ControllerOutputs& out) const noexcept;
  bool at_rest(const ControllerInputs& in) const noexcept;
  bool drives_enabled(const ControllerInputs& in) const noexcept;
  double measured_speed(const ControllerInputs& in) const noexcept;
  void fill_geometry(const ControllerInputs& in, ControllerOutputs& out) noexcept;
  double floor_speed_cap(double lead_s) const noexcept;  // m/s

  ApproachControllerParams params_;
  ControllerMode mode_ = ControllerMode::kIdle;
  std::uint32_t consumed_approach_ = 0;  // last approach sequence taken (or discarded)
  bool approach_active_ = false;
  bool stopping_ = false;           // a halt/stop ended an approach; event pending at rest
  bool turning_ = false;
  double speed_limit_ = 0.0;        // m/s, of the current approach
  bool halt_at_comfort_ = true;
  double min_distance_ = 0.25;      // m
  double slow_zone_ = 0.0;          // m, of the current approach
  double slow_speed_ = 0.0;         // m/s
  bool slow_now_ = false;           // this cycle: inside the slow stretch
  double v_cmd_ = 0.0;              // m/s, slew-limited linear command
  double w_cmd_ = 0.0;              // rad/s, slew-limited angular command
  double distance_ = 0.0;
  double bearing_error_ = 0.0;
  bool target_is_floor_ = false;    // the floor, not the comfort/min distance, sets the target
  double speed_cap_ = 0.0;          // m/s, floor_speed_cap() of this cycle
  Halt last_halt_{};
  StopEvent event_{};
  std::uint32_t event_sequence_ = 0;
};

}  // namespace proxbase::control

#include "proxbase/control/watchdogs.hpp"

namespace proxbase::control {

StopCategory Watchdogs::category_of(StopReason reason) noexcept {
  switch (reason) {
    case StopReason::kNone: return StopCategory::kNone;
    case StopReason::kNoPersonPose:
    case StopReason::kPersonPoseStale:
    case StopReason::kNoComfortPrediction:
    case StopReason::kApproachCancelled:
    case StopReason::kComfortDistanceReached:
    case StopReason::kMinDistanceReached:
    case StopReason::kSafetyFloorReached:
    case StopReason::kPersonPoseImplausible:
      return StopCategory::kCategory2;
    default:
      return StopCategory::kCategory1;
  }
}

bool Watchdogs::latches(StopReason reason) noexcept {
  return category_of(reason) == StopCategory::kCategory1;
}

const WatchdogStatus& Watchdogs::update(TimeNs now, const WatchdogInputs& in) noexcept {  // RT
  WatchdogStatus trip{};
  auto set = [&trip](StopReason reason, int drive) {
    if (trip.reason != StopReason::kNone) return;  // first found = highest priority
    trip.reason = reason;
    trip.category = category_of(reason);
    trip.drive_index = drive;
  };
  // Per-drive checks, highest priority first: (flag, value that trips, reason).
  const struct {
    const std::array<bool, kMaxDrives>& flags;
    bool trips_when;
    StopReason reason;
  } drive_checks[] = {
      {in.drive_fault, true, StopReason::kDriveFault},
      {in.drive_emergency, true, StopReason::kDriveEmergency},
      {in.drive_heartbeat_ok, false, StopReason::kDriveHeartbeatLost},
      {in.drive_nmt_operational, false, StopReason::kDriveNmtNotOperational},
      {in.drive_feedback_fresh, false, StopReason::kDriveFeedbackStale},
      {in.drive_feedback_consistent, false, StopReason::kDriveFeedbackMismatch},
  };
  for (const auto& check : drive_checks) {
    for (int i = 0; i < kMaxDrives; ++i) {
      if (check.flags[i] == check.trips_when) set(check.reason, i);
    }
  }
  if (in.can_error || in.can_bus_off) set(StopReason::kCanError, -1);
  if (in.consecutive_overruns > params_.max_consecutive_overruns) {
    set(StopReason::kLoopOverrun, -1);
  }
  if (params_.dead_man && !in.stop_publisher_alive) set(StopReason::kStopLivelinessLost, -1);
  if (in.person_pose_implausible) set(StopReason::kPersonPoseImplausible, -1);
  if (!in.have_person_pose) {
    set(StopReason::kNoPersonPose, -1);
  } else if (now - in.person_pose_received > s_to_ns(params_.pose_max_age_s)) {
    set(StopReason::kPersonPoseStale, -1);
  }

  if (latched_.reason == StopReason::kNone && latches(trip.reason)) latched_ = trip;
  // A latched trip outranks whatever is active now, so the reported reason stays the cause.
  status_ = latched_.reason != StopReason::kNone ? latched_ : trip;
  return status_;
}

void Watchdogs::reset() noexcept { latched_ = WatchdogStatus{}; }  // RT

}  // namespace proxbase::control

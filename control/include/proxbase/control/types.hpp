// Shared vocabulary of the control module: poses, modes, stop reasons, drive commands.
// Frames: REP-103 world frame (x forward at start, y left, yaw counter-clockwise from +x).
// Time: monotonic nanoseconds (CLOCK_MONOTONIC) as taken by the controller itself.
#pragma once

#include <cstdint>

#include "proxbase/common/angles.hpp"
#include "proxbase/common/clock.hpp"

namespace proxbase::control {

// The project's clock and angles (common/), under the names the control code uses.
using proxbase::kNsPerSecond;
using proxbase::monotonic_now;
using proxbase::ns_to_s;
using proxbase::s_to_ns;
using proxbase::TimeNs;
using proxbase::wrap_angle;

struct Pose2d {
  double x = 0.0;    // m, REP-103 world frame
  double y = 0.0;    // m
  double yaw = 0.0;  // rad, CCW from +x, wrapped to (-pi, pi]
};

// IEC 60204-1 stop categories as this base uses them (docs/design.md §4).
enum class StopCategory : std::uint8_t {
  kNone = 0,
  kCategory1 = 1,  // quick-stop ramp (0x6085), then power off; latched
  kCategory2 = 2,  // ramp to zero with the Halt bit, drives stay enabled
};

// Why the base is (or last was) stopped. Stable numeric values: they go out in BaseState/StopEvent.
enum class StopReason : std::uint8_t {
  kNone = 0,
  kComfortDistanceReached = 1,  // cat 2: the planned halt at the predicted comfort distance
  kStopSignal = 2,              // cat 1: DDS Stop (latched until Reset)
  kNoPersonPose = 3,            // no pose received yet: don't move
  kPersonPoseStale = 4,         // pose older than watchdog.pose_max_age_s (own receive clock)
  kDriveHeartbeatLost = 5,      // a drive's heartbeat missed its consumer timeout
  kDriveEmergency = 6,          // a drive sent EMCY
  kDriveFault = 7,              // a drive's statusword reports Fault / Fault reaction active
  kCanError = 8,                // socket error, error frame, bus-off
  kStopLivelinessLost = 9,      // dead-man on and the stop publisher's liveliness was lost
  kLoopOverrun = 10,            // more consecutive overruns than watchdog.max_consecutive_overruns
  kNoComfortPrediction = 11,    // predictor gave no valid distance (bad geometry / no model)
  kApproachCancelled = 12,      // approach command withdrawn
  kDrivesNotEnabled = 13,       // drives left Operation Enabled during an approach
  kMinDistanceReached = 14,     // cat 2: halt-on-user-stop approach reached its minimum distance
  kDriveNmtNotOperational = 15, // cat 1: a drive's heartbeat reports an NMT state but Operational
  kDriveFeedbackStale = 16,     // cat 1: a drive's TPDO1 older than watchdog.feedback_max_age_periods
  kDriveFeedbackMismatch = 17,  // cat 1: a drive's velocity contradicts what it was commanded
  kSafetyFloorReached = 18,     // cat 2: the hard minimum person distance (safety.*) reached
  kPersonPoseImplausible = 19,  // cat 2: pose not finite, or jumped faster than a person moves
};
inline constexpr StopReason kLastStopReason = StopReason::kPersonPoseImplausible;

const char* to_string(StopReason reason) noexcept;

// What the drives must do this cycle; the daemon maps it to CiA 402 controlwords.
enum class DriveCommand : std::uint8_t {
  kDisable = 0,    // stay / go to Switch On Disabled (power off), target 0
  kEnable = 1,     // run the enable sequence up to Operation Enabled and follow the targets
  kHalt = 2,       // cat 2: Operation Enabled with the Halt bit (ramp on 0x6084), target 0
  kQuickStop = 3,  // cat 1: quick stop (ramp on 0x6085; 0x605A = 2 then Switch On Disabled)
  kHold = 4,       // Operation Enabled, target 0, no Halt bit: standing still, ready to move
};

const char* to_string(DriveCommand command) noexcept;

enum class ControllerMode : std::uint8_t {
  kIdle = 0,         // no approach: standing, drives held at zero
  kTurning = 1,      // turning in place toward the person
  kApproaching = 2,  // driving toward the person, heading controlled
  kHalting = 3,      // cat 2 ramp to zero in progress
  kHalted = 4,       // at rest after a halt (comfort distance or watchdog)
  kQuickStopping = 5,// cat 1 in progress / latched
  kEnabling = 6,     // waiting for the drives to reach Operation Enabled
};

const char* to_string(ControllerMode mode) noexcept;

// What the controller needs to know of one wheel drive (filled by the daemon from the CiA 402
// state machine and the TPDOs).
struct DriveFeedback {
  bool operation_enabled = false;  // statusword says Operation Enabled
  bool fault = false;              // Fault or Fault reaction active
  bool quick_stop_active = false;
  double velocity = 0.0;           // m/s at the wheel rim (velocity actual, converted), + forward
  bool fresh = true;               // the velocity is from a TPDO within the freshness bound
};

}  // namespace proxbase::control

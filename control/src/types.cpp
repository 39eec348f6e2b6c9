#include "proxbase/control/types.hpp"

namespace proxbase::control {

const char* to_string(StopReason reason) noexcept {
  switch (reason) {
    case StopReason::kNone: return "none";
    case StopReason::kComfortDistanceReached: return "comfort distance reached";
    case StopReason::kStopSignal: return "stop signal (latched until reset)";
    case StopReason::kNoPersonPose: return "no person pose received yet";
    case StopReason::kPersonPoseStale: return "person pose stale";
    case StopReason::kDriveHeartbeatLost: return "drive heartbeat lost";
    case StopReason::kDriveEmergency: return "drive emergency (EMCY)";
    case StopReason::kDriveFault: return "drive fault";
    case StopReason::kCanError: return "CAN error or bus-off";
    case StopReason::kStopLivelinessLost: return "stop publisher liveliness lost (dead-man)";
    case StopReason::kLoopOverrun: return "control loop overruns";
    case StopReason::kNoComfortPrediction: return "no comfort-distance prediction";
    case StopReason::kApproachCancelled: return "approach cancelled";
    case StopReason::kDrivesNotEnabled: return "drives left operation enabled";
    case StopReason::kMinDistanceReached: return "minimum approach distance reached";
    case StopReason::kDriveNmtNotOperational: return "drive left NMT Operational";
    case StopReason::kDriveFeedbackStale: return "drive feedback (TPDO) stale";
    case StopReason::kDriveFeedbackMismatch: return "drive feedback contradicts the command";
    case StopReason::kSafetyFloorReached: return "hard minimum person distance reached";
    case StopReason::kPersonPoseImplausible: return "person pose implausible (not finite or jumped)";
  }
  return "unknown";
}

const char* to_string(DriveCommand command) noexcept {
  switch (command) {
    case DriveCommand::kDisable: return "disable";
    case DriveCommand::kEnable: return "enable";
    case DriveCommand::kHalt: return "halt";
    case DriveCommand::kQuickStop: return "quick stop";
    case DriveCommand::kHold: return "hold";
  }
  return "unknown";
}

const char* to_string(ControllerMode mode) noexcept {
  switch (mode) {
    case ControllerMode::kIdle: return "idle";
    case ControllerMode::kTurning: return "turning";
    case ControllerMode::kApproaching: return "approaching";
    case ControllerMode::kHalting: return "halting";
    case ControllerMode::kHalted: return "halted";
    case ControllerMode::kQuickStopping: return "quick stopping";
    case ControllerMode::kEnabling: return "enabling";
  }
  return "unknown";
}

}  // namespace proxbase::control

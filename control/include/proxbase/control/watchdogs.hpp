// Watchdogs: each condition that must stop the base, with its reason and stop category.
// Staleness is judged by the controller's own monotonic receive time, never a sender's stamp.
// Trips that point at hardware or timing (drive heartbeat/EMCY/fault, CAN, overruns, dead-man)
// latch until reset(); pose trips (none yet / stale) clear by themselves, but the controller
// aborts the approach on any trip, so the base never resumes on its own.
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/control/types.hpp"

namespace proxbase::control {

inline constexpr int kMaxDrives = 2;

struct WatchdogParams {
  double pose_max_age_s = 0.5;         // s, person pose older than this (receive time) halts
  bool dead_man = true;                // stop-publisher liveliness lost => stop
  int max_consecutive_overruns = 5;    // more than this many overruns in a row halts
  double feedback_max_age_periods = 10.0;  // SYNC periods; a drive's TPDO1 older than this trips
  double feedback_mismatch_mps = 0.05;    // m/s beyond what the drive's ramps explain
  double feedback_mismatch_s = 0.2;       // s the mismatch must persist before it trips
  double max_person_speed_mps = 3.0;      // m/s; a tracked person "moving" faster jumped
  double pose_jump_grace_s = 1.0;         // s after an approach began without the jump check
};

// Per-cycle observations the daemon gathers (all cheap flags, RT).
struct WatchdogInputs {
  bool have_person_pose = false;
  bool person_pose_implausible = false;  // not finite, or a jump during an approach
  TimeNs person_pose_received = 0;  // own monotonic receive time of the latest pose
  std::array<bool, kMaxDrives> drive_heartbeat_ok{true, true};
  std::array<bool, kMaxDrives> drive_emergency{false, false};  // EMCY seen since last reset
  std::array<bool, kMaxDrives> drive_fault{false, false};
  std::array<bool, kMaxDrives> drive_nmt_operational{true, true};  // last heartbeat: Operational
  std::array<bool, kMaxDrives> drive_feedback_fresh{true, true};   // TPDO1 age within the bound
  std::array<bool, kMaxDrives> drive_feedback_consistent{true, true};  // velocity follows command
  bool can_error = false;           // socket error / error frame / bus-off this cycle
  bool can_bus_off = false;
  bool stop_publisher_alive = true; // liveliness of the stop publisher (comms)
  int consecutive_overruns = 0;     // from RtLoop stats
};

struct WatchdogStatus {
  StopReason reason = StopReason::kNone;  // first (highest-priority) active trip
  StopCategory category = StopCategory::kNone;
  int drive_index = -1;                   // which drive, for drive trips
  bool ok() const noexcept { return reason == StopReason::kNone; }
};

class Watchdogs {
 public:
  explicit Watchdogs(WatchdogParams params) noexcept : params_(params) {}

  // Evaluates all conditions; returns the status to act on this cycle. RT.
  const WatchdogStatus& update(TimeNs now, const WatchdogInputs& in) noexcept;

  // Clears latched trips whose condition is gone (called on an operator Reset). RT.
  void reset() noexcept;

  const WatchdogStatus& status() const noexcept { return status_; }
  const WatchdogParams& params() const noexcept { return params_; }

  // Category a reason calls for: hardware/timing/dead-man trips quick-stop (cat 1), pose and
  // prediction trips halt on the ramp (cat 2).
  static StopCategory category_of(StopReason reason) noexcept;
  static bool latches(StopReason reason) noexcept;

 private:
  WatchdogParams params_;
  WatchdogStatus latched_{};
  WatchdogStatus status_{};
};

}  // namespace proxbase::control

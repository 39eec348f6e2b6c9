// Ports: the lock-free hand-off between the daemon's comms side (DDS threads) and its RT loop
// (docs/design.md §3). Every box has exactly one writer thread and one reader thread:
//   comms -> RT : latest person pose, room, stop/reset counters, approach command, liveliness
//   RT -> comms : latest loop snapshot (BaseState material), stop events (queue: none lost)
// All samples are trivially copyable and fixed-size; receive times are the daemon's OWN
// CLOCK_MONOTONIC time at take(), never a sender's stamp.
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/comms/mailbox.hpp"
#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/types.hpp"
#include "proxbase/proxemics/features.hpp"

namespace proxbase::daemon {

inline constexpr int kIdLength = 33;  // IDL string<32> + NUL

struct PersonSample {
  control::Pose2d pose{};          // m / rad, REP-103 world frame
  control::TimeNs received = 0;    // own monotonic receive time
  std::uint32_t count = 0;         // samples received so far
  char person_id[kIdLength] = {};
};

struct RoomSample {
  bool valid = false;
  proxemics::RoomPolygon world{};  // m, REP-103 world frame, as received
  proxemics::RoomPolygon scene{};  // the same polygon in the predictor's scene frame
};

struct StopSample {
  std::uint32_t stop_sequence = 0;   // Stop samples received (any source)
  std::uint32_t reset_sequence = 0;  // Reset samples received
  control::TimeNs stop_received = 0; // own monotonic receive time of the latest Stop (0 = none)
  char source[kIdLength] = {};       // source of the latest Stop
  std::int64_t sender_stamp_ns = 0;  // its Stop_.stamp (sender's wall clock), echoed in StopEvent
};

struct ApproachSample {
  control::ApproachRequest request{};  // sequence: our own count of accepted commands
  float bearing = 0.0f;                // rad, commanded (IDL convention), echoed in StopEvent
  std::uint32_t trial_id = 0;
  std::uint32_t sender_sequence = 0;   // ApproachCommand_.sequence_number
  bool cancel = false;
  char person_id[kIdLength] = {};
};

struct LivelinessSample {
  bool alive = true;  // stop publisher alive (only consulted in dead-man mode)
};

// What the RT loop reports each cycle (the comms thread turns it into BaseState).
struct LoopSnapshot {
  control::TimeNs now = 0;
  control::Pose2d base_pose{};
  double linear_velocity = 0.0;   // m/s, odometry
  double angular_velocity = 0.0;  // rad/s
  double wheel_velocity[2] = {0.0, 0.0};  // m/s at the rim
  double commanded_linear_velocity = 0.0;  // m/s
  control::ControllerMode mode = control::ControllerMode::kIdle;
  control::DriveCommand command = control::DriveCommand::kHold;
  control::StopReason stop_reason = control::StopReason::kNone;
  control::StopReason watchdog_reason = control::StopReason::kNone;
  control::StopLatchState latch = control::StopLatchState::kClear;
  std::uint8_t drive_state[2] = {0, 0};       // firmware_if::Cia402State
  std::uint16_t drive_statusword[2] = {0, 0};
  std::uint16_t drive_emcy_code[2] = {0, 0};
  bool drive_fault[2] = {false, false};
  std::uint8_t drive_nmt_state[2] = {0, 0};      // firmware_if::NmtState of the latest heartbeat
  bool drive_heartbeat_seen[2] = {false, false};
  double drive_feedback_age_s[2] = {-1.0, -1.0}; // s since the latest TPDO1, -1 = none yet
  bool drive_feedback_fresh[2] = {false, false};
  control::ResetRefusal reset_refusal = control::ResetRefusal::kNone;  // latest Reset's
  bool dead_man = true;                          // watchdog.dead_man as configured
  double min_person_distance = 0.0;              // m, the floor (safety.*)
  bool stop_publisher_alive = true;
  bool person_valid = false;
  bool person_stale = false;
  double person_distance = 0.0;      // m
  double bearing = 0.0;              // rad, robot as seen from the person (IDL convention)
  bool comfort_valid = false;
  double comfort_distance = 0.0;     // m, along the current bearing
  std::uint8_t comfort_flag = 0;     // proxemics::ComfortFlag
  std::uint32_t model_version = 0;
  std::uint32_t approach_sender_sequence = 0;
  std::uint64_t quick_stop_frames = 0;  // cycles in which a quick stop RPDO went out
};

// The predictor's inputs in one cycle, as predict() used them, and its answer: enough to replay a
// ray offline (ComfortPredictor + world_frame.hpp) when a halt had no prediction.
struct TriggerScene {
  bool person_valid = false;        // false: no pose yet, nothing below was used
  std::uint8_t comfort_flag = 0;    // proxemics::ComfortFlag
  double person_x = 0.0, person_y = 0.0, person_yaw = 0.0;  // m, rad, REP-103 odometry frame
  double base_x = 0.0, base_y = 0.0;                        // m, odometry
  double bearing = 0.0;                                     // rad, IDL convention
  bool room_received = false;       // false: the default square room around the person
  proxemics::RoomPolygon room{};    // scene frame, as given to the predictor
};

// A halt, with what the comms side needs to publish the full scenario.
struct StopRecord {
  control::StopEvent event{};
  float commanded_bearing = 0.0f;
  std::uint32_t trial_id = 0;
  std::uint32_t approach_sender_sequence = 0;
  float trigger_speed = 0.0f;    // m/s
  std::uint32_t model_version = 0;
  double person_yaw = 0.0;       // rad, world
  // The predictor in the cycle the stop was taken in: why a "no comfort-distance prediction"
  // halt had none (log only; the StopEvent's reason is the wire's answer).
  TriggerScene trigger_scene{};
  char person_id[kIdLength] = {};
  char stop_source[kIdLength] = {};
  std::int64_t stop_sender_stamp_ns = 0;  // the Stop's own stamp (user stops only)
};

struct Ports {
  comms::Mailbox<PersonSample> person;
  comms::Mailbox<RoomSample> room;
  comms::Mailbox<StopSample> stop;
  comms::Mailbox<ApproachSample> approach;
  comms::Mailbox<LivelinessSample> liveliness;
  comms::Mailbox<LoopSnapshot> snapshot;
  comms::SpscQueue<StopRecord, 64> stop_events;
};

}  // namespace proxbase::daemon

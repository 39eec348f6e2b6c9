#include "proxbase/daemon/message_adapters.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "proxbase/daemon/loop_body.hpp"
#include "proxbase/firmware_if/cia402.hpp"
#include "proxbase/proxemics/world_frame.hpp"

namespace proxbase::daemon {

static_assert(comms::msg::kProfileSize == proxemics::kProfileBearings,
              "ComfortRadius.profile has one entry per predictor profile ray");

namespace msg = comms::msg;
namespace px = proxemics;
using control::StopReason;

std::uint8_t to_idl_reason(StopReason r) noexcept {
  using R = msg::StopReason;
  R out = R::kNone;
  switch (r) {
    case StopReason::kNone: out = R::kNone; break;
    case StopReason::kComfortDistanceReached: out = R::kComfortDistance; break;
    case StopReason::kStopSignal: out = R::kUserStop; break;
    case StopReason::kNoPersonPose: out = R::kWatchdogNoPose; break;
    case StopReason::kPersonPoseStale: out = R::kWatchdogPoseStale; break;
    case StopReason::kDriveHeartbeatLost: out = R::kDriveHeartbeatLost; break;
    case StopReason::kDriveEmergency:
    case StopReason::kDriveFault:
    case StopReason::kDrivesNotEnabled: out = R::kDriveFault; break;
    case StopReason::kCanError: out = R::kCanError; break;
    case StopReason::kStopLivelinessLost: out = R::kWatchdogStopPublisherLost; break;
    case StopReason::kLoopOverrun: out = R::kWatchdogLoopOverrun; break;
    case StopReason::kNoComfortPrediction: out = R::kCommandInvalid; break;
    case StopReason::kApproachCancelled: out = R::kCancelled; break;
    case StopReason::kMinDistanceReached: out = R::kMinDistance; break;
    case StopReason::kDriveNmtNotOperational: out = R::kDriveNmtState; break;
    case StopReason::kDriveFeedbackStale: out = R::kDriveFeedbackStale; break;
    case StopReason::kDriveFeedbackMismatch: out = R::kDriveFeedbackMismatch; break;
    case StopReason::kSafetyFloorReached: out = R::kSafetyFloor; break;
    case StopReason::kPersonPoseImplausible: out = R::kWatchdogPoseImplausible; break;
  }
  return static_cast<std::uint8_t>(out);
}

std::uint8_t to_idl_drive_state(std::uint8_t s) noexcept {
  using S = firmware_if::Cia402State;
  switch (static_cast<S>(s)) {
    case S::kNotReadyToSwitchOn: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_NOT_READY_TO_SWITCH_ON;
    case S::kSwitchOnDisabled: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_SWITCH_ON_DISABLED;
    case S::kReadyToSwitchOn: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_READY_TO_SWITCH_ON;
    case S::kSwitchedOn: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_SWITCHED_ON;
    case S::kOperationEnabled: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_OPERATION_ENABLED;
    case S::kQuickStopActive: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_QUICK_STOP_ACTIVE;
    case S::kFaultReactionActive: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_FAULT_REACTION_ACTIVE;
    case S::kFault: return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_FAULT;
    case S::kUnknown: break;
  }
  return proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_UNKNOWN;
}

std::uint8_t to_idl_mode(const LoopSnapshot& s) noexcept {
  using M = control::ControllerMode;
  const bool hardware_trip = s.drive_fault[0] || s.drive_fault[1] ||
                             s.watchdog_reason == StopReason::kDriveFault ||
                             s.watchdog_reason == StopReason::kDriveEmergency ||
                             s.watchdog_reason == StopReason::kDriveHeartbeatLost ||
                             s.watchdog_reason == StopReason::kDriveNmtNotOperational ||
                             s.watchdog_reason == StopReason::kDriveFeedbackStale ||
                             s.watchdog_reason == StopReason::kDriveFeedbackMismatch ||
                             s.watchdog_reason == StopReason::kCanError;
  if (hardware_trip) return proxbase_msgs_msg_dds__BaseState_Constants_MODE_FAULT;
  if (s.latch != control::StopLatchState::kClear) {
    return proxbase_msgs_msg_dds__BaseState_Constants_MODE_STOPPED_LATCHED;
  }
  switch (s.mode) {
    case M::kIdle: return proxbase_msgs_msg_dds__BaseState_Constants_MODE_IDLE;
    case M::kTurning:
    case M::kApproaching: return proxbase_msgs_msg_dds__BaseState_Constants_MODE_APPROACHING;
    case M::kHalting:
    case M::kQuickStopping: return proxbase_msgs_msg_dds__BaseState_Constants_MODE_HALTING;
    case M::kHalted: return proxbase_msgs_msg_dds__BaseState_Constants_MODE_HALTED;
    case M::kEnabling: return proxbase_msgs_msg_dds__BaseState_Constants_MODE_ENABLING;
  }
  return proxbase_msgs_msg_dds__BaseState_Constants_MODE_DISABLED;
}

void take_stop(const msg::Stop& stop, control::TimeNs received, StopSample& sample) noexcept {
  ++sample.stop_sequence;
  sample.stop_received = received;
  comms::set_string(sample.source, comms::get_string(stop.source));
  sample.sender_stamp_ns = comms::to_nanoseconds(stop.stamp);
}

void take_reset(const msg::Reset& /*reset*/, StopSample& sample) noexcept { ++sample.reset_sequence; }

PersonSample person_sample(const msg::PersonPose& pose, control::TimeNs received,
                           std::uint32_t count) noexcept {
  PersonSample p{};
  p.pose = {pose.x, pose.y, control::wrap_angle(pose.yaw)};
  p.received = received;
  p.count = count;
  comms::set_string(p.person_id, comms::get_string(pose.person_id));
  return p;
}

bool room_sample(const msg::Room& room, RoomSample& out) noexcept {
  if (room.vertex_count < 3 || room.vertex_count > comms::msg::kRoomMaxVertices) return false;
  RoomSample r{};
  r.valid = true;
  r.world.count = static_cast<int>(room.vertex_count);
  for (std::uint32_t i = 0; i < room.vertex_count; ++i) {
    r.world.vertices[i] = {room.vertices[i].x, room.vertices[i].y};
  }
  r.scene = px::scene_room_from_world(r.world.vertices.data(), r.world.count);
  out = r;
  return true;
}

bool approach_sample(const msg::ApproachCommand& cmd, double max_speed, std::uint32_t sequence,
                     ApproachSample& out) noexcept {
  const bool cancel = cmd.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kCancel);
  const bool speed_ok = std::isfinite(cmd.speed_limit) && cmd.speed_limit > 0.0f;
  if (!cancel && (!speed_ok || cmd.halt_policy > 2)) return false;
  ApproachSample a{};
  a.request.sequence = sequence;
  a.request.active = !cancel;
  a.request.speed_limit = speed_ok ? std::min<double>(cmd.speed_limit, max_speed) : max_speed;
  a.request.halt_at_comfort =
      cmd.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kHaltAtComfortDistance);
  a.request.min_distance =
      std::isfinite(cmd.min_distance) && cmd.min_distance > 0.0f ? cmd.min_distance : 0.25;
  // A slow stretch that is not a finite, non-negative number is none (the approach is not refused:
  // it only ever lowers the speed).
  const bool slow_ok = std::isfinite(cmd.slow_zone) && std::isfinite(cmd.slow_speed) &&
                       cmd.slow_zone > 0.0f && cmd.slow_speed > 0.0f;
  a.request.slow_zone = slow_ok ? static_cast<double>(cmd.slow_zone) : 0.0;
  a.request.slow_speed = slow_ok ? std::min<double>(cmd.slow_speed, a.request.speed_limit) : 0.0;
  a.bearing = cmd.bearing;
  a.trial_id = cmd.trial_id;
  a.sender_sequence = cmd.sequence_number;
  a.cancel = cancel;
  comms::set_string(a.person_id, comms::get_string(cmd.person_id));
  out = a;
  return true;
}

msg::BaseState base_state_message(const LoopSnapshot& s, bool dds_security, double loop_period_s,
                                  const control::LoopStats* stats,
                                  const comms::msg::Time& stamp) noexcept {
  msg::BaseState b{};
  b.stamp = stamp;
  b.pose = {s.base_pose.x, s.base_pose.y, s.base_pose.yaw};
  b.linear_velocity = static_cast<float>(s.linear_velocity);
  b.angular_velocity = static_cast<float>(s.angular_velocity);
  for (int i = 0; i < 2; ++i) {
    b.wheel_velocity[i] = static_cast<float>(s.wheel_velocity[i]);  // m/s at the rim
    // A state not seen recently is not reported: stale feedback reads as unknown.
    b.drive_state[i] = s.drive_feedback_fresh[i] ? to_idl_drive_state(s.drive_state[i])
                                                 : proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_UNKNOWN;
    b.drive_nmt_state[i] = s.drive_heartbeat_seen[i] ? s.drive_nmt_state[i] : 255;
    b.drive_feedback_age_ms[i] =
        s.drive_feedback_age_s[i] < 0.0 ? -1.0f : static_cast<float>(s.drive_feedback_age_s[i] * 1e3);
    b.drive_statusword[i] = s.drive_statusword[i];
    b.drive_error_code[i] = s.drive_emcy_code[i];
  }
  b.commanded_linear_velocity = static_cast<float>(s.commanded_linear_velocity);
  b.mode = to_idl_mode(s);
  const StopReason reason =
      s.stop_reason != StopReason::kNone ? s.stop_reason : s.watchdog_reason;
  b.stop_reason = to_idl_reason(reason);
  b.stop_latched = s.latch != control::StopLatchState::kClear;
  b.stop_publisher_alive = s.stop_publisher_alive;
  b.feedback_fresh = s.drive_feedback_fresh[0] && s.drive_feedback_fresh[1];
  b.reset_refusal = static_cast<std::uint8_t>(s.reset_refusal);
  b.dead_man = s.dead_man;
  b.min_person_distance = static_cast<float>(s.min_person_distance);
  b.dds_security = dds_security;
  b.comfort_distance = s.comfort_valid ? static_cast<float>(s.comfort_distance) : 0.0f;
  b.person_distance = static_cast<float>(s.person_distance);
  b.approach_sequence = s.approach_sender_sequence;
  b.loop_period_us = static_cast<float>(loop_period_s * 1e6);
  if (stats != nullptr) {
    // Cumulative since start (the histograms are single-writer, never cleared while running).
    const auto us = [](std::int64_t ns) { return static_cast<float>(ns) * 1e-3f; };
    b.wakeup_latency_p50_us = us(stats->wake_latency.quantile(0.5));
    b.wakeup_latency_p99_us = us(stats->wake_latency.quantile(0.99));
    b.wakeup_latency_max_us = us(stats->wake_latency.max());
    b.cycle_time_p50_us = us(stats->cycle_time.quantile(0.5));
    b.cycle_time_p99_us = us(stats->cycle_time.quantile(0.99));
    b.cycle_time_max_us = us(stats->cycle_time.max());
    b.cycles = stats->cycles.load();
    b.overruns = stats->overruns.load();
  }
    return b;
}

msg::StopEvent stop_event_message(const StopRecord& r, const RoomSample& room,
                                  double default_room_half_size_m,
                                  std::int64_t mono_to_real_ns) noexcept {

  const control::StopEvent& e = r.event;
  msg::StopEvent m{};
  m.stamp = comms::to_time(e.at_rest_at + mono_to_real_ns);
  m.trigger_stamp = comms::to_time(e.triggered_at + mono_to_real_ns);
  comms::set_string(m.person_id, comms::get_string(r.person_id));
  m.trial_id = r.trial_id;
  m.approach_sequence = r.approach_sender_sequence;
  m.reason = to_idl_reason(e.reason);
  comms::set_string(m.stop_source, comms::get_string(r.stop_source));
  m.stop_stamp = comms::to_time(r.stop_sender_stamp_ns);
  m.stop_distance = static_cast<float>(e.stop_distance);
  m.trigger_distance = static_cast<float>(e.distance_at_trigger);
  m.trigger_speed = r.trigger_speed;
  const double beta = bearing_from_person(
      {e.person_pose.x, e.person_pose.y, e.person_pose.yaw}, e.base_pose.x, e.base_pose.y);
  m.bearing = static_cast<float>(beta);
  m.commanded_bearing = r.commanded_bearing;
  m.predicted_comfort_distance = static_cast<float>(e.comfort_distance);
  m.model_version = r.model_version;
  m.person_pose = {e.person_pose.x, e.person_pose.y, e.person_pose.yaw};
  m.robot_pose = {e.base_pose.x, e.base_pose.y, e.base_pose.yaw};
  const px::WorldPose person{e.person_pose.x, e.person_pose.y, e.person_pose.yaw};
  const px::RoomPolygon scene_room =
      room.valid ? room.scene : default_room_around(person, default_room_half_size_m);
  const px::Scene scene =
      px::scene_from_world(person, {e.base_pose.x, e.base_pose.y, e.base_pose.yaw}, scene_room);
  if (room.valid) {
    m.room_vertex_count = static_cast<std::uint32_t>(room.world.count);
    for (int i = 0; i < room.world.count; ++i) {
      m.room[i] = {room.world.vertices[i].x, room.world.vertices[i].y};
    }
  } else {
    m.room_vertex_count = 4;
    for (int i = 0; i < 4; ++i) {
      // Mirrored into the world the square runs clockwise: reordered below.
      const px::Vec2 v = px::world_point_from_scene(scene.room.vertices[i]);
      m.room[i] = {v.x, v.y};
    }
    std::swap(m.room[1], m.room[3]);  // counter-clockwise in the world frame
  }
  px::FeatureVector f{};
  if (px::compute_features(scene, f) == px::FeatureStatus::kOk) {
    for (int i = 0; i < comms::msg::kFeatureCount; ++i) m.features[i] = f[i];
  }
  return m;
}

}  // namespace proxbase::daemon

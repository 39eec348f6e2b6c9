#include "proxbase/daemon/comms_bridge.hpp"

#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "proxbase/comms/qos.hpp"
#include "proxbase/daemon/loop_body.hpp"
#include "proxbase/firmware_if/cia402.hpp"

namespace proxbase::daemon {

namespace msg = comms::msg;
namespace px = proxemics;
using control::StopReason;
using namespace std::chrono_literals;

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

CommsBridge::CommsBridge(const comms::Participant& participant, Ports& ports,
                         const px::ModelSwap<>& models, const px::ComfortConfig& comfort,
                         const CommsParams& params, const control::LoopStats* stats)
    : ports_(ports),
      models_(models),
      params_(params),
      stats_(stats),
      secure_(participant.secure()),
      stop_reader_(participant, comms::qos::stop(), comms::topic::kStop, &liveliness_),
      reset_reader_(participant),
      person_reader_(participant),
      room_reader_(participant),
      approach_reader_(participant),
      base_state_writer_(participant),
      stop_event_writer_(participant),
      comfort_writer_(participant),
      waitset_(participant),
      stop_waitset_(participant) {
  std::string error;
  if (!predictor_.configure(comfort, &error)) throw std::invalid_argument("comfort: " + error);
  stop_waitset_.attach(stop_reader_);
  stop_waitset_.attach(reset_reader_);
  waitset_.attach(person_reader_);
  waitset_.attach(room_reader_);
  waitset_.attach(approach_reader_);
  ports_.liveliness.try_set(LivelinessSample{false});
}

CommsBridge::~CommsBridge() { stop(); }

void CommsBridge::start() {
  running_ = true;
  stop_thread_ = std::thread([this] { run_stops(); });
  thread_ = std::thread([this] { run(); });
}

void CommsBridge::stop() {
  if (!thread_.joinable()) return;
  running_ = false;
  waitset_.wake();
  stop_waitset_.wake();
  thread_.join();
  stop_thread_.join();
}

void CommsBridge::run_stops() {
  if (stop_thread_priority_ > 0) {
    sched_param sp{};
    sp.sched_priority = stop_thread_priority_;
    if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0) {
      std::fprintf(stderr, "proxbase run: warning: stop thread: SCHED_FIFO %d refused (%s)\n",
                   stop_thread_priority_, std::strerror(rc));
    }
  }
  while (running_.load()) {
    stop_waitset_.wait(50ms);
    drain_stops();
  }
}

void CommsBridge::drain_stops() {
  bool stop_changed = false;
  bool stop_taken = false;
  msg::Stop stop{};
  while (stop_reader_.take(stop)) {
    ++stop_.stop_sequence;
    stop_.stop_received = control::monotonic_now();  // own clock: the release debounce's start
    comms::set_string(stop_.source, comms::get_string(stop.source));
    stop_changed = true;
    stop_taken = true;
    liveliness_.clear_deadline_missed();
  }
  msg::Reset reset{};
  while (reset_reader_.take(reset)) {
    ++stop_.reset_sequence;
    stop_changed = true;
  }
  if (stop_changed) ports_.stop.try_set(stop_);
  // After the hand-off, so that the safety cycle finds the new sample.
  if (stop_taken && rt_waker_ != nullptr) rt_waker_->wake_from_non_rt();
}

void CommsBridge::drain_inputs() {
  msg::PersonPose pose{};
  bool have_pose = false;
  while (person_reader_.take(pose)) have_pose = true;
  if (have_pose) {
    person_.pose = {pose.x, pose.y, control::wrap_angle(pose.yaw)};
    person_.received = control::monotonic_now();  // own clock, never the sender's stamp
    ++person_.count;
    comms::set_string(person_.person_id, comms::get_string(pose.person_id));
    ports_.person.try_set(person_);
  }

  msg::Room room{};
  while (room_reader_.take(room)) {
    if (room.vertex_count < 3 || room.vertex_count > comms::msg::kRoomMaxVertices) {
      std::fprintf(stderr, "proxbase run: Room ignored: vertex_count %u not in 3..64\n",
                   room.vertex_count);
      continue;
    }
    RoomSample r{};
    r.valid = true;
    r.world.count = r.scene.count = static_cast<int>(room.vertex_count);
    for (std::uint32_t i = 0; i < room.vertex_count; ++i) {
      r.world.vertices[i] = {room.vertices[i].x, room.vertices[i].y};
      r.scene.vertices[i] = px::scene_point_from_rep103(r.world.vertices[i]);
    }
    room_ = r;
    ports_.room.try_set(room_);
  }

  msg::ApproachCommand cmd{};
  while (approach_reader_.take(cmd)) {
    const bool cancel = cmd.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kCancel);
    const bool speed_ok = std::isfinite(cmd.speed_limit) && cmd.speed_limit > 0.0f;
    if (!cancel && (!speed_ok || cmd.halt_policy > 2)) {
      std::fprintf(stderr, "proxbase run: ApproachCommand %u refused (speed_limit %g, policy %u)\n",
                   cmd.sequence_number, static_cast<double>(cmd.speed_limit), cmd.halt_policy);
      continue;
    }
    ApproachSample a{};
    a.request.sequence = ++approach_count_;
    a.request.active = !cancel;
    a.request.speed_limit = speed_ok ? std::min<double>(cmd.speed_limit, params_.max_speed)
                                     : params_.max_speed;
    a.request.halt_at_comfort =
        cmd.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kHaltAtComfortDistance);
    a.request.min_distance =
        std::isfinite(cmd.min_distance) && cmd.min_distance > 0.0f ? cmd.min_distance : 0.25;
    a.bearing = cmd.bearing;
    a.trial_id = cmd.trial_id;
    a.sender_sequence = cmd.sequence_number;
    a.cancel = cancel;
    comms::set_string(a.person_id, comms::get_string(cmd.person_id));
    approach_ = a;
    ports_.approach.try_set(approach_);
  }

  const auto live = liveliness_.status();
  ports_.liveliness.try_set(
      LivelinessSample{live.state == comms::LivelinessMonitor::State::kAlive});
}

void CommsBridge::publish_base_state(const LoopSnapshot& s) {
  msg::BaseState b{};
  b.stamp = comms::now_stamp();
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
  b.dds_security = secure_;
  b.comfort_distance = s.comfort_valid ? static_cast<float>(s.comfort_distance) : 0.0f;
  b.person_distance = static_cast<float>(s.person_distance);
  b.approach_sequence = s.approach_sender_sequence;
  b.loop_period_us = static_cast<float>(params_.loop_period_s * 1e6);
  if (stats_ != nullptr) {
    // Cumulative since start (the histograms are single-writer, never cleared while running).
    const auto us = [](std::int64_t ns) { return static_cast<float>(ns) * 1e-3f; };
    b.wakeup_latency_p50_us = us(stats_->wake_latency.quantile(0.5));
    b.wakeup_latency_p99_us = us(stats_->wake_latency.quantile(0.99));
    b.wakeup_latency_max_us = us(stats_->wake_latency.max());
    b.cycle_time_p50_us = us(stats_->cycle_time.quantile(0.5));
    b.cycle_time_p99_us = us(stats_->cycle_time.quantile(0.99));
    b.cycle_time_max_us = us(stats_->cycle_time.max());
    b.cycles = stats_->cycles.load();
    b.overruns = stats_->overruns.load();
  }
  base_state_writer_.write(b);
}

void CommsBridge::publish_stop_event(const StopRecord& r) {
  const control::StopEvent& e = r.event;
  msg::StopEvent m{};
  const std::int64_t mono_to_real =
      comms::to_nanoseconds(comms::now_stamp()) - control::monotonic_now();
  m.stamp = comms::to_time(e.at_rest_at + mono_to_real);
  m.trigger_stamp = comms::to_time(e.triggered_at + mono_to_real);
  comms::set_string(m.person_id, comms::get_string(r.person_id));
  m.trial_id = r.trial_id;
  m.approach_sequence = r.approach_sender_sequence;
  m.reason = to_idl_reason(e.reason);
  comms::set_string(m.stop_source, comms::get_string(r.stop_source));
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
  px::Scene scene{};
  scene.person = px::scene_point_from_rep103({e.person_pose.x, e.person_pose.y});
  scene.person_orientation = px::scene_orientation_from_rep103_yaw(e.person_pose.yaw);
  scene.robot = px::scene_point_from_rep103({e.base_pose.x, e.base_pose.y});
  scene.robot_orientation = px::scene_orientation_from_rep103_yaw(e.base_pose.yaw);
  if (room_.valid) {
    scene.room = room_.scene;
    m.room_vertex_count = static_cast<std::uint32_t>(room_.world.count);
    for (int i = 0; i < room_.world.count; ++i) {
      m.room[i] = {room_.world.vertices[i].x, room_.world.vertices[i].y};
    }
  } else {
    scene.room = default_room_around(scene.person, params_.default_room_half_size_m);
    m.room_vertex_count = 4;
    for (int i = 0; i < 4; ++i) {
      const px::Vec2 v = scene.room.vertices[i];
      m.room[i] = {v.x, -v.y};  // scene -> world (y mirrored); reversed order is CW -> fix below
    }
    std::swap(m.room[1], m.room[3]);  // counter-clockwise in the world frame
  }
  px::FeatureVector f{};
  if (px::compute_features(scene, f) == px::FeatureStatus::kOk) {
    for (int i = 0; i < comms::msg::kFeatureCount; ++i) m.features[i] = f[i];
  }
  if (stop_event_writer_.write(m)) ++events_published_;
  std::fprintf(stderr,
               "proxbase run: stop event #%u: %s (cat %d), stop distance %.3f m, predicted comfort "
               "%.3f m, bearing %.1f deg\n",
               e.sequence, control::to_string(e.reason), static_cast<int>(e.category),
               e.stop_distance, e.comfort_distance, beta * 180.0 / M_PI);
}

void CommsBridge::publish_comfort(const LoopSnapshot& s) {
  if (person_.count == 0) return;
  msg::ComfortRadius c{};
  c.stamp = comms::now_stamp();
  comms::set_string(c.person_id, comms::get_string(person_.person_id));
  const double beta = bearing_from_person(person_.pose, s.base_pose.x, s.base_pose.y);
  c.bearing = static_cast<float>(beta);
  c.threshold = predictor_.config().tau;
  const px::Vec2 p = px::scene_point_from_rep103({person_.pose.x, person_.pose.y});
  const double o = px::scene_orientation_from_rep103_yaw(person_.pose.yaw);
  const px::RoomPolygon room =
      room_.valid ? room_.scene : default_room_around(p, params_.default_room_half_size_m);
  std::uint16_t flags = 0;
  {
    const auto engine = models_.acquire();
    c.model_version = engine->model_version_id();
    const px::ComfortResult r = predictor_.comfort_distance(*engine, p, o, room, -beta);
    c.radius = static_cast<float>(r.distance_m);
    if (r.flag == px::ComfortFlag::kOk) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_RADIUS_VALID;
    if (r.flag == px::ComfortFlag::kNeverComfortable) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_NEVER_COMFORTABLE;
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_profile_) {
      next_profile_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(1.0 / params_.profile_rate_hz));
      px::ComfortProfile profile;
      predictor_.profile(*engine, p, o, room, profile);
      profile_valid_ = true;
      for (int k = 0; k < comms::msg::kProfileSize; ++k) {
        // IDL bearing k*10 deg (CCW) is scene bearing -k*10 deg: ray (36 - k) % 36.
        const px::ComfortResult& ray = profile.rays[static_cast<std::size_t>((36 - k) % 36)];
        profile_[k] = static_cast<float>(ray.distance_m);
        profile_valid_ = profile_valid_ && ray.flag == px::ComfortFlag::kOk;
      }
    }
    for (int k = 0; k < comms::msg::kProfileSize; ++k) c.profile[k] = profile_[k];
    const bool all_ok = profile_valid_;
    if (all_ok) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PROFILE_VALID;
  }
  if (control::ns_to_s(control::monotonic_now() - person_.received) > params_.pose_max_age_s) {
    flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PERSON_STALE;
  }
  if (!room_.valid) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_ROOM_UNKNOWN;
  c.flags = flags;
  comfort_writer_.write(c);
}

void CommsBridge::run() {
  const auto base_period = std::chrono::duration<double>(1.0 / params_.base_state_rate_hz);
  const auto comfort_period = std::chrono::duration<double>(1.0 / params_.comfort_rate_hz);
  auto next_base = std::chrono::steady_clock::now();
  auto next_comfort = next_base;
  while (running_.load()) {
    waitset_.wait(2ms);  // short: stop events and liveliness are polled here too
    drain_inputs();
    LoopSnapshot s;
    if (ports_.snapshot.try_get(s)) {
      snapshot_ = s;
      have_snapshot_ = true;
    }
    StopRecord r;
    while (ports_.stop_events.try_pop(r)) publish_stop_event(r);
    const auto now = std::chrono::steady_clock::now();
    if (have_snapshot_ && now >= next_base) {
      publish_base_state(snapshot_);
      next_base += std::chrono::duration_cast<std::chrono::steady_clock::duration>(base_period);
      if (next_base < now) next_base = now;
    }
    if (have_snapshot_ && now >= next_comfort) {
      publish_comfort(snapshot_);
      next_comfort +=
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(comfort_period);
      if (next_comfort < now) next_comfort = now;
    }
  }
}

}  // namespace proxbase::daemon

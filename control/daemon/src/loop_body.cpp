#include "proxbase/daemon/loop_body.hpp"

#include "proxbase/firmware_if/drive_bus.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace proxbase::daemon {

using control::TimeNs;
namespace px = proxemics;

px::RoomPolygon default_room_around(const px::WorldPose& person, double h) noexcept {  // RT
  const px::Vec2 p = px::scene_point_from_rep103({person.x, person.y});
  px::RoomPolygon room{};
  room.vertices[0] = {p.x - h, p.y - h};
  room.vertices[1] = {p.x + h, p.y - h};
  room.vertices[2] = {p.x + h, p.y + h};
  room.vertices[3] = {p.x - h, p.y + h};
  room.count = 4;
  return room;
}

double bearing_from_person(const control::Pose2d& person, double rx, double ry) noexcept {  // RT
  return control::wrap_angle(std::atan2(ry - person.y, rx - person.x) - person.yaw);
}

DaemonLoop::DaemonLoop(const LoopParams& params, firmware_if::CanBus& bus,
                       firmware_if::Cia402Drive& left, firmware_if::Cia402Drive& right,
                       firmware_if::CanopenMaster& master, Ports& ports,
                       const px::ModelSwap<>& models, const px::ComfortConfig& comfort)
    : params_(params),
      bus_(bus),
      drives_{&left, &right},
      link_(left, right, params.supervision),
      safety_(params.watchdog, params.latch, link_),
      master_(master),
      ports_(ports),
      models_(models),
      odometry_(params.odometry),
      controller_(params.controller) {
  std::string error;
  if (!predictor_.configure(comfort, &error)) {
    throw std::invalid_argument("comfort predictor: " + error);
  }
}

void DaemonLoop::read_bus(TimeNs now) noexcept {  // RT
  firmware_if::drain_bus(bus_, frames_, [&](std::span<const firmware_if::CanFrame> frames, int rc) {
    link_.handle_frames(frames, rc, now);
  });
}

void DaemonLoop::take_person(const PersonSample& sample, TimeNs now) noexcept {  // RT
  const bool finite = std::isfinite(sample.pose.x) && std::isfinite(sample.pose.y) &&
                      std::isfinite(sample.pose.yaw);
  if (!finite) {
    // Never steer by it: the last good pose stays, and the approach halts (implausible).
    pose_implausible_until_ = now + control::s_to_ns(params_.watchdog.pose_max_age_s);
    return;
  }
  if (person_.count > 0) {
    const double dt = std::max(control::ns_to_s(sample.received - person_.received), 0.02);
    const double moved = std::hypot(sample.pose.x - person_.pose.x, sample.pose.y - person_.pose.y);
    // A placement between approaches is a new scene, and the tracker may still be settling on
    // the person as an approach begins (a scenario places them as it sends the command); once
    // the approach is under way, no person moves this fast.
    const bool under_way =
        control::is_moving(last_mode_) && now - approach_began_ > control::s_to_ns(params_.watchdog.pose_jump_grace_s);
    if (under_way && moved / dt > params_.watchdog.max_person_speed_mps) {
      pose_implausible_until_ = now + control::s_to_ns(params_.watchdog.pose_max_age_s);
    }
  }
  person_ = sample;
}

void DaemonLoop::take_inputs(TimeNs now) noexcept {  // RT
  PersonSample sample;
  if (ports_.person.try_get(sample)) take_person(sample, now);
  ports_.room.try_get(room_);
  ports_.stop.try_get(stop_);
  ports_.approach.try_get(approach_);
  ports_.liveliness.try_get(liveliness_);

  in_.person.valid = person_.count > 0;
  in_.person.pose = person_.pose;
  in_.person.received = person_.received;
  in_.approach = approach_.request;
  wd_.have_person_pose = in_.person.valid;
  wd_.person_pose_implausible = now < pose_implausible_until_;
  wd_.person_pose_received = person_.received;
  if (liveliness_.alive) stop_publisher_seen_ = true;
  wd_.stop_publisher_alive = liveliness_.alive || !stop_publisher_seen_;  // see run_safety
}

void DaemonLoop::predict() noexcept {  // RT
  in_.comfort = {};
  snap_.comfort_valid = false;
  snap_.comfort_flag = static_cast<std::uint8_t>(px::ComfortFlag::kNoModel);
  scene_.person_valid = in_.person.valid;
  scene_.comfort_flag = snap_.comfort_flag;
  if (!in_.person.valid) return;
  const auto& base = in_.base_pose;
  const double beta = bearing_from_person(person_.pose, base.x, base.y);
  snap_.bearing = beta;
  const px::WorldPose person{person_.pose.x, person_.pose.y, person_.pose.yaw};
  scene_.room = room_.valid ? room_.scene : default_room_around(person, params_.default_room_half_size_m);
  scene_.room_received = room_.valid;
  scene_.person_x = person.x;
  scene_.person_y = person.y;
  scene_.person_yaw = person.yaw;
  scene_.base_x = base.x;
  scene_.base_y = base.y;
  scene_.bearing = beta;
  const auto engine = models_.acquire();  // pinned for this cycle only
  model_version_ = engine->model_version_id();
  const px::ComfortResult r =
      px::comfort_distance_in_world(predictor_, *engine, person, scene_.room, beta);
  snap_.comfort_flag = static_cast<std::uint8_t>(r.flag);
  scene_.comfort_flag = snap_.comfort_flag;
  if (r.flag == px::ComfortFlag::kOk) {
    in_.comfort.valid = true;
    in_.comfort.distance = r.distance_m;
    snap_.comfort_valid = true;
  }
  snap_.comfort_distance = r.distance_m;
}

void DaemonLoop::cycle(const control::CycleInfo& info) noexcept {  // RT
  const TimeNs now = control::monotonic_now();
  const double dt = first_cycle_ ? info.period_s : control::ns_to_s(now - last_now_);
  last_now_ = now;

  read_bus(now);
  link_.feedback(now, bus_.status(), in_, wd_);
  odometry_.update(link_.left_position(), link_.right_position(), dt);
  in_.base_pose = odometry_.pose();

  take_inputs(now);
  if (first_cycle_) {
    safety_.begin(stop_);
    first_cycle_ = false;
  }
  predict();
  safety_.supervise(now, stop_, stop_publisher_seen_, info.consecutive_overruns, wd_, in_);
  track_lateness(info, now);
  controller_.update(now, info.period_s, in_, out_);
  safety_.gate(in_, out_);
  if (shutdown_requested_.load(std::memory_order_acquire)) shutdown_step(now);

  link_.apply(out_);
  link_.write(bus_, now);
  master_.cycle(bus_, now);
  publish(now);
}

void DaemonLoop::safety_cycle() noexcept {  // RT
  if (first_cycle_) return;  // the first periodic cycle takes the history of the mailboxes
  if (!ports_.stop.try_get(stop_)) return;
  const TimeNs now = control::monotonic_now();
  control::ControllerOutputs quick;
  if (!safety_.fast_stop(now, stop_, out_, quick)) return;
  link_.apply(quick);
  link_.write(bus_, now);
  bus_.send(firmware_if::encode_sync());  // the drives act on the RPDO at this SYNC
  ++safety_cycles_;
}

void DaemonLoop::track_lateness(const control::CycleInfo& info, TimeNs now) noexcept {  // RT
  // Braking is planned with the time before a command bites; under load that is longer than
  // the nominal pipeline: the loop wakes late and the drives' TPDOs arrive late. The worst
  // wake-up lateness is held and decays by one period per second so that a burst of load keeps
  // the planner cautious for a while after it.
  const double late = info.deadline > 0 ? std::max(0.0, control::ns_to_s(info.wake - info.deadline)) : 0.0;
  lateness_hold_s_ = std::max(late, lateness_hold_s_ - info.period_s * info.period_s);
  in_.reaction_lateness_s = std::min(1.0, lateness_hold_s_ + link_.feedback_lateness_s(now));
}

void DaemonLoop::shutdown_step(TimeNs now) noexcept {  // RT
  // After the gate: a quick stop it commanded stays one. Otherwise ramp to zero with the Halt
  // bit (category 2) until both drives report standstill, then disable; each phase at most
  // kShutdownPhaseS, and shutdown_done() once both drives left Operation Enabled (or the
  // second phase ran out).
  using control::DriveCommand;
  if (shutdown_phase_ == 0) {
    shutdown_phase_ = 1;
    shutdown_phase_since_ = now;
  }
  const bool still = std::abs(drives_[0]->velocity_mps()) < 1e-3 &&
                     std::abs(drives_[1]->velocity_mps()) < 1e-3;
  const bool off = drives_[0]->state() != firmware_if::Cia402State::kOperationEnabled &&
                   drives_[1]->state() != firmware_if::Cia402State::kOperationEnabled;
  const bool phase_over = now - shutdown_phase_since_ > control::s_to_ns(kShutdownPhaseS);
  if (shutdown_phase_ == 1 && (still || phase_over)) {
    shutdown_phase_ = 2;
    shutdown_phase_since_ = now;
  } else if (shutdown_phase_ == 2 && (off || phase_over)) {
    shutdown_done_.store(true, std::memory_order_release);
  }
  if (out_.command != DriveCommand::kQuickStop) {
    out_.command = shutdown_phase_ == 1 ? DriveCommand::kHalt : DriveCommand::kDisable;
  }
  out_.left_velocity = out_.right_velocity = 0.0;
}

double DaemonLoop::speed_at_trigger() const noexcept {  // RT
  // Not the odometry step speed: that is ds/dt of THIS cycle, 0 whenever the drives' TPDOs
  // answering the last SYNC have not arrived yet (late in a loaded or single-CPU guest; the next
  // cycle then sees two steps), so a stop taken in such a cycle recorded 0 m/s at speed.
  // The drives' reported velocities are held from their last TPDO (one SYNC old): at most the
  // true speed while the ramp accelerates, at least it while it decelerates. The speed commanded
  // in the previous cycle is what the drives' ramps were heading for: at least the true speed
  // while accelerating. Their maximum is therefore never below the speed the base had when
  // the stop was taken, which is what the stop-distance bound needs.
  const double measured =
      0.5 * (drives_[0]->velocity_mps() + drives_[1]->velocity_mps());
  return std::max(std::abs(measured), std::abs(previous_commanded_speed_));
}

void DaemonLoop::publish(TimeNs now) noexcept {  // RT
  using control::ControllerMode;
  const bool stopping = out_.mode == ControllerMode::kHalting ||
                        out_.mode == ControllerMode::kQuickStopping;
  if (stopping && last_mode_ != out_.mode) {
    trigger_speed_ = speed_at_trigger();
    trigger_scene_ = scene_;  // predict() ran earlier in this cycle
  }
  if (control::is_moving(out_.mode) && !control::is_moving(last_mode_)) approach_began_ = now;
  last_mode_ = out_.mode;
  previous_commanded_speed_ = 0.5 * (out_.left_velocity + out_.right_velocity);

  if (out_.stop_event_ready) {
    record_ = {};
    record_.event = out_.stop_event;
    record_.commanded_bearing = approach_.bearing;
    record_.trial_id = approach_.trial_id;
    record_.approach_sender_sequence = approach_.sender_sequence;
    record_.trigger_speed = static_cast<float>(trigger_speed_);
    record_.model_version = model_version_;
    record_.person_yaw = person_.pose.yaw;
    record_.trigger_scene = trigger_scene_;
    std::memcpy(record_.person_id, person_.person_id, sizeof record_.person_id);
    if (out_.stop_event.reason == control::StopReason::kStopSignal) {
      std::memcpy(record_.stop_source, stop_.source, sizeof record_.stop_source);
      record_.stop_sender_stamp_ns = stop_.sender_stamp_ns;
    }
    pending_record_ = true;
  }
  // A full queue keeps the record for the next cycle (an event is never dropped silently).
  if (pending_record_ && ports_.stop_events.try_push(record_)) pending_record_ = false;

  snap_.now = now;
  snap_.base_pose = in_.base_pose;
  snap_.linear_velocity = odometry_.linear_velocity();
  snap_.angular_velocity = odometry_.angular_velocity();
  snap_.commanded_linear_velocity = 0.5 * (out_.left_velocity + out_.right_velocity);
  snap_.mode = out_.mode;
  snap_.command = out_.command;
  snap_.stop_reason = out_.stop_reason;
  snap_.watchdog_reason = in_.watchdog.reason;
  snap_.latch = in_.latch;
  for (int i = 0; i < 2; ++i) {
    const auto& d = *drives_[i];
    snap_.wheel_velocity[i] = d.velocity_mps();
    snap_.drive_state[i] = static_cast<std::uint8_t>(d.state());
    snap_.drive_statusword[i] = d.statusword();
    snap_.drive_emcy_code[i] = d.last_emcy_code();
    snap_.drive_fault[i] = d.has_fault();
    snap_.drive_nmt_state[i] = static_cast<std::uint8_t>(d.nmt_state());
    snap_.drive_heartbeat_seen[i] = d.heartbeat_seen();
    snap_.drive_feedback_age_s[i] =
        d.has_feedback() ? std::min(control::ns_to_s(d.feedback_age_ns(now)), 3600.0) : -1.0;
    snap_.drive_feedback_fresh[i] = link_.feedback_fresh(i);
  }
  snap_.reset_refusal = safety_.reset_refusal();
  snap_.dead_man = params_.watchdog.dead_man;
  snap_.min_person_distance = params_.controller.min_person_distance;

  snap_.stop_publisher_alive = liveliness_.alive;
  snap_.person_valid = in_.person.valid;
  snap_.person_stale = in_.watchdog.reason == control::StopReason::kPersonPoseStale;
  snap_.person_distance = in_.person.valid ? out_.distance_to_person : 0.0;
  snap_.model_version = model_version_;
  snap_.approach_sender_sequence = approach_.sender_sequence;
  ports_.snapshot.try_set(snap_);
}

}  // namespace proxbase::daemon

#include "proxbase/daemon/comms_bridge.hpp"

#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "proxbase/common/angles.hpp"
#include "proxbase/comms/qos.hpp"
#include "proxbase/daemon/loop_body.hpp"
#include "proxbase/daemon/message_adapters.hpp"

namespace proxbase::daemon {

namespace msg = comms::msg;
namespace px = proxemics;
using control::StopReason;
using namespace std::chrono_literals;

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
    // Own clock: the release debounce's start.
    take_stop(stop, control::monotonic_now(), stop_);
    stop_changed = true;
    stop_taken = true;
    liveliness_.clear_deadline_missed();
  }
  msg::Reset reset{};
  while (reset_reader_.take(reset)) {
    take_reset(reset, stop_);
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
    // Own clock, never the sender's stamp.
    person_ = person_sample(pose, control::monotonic_now(), person_.count + 1);
    ports_.person.try_set(person_);
    const std::string_view id = comms::get_string(person_.person_id);
    if (person_listener_ && id != last_person_id_) {
      last_person_id_.assign(id);
      person_listener_(id);
    }
  }

  msg::Room room{};
  while (room_reader_.take(room)) {
    if (!room_sample(room, room_)) {
      std::fprintf(stderr, "proxbase run: Room ignored: vertex_count %u not in 3..%d\n",
                   room.vertex_count, comms::msg::kRoomMaxVertices);
      continue;
    }
    ports_.room.try_set(room_);
  }

  msg::ApproachCommand cmd{};
  while (approach_reader_.take(cmd)) {
    if (!approach_sample(cmd, params_.max_speed, approach_count_ + 1, approach_)) {
      std::fprintf(stderr, "proxbase run: ApproachCommand %u refused (speed_limit %g, policy %u)\n",
                   cmd.sequence_number, static_cast<double>(cmd.speed_limit), cmd.halt_policy);
      continue;
    }
    ++approach_count_;
    ports_.approach.try_set(approach_);
  }

  const auto live = liveliness_.status();
  ports_.liveliness.try_set(
      LivelinessSample{live.state == comms::LivelinessMonitor::State::kAlive});
}

void CommsBridge::publish_base_state(const LoopSnapshot& s) {
  base_state_writer_.write(
      base_state_message(s, secure_, params_.loop_period_s, stats_, comms::now_stamp()));
}

void CommsBridge::publish_stop_event(const StopRecord& r) {
  const control::StopEvent& e = r.event;
  const std::int64_t mono_to_real =
      comms::to_nanoseconds(comms::now_stamp()) - control::monotonic_now();
  const msg::StopEvent m =
      stop_event_message(r, room_, params_.default_room_half_size_m, mono_to_real);
  const double beta = m.bearing;
  if (stop_event_writer_.write(m)) ++events_published_;
  std::fprintf(stderr,
               "proxbase run: stop event #%u: %s (cat %d), stop distance %.3f m, predicted comfort "
               "%.3f m, bearing %.1f deg\n",
               e.sequence, control::to_string(e.reason), static_cast<int>(e.category),
               e.stop_distance, e.comfort_distance, rad_to_deg(beta));
  if (e.reason == control::StopReason::kNoComfortPrediction) {
    const TriggerScene& t = r.trigger_scene;
    std::fprintf(stderr, "proxbase run: stop event #%u: no prediction because: %s\n", e.sequence,
                 t.person_valid ? proxemics::to_string(static_cast<proxemics::ComfortFlag>(t.comfort_flag))
                                : "no person pose received");
    if (t.person_valid) {
      // The cycle's inputs, exactly, so the ray can be replayed through the predictor offline.
      std::string room;
      for (int i = 0; i < t.room.count && i < proxemics::kMaxRoomVertices; ++i) {
        char v[64];
        std::snprintf(v, sizeof v, " %.17g,%.17g", t.room.vertices[static_cast<std::size_t>(i)].x,
                      t.room.vertices[static_cast<std::size_t>(i)].y);
        room += v;
      }
      std::fprintf(stderr, "proxbase run: stop event #%u: predictor inputs: person %.17g %.17g yaw "
                   "%.17g, base %.17g %.17g, bearing %.17g rad, room (%s, scene frame)%s\n",
                   e.sequence, t.person_x, t.person_y, t.person_yaw, t.base_x, t.base_y, t.bearing,
                   t.room_received ? "received" : "default", room.c_str());
    }
  }
  if (e.reason == control::StopReason::kCanError && !params_.can_interface.empty()) {
    // Error frames, bus-off or the interface gone down: say which bus, as at start-up.
    std::fprintf(stderr, "proxbase run: stop event #%u: the drive bus, CAN interface '%s' (key "
                 "'can.interface'), reported errors, bus-off or went down; check the wiring, the "
                 "termination and the adapter, then Reset\n",
                 e.sequence, params_.can_interface.c_str());
  }
}

void CommsBridge::publish_comfort(const LoopSnapshot& s) {
  if (person_.count == 0) return;
  msg::ComfortRadius c{};
  c.stamp = comms::now_stamp();
  comms::set_string(c.person_id, comms::get_string(person_.person_id));
  const double beta = bearing_from_person(person_.pose, s.base_pose.x, s.base_pose.y);
  c.bearing = static_cast<float>(beta);
  c.threshold = predictor_.config().tau;
  const px::WorldPose person{person_.pose.x, person_.pose.y, person_.pose.yaw};
  const px::RoomPolygon room =
      room_.valid ? room_.scene : default_room_around(person, params_.default_room_half_size_m);
  std::uint16_t flags = 0;
  {
    const auto engine = models_.acquire();
    c.model_version = engine->model_version_id();
    comms::set_string(c.model_owner, engine.label());
    const px::ComfortResult r = px::comfort_distance_in_world(predictor_, *engine, person, room, beta);
    c.radius = static_cast<float>(r.distance_m);
    if (r.flag == px::ComfortFlag::kOk) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_RADIUS_VALID;
    if (r.flag == px::ComfortFlag::kNeverComfortable) flags |= proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_NEVER_COMFORTABLE;
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_profile_) {
      next_profile_ = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(1.0 / params_.profile_rate_hz));
      px::ComfortProfile profile;
      profile_valid_ = px::comfort_profile_in_world(predictor_, *engine, person, room, profile, profile_);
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

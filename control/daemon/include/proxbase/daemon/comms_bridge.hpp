// CommsBridge: the daemon's comms thread (non-RT), the DDS I/O side of the daemon; what a
// message means for the loop is message_adapters.hpp's. DDS readers -> Ports mailboxes, stamped with
// the daemon's own CLOCK_MONOTONIC receive time; Ports -> DDS writers: BaseState (~50 Hz),
// every StopEvent (with the full scenario and features), ComfortRadius (25 Hz while a person is
// tracked; the 36-bearing profile computed here with this thread's own ComfortPredictor).
// Dead-man: a LivelinessMonitor on the Stop reader feeds Ports::liveliness.
// Stop and Reset have a thread of their own (the stop fast path): it waits on those two readers
// only, so a Stop is never queued behind this side's other work (a comfort profile takes
// milliseconds), owns Ports::stop (its one writer) and wakes the RT loop for an immediate safety
// cycle. It runs SCHED_FIFO just below the RT loop when permitted.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <string_view>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>

#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/liveliness_monitor.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/daemon/message_adapters.hpp"
#include "proxbase/daemon/ports.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/model_swap.hpp"

namespace proxbase::daemon {

struct CommsParams {
  double base_state_rate_hz = 50.0;
  double comfort_rate_hz = 25.0;
  // The 36-bearing profile costs 36 ray scans: recomputed at this rate and re-sent with every
  // ComfortRadius in between (the radius along the current bearing is fresh every message).
  double profile_rate_hz = 5.0;
  double pose_max_age_s = 0.5;  // s, for FLAG_PERSON_STALE
  double loop_period_s = 0.005;
  double default_room_half_size_m = 5.0;
  double max_speed = 0.33;      // m/s, ApproachCommand speed limits are capped to this
  std::string can_interface;    // can.interface, named when the drive bus stops the base
};

class CommsBridge {
 public:
  CommsBridge(const comms::Participant& participant, Ports& ports,
              const proxemics::ModelSwap<>& models, const proxemics::ComfortConfig& comfort,
              const CommsParams& params, const control::LoopStats* stats);
  ~CommsBridge();
  // The RT loop to wake for an immediate safety cycle whenever a Stop arrives (the stop fast
  // path), and the SCHED_FIFO priority of the stop thread (0 = default scheduler); set before
  // start(). nullptr: the Stop waits for the next period.
  void set_rt_waker(control::RtLoop* loop, int stop_thread_priority = 0) noexcept {
    rt_waker_ = loop;
    stop_thread_priority_ = stop_thread_priority;
  }
  // Called on this bridge's thread whenever PersonPose names a different person than before
  // (the per-person model choice, ModelWatcher::select_person_from_non_rt); set before start().
  void set_person_listener(std::function<void(std::string_view person_id)> listener) {
    person_listener_ = std::move(listener);
  }
  void start();
  void stop();

  std::uint64_t stop_events_published() const noexcept { return events_published_.load(); }

 private:
  void run();
  void run_stops();
  void drain_stops();
  void drain_inputs();
  void publish_base_state(const LoopSnapshot& s);
  void publish_stop_event(const StopRecord& r);
  void publish_comfort(const LoopSnapshot& s);

  Ports& ports_;
  const proxemics::ModelSwap<>& models_;
  CommsParams params_;
  const control::LoopStats* stats_;
  bool secure_;  // BaseState.dds_security
  proxemics::ComfortPredictor predictor_;
  comms::LivelinessMonitor liveliness_;
  comms::Reader<comms::msg::Stop> stop_reader_;
  comms::Reader<comms::msg::Reset> reset_reader_;
  comms::Reader<comms::msg::PersonPose> person_reader_;
  comms::Reader<comms::msg::Room> room_reader_;
  comms::Reader<comms::msg::ApproachCommand> approach_reader_;
  comms::Writer<comms::msg::BaseState> base_state_writer_;
  comms::Writer<comms::msg::StopEvent> stop_event_writer_;
  comms::Writer<comms::msg::ComfortRadius> comfort_writer_;
  comms::WaitSet waitset_;

  // Latest inputs as this thread knows them (the scenario of StopEvents, ComfortRadius).
  PersonSample person_{};
  RoomSample room_{};
  StopSample stop_{};
  ApproachSample approach_{};
  std::uint32_t approach_count_ = 0;
  LoopSnapshot snapshot_{};
  bool have_snapshot_ = false;
  float profile_[proxemics::kProfileBearings] = {};
  bool profile_valid_ = false;
  std::chrono::steady_clock::time_point next_profile_{};

  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> events_published_{0};
  std::thread thread_;
  control::RtLoop* rt_waker_ = nullptr;
  std::function<void(std::string_view)> person_listener_;
  std::string last_person_id_;
  int stop_thread_priority_ = 0;
  comms::WaitSet stop_waitset_;
  std::thread stop_thread_;
};

}  // namespace proxbase::daemon

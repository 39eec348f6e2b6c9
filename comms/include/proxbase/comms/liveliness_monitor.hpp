// Dead-man detection on the stop topic: attach a LivelinessMonitor to the Reader<msg::Stop> and
// it tracks whether any stop publisher is alive, from LIVELINESS_CHANGED (the publisher's
// MANUAL_BY_TOPIC lease, qos::stop) and, if the topic has a deadline, REQUESTED_DEADLINE_MISSED.
//
//   LivelinessMonitor monitor;
//   Reader<msg::Stop> stops(participant, qos::stop(), topic::kStop, &monitor);
//   if (monitor.status().state == LivelinessMonitor::State::kLost) -> treat as a stop (dead-man)
//
// Callbacks arrive on Cyclone's threads; status() is cheap but takes a mutex: not for the RT
// thread (copy the status into a mailbox on the comms thread).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "proxbase/comms/endpoint.hpp"

namespace proxbase::comms {

class LivelinessMonitor final : public ReaderListener {
 public:
  enum class State : std::uint8_t {
    kNeverSeen,  // no stop publisher has been alive yet
    kAlive,      // at least one stop publisher's lease is alive
    kLost,       // every stop publisher that was alive has lost its lease (or vanished)
  };
  struct Status {
    State state = State::kNeverSeen;
    std::int32_t alive_writers = 0;              // writers whose lease is alive
    std::chrono::steady_clock::time_point since; // when `state` was entered (receiver's clock)
    std::uint64_t lost_events = 0;               // transitions to kLost so far
    // Deadline (only when the topic has one): set on the first miss while alive; repeats of the
    // same miss (Cyclone reports a dead writer's instance again every period) are only counted.
    bool deadline_missed = false;
    std::uint64_t deadline_missed_total = 0;     // Cyclone's total_count
  };

  LivelinessMonitor();

  Status status() const;
  // Blocks until status().state == state or the timeout passes; true if reached.
  bool wait_for(State state, std::chrono::nanoseconds timeout) const;
  // Call when a sample from the publisher arrived, so a later deadline miss is reported anew.
  void clear_deadline_missed();

  void on_liveliness_changed(const dds_liveliness_changed_status_t& status) override;
  void on_requested_deadline_missed(
      const dds_requested_deadline_missed_status_t& status) override;

 private:
  void enter(State state);  // with mutex_ held

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  Status status_;
};

const char* to_string(LivelinessMonitor::State state);

}  // namespace proxbase::comms

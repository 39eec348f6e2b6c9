// A stop source (tablet, voice front-end, operator console, the simulated user): publishes Stop
// and Reset with increasing sequence numbers and keeps its dead-man lease alive from a
// background thread, so a receiver with dead-man mode on halts the base if this process dies.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "proxbase/comms/endpoint.hpp"

namespace proxbase::comms {

class StopPublisher {
 public:
  struct Options {
    std::string source = "operator";  // Stop_.source / Reset_.source
    std::chrono::nanoseconds lease = qos::kDefaultStopLease;  // must match the readers' qos::stop
    std::string stop_topic = topic::kStop;
    std::string reset_topic = topic::kReset;
  };

  StopPublisher(const Participant& participant, Options options);
  ~StopPublisher();  // stops the heartbeat; readers then see the lease lapse
  StopPublisher(const StopPublisher&) = delete;
  StopPublisher& operator=(const StopPublisher&) = delete;

  bool stop();   // publishes a Stop (stamp now, next sequence number)
  bool reset();  // publishes a Reset
  Writer<msg::Stop>& stop_writer() { return stop_writer_; }
  Writer<msg::Reset>& reset_writer() { return reset_writer_; }

 private:
  void heartbeat_loop(std::chrono::nanoseconds period);

  Options options_;
  Writer<msg::Stop> stop_writer_;
  Writer<msg::Reset> reset_writer_;
  std::uint32_t stop_sequence_ = 0;
  std::uint32_t reset_sequence_ = 0;
  std::atomic<bool> running_{true};
  std::thread heartbeat_;
};

}  // namespace proxbase::comms

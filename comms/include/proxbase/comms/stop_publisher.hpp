// A stop source (tablet, voice front-end, operator console, the simulated user): publishes Stop
// and Reset with increasing sequence numbers and keeps its dead-man lease alive, so a receiver
// with dead-man mode on halts the base if this process dies. Who keeps it alive:
//   - Liveliness::kOwnThread: a background thread of its own (tools, the simulated user);
//   - Liveliness::kByCaller: nothing but assert_alive(), called by the thread that receives and
//     sends the Stops (the companion's I/O loop). That thread hung is then a lapsed lease, and
//     the daemon's dead-man trips, however alive the rest of the process is.
// stop() and assert_alive() are for one thread; reset() may be called from another.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <thread>

#include "proxbase/comms/endpoint.hpp"

namespace proxbase::comms {

class StopPublisher {
 public:
  enum class Liveliness { kOwnThread, kByCaller };
  struct Options {
    std::string source = "operator";  // Stop_.source / Reset_.source
    Liveliness liveliness = Liveliness::kOwnThread;  // kByCaller: assert_alive() at lease / 4
    std::chrono::nanoseconds lease = qos::kDefaultStopLease;  // must match the readers' qos::stop
    std::string stop_topic = topic::kStop;
    std::string reset_topic = topic::kReset;
  };

  StopPublisher(const Participant& participant, Options options);
  ~StopPublisher();  // stops the heartbeat; readers then see the lease lapse
  StopPublisher(const StopPublisher&) = delete;
  StopPublisher& operator=(const StopPublisher&) = delete;

  bool stop();   // publishes a Stop (stamp now, next sequence number)
  bool stop(std::string_view source);  // ... naming another source (Stop_.source)
  bool reset();  // publishes a Reset
  void assert_alive();  // renews the lease (kByCaller)
  std::chrono::nanoseconds lease() const noexcept { return options_.lease; }
  Writer<msg::Stop>& stop_writer() { return stop_writer_; }
  Writer<msg::Reset>& reset_writer() { return reset_writer_; }

 private:
  void heartbeat_loop(std::chrono::nanoseconds period);

  Options options_;
  Writer<msg::Stop> stop_writer_;
  Writer<msg::Reset> reset_writer_;
  std::atomic<std::uint32_t> stop_sequence_{0};
  std::atomic<std::uint32_t> reset_sequence_{0};
  std::atomic<bool> running_{true};
  std::thread heartbeat_;
};

}  // namespace proxbase::comms

#include "proxbase/comms/stop_publisher.hpp"

#include <utility>

namespace proxbase::comms {

StopPublisher::StopPublisher(const Participant& participant, Options options)
    : options_(std::move(options)),
      stop_writer_(participant, qos::stop(options_.lease), options_.stop_topic),
      reset_writer_(participant, qos::reset(), options_.reset_topic) {
  // Assert well inside the lease so one late wake-up or a lost heartbeat never lapses it.
  if (options_.liveliness == Liveliness::kOwnThread) {
    heartbeat_ = std::thread([this, period = options_.lease / 4] { heartbeat_loop(period); });
  } else {
    stop_writer_.assert_liveliness();
  }
}

StopPublisher::~StopPublisher() {
  running_.store(false);
  if (heartbeat_.joinable()) heartbeat_.join();
}

void StopPublisher::assert_alive() { stop_writer_.assert_liveliness(); }

void StopPublisher::heartbeat_loop(std::chrono::nanoseconds period) {
  while (running_.load()) {
    stop_writer_.assert_liveliness();
    std::this_thread::sleep_for(period);
  }
}

bool StopPublisher::stop() { return stop(options_.source); }

bool StopPublisher::stop(std::string_view source) {
  msg::Stop s{};
  s.stamp = now_stamp();
  set_string(s.source, source);
  s.sequence_number = ++stop_sequence_;
  return stop_writer_.write(s);
}

bool StopPublisher::reset() {
  msg::Reset r{};
  r.stamp = now_stamp();
  set_string(r.source, options_.source);
  r.sequence_number = ++reset_sequence_;
  return reset_writer_.write(r);
}

}  // namespace proxbase::comms

// A separate DDS participant for tests that need more than one identity (Cyclone runs every
// participant of a process as the first one's identity): it joins a domain as a given identity of
// a PKI, or without security, does one thing and reports it on stdout.
//
//   dds_peer DOMAIN PKI_DIR|off IDENTITY ACTION [SECONDS]
//   ACTION: hold-stop-source | stop | reset | approach | pose | read-stop-events | read-base-state
//   (pose: a PersonPose of "sim_person" at (3.5, 0) m, 30 Hz for SECONDS)
//
// Lines: "matched N" (readers or writers matched within the wait), "sent", "received N",
// "latched 0|1", "ready". Exit: 0 done, 3 the participant was refused, 4 the endpoint was refused
// (e.g. no permission), 2 bad arguments.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <exception>
#include <memory>
#include <string>
#include <thread>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/participant.hpp"
#include "proxbase/comms/stop_publisher.hpp"

namespace pc = proxbase::comms;
using namespace std::chrono_literals;

namespace {

template <class W>
void wait_matched(W& writer, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (writer.matched_readers() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  std::printf("matched %d\n", writer.matched_readers());
  std::fflush(stdout);
}

int act(const pc::Participant& p, const std::string& action, int seconds) {
  if (action == "hold-stop-source") {
    pc::StopPublisher publisher(p, {.source = "dds_peer"});
    std::printf("ready\n");
    std::fflush(stdout);
    for (;;) std::this_thread::sleep_for(1s);
  }
  if (action == "stop" || action == "reset") {
    pc::StopPublisher publisher(p, {.source = "dds_peer"});
    if (action == "stop") {
      wait_matched(publisher.stop_writer(), std::chrono::seconds(seconds));
      publisher.stop();
    } else {
      wait_matched(publisher.reset_writer(), std::chrono::seconds(seconds));
      publisher.reset();
    }
    std::printf("sent\n");
    std::fflush(stdout);
    std::this_thread::sleep_for(1s);  // reliable delivery completes before the process ends
    return 0;
  }
  if (action == "approach") {
    pc::Writer<pc::msg::ApproachCommand> writer(p);
    wait_matched(writer, std::chrono::seconds(seconds));
    pc::msg::ApproachCommand c{};
    c.stamp = pc::now_stamp();
    pc::set_string(c.person_id, "p1");
    c.bearing = 0.0f;
    c.start_distance = 2.0f;
    c.speed_limit = 0.3f;
    c.min_distance = 0.01f;
    c.halt_policy = static_cast<std::uint8_t>(pc::msg::HaltPolicy::kHaltOnUserStop);
    c.sequence_number = 9001;
    writer.write(c);
    std::printf("sent\n");
    std::fflush(stdout);
    std::this_thread::sleep_for(1s);
    return 0;
  }
  if (action == "pose") {
    pc::Writer<pc::msg::PersonPose> writer(p);
    std::printf("writing\n");
    std::fflush(stdout);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    int matched = 0;
    while (std::chrono::steady_clock::now() < deadline) {
      pc::msg::PersonPose pose{};
      pose.stamp = pc::now_stamp();
      pc::set_string(pose.person_id, "sim_person");
      pose.x = 3.5;
      pose.yaw = 3.14159;
      writer.write(pose);
      matched = std::max(matched, writer.matched_readers());
      std::this_thread::sleep_for(33ms);
    }
    std::printf("matched %d\nsent\n", matched);
    return 0;
  }
  if (action == "read-stop-events" || action == "read-base-state") {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    int received = 0, matched = 0, latched = -1;
    if (action == "read-stop-events") {
      pc::Reader<pc::msg::StopEvent> reader(p);
      pc::msg::StopEvent e{};
      while (std::chrono::steady_clock::now() < deadline) {
        reader.wait(50ms);
        while (reader.take(e)) ++received;
        matched = std::max(matched, reader.matched_writers());
      }
    } else {
      pc::Reader<pc::msg::BaseState> reader(p);
      pc::msg::BaseState b{};
      while (std::chrono::steady_clock::now() < deadline) {
        reader.wait(50ms);
        while (reader.take(b)) {
          ++received;
          latched = b.stop_latched ? 1 : 0;
        }
        matched = std::max(matched, reader.matched_writers());
      }
    }
    std::printf("matched %d\nreceived %d\nlatched %d\n", matched, received, latched);
    return 0;
  }
  std::fprintf(stderr, "dds_peer: unknown action '%s'\n", action.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: dds_peer DOMAIN PKI_DIR|off IDENTITY ACTION [SECONDS]\n");
    return 2;
  }
  pc::use_default_config_if_unset();
  const auto domain = static_cast<std::uint32_t>(std::atoi(argv[1]));
  const std::string pki = argv[2];
  const pc::SecuritySettings security = pki == "off" ? pc::insecure()
                                                     : pc::SecuritySettings{true, pki, argv[3]};
  const int seconds = argc > 5 ? std::atoi(argv[5]) : 5;
  std::unique_ptr<pc::Participant> participant;
  try {
    participant = std::make_unique<pc::Participant>(domain, security);
  } catch (const std::exception& e) {
    std::printf("participant refused: %s\n", e.what());
    return 3;
  }
  try {
    return act(*participant, argv[4], seconds);
  } catch (const std::exception& e) {
    std::printf("endpoint refused: %s\n", e.what());
    return 4;
  }
}

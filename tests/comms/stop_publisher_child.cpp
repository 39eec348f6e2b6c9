// Test helper: a stop source in its own process. Usage: comms_stop_publisher_child DOMAIN [STOP]
// Keeps its liveliness lease alive (and optionally publishes one Stop) until it is killed.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/stop_publisher.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DOMAIN [stop]\n", argv[0]);
    return 2;
  }
  using namespace proxbase::comms;
  use_default_config_if_unset();
  Participant participant(static_cast<std::uint32_t>(std::atoi(argv[1])), insecure());
  StopPublisher publisher(participant, {.source = "child"});
  if (argc > 2 && std::strcmp(argv[2], "stop") == 0) {
    publisher.stop();
  }
  std::printf("ready\n");
  std::fflush(stdout);
  for (;;) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

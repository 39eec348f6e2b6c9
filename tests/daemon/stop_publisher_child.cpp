// Child process for the dead-man HIL test: a StopPublisher (keeps its liveliness lease alive)
// that the test SIGKILLs. Prints "ready" once its writers exist.
#include <chrono>
#include <cstdio>
#include <thread>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/participant.hpp"
#include "proxbase/comms/stop_publisher.hpp"

int main() {
  proxbase::comms::use_default_config_if_unset();
  proxbase::comms::Participant participant(0);
  proxbase::comms::StopPublisher::Options options;
  options.source = "deadman_child";
  proxbase::comms::StopPublisher publisher(participant, options);
  std::printf("ready\n");
  std::fflush(stdout);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
}

// The command plane under attack, end to end on real vcan in the HIL rig (UML): the daemon
// process on config/robot.yaml with DDS Security on (the rig's throw-away PKI). After the
// person's Stop has latched the base mid-approach, intruders try what was open before security: a
// participant of another PKI and one without credentials send Reset, an ApproachCommand with
// min_distance 0.01 m, and a second PersonPose of the same person 3.5 m away. None of it reaches
// the daemon: the base stays latched where it stopped, the person stays where the tracker has
// them, and only the companion's Reset releases the latch.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/hil_sim/hil_rig.hpp"
#include "test_pki.hpp"

namespace {

using namespace std::chrono_literals;
using namespace proxbase;
namespace fs = std::filesystem;

struct Peer {
  Peer(std::uint32_t domain, const std::string& pki, const std::string& identity,
       const std::string& action, int seconds) {
    child.start({PROXBASE_DDS_PEER_EXE, std::to_string(domain), pki, identity, action,
                 std::to_string(seconds)},
                "  [" + std::string(pki == "off" ? "no credentials" : pki.find("rogue") != std::string::npos ? "rogue " : "") +
                    (pki == "off" ? "" : identity) + " " + action + "] ",
                true);
  }
  std::string finish(std::chrono::seconds timeout = 120s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (child.running() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
    status = child.stop(1000ms);
    std::string out;
    for (const auto& l : child.lines()) out += l + "\n";
    return out;
  }
  hil_sim::ChildProcess child;
  int status = -1;
};

TEST(SecurityHil, intruders_cannot_release_a_latched_stop_drive_the_base_or_move_the_person) {
  const fs::path out = fs::temp_directory_path() / ("security_hil_" + std::to_string(::getpid()));
  fs::remove_all(out);
  hil_sim::RigOptions o;
  o.config_path = PROXBASE_SOURCE_DIR "/config/robot.yaml";
  o.out_dir = out.string();
  o.loop_rate_hz = 50;
  o.log_prefix = "security";
  o.daemon_overrides = hil_sim::starved_guest_overrides();
  hil_sim::HilRig rig(o);
  ASSERT_EQ(rig.start(), 0);
  ASSERT_TRUE(rig.security().enabled);
  const std::string pki = rig.security().pki_dir;
  auto& link = rig.link();
  ASSERT_TRUE(link.state().dds_security) << "the daemon does not report DDS Security on";

  ASSERT_TRUE(rig.place_person_ahead(0.0, 2.0, {}));
  ASSERT_TRUE(link.wait_person_at(2.0, 0.05, 30s));
  link.approach(0.0, 2.0, 0.2, /*halt_at_comfort=*/false, 1);
  const auto moving_deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < moving_deadline &&
         std::abs(link.state().linear_velocity) < 0.05f) {
    link.drain();
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_GT(std::abs(link.state().linear_velocity), 0.05f) << "the approach did not start";
  std::this_thread::sleep_for(1s);
  // The person presses Stop on their tablet (the companion identity of the robot's PKI).
  Peer stop(rig.domain(), pki, "companion", "stop", 30);
  const std::string stop_out = stop.finish();
  ASSERT_NE(stop_out.find("matched 1"), std::string::npos) << stop_out;
  const auto rest_deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < rest_deadline &&
         !(link.state().stop_latched && std::abs(link.state().linear_velocity) < 0.002f)) {
    link.drain();
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(link.state().stop_latched);
  const double latched_at = rig.person().distance_to_robot();
  const float tracked = link.state().person_distance;
  std::printf("security: latched by the companion's Stop %.3f m from the person\n", latched_at);

  // Intruders, all at once, for 20 s.
  const std::string rogue = proxbase::testing::rogue_pki();
  std::vector<std::unique_ptr<Peer>> intruders;
  for (const char* action : {"reset", "approach"}) {
    intruders.push_back(std::make_unique<Peer>(rig.domain(), rogue, "companion", action, 20));
    intruders.push_back(std::make_unique<Peer>(rig.domain(), "off", "-", action, 20));
  }
  intruders.push_back(std::make_unique<Peer>(rig.domain(), rogue, "tracker", "pose", 20));
  intruders.push_back(std::make_unique<Peer>(rig.domain(), "off", "-", "pose", 20));
  double closest = latched_at;
  float max_tracked_error = 0.0f;
  bool released = false;
  while (std::any_of(intruders.begin(), intruders.end(), [](auto& p) { return p->child.running(); })) {
    link.drain();
    released = released || !link.state().stop_latched;
    closest = std::min(closest, rig.person().distance_to_robot());
    max_tracked_error = std::max(max_tracked_error, std::abs(link.state().person_distance - tracked));
    std::this_thread::sleep_for(20ms);
  }
  for (auto& p : intruders) {
    const std::string text = p->finish();
    EXPECT_NE(text.find("matched 0"), std::string::npos) << text;
  }
  link.drain();
  EXPECT_FALSE(released) << "an intruder released the latched stop";
  EXPECT_TRUE(link.state().stop_latched);
  EXPECT_GT(closest, latched_at - 0.01) << "the base moved toward the person";
  EXPECT_LT(max_tracked_error, 0.1f) << "a spoofed PersonPose replaced the tracked person";
  std::printf("security: after 20 s of intruders: latched %d, closest %.3f m, tracked person "
              "moved at most %.3f m\n", link.state().stop_latched, closest, max_tracked_error);

  // The companion's Reset releases it.
  std::this_thread::sleep_for(500ms);
  Peer reset(rig.domain(), pki, "companion", "reset", 30);
  reset.finish();
  const auto release_deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < release_deadline && link.state().stop_latched) {
    link.drain();
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_FALSE(link.state().stop_latched) << "the companion's Reset did not release the latch";
  rig.stop();
  if (std::getenv("PROXBASE_KEEP_TEST_DIR") == nullptr) fs::remove_all(out);
}

}  // namespace

// DDS Security with Cyclone's real plugins, host loopback: the daemon runs in this process (on
// the in-process bus with simulated drives) as the 'in-process' identity of a throw-away PKI;
// other identities are separate processes (dds_peer: Cyclone runs every participant of a
// process as the first one's identity). What a rogue, an unprivileged or an unauthenticated
// participant tries never reaches the loop; a credential that is expired, tampered with or
// signed by the wrong CA refuses start naming the file.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/stop_publisher.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"
#include "sim_fixture.hpp"
#include "test_model.hpp"
#include "test_pki.hpp"

namespace {

using namespace proxbase;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace msg = comms::msg;
using proxbase::testing::rogue_pki;
using proxbase::testing::test_pki;

struct PeerResult {
  int exit_code = -1;
  std::vector<std::string> lines;
  bool said(const std::string& text) const {
    for (const auto& l : lines) {
      if (l.find(text) != std::string::npos) return true;
    }
    return false;
  }
  std::string all() const {
    std::string s;
    for (const auto& l : lines) s += l + "\n";
    return s;
  }
};

// A dds_peer run in the background; result() waits for its end.
class Peer {
 public:
  Peer(std::uint32_t domain, const std::string& pki, const std::string& identity,
       const std::string& action, int seconds) {
    err_ = child_.start({PROXBASE_DDS_PEER_EXE, std::to_string(domain), pki, identity, action,
                         std::to_string(seconds)},
                        "  [peer " + identity + "] ", false);
  }
  PeerResult result(std::chrono::seconds timeout = 60s) {
    PeerResult r;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (child_.running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(50ms);
    }
    const int status = child_.stop(500ms);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.lines = child_.lines();
    if (!err_.empty()) r.lines.push_back(err_);
    return r;
  }

 private:
  hil_sim::ChildProcess child_;
  std::string err_;
};

// Every packet on the loopback interface while it runs (AF_PACKET; needs CAP_NET_RAW).
class LoopbackCapture {
 public:
  LoopbackCapture() {
    fd_ = ::socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
    if (fd_ < 0) return;
    sockaddr_ll addr{};
    addr.sll_family = AF_PACKET;
    addr.sll_protocol = htons(ETH_P_ALL);
    addr.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      ::close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] {
      std::vector<char> buf(70000);
      while (running_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 50) <= 0) continue;
        const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
        if (n > 0) {
          std::lock_guard lock(mutex_);
          bytes_.append(buf.data(), static_cast<std::size_t>(n));
          ++packets_;
        }
      }
    });
  }
  ~LoopbackCapture() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  bool saw(const std::string& text) {
    std::lock_guard lock(mutex_);
    return bytes_.find(text) != std::string::npos;
  }
  long packets() {
    std::lock_guard lock(mutex_);
    return packets_;
  }

 private:
  int fd_ = -1;
  std::atomic<bool> running_{true};
  std::thread thread_;
  std::mutex mutex_;
  std::string bytes_;
  long packets_ = 0;
};

PeerResult run_peer(std::uint32_t domain, const std::string& pki, const std::string& identity,
                    const std::string& action, int seconds = 5) {
  return Peer(domain, pki, identity, action, seconds).result();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A copy of the test PKI to damage.
fs::path copy_of_test_pki(const std::string& tag) {
  const fs::path dir = fs::path(test_pki()).parent_path() / ("copy_" + tag);
  fs::remove_all(dir);
  fs::copy(test_pki(), dir, fs::copy_options::recursive);
  return dir;
}

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    comms::use_default_config_if_unset();
    domain_ = 1 + static_cast<std::uint32_t>(::getpid()) % 220;
    model_ = daemon::testing::write_test_model(
        fs::temp_directory_path() / ("dds_security_model_" + std::to_string(::getpid()) + ".pxbm"), 3);
    config_ = config_with({});
    hub_ = std::make_unique<firmware_if::InProcessHub>(2, 4096);
    sim_ = std::make_unique<hil_sim::SimBus>(hub_->endpoint(1),
                                             daemon::testing::sim_config_for(config_), "inproc");
    sim_->power_on(0.0);
    sim_->start(2000.0);
    daemon_ = std::make_unique<daemon::Daemon>(config_, &hub_->endpoint(0));
    ASSERT_EQ(daemon_->configure(), "");
    ASSERT_EQ(daemon_->activate(), "");
    // The test's own endpoints share the daemon's identity (one per process).
    dds_ = std::make_unique<comms::Participant>(domain_, daemon::dds_security(config_));
    tablet_ = std::make_unique<comms::StopPublisher>(*dds_, comms::StopPublisher::Options{.source = "test-tablet"});
    states_ = std::make_unique<comms::Reader<msg::BaseState>>(*dds_);
    poses_ = std::make_unique<comms::Writer<msg::PersonPose>>(*dds_);
    approaches_ = std::make_unique<comms::Writer<msg::ApproachCommand>>(*dds_);
    feeder_ = std::thread([this] {
      msg::PersonPose p{};
      comms::set_string(p.person_id, kPerson);
      p.x = 2.0;
      p.yaw = M_PI;
      while (feeding_) {
        p.stamp = comms::now_stamp();
        poses_->write(p);
        std::this_thread::sleep_for(30ms);
      }
    });
    ASSERT_TRUE(wait_state([](const msg::BaseState& b) { return !b.stop_latched && b.feedback_fresh; }, 15s))
        << "the daemon never reported ready";
  }
  void TearDown() override {
    feeding_ = false;
    if (feeder_.joinable()) feeder_.join();
    if (daemon_) daemon_->shutdown();
    if (sim_) sim_->stop();
  }

  control::RobotConfig config_with(std::vector<std::string> extra) const {
    std::vector<std::string> o = {"model.path=" + model_.string(), "loop.rate_hz=100",
                                  "loop.lock_memory=false", "dds.domain=" + std::to_string(domain_),
                                  "dds.security.pki=" + test_pki(), "dds.security.identity=in-process"};
    o.insert(o.end(), extra.begin(), extra.end());
    return daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", o);
  }

  template <class Pred>
  bool wait_state(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      states_->wait(50ms);
      while (states_->take(last_)) {
        seen_ = true;
        if (pred(last_)) return true;
      }
    }
    return false;
  }
  void latch_with_companion_stop() {
    const PeerResult r = run_peer(domain_, test_pki(), "companion", "stop");
    ASSERT_EQ(r.exit_code, 0) << r.all();
    ASSERT_TRUE(r.said("matched 1")) << r.all();
    ASSERT_TRUE(wait_state([](const msg::BaseState& b) { return b.stop_latched; }, 5s))
        << "the companion's Stop did not latch the base";
    EXPECT_EQ(last_.stop_reason, proxbase_msgs_msg_dds__StopReason_Constants_USER_STOP);
  }
  // Still latched, not approaching, no trace of the intruder's approach sequence 9001, and the
  // person where the real tracker has them.
  void expect_latch_holds(std::chrono::milliseconds for_how_long) {
    const auto until = std::chrono::steady_clock::now() + for_how_long;
    while (std::chrono::steady_clock::now() < until) {
      states_->wait(50ms);
      while (states_->take(last_)) {
        ASSERT_TRUE(last_.stop_latched) << "the latch was released";
        ASSERT_NE(last_.approach_sequence, 9001u) << "the intruder's approach reached the loop";
        ASSERT_LT(std::abs(last_.linear_velocity), 0.01f) << "the base moved";
        ASSERT_LT(last_.person_distance, 3.0f) << "a spoofed person pose was taken";
      }
    }
  }

  std::uint32_t domain_ = 0;
  fs::path model_;
  control::RobotConfig config_;
  std::unique_ptr<firmware_if::InProcessHub> hub_;
  std::unique_ptr<hil_sim::SimBus> sim_;
  std::unique_ptr<daemon::Daemon> daemon_;
  std::unique_ptr<comms::Participant> dds_;
  std::unique_ptr<comms::StopPublisher> tablet_;
  std::unique_ptr<comms::Reader<msg::BaseState>> states_;
  std::unique_ptr<comms::Writer<msg::PersonPose>> poses_;
  std::unique_ptr<comms::Writer<msg::ApproachCommand>> approaches_;
  std::atomic<bool> feeding_{true};
  std::thread feeder_;
  msg::BaseState last_{};
  bool seen_ = false;

 public:
  // The person's id: in PersonPose, ApproachCommand, ComfortRadius and StopEvent, all encrypted.
  static constexpr const char* kPerson = "secret-person-77";

 protected:
  void approach_and_wait_moving() {
    msg::ApproachCommand c{};
    c.stamp = comms::now_stamp();
    comms::set_string(c.person_id, kPerson);
    c.start_distance = 2.0f;
    c.speed_limit = 0.3f;
    c.min_distance = 0.5f;
    c.halt_policy = static_cast<std::uint8_t>(msg::HaltPolicy::kHaltOnUserStop);
    c.sequence_number = 1;
    approaches_->write(c);
    ASSERT_TRUE(wait_state([](const msg::BaseState& b) { return std::abs(b.linear_velocity) > 0.05f; }, 8s))
        << "the approach did not start";
  }
};

TEST_F(DdsSecurity, the_daemon_announces_security_on_in_base_state) {
  ASSERT_TRUE(seen_);
  EXPECT_TRUE(last_.dds_security);
}

TEST_F(DdsSecurity, the_companion_stop_latches_the_base_and_its_reset_releases_it) {
  latch_with_companion_stop();
  std::this_thread::sleep_for(300ms);  // past watchdog.stop_release_debounce_s
  const PeerResult r = run_peer(domain_, test_pki(), "companion", "reset");
  ASSERT_EQ(r.exit_code, 0) << r.all();
  EXPECT_TRUE(wait_state([](const msg::BaseState& b) { return !b.stop_latched; }, 5s))
      << "the companion's Reset did not release the latch";
}

TEST_F(DdsSecurity, a_participant_certified_by_another_ca_is_never_matched_and_the_latch_holds) {
  latch_with_companion_stop();
  std::this_thread::sleep_for(300ms);
  const float person_distance = last_.person_distance;
  // The rogue holds a complete, self-consistent PKI of its own, with the companion and tracker
  // roles in it; the second intruder has no credentials at all.
  Peer reset(domain_, rogue_pki(), "companion", "reset", 4);
  Peer approach(domain_, rogue_pki(), "companion", "approach", 4);
  Peer pose(domain_, rogue_pki(), "tracker", "pose", 4);
  Peer bare_reset(domain_, "off", "-", "reset", 4);
  Peer bare_approach(domain_, "off", "-", "approach", 4);
  Peer bare_pose(domain_, "off", "-", "pose", 4);
  for (Peer* p : {&reset, &approach, &pose, &bare_reset, &bare_approach, &bare_pose}) {
    const PeerResult r = p->result();
    EXPECT_TRUE(r.said("matched 0")) << r.all();
  }
  expect_latch_holds(2s);
  // The spoofed person 3.5 m away never replaced the tracked one at 2 m.
  EXPECT_NEAR(last_.person_distance, person_distance, 0.05);
}

TEST_F(DdsSecurity, a_revoked_tablet_with_its_own_copy_of_the_pki_is_never_matched) {
  latch_with_companion_stop();
  std::this_thread::sleep_for(300ms);
  // The lost tablet's copy predates the revocation: no revocation list in it.
  const fs::path stolen = copy_of_test_pki("stolen");
  fs::remove(stolen / "identity_ca.crl");
  Peer reset(domain_, stolen.string(), "lost-tablet", "reset", 4);
  Peer approach(domain_, stolen.string(), "lost-tablet", "approach", 4);
  for (Peer* p : {&reset, &approach}) {
    const PeerResult r = p->result();
    EXPECT_TRUE(r.said("matched 0")) << r.all();
  }
  expect_latch_holds(2s);
  // With the current list, the tablet's own start is refused, naming its certificate.
  const PeerResult own = run_peer(domain_, test_pki(), "lost-tablet", "reset");
  EXPECT_EQ(own.exit_code, 3) << own.all();
  EXPECT_TRUE(own.said("revoked on")) << own.all();
}

TEST_F(DdsSecurity, a_tracker_identity_may_not_write_reset_or_approach_commands) {
  latch_with_companion_stop();
  std::this_thread::sleep_for(300ms);
  const PeerResult reset = run_peer(domain_, test_pki(), "tracker", "reset");
  EXPECT_EQ(reset.exit_code, 4) << reset.all();
  EXPECT_TRUE(reset.said("Not Allowed By Security")) << reset.all();
  const PeerResult approach = run_peer(domain_, test_pki(), "tracker", "approach");
  EXPECT_EQ(approach.exit_code, 4) << approach.all();
  expect_latch_holds(1s);
}

TEST_F(DdsSecurity, a_reader_without_credentials_never_receives_stop_events) {
  Peer passive(domain_, "off", "-", "read-stop-events", 8);
  Peer companion(domain_, test_pki(), "companion", "read-stop-events", 8);
  Peer tracker(domain_, test_pki(), "tracker", "read-stop-events", 8);
  std::this_thread::sleep_for(2s);  // the secured reader matched (handshake) before the event
  approach_and_wait_moving();
  tablet_->stop();
  ASSERT_TRUE(wait_state([](const msg::BaseState& b) { return b.stop_latched; }, 5s));
  const PeerResult p = passive.result();
  const PeerResult ok = companion.result();
  const PeerResult t = tracker.result();
  EXPECT_TRUE(p.said("matched 0")) << p.all();
  EXPECT_TRUE(p.said("received 0")) << p.all();
  EXPECT_TRUE(ok.said("matched 1")) << ok.all();
  EXPECT_FALSE(ok.said("received 0")) << "control: the companion may read StopEvent\n" << ok.all();
  EXPECT_EQ(t.exit_code, 4) << "the tracker has no read permission on StopEvent\n" << t.all();
}

TEST_F(DdsSecurity, on_the_wire_a_persons_data_is_ciphertext_while_a_stop_is_only_signed) {
  LoopbackCapture capture;
  if (!capture.ok()) GTEST_SKIP() << "no AF_PACKET socket on lo (needs CAP_NET_RAW): run as root";
  // A reader in another process: the person's data must cross the loopback to reach it.
  Peer companion(domain_, test_pki(), "companion", "read-stop-events", 10);
  std::this_thread::sleep_for(2s);
  approach_and_wait_moving();
  // The companion's Stop (source "dds_peer", signed only) crosses the wire to the daemon ...
  const PeerResult stop = run_peer(domain_, test_pki(), "companion", "stop");
  ASSERT_EQ(stop.exit_code, 0) << stop.all();
  ASSERT_TRUE(wait_state([](const msg::BaseState& b) { return b.stop_latched; }, 5s));
  const PeerResult events = companion.result();
  ASSERT_FALSE(events.said("received 0")) << "the StopEvent never reached the companion\n" << events.all();
  EXPECT_GT(capture.packets(), 0);
  // ... and is readable there (the capture works and sees DDS payloads in the clear) ...
  EXPECT_TRUE(capture.saw("dds_peer")) << "control: the signed Stop's source should be visible";
  // ... while the StopEvent, the poses and the command that carry the person's id do not show it.
  EXPECT_FALSE(capture.saw(kPerson)) << "the person's id crossed the loopback in the clear";
}

// ---- start refusals: the daemon's configure() and `proxbase run` ----------------------------

class DdsSecurityStart : public ::testing::Test {
 protected:
  static std::string configure_with(const std::string& pki, const std::string& identity) {
    const auto model = daemon::testing::write_test_model(fs::temp_directory_path() / "dds_security_start.pxbm", 3);
    const auto config = daemon::load_config(
        PROXBASE_SOURCE_DIR "/config/robot.yaml",
        {"model.path=" + model.string(), "dds.security.pki=" + pki, "dds.security.identity=" + identity});
    firmware_if::InProcessHub hub(2, 256);
    daemon::Daemon d(config, &hub.endpoint(0));
    return d.configure();
  }
};

TEST_F(DdsSecurityStart, an_expired_certificate_refuses_start_naming_the_file) {
  const fs::path dir = copy_of_test_pki("expired");
  pki::add_identity(dir.string(), "daemon", {"daemon"}, {std::time(nullptr) - 10 * 86400, 1});
  const std::string err = configure_with(dir.string(), "daemon");
  EXPECT_NE(err.find((dir / "identities/daemon/cert.pem").string()), std::string::npos) << err;
  EXPECT_NE(err.find("expired"), std::string::npos) << err;
}

TEST_F(DdsSecurityStart, a_tampered_permissions_document_refuses_start_naming_the_file) {
  const fs::path dir = copy_of_test_pki("tampered");
  const fs::path file = dir / "identities/tracker/permissions.p7s";
  std::string text = slurp(file);
  // The tracker grants itself the right to write Reset: one topic name changed in the document.
  const auto at = text.find("<topic>rt/proxemics/room</topic>");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 32, "<topic>rt/proxemics/reset</topic>");
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  const std::string err = configure_with(dir.string(), "tracker");
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find("signature does not verify"), std::string::npos) << err;
}

TEST_F(DdsSecurityStart, a_governance_signed_by_another_ca_refuses_start_naming_the_file) {
  const fs::path dir = copy_of_test_pki("governance");
  fs::copy_file(fs::path(rogue_pki()) / "governance.p7s", dir / "governance.p7s",
                fs::copy_options::overwrite_existing);
  const std::string err = configure_with(dir.string(), "daemon");
  EXPECT_NE(err.find((dir / "governance.p7s").string()), std::string::npos) << err;
  EXPECT_NE(err.find("signature does not verify"), std::string::npos) << err;
}

TEST_F(DdsSecurityStart, a_missing_pki_refuses_start_and_says_how_to_make_one) {
  const std::string err = configure_with("/nonexistent/pki", "daemon");
  EXPECT_NE(err.find("dds.security.pki"), std::string::npos) << err;
  EXPECT_NE(err.find("proxbase security init"), std::string::npos) << err;
}

TEST_F(DdsSecurityStart, proxbase_run_exits_with_the_file_named_before_touching_the_bus) {
  const fs::path dir = copy_of_test_pki("run");
  fs::copy_file(fs::path(rogue_pki()) / "governance.p7s", dir / "governance.p7s",
                fs::copy_options::overwrite_existing);
  hil_sim::ChildProcess run;
  ASSERT_EQ(run.start({PROXBASE_APP_EXE, "run", "--config", PROXBASE_SOURCE_DIR "/config/robot.yaml",
                       "--set", "dds.security.pki=" + dir.string(), "--set",
                       "can.interface=proxbase_no_such_can"},
                      "  [run] ", false),
            "");
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (run.running() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
  const int status = run.stop(500ms);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  std::string out;
  for (const auto& l : run.lines()) out += l + "\n";
  EXPECT_NE(out.find((dir / "governance.p7s").string()), std::string::npos) << out;
  EXPECT_EQ(out.find("proxbase_no_such_can"), std::string::npos) << "opened CAN first:\n" << out;
}

}  // namespace

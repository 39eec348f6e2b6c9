// The daemon's clean shutdown seen on the bus (issue 28): the real Daemon (configure, activate,
// shutdown) over the in-process bus with hil_sim's simulated drives, and a third endpoint that
// records every frame. A clean stop must leave no EMCY frame: the drives' heartbeat consumers
// are disabled (0x1016:1 = 0) and the drives put in NMT pre-operational before the master's
// heartbeat ends. DDS Security off (this test is about the bus; the security tests are
// dds_security_test). And the identity check as the daemon reports it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"
#include "sim_fixture.hpp"
#include "test_model.hpp"

namespace proxbase {
namespace {

namespace fs = std::filesystem;
namespace fw = firmware_if;
using namespace std::chrono_literals;

// Every frame anyone puts on the bus, from the recorder's endpoint.
class Recorder {
 public:
  explicit Recorder(fw::CanBus& bus) : bus_(bus), thread_([this] { run(); }) {}
  ~Recorder() {
    stop_ = true;
    thread_.join();
  }
  std::vector<fw::CanFrame> frames() {
    std::lock_guard lock(mutex_);
    return frames_;
  }

 private:
  void run() {
    std::array<fw::CanFrame, 64> buf;
    while (!stop_) {
      if (!bus_.wait_readable(1ms)) continue;
      const int n = bus_.receive(buf);
      std::lock_guard lock(mutex_);
      for (int i = 0; i < n; ++i) frames_.push_back(buf[static_cast<std::size_t>(i)]);
    }
  }
  fw::CanBus& bus_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<fw::CanFrame> frames_;
  std::thread thread_;
};

std::vector<fw::EmcyMessage> emcy_frames(const std::vector<fw::CanFrame>& frames) {
  std::vector<fw::EmcyMessage> out;
  for (const fw::CanFrame& f : frames) {
    if (fw::classify_cob_id(f.id).kind != fw::CobKind::kEmcy) continue;
    const auto m = fw::decode_emcy(f);
    out.push_back(m.ok() ? *m : fw::EmcyMessage{});
  }
  return out;
}

control::RobotConfig test_config() {
  const auto model = daemon::testing::write_test_model(
      fs::temp_directory_path() / ("daemon_shutdown_model_" + std::to_string(::getpid()) + ".pxbm"), 3);
  const int domain = 1 + static_cast<int>(::getpid() % 220);
  return daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml",
                             {"model.path=" + model.string(), "loop.rate_hz=100", "loop.fifo_priority=0",
                              "loop.lock_memory=false", "dds.security=off",
                              "dds.domain=" + std::to_string(domain)});
}

// Starts the daemon against in-process simulated drives made from `config`, changed by `drives`
// (another maker's identity, a slower SDO server, a fixed mapping): configure()'s answer.
std::string configure_against(const control::RobotConfig& config,
                              const std::function<void(hil_sim::SimConfig&)>& drives) {
  fw::InProcessHub hub(2, 4096);
  hil_sim::SimConfig sc = daemon::testing::sim_config_for(config);
  drives(sc);
  hil_sim::SimBus sim(hub.endpoint(1), sc, "inproc");
  sim.power_on(0.0);
  sim.start(2000.0);
  daemon::Daemon d(config, &hub.endpoint(0));
  const std::string e = d.configure();
  sim.stop();
  return e;
}

TEST(DaemonShutdown, a_clean_shutdown_puts_no_emcy_frame_on_the_bus) {
  const control::RobotConfig config = test_config();
  fw::InProcessHub hub(3, 8192);
  hil_sim::SimBus sim(hub.endpoint(1), daemon::testing::sim_config_for(config), "inproc");
  Recorder recorder(hub.endpoint(2));
  sim.power_on(0.0);
  sim.start(2000.0);
  {
    daemon::Daemon d(config, &hub.endpoint(0));
    ASSERT_EQ(d.configure(), "");
    ASSERT_EQ(d.activate(), "");
    std::this_thread::sleep_for(500ms);  // running: SYNC, PDOs, heartbeats both ways
    d.shutdown();
    EXPECT_EQ(d.shutdown_report(), "drives halted and disabled (seen in fresh feedback)");
  }
  // The master's heartbeat has ended; a consumer still armed would trip after 0.2 s.
  std::this_thread::sleep_for(1000ms);
  const auto frames = recorder.frames();
  ASSERT_GT(frames.size(), 100u) << "the recorder saw the run";
  const auto emcys = emcy_frames(frames);
  EXPECT_TRUE(emcys.empty()) << emcys.size() << " EMCY frame(s), first 0x" << std::hex
                             << (emcys.empty() ? 0 : emcys[0].error_code) << " from node "
                             << std::dec << (emcys.empty() ? 0 : int(emcys[0].node_id));
  sim.with_simulator([](hil_sim::DriveSimulator& s) {
    for (std::uint8_t node : {std::uint8_t{1}, std::uint8_t{2}}) {
      SCOPED_TRACE(int(node));
      EXPECT_FALSE(s.drive(node)->heartbeat_consumer_timed_out());
      EXPECT_EQ(s.drive(node)->nmt_state(), fw::NmtState::kPreOperational);
      EXPECT_EQ(s.drive(node)->power_state(), fw::Cia402State::kSwitchOnDisabled);
    }
  });
  sim.stop();
}

TEST(DaemonStart, a_drive_of_another_maker_refuses_start_naming_the_node_what_it_found_and_the_keys) {
  const control::RobotConfig config = test_config();
  const std::string e = configure_against(config, [](hil_sim::SimConfig& c) {
    c.drive.vendor_id = 0x000000ABu;
  });
  EXPECT_NE(e.find("node 1: identity mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("vendor id 0x000000ab"), std::string::npos) << e;
  EXPECT_NE(e.find("expected device type 0x00020192, vendor id 0x00505842"), std::string::npos) << e;
  EXPECT_NE(e.find("'drives.left.vendor_id'"), std::string::npos) << e;
}

// A drive whose fixed mapping is not the configured layout (another maker's: TPDO1 = statusword
// + 0x6061 + velocity actual), with pdo_mapping verify and the default tpdo_layout: start is
// refused naming the node, the PDO, what the drive maps, and the keys to set.
TEST(DaemonStart, verify_refuses_a_drive_whose_fixed_pdo_mapping_differs_naming_node_pdo_found_and_keys) {
  control::RobotConfig config = test_config();
  config.left.pdo_mapping = config.right.pdo_mapping = "verify";
  const std::string e = configure_against(config, [](hil_sim::SimConfig& c) {
    c.drive.pdo_layout = hil_sim::other_maker_pdo_layout();
    c.drive.fixed_pdo_mapping = true;
  });
  EXPECT_NE(e.find("node 1: PDO mapping 0x1600 (RPDO1 mapping): the drive maps 0 objects (nothing), the "
                   "layout 2 (0x6040:00/16 0x60ff:00/32)"),
            std::string::npos) << e;
  EXPECT_NE(e.find("(keys 'drives.left.pdo_mapping', 'drives.left.rpdo_layout')"), std::string::npos) << e;
}

// A drive slower than the configured SDO timeout: the refusal names the keys that set it.
TEST(DaemonStart, a_drive_slower_than_the_sdo_timeout_refuses_start_naming_the_timeout_keys) {
  control::RobotConfig config = test_config();
  config.left.sdo_timeout_s = config.right.sdo_timeout_s = 0.05;
  config.left.sdo_retries = config.right.sdo_retries = 0;
  const std::string e = configure_against(config, [](hil_sim::SimConfig& c) {
    c.drive.sdo_response_delay_s = 0.3;
  });
  EXPECT_NE(e.find("no response within 50 ms"), std::string::npos) << e;
  EXPECT_NE(e.find("(keys 'drives.left.sdo_timeout_s', 'drives.left.sdo_retries')"), std::string::npos) << e;
}

// Another maker's drive with a fixed mapping, and the default pdo_mapping (write): its read-only
// mapping aborts the CiA 301 procedure, and the refusal says what to set instead.
TEST(DaemonStart, writing_a_layout_to_a_fixed_mapping_refuses_start_and_says_to_verify_it) {
  const control::RobotConfig config = test_config();
  const std::string e = configure_against(config, [](hil_sim::SimConfig& c) {
    c.drive.pdo_layout = hil_sim::other_maker_pdo_layout();
    c.drive.fixed_pdo_mapping = true;
  });
  EXPECT_NE(e.find("aborted 0x06010002"), std::string::npos) << e;
  EXPECT_NE(e.find("the drive's PDO mapping is fixed: key 'drives.left.pdo_mapping: verify'"),
            std::string::npos) << e;
}

}  // namespace
}  // namespace proxbase

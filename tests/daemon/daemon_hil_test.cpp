// HIL: the daemon (in-process, SocketCAN on vcan0, 50 Hz loop) against proxbase_hil_sim (a child
// process playing both CiA 402 drives and the base), with every input and output over real
// Cyclone DDS. True halt distances come from the simulator's `pose` command, never from the
// daemon's own odometry. Tolerances come from physics (v*period, v^2/2a), never from timing.
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/stop_publisher.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/hil_sim/sim_control_client.hpp"
#include "test_model.hpp"
#include "test_pki.hpp"

extern char** environ;

namespace {

using namespace proxbase;
using namespace std::chrono_literals;
namespace msg = comms::msg;
using Clock = std::chrono::steady_clock;

constexpr double kRateHz = 50.0;
constexpr double kPeriod = 1.0 / kRateHz;
constexpr double kQuickStopDecel = 1.5;  // m/s^2, robot.yaml limits.quick_stop_decel
const std::filesystem::path kTmp = std::filesystem::temp_directory_path();

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  return posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0 ? pid : -1;
}

void kill_child(pid_t& pid, int sig = SIGTERM) {
  if (pid <= 0) return;
  ::kill(pid, sig);
  int status = 0;
  ::waitpid(pid, &status, 0);
  pid = -1;
}

bool wait_until(const std::function<bool()>& f, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return f();
}

// The simulator process and its control socket.
class Sim {
 public:
  Sim() {
    socket_ = (kTmp / ("daemon_hil_" + std::to_string(::getpid()) + ".sock")).string();
    const std::string error =
        process_.start({PROXBASE_HIL_SIM_EXE, "--iface", "vcan0", "--nodes", "1,2", "--control", socket_,
                        "--gear-ratio", "10", "--encoder-cpr", "4096", "--wheel-radius", "0.05",
                        "--track-width", "0.28", "--rate-hz", "500", "--log",
                        (kTmp / "daemon_hil_bus.log").string()},
                       "[sim] ", /*verbose=*/true);
    ok_ = error.empty() && client_.connect(socket_, 5000ms).empty();
  }
  // Generous: under UML on a loaded host a reply can take well over a second.
  std::string command(const std::string& line) { return client_.request(line, 10s).value_or(""); }
  nlohmann::json status() {
    const std::string r = command("pose");
    return r.empty() ? nlohmann::json{} : nlohmann::json::parse(r, nullptr, false);
  }
  double x() { return status()["pose"]["x"].get<double>(); }
  double distance_to(double px, double py) {
    const auto s = status();
    return std::hypot(px - s["pose"]["x"].get<double>(), py - s["pose"]["y"].get<double>());
  }
  double speed() {
    const auto s = status();
    return 0.5 * (std::abs(s["drives"][0]["v_act_mps"].get<double>()) +
                  std::abs(s["drives"][1]["v_act_mps"].get<double>()));
  }
  bool ok() const { return ok_; }

 private:
  std::string socket_;
  hil_sim::ChildProcess process_;  // declared before the client: destroyed (killed) after it
  hil_sim::SimControlClient client_;
  bool ok_ = false;
};

// The test side of DDS: a tracker, a commander, a stop source, and listeners.
struct World {
  static World& get() {
    static World w;
    return w;
  }
  // The test process holds the daemon too: one identity for both ('in-process', every role),
  // from the throw-away PKI of this process.
  World() : participant((comms::use_default_config_if_unset(), 0u),
                        comms::SecuritySettings{true, proxbase::testing::test_pki(), "in-process"}),
            pose_writer(participant), room_writer(participant), approach_writer(participant),
            event_reader(participant), state_reader(participant), comfort_reader(participant) {}

  comms::Participant participant;
  comms::Writer<msg::PersonPose> pose_writer;
  comms::Writer<msg::Room> room_writer;
  comms::Writer<msg::ApproachCommand> approach_writer;
  comms::Reader<msg::StopEvent> event_reader;
  comms::Reader<msg::BaseState> state_reader;
  comms::Reader<msg::ComfortRadius> comfort_reader;
  std::uint32_t approach_sequence = 0;
};

class DaemonHil : public ::testing::Test {
 protected:
  // tablet: a stop source ("tablet") is up for the whole case, as on the robot (the dead-man is
  // on in robot.yaml: without a stop source seen the base does not move).
  void start(std::vector<std::string> overrides = {}, bool tablet = true) {
    if (tablet) {
      comms::StopPublisher::Options o;
      o.source = "fixture-tablet";
      tablet_ = std::make_unique<comms::StopPublisher>(world().participant, o);
    }
    model_ = daemon::testing::write_test_model(kTmp / "daemon_hil_model.pxbm", 7);
    sim_ = std::make_unique<Sim>();
    ASSERT_TRUE(sim_->ok()) << "proxbase_hil_sim did not start";
    overrides.insert(overrides.end(),
                     {"loop.rate_hz=50", "drives.left.inverted=false", "can.interface=vcan0",
                      "model.path=" + model_.string(), "loop.lock_memory=false",
                      "drives.heartbeat_timeout_s=1.0",
                      "dds.security.pki=" + proxbase::testing::test_pki(), "dds.security.identity=in-process"});
    auto cfg = daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", overrides);
    daemon_ = std::make_unique<daemon::Daemon>(cfg);
    const std::string c = daemon_->configure();
    ASSERT_EQ(c, "");
    const std::string a = daemon_->activate();
    ASSERT_EQ(a, "");
    drain();
  }
  void TearDown() override {
    stop_feeding();
    print_loop_timing();
    daemon_.reset();
    sim_.reset();
    tablet_.reset();
  }
  void drain() {
    msg::StopEvent e;
    while (world().event_reader.take(e)) {}
    msg::BaseState b;
    while (world().state_reader.take(b)) {}
  }
  World& world() { return World::get(); }
  // Loop timing of the case just run (a figure for the log, never an assertion).
  void print_loop_timing() {
    const control::LoopStats* st = daemon_ ? daemon_->loop_stats() : nullptr;
    if (st == nullptr || st->cycles.load() == 0) return;
    const auto ms = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-6; };
    std::printf("  loop: %llu cycles, cycle p50 %.2f p99 %.2f max %.2f ms, wake p99 %.2f max %.2f ms, "
                "overruns %llu\n",
                static_cast<unsigned long long>(st->cycles.load()), ms(st->cycle_time.quantile(0.5)),
                ms(st->cycle_time.quantile(0.99)), ms(st->cycle_time.max()),
                ms(st->wake_latency.quantile(0.99)), ms(st->wake_latency.max()),
                static_cast<unsigned long long>(st->overruns.load()));
  }

  // Person at (px, 0) facing so the base (at the origin) is at IDL bearing `beta`.
  void feed_person(double px, double beta) {
    stop_feeding();
    feeding_ = true;
    person_x_ = px;
    feeder_ = std::thread([this, px, beta] {
      msg::PersonPose p{};
      comms::set_string(p.person_id, "alice");
      p.x = px;
      p.y = 0.0;
      p.yaw = std::remainder(M_PI - beta, 2 * M_PI);
      while (feeding_.load()) {
        if (!paused_.load()) {
          p.stamp = comms::now_stamp();
          world().pose_writer.write(p);
        }
        std::this_thread::sleep_for(50ms);
      }
    });
  }
  void stop_feeding() {
    feeding_ = false;
    if (feeder_.joinable()) feeder_.join();
  }
  void approach(std::uint8_t policy, float bearing = 0.0f) {
    msg::ApproachCommand c{};
    c.stamp = comms::now_stamp();
    comms::set_string(c.person_id, "alice");
    c.bearing = bearing;
    c.start_distance = 2.0f;
    c.speed_limit = 0.33f;
    c.min_distance = 0.3f;
    c.halt_policy = policy;
    c.sequence_number = ++world().approach_sequence;
    world().approach_writer.write(c);
  }
  bool wait_event(msg::StopEvent& e, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (world().event_reader.take(e)) return true;
      world().event_reader.wait(50ms);
    }
    return false;
  }
  static void summary(const char* name, const msg::StopEvent& e) {
    std::printf("SUMMARY %s: reason %u, trigger at %.3f m / %.3f m/s, rest at %.3f m\n", name,
                unsigned(e.reason), e.trigger_distance, e.trigger_speed, e.stop_distance);
  }
  bool latest_state(msg::BaseState& out) {
    bool any = false;
    msg::BaseState b;
    while (world().state_reader.take(b)) {
      out = b;
      any = true;
    }
    return any;
  }
  bool wait_moving(std::chrono::milliseconds timeout) {
    return wait_until([&] { return sim_->speed() > 0.05; }, timeout);
  }

  std::filesystem::path model_;
  std::unique_ptr<Sim> sim_;
  std::unique_ptr<daemon::Daemon> daemon_;
  std::thread feeder_;
  std::unique_ptr<comms::StopPublisher> tablet_;
  std::atomic<bool> feeding_{false}, paused_{false};
  double person_x_ = 2.0;
};

constexpr std::uint8_t kHaltAtComfort = 0, kHaltOnUserStop = 1;

TEST_F(DaemonHil, halts_within_2cm_of_predicted_comfort_distance) {
  for (int i = 0; i < 9; ++i) {
    const double beta = (-90.0 + 22.5 * i) * M_PI / 180.0;
    SCOPED_TRACE("bearing " + std::to_string(-90.0 + 22.5 * i) + " deg");
    start();
    feed_person(2.0, beta);
    std::this_thread::sleep_for(300ms);
    approach(kHaltAtComfort, static_cast<float>(beta));
    msg::StopEvent e{};
    ASSERT_TRUE(wait_event(e, 15000ms));
    EXPECT_EQ(e.reason, proxbase_msgs_msg_dds__StopReason_Constants_COMFORT_DISTANCE);
    const double halt = sim_->distance_to(2.0, 0.0);
    // The prediction is refreshed every cycle from the live bearing; its range over the
    // approach (published ComfortRadius) shows how much it moved while driving in.
    msg::ComfortRadius c{};
    bool got = false;
    double r_min = 1e9, r_max = -1e9;
    while (world().comfort_reader.take(c)) {
      got = true;
      r_min = std::min(r_min, double(c.radius));
      r_max = std::max(r_max, double(c.radius));
    }
    std::printf("SUMMARY bearing %6.1f deg: predicted %.3f m, true halt %.3f m, error %+.1f mm "
                "(published radius %.3f..%.3f m during the approach)\n",
                -90.0 + 22.5 * i, e.predicted_comfort_distance, halt,
                (halt - e.predicted_comfort_distance) * 1e3, r_min, r_max);
    EXPECT_NEAR(halt, e.predicted_comfort_distance, 0.02);
    EXPECT_EQ(e.model_version, 7u);
    EXPECT_NEAR(e.bearing, beta, 0.05);
    EXPECT_TRUE(got) << "ComfortRadius published while the person is tracked";
    TearDown();
  }
}

TEST_F(DaemonHil, dds_stop_halts_within_quick_stop_distance_and_latches_until_reset) {
  start();
  comms::StopPublisher::Options o;
  o.source = "tablet";
  comms::StopPublisher stopper(world().participant, o);
  feed_person(2.0, 0.0);
  std::this_thread::sleep_for(300ms);
  approach(kHaltOnUserStop);
  ASSERT_TRUE(wait_until([&] { return sim_->x() > 0.3; }, 8000ms));
  const double x0 = sim_->x();
  const std::int64_t sent_ns = comms::to_nanoseconds(comms::now_stamp());
  stopper.stop();
  msg::StopEvent e{};
  ASSERT_TRUE(wait_event(e, 5000ms));
  EXPECT_EQ(e.reason, proxbase_msgs_msg_dds__StopReason_Constants_USER_STOP);
  EXPECT_EQ(comms::get_string(e.stop_source), "tablet");
  // The bound describes the loop's reaction: from the cycle that took the Stop (trigger) to
  // rest, at the speed the base had then. DDS delivery before that is reported, not bounded
  // (UML's DDS p99 is ~100 ms; the host benchmark measures it).
  const double v = e.trigger_speed;
  const double travel = e.trigger_distance - e.stop_distance;  // straight approach, bearing 0
  const double bound = v * v / (2 * kQuickStopDecel) + v * 2 * kPeriod + 0.01;
  const double delivery_ms =
      static_cast<double>(comms::to_nanoseconds(e.trigger_stamp) - sent_ns) * 1e-6;
  std::printf("SUMMARY dds stop: v %.3f m/s at trigger, travelled %.1f mm trigger->rest (bound "
              "%.1f mm); Stop written->trigger %.1f ms, %.1f mm true travel since written\n",
              v, travel * 1e3, bound * 1e3, delivery_ms, (sim_->x() - x0) * 1e3);
  EXPECT_GT(v, 0.2) << "stopped mid-approach at speed";
  EXPECT_LE(travel, bound);
  EXPECT_NEAR(sim_->distance_to(2.0, 0.0), e.stop_distance, 0.01) << "odometry agrees with the sim";

  // Latched: further approach commands do not move the base.
  const double x_halted = sim_->x();
  approach(kHaltAtComfort);
  std::this_thread::sleep_for(1500ms);
  EXPECT_NEAR(sim_->x(), x_halted, 0.002);
  msg::BaseState b{};
  ASSERT_TRUE(latest_state(b));
  EXPECT_TRUE(b.stop_latched);

  // Reset, then a new command moves it again.
  stopper.reset();
  std::this_thread::sleep_for(800ms);
  approach(kHaltOnUserStop);  // drives past the comfort distance: moves from wherever it halted
  EXPECT_TRUE(wait_until([&] { return sim_->x() > x_halted + 0.05; }, 8000ms));
}

TEST_F(DaemonHil, no_pose_yet_means_no_motion) {
  start();
  approach(kHaltAtComfort);
  std::this_thread::sleep_for(2000ms);
  EXPECT_LT(std::abs(sim_->x()), 0.001);
}

TEST_F(DaemonHil, pose_going_stale_mid_approach_halts) {
  start();
  feed_person(2.0, 0.0);
  std::this_thread::sleep_for(300ms);
  approach(kHaltOnUserStop);
  ASSERT_TRUE(wait_moving(8000ms));
  paused_ = true;
  msg::StopEvent e{};
  ASSERT_TRUE(wait_event(e, 5000ms));
  summary("pose stale", e);
  EXPECT_EQ(e.reason, proxbase_msgs_msg_dds__StopReason_Constants_WATCHDOG_POSE_STALE);
  EXPECT_TRUE(wait_until([&] { return sim_->speed() < 0.002; }, 3000ms));
}

// A silent drive: its TPDOs stop first (feedback stale after 10 periods), its heartbeat later
// (1 s timeout here): the faster check names it.
TEST_F(DaemonHil, silent_drive_halts_and_drive_quick_stops) {
  start();
  feed_person(2.0, 0.0);
  std::this_thread::sleep_for(300ms);
  approach(kHaltOnUserStop);
  ASSERT_TRUE(wait_until([&] { return sim_->x() > 0.2; }, 8000ms));
  EXPECT_EQ(sim_->command("silent 1"), "ok");
  msg::StopEvent e{};
  ASSERT_TRUE(wait_event(e, 5000ms));
  summary("drive silent", e);
  EXPECT_TRUE(e.reason == proxbase_msgs_msg_dds__StopReason_Constants_DRIVE_FEEDBACK_STALE ||
              e.reason == proxbase_msgs_msg_dds__StopReason_Constants_DRIVE_HEARTBEAT_LOST)
      << int(e.reason);
  EXPECT_TRUE(wait_until([&] { return sim_->speed() < 0.002; }, 3000ms));
  // The silent drive heard no master heartbeat either: it quick-stopped on its own.
  const auto s = sim_->status();
  EXPECT_NE(s["drives"][0]["state"].get<std::string>(), "Operation Enabled") << s.dump();
}

TEST_F(DaemonHil, injected_drive_fault_halts_is_reported_and_recovers_only_via_reset) {
  start();
  comms::StopPublisher stopper(world().participant, {});
  feed_person(2.0, 0.0);
  std::this_thread::sleep_for(300ms);
  approach(kHaltOnUserStop);
  ASSERT_TRUE(wait_until([&] { return sim_->x() > 0.2; }, 8000ms));
  EXPECT_EQ(sim_->command("fault 1"), "ok");
  msg::StopEvent e{};
  ASSERT_TRUE(wait_event(e, 5000ms));
  summary("drive fault", e);
  EXPECT_EQ(e.reason, proxbase_msgs_msg_dds__StopReason_Constants_DRIVE_FAULT);
  std::this_thread::sleep_for(500ms);
  msg::BaseState b{};
  ASSERT_TRUE(latest_state(b));
  EXPECT_EQ(b.mode, proxbase_msgs_msg_dds__BaseState_Constants_MODE_FAULT);
  EXPECT_EQ(b.drive_state[0], proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_FAULT);
  const double x_halted = sim_->x();
  approach(kHaltOnUserStop);
  std::this_thread::sleep_for(1500ms);
  EXPECT_NEAR(sim_->x(), x_halted, 0.002) << "no motion before a reset";
  stopper.reset();
  std::this_thread::sleep_for(1500ms);
  approach(kHaltOnUserStop);
  EXPECT_TRUE(wait_until([&] { return sim_->x() > x_halted + 0.05; }, 8000ms));
}

TEST_F(DaemonHil, killed_stop_publisher_with_dead_man_on_halts) {
  start({"watchdog.dead_man=true"}, /*tablet=*/false);  // the child is the only stop source
  pid_t child = spawn({PROXBASE_DDS_PEER_EXE, "0", proxbase::testing::test_pki(), "companion",
                       "hold-stop-source"});
  ASSERT_GT(child, 0);
  feed_person(2.0, 0.0);
  msg::BaseState b{};
  ASSERT_TRUE(wait_until([&] { return latest_state(b) && b.stop_publisher_alive; }, 8000ms));
  approach(kHaltOnUserStop);
  ASSERT_TRUE(wait_moving(8000ms));
  kill_child(child, SIGKILL);
  msg::StopEvent e{};
  ASSERT_TRUE(wait_event(e, 5000ms));
  summary("dead-man", e);
  EXPECT_EQ(e.reason, proxbase_msgs_msg_dds__StopReason_Constants_WATCHDOG_STOP_PUBLISHER_LOST);
  EXPECT_TRUE(wait_until([&] { return sim_->speed() < 0.002; }, 3000ms));
}

}  // namespace

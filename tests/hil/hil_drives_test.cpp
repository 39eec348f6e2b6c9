// HIL: the simulated drives (proxbase_hil_sim, a separate process) on a real vcan0, driven by
// firmware_if's master side. Loop at 50 Hz; tolerances follow from the physics (v·period,
// a·tau), never from tight timing (UML's clock is slow and noisy).
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <proxbase/firmware_if/can_log.hpp>
#include <proxbase/firmware_if/canopen_master.hpp>
#include <proxbase/firmware_if/cia402_drive.hpp>
#include <proxbase/firmware_if/object_dictionary.hpp>
#include <proxbase/firmware_if/socket_can_bus.hpp>
#include <proxbase/hil_sim/child_process.hpp>
#include <proxbase/hil_sim/sim_control_client.hpp>

extern char** environ;

namespace {

namespace fw = proxbase::firmware_if;
using namespace std::chrono_literals;
using State = fw::Cia402State;

constexpr double kPeriod = 0.02;        // master loop, s (50 Hz)
constexpr double kAccel = 0.5;          // m/s², 0x6083
constexpr double kQuickStopDecel = 1.5; // m/s², 0x6085
constexpr double kMotorTau = 0.02;      // the simulator's default motor lag, s

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
double mono_s() { return static_cast<double>(mono_ns()) * 1e-9; }

// Runs `argv` as a child; returns its pid (or -1).
pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

fw::Cia402DriveConfig drive_config(std::uint8_t node) {
  fw::Cia402DriveConfig c;
  c.node_id = node;
  c.wheel = {1.0, 4096.0, 0.05, false};  // = the simulator's defaults
  c.profile_acceleration_mps2 = kAccel;
  c.profile_deceleration_mps2 = kAccel;
  c.quick_stop_deceleration_mps2 = kQuickStopDecel;
  c.sdo_timeout = 500ms;  // UML is slow; a missing answer still fails within bounds
  c.state_transition_timeout = 1000ms;
  return c;
}

struct Sample {
  double t;  // s since the command
  double v;  // m/s
  double x;  // m
  State state;
};

class HilDrives : public ::testing::Test {
 protected:
  void SetUp() override {
    // Short: a Unix socket path must fit in 108 bytes.
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("pbhil" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir_);
    sock_ = (dir_ / "ctl.sock").string();
    log_ = (dir_ / "bus.log").string();
    ASSERT_EQ(sim_.start({PROXBASE_HIL_SIM_EXE, "--iface", "vcan0", "--nodes", "1,2", "--rate-hz", "200",
                          "--log", log_, "--control", sock_},
                         "[sim] ", /*verbose=*/true),
              "");
    ASSERT_EQ(sim_ctl_.connect(sock_, 4000ms), "") << "simulator did not come up";
    fw::SocketCanOptions o;
    o.interface = "vcan0";
    ASSERT_EQ(bus_.open(o), "");
  }
  void TearDown() override {
    bus_.close();
    if (sim_.pid() > 0) {
      const int status = sim_.stop();
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "simulator did not shut down cleanly";
    }
    std::filesystem::remove_all(dir_);
  }

  void configure_and_enable() {
    for (auto* d : {&left_, &right_}) ASSERT_EQ(d->configure(bus_), "");
    for (auto* d : {&left_, &right_}) ASSERT_EQ(d->enable(bus_, 3000ms), "");
  }

  // One master cycle: receive, hand to the drives, RPDOs, SYNC + heartbeat.
  void cycle(bool silent = false) {
    std::array<fw::CanFrame, 64> buf;
    const std::int64_t now = mono_ns();
    for (int n; (n = bus_.receive(buf)) > 0;) {
      for (int i = 0; i < n; ++i) {
        left_.handle_frame(buf[static_cast<std::size_t>(i)], now);
        right_.handle_frame(buf[static_cast<std::size_t>(i)], now);
      }
    }
    if (silent) return;
    fw::CanFrame rpdo;
    for (auto* d : {&left_, &right_}) {
      d->make_rpdo(rpdo);
      bus_.send(rpdo);
    }
    master_.cycle(bus_, now);
  }
  // Cycles for `seconds` at kPeriod (absolute deadlines), calling `each` after every cycle.
  void run_for(double seconds, const std::function<void()>& each = {}, bool silent = false) {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    const double end = mono_s() + seconds;
    while (mono_s() < end) {
      cycle(silent);
      if (each) each();
      next.tv_nsec += static_cast<long>(kPeriod * 1e9);
      while (next.tv_nsec >= 1'000'000'000) {
        next.tv_nsec -= 1'000'000'000;
        ++next.tv_sec;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
  }
  nlohmann::json pose() {
    const auto reply = sim_ctl_.request("pose", 10s);
    return reply ? nlohmann::json::parse(*reply, nullptr, false) : nlohmann::json{};
  }
  std::string control(const std::string& command) { return sim_ctl_.request(command, 10s).value_or(""); }

  std::filesystem::path dir_;
  std::string sock_, log_;
  proxbase::hil_sim::ChildProcess sim_;
  proxbase::hil_sim::SimControlClient sim_ctl_;
  fw::SocketCanBus bus_;
  fw::CanopenMaster master_;
  fw::Cia402Drive left_{drive_config(1)};
  fw::Cia402Drive right_{drive_config(2)};
};

// Least-squares slope of v(t).
double slope(const std::vector<Sample>& s) {
  double st = 0, sv = 0, stt = 0, stv = 0;
  for (const auto& p : s) {
    st += p.t;
    sv += p.v;
    stt += p.t * p.t;
    stv += p.t * p.v;
  }
  const double n = static_cast<double>(s.size());
  return (n * stv - st * sv) / (n * stt - st * st);
}

TEST_F(HilDrives, both_drives_reach_operation_enabled_from_power_up) {
  configure_and_enable();
  run_for(0.2);
  EXPECT_EQ(left_.state(), State::kOperationEnabled);
  EXPECT_EQ(right_.state(), State::kOperationEnabled);
  EXPECT_EQ(left_.nmt_state(), fw::NmtState::kOperational);
  const auto j = pose();
  for (const auto& d : j["drives"]) EXPECT_EQ(d["state"], "Operation Enabled") << d.dump();
}

TEST_F(HilDrives, commanded_velocity_ramps_at_configured_acceleration_with_consistent_feedback) {
  configure_and_enable();
  run_for(0.1);
  const double v_target = 0.3;
  left_.set_target_velocity(v_target);
  right_.set_target_velocity(v_target);
  std::vector<Sample> s;
  const double t0 = mono_s();
  const double x0 = left_.position_m();
  run_for(1.2, [&] { s.push_back({mono_s() - t0, left_.velocity_mps(), left_.position_m(), left_.state()}); });
  // The ramp part (well inside 0..v_target): v and x of one TPDO pair come from the same SYNC,
  // so d(v²)/dx = 2a measures the acceleration free of timing noise.
  std::vector<Sample> ramp;
  for (const auto& p : s) {
    if (p.v > 0.05 && p.v < 0.25) ramp.push_back({p.x, p.v * p.v, p.x, p.state});
  }
  ASSERT_GE(ramp.size(), 8u);
  EXPECT_NEAR(slope(ramp) / 2.0, kAccel, 0.1 * kAccel);
  // Settled at the target, within the velocity a 1-count/s feedback and the lag allow.
  EXPECT_NEAR(s.back().v, v_target, 0.005);
  EXPECT_TRUE(left_.target_reached());
  // Position feedback is the integral of velocity feedback: trapezoid over the samples, with
  // one period of v as slack for the unsampled edges.
  double integral = 0;
  for (std::size_t i = 1; i < s.size(); ++i) integral += 0.5 * (s[i].v + s[i - 1].v) * (s[i].t - s[i - 1].t);
  EXPECT_NEAR(s.back().x - x0, integral, v_target * 2 * kPeriod + 0.005);
  // And both ends agree with the ramp physics: x = v·(T - v/(2a)) - v·tau, within v·2 periods.
  const double T = s.back().t;
  EXPECT_NEAR(s.back().x - x0, v_target * (T - v_target / (2 * kAccel)) - v_target * kMotorTau,
              v_target * 3 * kPeriod);
  // The base moved straight ahead.
  const auto j = pose();
  EXPECT_NEAR(j["pose"]["y"].get<double>(), 0.0, 1e-3);
  EXPECT_GT(j["pose"]["x"].get<double>(), 0.2);
}

TEST_F(HilDrives, quick_stop_ramps_to_zero_at_6085_and_ends_in_switch_on_disabled) {
  configure_and_enable();
  const double v0 = 0.3;
  left_.set_target_velocity(v0);
  right_.set_target_velocity(v0);
  run_for(1.0);
  ASSERT_NEAR(left_.velocity_mps(), v0, 0.005);
  left_.request_quick_stop();
  right_.request_quick_stop();
  std::vector<Sample> s;
  const double t0 = mono_s();
  const double x0 = left_.position_m();
  run_for(0.8, [&] { s.push_back({mono_s() - t0, left_.velocity_mps(), left_.position_m(), left_.state()}); });
  // Velocity and position of one TPDO pair are sampled at the same SYNC, so v² against x is free
  // of any timing noise: on a constant-deceleration ramp d(v²)/dx = -2a (also through the
  // first-order lag once its transient has passed, hence v < 0.2).
  std::vector<Sample> ramp;
  for (const auto& p : s) {
    if (p.v > 0.03 && p.v < 0.2) ramp.push_back({p.x, p.v * p.v, p.x, p.state});
  }
  ASSERT_GE(ramp.size(), 3u);
  EXPECT_NEAR(slope(ramp) / -2.0, kQuickStopDecel, 0.1 * kQuickStopDecel);
  EXPECT_EQ(left_.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(right_.state(), State::kSwitchOnDisabled);
  EXPECT_NEAR(s.back().v, 0.0, 1e-3);
  // The drive reacted within a few loop periods of the request.
  std::size_t first_slower = 0;
  while (first_slower < s.size() && s[first_slower].v > v0 - 0.01) ++first_slower;
  ASSERT_LT(first_slower, s.size());
  EXPECT_LT(s[first_slower].t, 4 * kPeriod + 0.05);
  // Stop distance from the last full-speed sample: v²/2a plus the lag's v·tau, within the one
  // period of travel between samples.
  const double x_start = first_slower > 0 ? s[first_slower - 1].x : x0;
  const double d = s.back().x - x_start;
  const double d_ramp = v0 * v0 / (2 * kQuickStopDecel) + v0 * kMotorTau;
  EXPECT_NEAR(d, d_ramp, v0 * kPeriod + 0.002) << "stop distance";
}

TEST_F(HilDrives, master_falling_silent_makes_drives_quick_stop_and_send_emcy_8130) {
  configure_and_enable();
  left_.set_target_velocity(0.2);
  right_.set_target_velocity(0.2);
  run_for(0.8);
  ASSERT_EQ(left_.state(), State::kOperationEnabled);
  // No heartbeat, SYNC or RPDO for longer than the drives' consumer timeout (250 ms).
  run_for(0.8, {}, /*silent=*/true);
  EXPECT_EQ(left_.last_emcy_code(), fw::kEmcyHeartbeatError);
  EXPECT_EQ(right_.last_emcy_code(), fw::kEmcyHeartbeatError);
  EXPECT_NE(left_.last_emcy_error_register() & 0x10, 0) << "communication error bit";
  const auto j = pose();
  for (const auto& d : j["drives"]) {
    EXPECT_EQ(d["state"], "Switch On Disabled") << d.dump();
    EXPECT_NEAR(d["v_act_mps"].get<double>(), 0.0, 1e-3) << d.dump();
  }
  // The master resumes and sees the drives disabled (restart needs the full sequence).
  run_for(0.2);
  EXPECT_EQ(left_.state(), State::kSwitchOnDisabled);
  EXPECT_TRUE(left_.dropped_out_of_operation());
}

TEST_F(HilDrives, injected_fault_is_reported_and_cleared_only_by_explicit_reset) {
  configure_and_enable();
  left_.set_target_velocity(0.1);
  run_for(0.5);
  ASSERT_EQ(control("fault 1 0x2310"), "ok");
  run_for(0.5);
  EXPECT_TRUE(left_.has_fault());
  EXPECT_EQ(left_.state(), State::kFault);
  EXPECT_EQ(left_.last_emcy_code(), 0x2310);
  EXPECT_EQ(right_.state(), State::kOperationEnabled) << "only node 1 faulted";
  // Asking to enable does not clear a latched fault.
  left_.request_enable();
  run_for(0.3);
  EXPECT_EQ(left_.state(), State::kFault);
  left_.request_fault_reset();
  run_for(0.5);
  EXPECT_EQ(left_.state(), State::kSwitchOnDisabled);
  left_.request_enable();
  run_for(0.5);
  EXPECT_EQ(left_.state(), State::kOperationEnabled);
  EXPECT_NEAR(left_.velocity_mps(), 0.0, 1e-3) << "no leftover target after the reset";
}

TEST_F(HilDrives, sdo_to_missing_object_gets_abort_code) {
  fw::SdoValue v;
  const std::string err = left_.sdo_read(bus_, 0x2000, 0, v);
  EXPECT_NE(err.find("0x06020000"), std::string::npos) << err;
  const std::string ro = left_.sdo_write(bus_, fw::od::kStatusword, 0, fw::SdoValue::u16(0));
  EXPECT_NE(ro.find("0x06010002"), std::string::npos) << ro;
  EXPECT_EQ(left_.sdo_read(bus_, fw::od::kDeviceType, 0, v), "");
  EXPECT_EQ(v.raw(), 0x00020192u);
}

// can-utils as an independent peer: candump records the drives' heartbeats, and an NMT stop sent
// with cansend is obeyed (the heartbeat then reports Stopped).
TEST_F(HilDrives, candump_sees_heartbeats_and_cansend_nmt_is_obeyed) {
  configure_and_enable();
  const std::string dump = (dir_ / "candump.txt").string();
  // candump exits by itself after 40 frames (~1 s of two 50 ms producers), so its output is
  // complete and flushed; timeout bounds it if the heartbeats never come.
  const pid_t cd = spawn({"/bin/sh", "-c", "exec timeout 10 candump -L -n 40 vcan0,701:7FF,702:7FF > " + dump});
  ASSERT_GT(cd, 0);
  run_for(0.5);
  ASSERT_EQ(std::system("cansend vcan0 000#0201"), 0);  // NMT stop node 1
  int status = -1;
  for (int i = 0; i < 500 && ::waitpid(cd, &status, WNOHANG) == 0; ++i) run_for(kPeriod);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "candump did not see 40 heartbeats";
  std::ifstream in(dump);
  int hb1 = 0, hb2 = 0, stopped1 = 0;
  for (std::string line; std::getline(in, line);) {
    const auto p = fw::parse_candump_line(line);
    ASSERT_TRUE(p.ok) << line << ": " << p.error;
    if (p.frame.id == 0x701) ++hb1;
    if (p.frame.id == 0x702) ++hb2;
    if (p.frame.id == 0x701 && p.frame.data[0] == 0x04) ++stopped1;
  }
  EXPECT_EQ(hb1 + hb2, 40);
  EXPECT_GE(hb1, 10);
  EXPECT_GE(hb2, 10);
  EXPECT_GE(stopped1, 2);
  EXPECT_EQ(left_.nmt_state(), fw::NmtState::kStopped);
  EXPECT_EQ(right_.nmt_state(), fw::NmtState::kOperational);
  // The simulator's own bus log is candump format too, with what it saw and sent.
  std::ifstream log(log_);
  int lines = 0, nmt_seen = 0, tpdo1 = 0;
  for (std::string line; std::getline(log, line); ++lines) {
    const auto p = fw::parse_candump_line(line);
    ASSERT_TRUE(p.ok) << line;
    if (p.frame.id == 0x000) ++nmt_seen;
    if (p.frame.id == 0x181) ++tpdo1;
  }
  EXPECT_GT(lines, 100);
  EXPECT_GE(nmt_seen, 1);
  EXPECT_GT(tpdo1, 10);
}

// A drive answering every SDO in 400 ms (issue 28: 2 of 14 starts failed at 116..166 ms with the
// old 100 ms, no retry) starts with the default SDO timing, on a real vcan0 against the
// simulator process; its orderly end (release()) leaves no EMCY once the heartbeat ends. One
// drive only: each start-up SDO costs 0.4 s (~15 s for one drive).
TEST(HilDriveStartup, a_drive_answering_every_sdo_in_400_ms_starts_and_its_clean_end_raises_no_emcy) {
  proxbase::hil_sim::ChildProcess sim;
  ASSERT_EQ(sim.start({PROXBASE_HIL_SIM_EXE, "--iface", "vcan0", "--nodes", "1", "--rate-hz", "200",
                       "--sdo-delay", "400"},
                      "[slow sim] ", /*verbose=*/true),
            "");
  fw::SocketCanBus bus;
  fw::SocketCanOptions o;
  o.interface = "vcan0";
  ASSERT_EQ(bus.open(o), "");
  std::this_thread::sleep_for(500ms);  // the simulator's socket is up
  fw::Cia402DriveConfig c;              // the default drive data: SDO 1 s, 2 retries, identity
  c.node_id = 1;
  c.wheel = {1.0, 4096.0, 0.05, false};
  c.state_transition_timeout = 1000ms;
  fw::Cia402Drive drive(c);
  fw::CanopenMaster master;
  const double t0 = mono_s();
  ASSERT_EQ(drive.configure(bus), "");
  const double configure_s = mono_s() - t0;
  ASSERT_EQ(drive.enable(bus, 5000ms, &master), "");
  std::printf("slow drive (400 ms per SDO) configured in %.1f s, enabled\n", configure_s);
  EXPECT_GT(configure_s, 10.0) << "every SDO answer really waited 400 ms";
  drive.request_disable();
  std::array<fw::CanFrame, 64> buf;
  int emcy = 0;
  const auto drain = [&] {
    for (int n; (n = bus.receive(buf)) > 0;) {
      for (int i = 0; i < n; ++i) {
        const auto& f = buf[static_cast<std::size_t>(i)];
        if (fw::classify_cob_id(f.id).kind == fw::CobKind::kEmcy) ++emcy;
        drive.handle_frame(f, mono_ns());
      }
    }
  };
  for (int i = 0; i < 25; ++i) {  // 0.5 s of cycles: disabled, heartbeat both ways
    drain();
    fw::CanFrame rpdo;
    drive.make_rpdo(rpdo);
    bus.send(rpdo);
    master.cycle(bus, mono_ns());
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(drive.release(bus, master), "");
  const double end = mono_s() + 1.0;  // the master heartbeat has ended: 5 x the consumer timeout
  while (mono_s() < end) {
    bus.wait_readable(50ms);
    drain();
  }
  EXPECT_EQ(emcy, 0) << "an EMCY after the clean end (0x8130: consumer still armed)";
  bus.close();
  EXPECT_EQ(WEXITSTATUS(sim.stop()), 0);
}

TEST(HilDriveStartup, a_drive_of_another_vendor_refuses_start_naming_the_node_found_and_expected) {
  proxbase::hil_sim::ChildProcess sim;
  ASSERT_EQ(sim.start({PROXBASE_HIL_SIM_EXE, "--iface", "vcan0", "--nodes", "2", "--rate-hz", "200",
                       "--vendor-id", "0x000000AB"},
                      "[other vendor] ", /*verbose=*/true),
            "");
  fw::SocketCanBus bus;
  fw::SocketCanOptions o;
  o.interface = "vcan0";
  ASSERT_EQ(bus.open(o), "");
  std::this_thread::sleep_for(500ms);
  fw::Cia402DriveConfig c;
  c.node_id = 2;
  fw::Cia402Drive drive(c);
  const std::string e = drive.configure(bus);
  EXPECT_NE(e.find("node 2: identity mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("vendor id 0x000000ab"), std::string::npos) << e;
  EXPECT_NE(e.find("expected device type 0x00020192, vendor id 0x00505842"), std::string::npos) << e;
  bus.close();
  EXPECT_EQ(WEXITSTATUS(sim.stop()), 0);
}

// proxbase_hil_sim with another maker's fixed mapping (RPDO2 = controlword + target velocity;
// TPDO1 = statusword + 0x6061 + velocity actual; TPDO3 = position actual) on vcan: the master
// with that layout in verify mode starts it and drives it; with the default layout it refuses.
TEST(HilDriveStartup, a_drive_with_another_makers_fixed_pdo_layout_is_verified_and_driven_over_vcan) {
  proxbase::hil_sim::ChildProcess sim;
  ASSERT_EQ(sim.start({PROXBASE_HIL_SIM_EXE, "--iface", "vcan0", "--nodes", "1", "--rate-hz", "500",
                       "--pdo-layout", "other_maker", "--fixed-pdo-mapping"},
                      "[other layout] ", /*verbose=*/true),
            "");
  fw::SocketCanBus bus;
  fw::SocketCanOptions o;
  o.interface = "vcan0";
  ASSERT_EQ(bus.open(o), "");
  std::this_thread::sleep_for(500ms);
  fw::Cia402DriveConfig c;
  c.node_id = 1;
  c.wheel = {1.0, 4096.0, 0.05, false};
  c.state_transition_timeout = 1000ms;
  c.pdo_mapping = fw::PdoMappingMode::kVerify;
  {
    fw::Cia402Drive refused(c);  // the default layout
    const std::string e = refused.configure(bus);
    EXPECT_NE(e.find("node 1: PDO mapping 0x1600 (RPDO1 mapping): the drive maps 0 objects"), std::string::npos) << e;
  }
  ASSERT_EQ(fw::parse_pdo_set("2: 0x6040 0x60FF", c.pdo_layout.rpdo), "");
  ASSERT_EQ(fw::parse_pdo_set("1: 0x6041 0x6061 0x606C; 3: 0x6064", c.pdo_layout.tpdo), "");
  fw::Cia402Drive drive(c);
  fw::CanopenMaster master;
  ASSERT_EQ(drive.configure(bus), "");
  ASSERT_EQ(drive.enable(bus, 5000ms, &master), "");
  drive.set_target_velocity(0.05);
  std::array<fw::CanFrame, 64> buf;
  for (int i = 0; i < 100; ++i) {  // 1 s of 10 ms cycles
    for (int n; (n = bus.receive(buf)) > 0;) {
      for (int k = 0; k < n; ++k) drive.handle_frame(buf[static_cast<std::size_t>(k)], mono_ns());
    }
    fw::CanFrame rpdo;
    drive.make_rpdo(rpdo);
    EXPECT_EQ(rpdo.id, 0x301u) << "the command on RPDO2";
    bus.send(rpdo);
    master.cycle(bus, mono_ns());
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(drive.state(), fw::Cia402State::kOperationEnabled);
  EXPECT_NEAR(drive.velocity_mps(), 0.05, 0.005) << "velocity from TPDO1, past 0x6061";
  EXPECT_GT(drive.position_m(), 0.02) << "position from TPDO3";
  EXPECT_LT(drive.feedback_age_ns(mono_ns()), 100'000'000);
  EXPECT_EQ(drive.malformed_frames(), 0u);
  drive.request_disable();
  ASSERT_EQ(drive.release(bus, master), "");
  bus.close();
  EXPECT_EQ(WEXITSTATUS(sim.stop()), 0);
}

}  // namespace

// The daemon's RT loop body on the host: InProcessBus + hil_sim's simulated drives, the REAL
// predictor (handmade model with a known comfort distance), mailboxes fed from a separate
// "comms" thread. Checks the docs/design.md §3 promise (zero heap allocations and zero minor page faults
// per cycle in steady state, over >= 10,000 cycles, with a hot swap in the middle) and that the
// base halts at the predicted comfort distance.
#include <gtest/gtest.h>

#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/daemon/loop_body.hpp"
#include "proxbase/firmware_if/cia402.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"
#include "proxbase/proxemics/world_frame.hpp"
#include "sim_fixture.hpp"
#include "test_model.hpp"
#include "../support/limit_malloc.hpp"

namespace {

using namespace proxbase;
using daemon::testing::InProcessRig;

void sleep_until(timespec& t, long period_ns) {
  t.tv_nsec += period_ns;
  while (t.tv_nsec >= 1'000'000'000) {
    t.tv_nsec -= 1'000'000'000;
    ++t.tv_sec;
  }
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
}

TEST(DaemonLoop, steady_state_cycles_make_no_allocation_and_no_page_fault_with_hot_swap) {
  // This case is about allocations over a whole approach: the in-process simulator thread may be
  // held off for more than 10 ms on a loaded 2-core host (ctest -j2), which the default feedback
  // supervision (10 periods at 1 kHz) rightly calls stale. Supervision has its own cases below.
  const control::RobotConfig cfg = daemon::load_config(
      PROXBASE_SOURCE_DIR "/config/robot.yaml",
      {"loop.rate_hz=1000", "model.path=/dev/null", "watchdog.feedback_max_age_periods=150"});
  InProcessRig rig(cfg);
  auto ports = std::make_unique<daemon::Ports>();
  proxemics::ModelSwap<> models;
  ASSERT_TRUE(models.publish(daemon::testing::comfort_test_model(1)));
  daemon::DaemonLoop body(daemon::loop_params(cfg), rig.bus(), rig.left, rig.right, *rig.master,
                          *ports, models, daemon::comfort_config(cfg));

  // Person 2 m ahead of the base, facing it (bearing 0: comfort distance d0 + c = 1.10 m).
  std::atomic<bool> feeding{true};
  std::thread comms([&] {
    daemon::PersonSample p{};
    p.pose = {2.0, 0.0, M_PI};
    while (feeding.load()) {
      p.received = control::monotonic_now();
      ++p.count;
      ports->person.try_set(p);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });

  control::RtLoop loop(cfg.loop_params());
  const control::RtSetupReport report = loop.configure_current_thread();
  if (!report.warnings.empty()) std::printf("rt setup: %s\n", report.warnings.c_str());

  constexpr long kPeriodNs = 1'000'000;
  control::CycleInfo info;
  info.period_s = 1e-3;
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  // Warm-up: enable, first predictions, every buffer touched once.
  for (int i = 0; i < 1000; ++i) {
    body.cycle(info);
    ++info.index;
    sleep_until(t, kPeriodNs);
  }
  daemon::ApproachSample a{};
  a.request.sequence = 1;
  a.request.active = true;
  a.request.speed_limit = 0.33;
  ports->approach.try_set(a);

  std::atomic<bool> swap_now{false}, swapped{false};
  std::thread swapper([&] {
    while (!swap_now.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    swapped = models.publish(daemon::testing::comfort_test_model(2));
  });

  constexpr int kCycles = 12000;
  std::int64_t allocations = 0, faults = 0;
  int comfort_valid = 0, approaching = 0;
  for (int i = 0; i < kCycles; ++i) {
    if (i == kCycles / 2) swap_now = true;
    proxbase::testing::AllocationCounts c;
    {
      proxbase::testing::AllocationGuard guard;
      body.cycle(info);
      c = guard.counts();
    }
    allocations += c.allocations;
    faults += c.minor_page_faults;
    comfort_valid += body.snapshot().comfort_valid ? 1 : 0;
    approaching += body.outputs().mode == control::ControllerMode::kApproaching ? 1 : 0;
    ++info.index;
    sleep_until(t, kPeriodNs);
  }
  swapper.join();
  feeding = false;
  comms.join();

  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(faults, 0);
  EXPECT_TRUE(swapped.load());
  EXPECT_EQ(body.snapshot().model_version, 2u) << "the loop runs on the swapped-in model";
  EXPECT_EQ(comfort_valid, kCycles) << "every cycle, including the swap, had a prediction";
  EXPECT_GT(approaching, 1000) << "the base really drove during the measured cycles";

  const auto& out = body.outputs();
  EXPECT_EQ(out.stop_reason, control::StopReason::kComfortDistanceReached);
  const auto pose = rig.true_pose();
  const double halt = std::hypot(2.0 - pose.x_m, 0.0 - pose.y_m);
  const double predicted = body.snapshot().comfort_distance;
  std::printf("halt %.4f m (true, sim), predicted comfort %.4f m\n", halt, predicted);
  EXPECT_NEAR(halt, predicted, 0.02);
  EXPECT_NEAR(predicted, 1.10, 0.05);
}

// A loop body over the in-process rig at 200 Hz (real time: the simulated drives run on their
// own thread), with a person 2 m ahead, fed fresh every cycle.
class LoopRig {
 public:
  explicit LoopRig(std::vector<std::string> overrides = {}) {
    overrides.insert(overrides.end(), {"loop.rate_hz=200", "model.path=/dev/null"});
    cfg_ = daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", overrides);
    rig_ = std::make_unique<InProcessRig>(cfg_);
    EXPECT_TRUE(models_.publish(daemon::testing::comfort_test_model(1)));
    body_ = std::make_unique<daemon::DaemonLoop>(daemon::loop_params(cfg_), rig_->bus(), rig_->left,
                                                 rig_->right, *rig_->master, ports_, models_,
                                                 daemon::comfort_config(cfg_));
    info_.period_s = 0.005;
    clock_gettime(CLOCK_MONOTONIC, &t_);
  }
  void run_for(double seconds) { run_cycles(static_cast<int>(seconds / info_.period_s)); }
  void set_consecutive_overruns(std::uint32_t n) { info_.consecutive_overruns = n; }
  void run_cycles(int n) {
    for (int i = 0; i < n; ++i) {
      person_.pose = person_pose_;
      person_.received = control::monotonic_now();
      ++person_.count;
      ports_.person.try_set(person_);
      body_->cycle(info_);
      ++info_.index;
      sleep_until(t_, 5'000'000);
    }
  }
  // An approach that drives past the comfort distance (stopped by the user, or at 0.3 m).
  void approach() {
    daemon::ApproachSample a{};
    a.request.sequence = ++approaches_;
    a.request.active = true;
    a.request.speed_limit = 0.33;
    a.request.halt_at_comfort = false;
    a.request.min_distance = 0.4;
    ports_.approach.try_set(a);
  }
  void reset() {
    ++stop_.reset_sequence;
    ports_.stop.try_set(stop_);
  }
  void set_stop_publisher_alive(bool alive) { ports_.liveliness.try_set({alive}); }
  void stop() {
    ++stop_.stop_sequence;
    stop_.stop_received = control::monotonic_now();
    ports_.stop.try_set(stop_);
  }
  // A frame from another node on the drive bus (the test thread is the loop's thread).
  void send_frame(const firmware_if::CanFrame& f) { EXPECT_TRUE(rig_->bus().send(f)); }
  void sim_command(const std::string& line) {
    const auto parsed = hil_sim::parse_control_command(line);
    ASSERT_TRUE(parsed.ok) << parsed.error;
    rig_->sim.with_simulator(
        [&](hil_sim::DriveSimulator& s) { EXPECT_EQ(s.apply(parsed.command), ""); });
  }
  firmware_if::Cia402State sim_state(std::uint8_t node) {
    firmware_if::Cia402State st{};
    rig_->sim.with_simulator([&](hil_sim::DriveSimulator& s) { st = s.drive(node)->power_state(); });
    return st;
  }
  void place_person(control::Pose2d p) { person_pose_ = p; }
  // A room (REP-103 world frame, as a RoomUpdate carries it).
  void set_room(const std::vector<proxemics::Vec2>& world) {
    daemon::RoomSample room{};
    room.valid = true;
    room.world.count = static_cast<int>(world.size());
    for (std::size_t i = 0; i < world.size(); ++i) room.world.vertices[i] = world[i];
    room.scene = proxemics::scene_room_from_world(room.world.vertices.data(), room.world.count);
    ports_.room.try_set(room);
  }
  void approach_to_comfort() {
    daemon::ApproachSample a{};
    a.request.sequence = ++approaches_;
    a.request.active = true;
    a.request.speed_limit = 0.33;
    ports_.approach.try_set(a);
  }
  void cancel() {
    daemon::ApproachSample a{};
    a.request.sequence = ++approaches_;
    a.request.active = false;
    ports_.approach.try_set(a);
  }
  firmware_if::Cia402Drive& left() { return rig_->left; }
  daemon::DaemonLoop& mutable_body() { return *body_; }
  firmware_if::Cia402Drive& right() { return rig_->right; }
  bool take_event(daemon::StopRecord& r) { return ports_.stop_events.try_pop(r); }
  void inject_fault(std::uint8_t node) {
    rig_->sim.with_simulator([node](hil_sim::DriveSimulator& s) {
      hil_sim::SimCommand c;
      c.kind = hil_sim::SimCommandKind::kFault;
      c.node = node;
      EXPECT_EQ(s.apply(c), "");
    });
  }
  double x() { return rig_->true_pose().x_m; }
  const daemon::DaemonLoop& body() const { return *body_; }

 private:
  control::RobotConfig cfg_;
  std::unique_ptr<InProcessRig> rig_;
  daemon::Ports ports_;
  proxemics::ModelSwap<> models_;
  std::unique_ptr<daemon::DaemonLoop> body_;
  control::CycleInfo info_;
  timespec t_{};
  daemon::PersonSample person_{};
  control::Pose2d person_pose_{2.0, 0.0, M_PI};
  daemon::StopSample stop_{};
  std::uint32_t approaches_ = 0;
};

namespace fw = firmware_if;
using Mode = control::ControllerMode;

// Safety gate (step 6a): reach each controller state, then a Stop: the RPDOs of THAT cycle carry
// the quick-stop controlword on both drives.
TEST(DaemonLoop, latched_stop_gives_the_quick_stop_controlword_at_once_in_every_controller_state) {
  struct Case {
    const char* name;
    std::function<void(LoopRig&)> reach;
    Mode expected;
  };
  const std::vector<Case> cases = {
      {"idle", [](LoopRig& r) { r.run_for(0.5); }, Mode::kIdle},
      {"turning",
       [](LoopRig& r) {
         r.place_person({0.0, 2.0, -M_PI / 2});  // to the left: turn in place first
         r.run_for(0.3);
         r.approach_to_comfort();
         r.run_for(0.1);
       },
       Mode::kTurning},
      {"approaching",
       [](LoopRig& r) {
         r.run_for(0.3);
         r.approach_to_comfort();
         r.run_for(1.0);
       },
       Mode::kApproaching},
      {"halting",
       [](LoopRig& r) {
         r.run_for(0.3);
         r.approach_to_comfort();
         r.run_for(1.5);
         r.cancel();
         r.run_cycles(3);
       },
       Mode::kHalting},
      {"halted",
       [](LoopRig& r) {
         r.run_for(0.3);
         r.approach_to_comfort();
         r.run_for(8.0);
       },
       Mode::kHalted},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    LoopRig r;
    c.reach(r);
    ASSERT_EQ(r.body().outputs().mode, c.expected) << "scenario did not reach the state";
    r.stop();
    r.run_cycles(1);
    EXPECT_EQ(r.left().last_controlword(), fw::controlword::kCmdQuickStop);
    EXPECT_EQ(r.right().last_controlword(), fw::controlword::kCmdQuickStop);
    EXPECT_EQ(r.body().outputs().command, control::DriveCommand::kQuickStop);
  }
}

TEST(DaemonLoop, a_stop_between_cycles_goes_out_in_a_safety_cycle_without_allocating) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  ASSERT_EQ(r.body().outputs().mode, Mode::kApproaching);
  r.stop();  // as the comms thread does, then RtLoop::wake_from_non_rt()
  proxbase::testing::AllocationCounts c;
  {
    proxbase::testing::AllocationGuard guard;
    r.mutable_body().safety_cycle();
    c = guard.counts();
  }
  EXPECT_EQ(c.allocations, 0);
  EXPECT_EQ(r.left().last_controlword(), fw::controlword::kCmdQuickStop);
  EXPECT_EQ(r.right().last_controlword(), fw::controlword::kCmdQuickStop);
  EXPECT_EQ(r.body().safety_cycles(), 1u);
  r.run_for(1.0);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched) << "one latch";
  daemon::StopRecord rec{};
  bool got = false;
  while (r.take_event(rec)) got = got || rec.event.reason == control::StopReason::kStopSignal;
  EXPECT_TRUE(got) << "the periodic cycles then report the stop";
  r.mutable_body().safety_cycle();  // nothing new in the mailbox: nothing sent
  EXPECT_EQ(r.body().safety_cycles(), 1u);
}

TEST(DaemonLoop, a_sustained_late_loop_trips_the_overrun_watchdog_with_its_reason) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  r.set_consecutive_overruns(6);  // watchdog.max_consecutive_overruns is 5
  r.run_cycles(1);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kLoopOverrun);
  EXPECT_EQ(r.left().last_controlword(), fw::controlword::kCmdQuickStop);
  r.set_consecutive_overruns(0);
  r.run_for(1.0);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched) << "latched until Reset";
}

TEST(DaemonLoop, reset_40_ms_after_a_stop_is_refused_and_says_why) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  r.stop();
  r.run_cycles(8);  // 40 ms at 200 Hz
  r.reset();
  r.run_cycles(2);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
  EXPECT_EQ(r.body().snapshot().reset_refusal, control::ResetRefusal::kStopNotReleased);
  r.run_for(1.0);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched) << "never deferred";
  r.reset();
  r.run_for(0.3);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kClear);
  EXPECT_EQ(r.body().snapshot().reset_refusal, control::ResetRefusal::kNone);
}

// The one-frame attack: NMT "enter pre-operational" to all nodes during an approach, with
// the drives' own abort-connection reaction (0x6007) removed by the same rogue node: the master
// sees the NMT state in the heartbeats, latches a category 1 stop with its reason and reaches the
// drives by SDO (served in Pre-operational), which quick-stops them.
TEST(DaemonLoop, nmt_pre_operational_to_all_nodes_quick_stops_the_base_by_sdo) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.5);
  ASSERT_GT(r.x(), 0.2);
  for (const std::uint8_t node : {std::uint8_t{1}, std::uint8_t{2}}) {
    r.send_frame(fw::encode_sdo_download_request(node, fw::od::kAbortConnectionOptionCode, 0,
                                                 fw::SdoValue::i16(0)));
  }
  r.run_cycles(2);
  r.send_frame(fw::encode_nmt({fw::NmtCommand::kEnterPreOperational, 0}));
  const double x_attack = r.x();
  r.run_for(1.5);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kDriveNmtNotOperational);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
  const double x_end = r.x();
  r.run_for(0.5);
  EXPECT_NEAR(r.x(), x_end, 0.001) << "the base is at rest";
  // 0.33 m/s, ~50 ms to see the heartbeat, then the 1.5 m/s^2 ramp: well under 0.15 m.
  EXPECT_LT(x_end - x_attack, 0.15) << "stopped, not driving on";
  EXPECT_NE(r.sim_state(1), firmware_if::Cia402State::kOperationEnabled);
  EXPECT_NE(r.sim_state(2), firmware_if::Cia402State::kOperationEnabled);
}

TEST(DaemonLoop, nmt_stop_to_one_node_is_answered_with_nmt_start_and_the_quick_stop_rpdo) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.5);
  r.send_frame(fw::encode_sdo_download_request(1, fw::od::kAbortConnectionOptionCode, 0,
                                               fw::SdoValue::i16(0)));
  r.run_cycles(2);
  r.send_frame(fw::encode_nmt({fw::NmtCommand::kStop, 1}));  // SDO is not served in Stopped
  const double x_attack = r.x();
  r.run_for(1.5);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kDriveNmtNotOperational);
  EXPECT_LT(r.x() - x_attack, 0.15);
  EXPECT_NE(r.sim_state(1), firmware_if::Cia402State::kOperationEnabled);
}

TEST(DaemonLoop, tpdo_loss_with_heartbeats_alive_is_a_feedback_stale_fault) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  // A rogue configuration write disables the left drive's TPDO1 (COB-ID bit 31).
  r.send_frame(fw::encode_sdo_download_request(1, fw::od::kTpdo1Communication, fw::od::kPdoCobIdSub,
                                               fw::SdoValue::u32(fw::od::kPdoCobIdDisabled | 0x181)));
  r.run_for(1.0);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kDriveFeedbackStale);
  EXPECT_FALSE(r.body().snapshot().drive_feedback_fresh[0]);
  EXPECT_TRUE(r.body().snapshot().drive_feedback_fresh[1]);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
}

// Drives of another maker whose fixed mapping is not the default (RPDO2 = controlword + target
// velocity; TPDO1 = statusword + 0x6061 + velocity actual; TPDO3 = position actual), set up by
// the configuration keys alone: the daemon verifies the mapping, approaches, halts at the
// comfort distance, and supervises the feedback TPDO's age as with the default layout.
const std::vector<std::string> kOtherMakerKeys = {
    "drives.left.pdo_mapping=verify", "drives.right.pdo_mapping=verify",
    "drives.left.rpdo_layout='2: 0x6040 0x60FF'", "drives.right.rpdo_layout='2: 0x6040 0x60FF'",
    "drives.left.tpdo_layout='1: 0x6041 0x6061 0x606C; 3: 0x6064'",
    "drives.right.tpdo_layout='1: 0x6041 0x6061 0x606C; 3: 0x6064'"};

TEST(DaemonLoop, drives_with_another_makers_fixed_pdo_layout_approach_and_halt_at_the_comfort_distance) {
  LoopRig r(kOtherMakerKeys);
  EXPECT_EQ(r.left().pdo_plan().command_rpdo, 2);
  EXPECT_EQ(r.right().pdo_plan().position_tpdo, 3);
  r.run_for(0.3);
  r.approach_to_comfort();
  r.run_for(8.0);
  EXPECT_EQ(r.body().outputs().mode, Mode::kHalted);
  EXPECT_EQ(r.body().outputs().stop_reason, control::StopReason::kComfortDistanceReached);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kClear);
  const double halt = 2.0 - r.x();
  EXPECT_NEAR(halt, r.body().snapshot().comfort_distance, 0.02) << "true halt vs prediction";
  EXPECT_NEAR(r.left().position_m(), r.x(), 0.02) << "position from TPDO3 followed the wheel";
  EXPECT_EQ(r.left().malformed_frames(), 0u);
}

TEST(DaemonLoop, with_another_makers_layout_losing_the_feedback_tpdo_is_a_feedback_stale_fault) {
  LoopRig r(kOtherMakerKeys);
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  // Statusword and velocity are on TPDO1 here too; position (TPDO3) goes on.
  r.send_frame(fw::encode_sdo_download_request(1, fw::od::kTpdo1Communication, fw::od::kPdoCobIdSub,
                                               fw::SdoValue::u32(fw::od::kPdoCobIdDisabled | 0x181)));
  r.run_for(1.0);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kDriveFeedbackStale);
  EXPECT_FALSE(r.body().snapshot().drive_feedback_fresh[0]);
  EXPECT_TRUE(r.body().snapshot().drive_feedback_fresh[1]);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
}

TEST(DaemonLoop, a_300_ms_link_delay_is_caught_by_drive_supervision) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.0);
  r.sim_command("delay 1 300");
  r.run_for(2.0);
  const auto reason = r.body().snapshot().watchdog_reason;
  EXPECT_TRUE(reason == control::StopReason::kDriveFeedbackStale ||
              reason == control::StopReason::kDriveFeedbackMismatch)
      << "reason " << static_cast<int>(reason);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
}

// A drive that no longer takes the master's RPDO (a rogue write disabled its RPDO1) keeps its
// last target while heartbeats and TPDOs flow: only the consistency check can see it.
TEST(DaemonLoop, a_drive_ignoring_its_commands_is_a_feedback_mismatch_fault) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.5);
  r.send_frame(fw::encode_sdo_download_request(1, fw::od::kRpdo1Communication, fw::od::kPdoCobIdSub,
                                               fw::SdoValue::u32(fw::od::kPdoCobIdDisabled | 0x201)));
  r.run_cycles(2);
  r.cancel();  // the controller halts; drive 1 does not follow
  r.run_for(1.5);
  EXPECT_EQ(r.body().snapshot().watchdog_reason, control::StopReason::kDriveFeedbackMismatch);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
  // The quick stop reached it by SDO: the wheel is at rest although its RPDO is dead.
  EXPECT_NE(r.sim_state(1), firmware_if::Cia402State::kOperationEnabled);
  EXPECT_LT(std::abs(r.left().velocity_mps()), 0.005);
}

TEST(DaemonLoop, drive_fault_halts_and_the_base_moves_again_only_after_a_reset) {
  LoopRig r;
  r.run_for(0.5);
  r.approach();
  r.run_for(1.5);
  ASSERT_GT(r.x(), 0.1) << "the approach started";
  r.inject_fault(1);
  r.run_for(1.0);
  EXPECT_EQ(r.body().outputs().stop_reason, control::StopReason::kDriveFault);
  EXPECT_TRUE(r.body().snapshot().drive_fault[0]);
  const double x_halted = r.x();
  r.approach();
  r.run_for(1.0);
  EXPECT_NEAR(r.x(), x_halted, 0.002) << "no motion before a reset";
  r.reset();
  r.run_for(1.0);
  EXPECT_FALSE(r.body().snapshot().drive_fault[0]) << "the reset sent the fault-reset edge";
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kClear)
      << "watchdog reason " << static_cast<int>(r.body().snapshot().watchdog_reason);
  r.approach();
  r.run_for(2.0);
  EXPECT_GT(r.x(), x_halted + 0.05) << "moves again after the reset";
}

TEST(DaemonLoop, dead_man_never_seen_stop_publisher_blocks_motion_without_latching) {
  LoopRig r({"watchdog.dead_man=true"});
  r.set_stop_publisher_alive(false);
  r.run_for(0.5);
  r.approach();
  r.run_for(1.0);
  EXPECT_LT(std::abs(r.x()), 0.001) << "no stop source seen yet: no motion";
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kClear);
  r.set_stop_publisher_alive(true);
  r.run_for(0.2);
  r.approach();
  r.run_for(1.5);
  const double x_moving = r.x();
  EXPECT_GT(x_moving, 0.1) << "the stop source appeared: the approach runs";
  r.set_stop_publisher_alive(false);
  r.run_for(1.5);
  EXPECT_EQ(r.body().outputs().stop_reason, control::StopReason::kStopLivelinessLost);
  EXPECT_EQ(r.body().snapshot().latch, control::StopLatchState::kLatched);
  const double x_halted = r.x();
  r.set_stop_publisher_alive(true);
  r.approach();
  r.run_for(1.0);
  EXPECT_NEAR(r.x(), x_halted, 0.002) << "the loss latched: no motion until a reset";
}

}  // namespace

TEST(DaemonLoop, stop_event_reports_the_speed_the_base_had_when_the_stop_was_taken) {
  LoopRig r;
  r.run_for(0.5);
  r.approach();
  r.run_for(1.5);
  const double x0 = r.x();
  r.run_for(0.2);
  const double v_true = (r.x() - x0) / 0.2;  // cruising: constant over the last 0.2 s
  ASSERT_GT(v_true, 0.2) << "moving at speed";
  r.stop();
  r.run_for(1.0);
  daemon::StopRecord rec{};
  bool got = false;
  while (r.take_event(rec)) got = got || rec.event.reason == control::StopReason::kStopSignal;
  ASSERT_TRUE(got);
  std::printf("trigger speed %.3f m/s, true speed before the stop %.3f m/s\n",
              double(rec.trigger_speed), v_true);
  // Never below the true speed (the stop-distance bound is computed from it); not far above.
  EXPECT_GE(rec.trigger_speed, v_true - 0.01);
  EXPECT_LE(rec.trigger_speed, v_true + 0.05);
}

// A comfort approach that cannot be predicted halts at once, and the record says what the
// predictor found in the cycle the halt was taken in (the daemon logs it beside the reason).
TEST(DaemonLoop, an_approach_to_a_person_outside_the_room_halts_and_records_why) {
  LoopRig r;
  r.set_room({{5.0, -1.0}, {7.0, -1.0}, {7.0, 1.0}, {5.0, 1.0}});  // the person at x = 2 is not in it
  r.run_for(0.5);
  r.approach_to_comfort();
  r.run_for(0.5);
  daemon::StopRecord rec{};
  bool got = false;
  while (r.take_event(rec)) got = got || rec.event.reason == control::StopReason::kNoComfortPrediction;
  ASSERT_TRUE(got);
  EXPECT_TRUE(rec.trigger_scene.person_valid);
  EXPECT_EQ(static_cast<proxemics::ComfortFlag>(rec.trigger_scene.comfort_flag),
            proxemics::ComfortFlag::kPersonOutsideRoom);
  EXPECT_TRUE(rec.trigger_scene.room_received);
  EXPECT_EQ(rec.trigger_scene.room.count, 4);
  EXPECT_NEAR(rec.trigger_scene.person_x, 2.0, 1e-9);
  EXPECT_LT(std::abs(r.x()), 0.01) << "the base did not move";
}

// Shutdown is a mode of the loop (step 6b), not a second loop: from full speed the drives ramp to
// zero with the Halt bit, then are disabled, and the loop says it is done.
TEST(DaemonLoop, shutdown_mode_halts_the_moving_base_then_disables_both_drives) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.5);
  ASSERT_EQ(r.body().outputs().mode, Mode::kApproaching);
  ASSERT_GT(std::abs(r.left().velocity_mps()), 0.1);
  r.mutable_body().request_shutdown_from_non_rt();
  r.run_cycles(1);
  EXPECT_EQ(r.body().outputs().command, control::DriveCommand::kHalt);
  EXPECT_TRUE(r.left().last_controlword() & fw::controlword::kHalt);
  int cycles = 0;
  while (!r.body().shutdown_done_from_non_rt() && cycles < 500) {
    r.run_cycles(1);
    ++cycles;
  }
  ASSERT_TRUE(r.body().shutdown_done_from_non_rt()) << "not done after " << cycles << " cycles";
  EXPECT_LT(std::abs(r.left().velocity_mps()), 1e-3);
  EXPECT_LT(std::abs(r.right().velocity_mps()), 1e-3);
  EXPECT_NE(r.left().state(), fw::Cia402State::kOperationEnabled);
  EXPECT_NE(r.right().state(), fw::Cia402State::kOperationEnabled);
  EXPECT_NE(r.sim_state(1), fw::Cia402State::kOperationEnabled);
  EXPECT_NE(r.sim_state(2), fw::Cia402State::kOperationEnabled);
}

// A Stop during shutdown is still a quick stop: the shutdown mode comes after the safety gate.
TEST(DaemonLoop, a_stop_during_shutdown_stays_a_quick_stop) {
  LoopRig r;
  r.run_for(0.3);
  r.approach();
  r.run_for(1.5);
  r.mutable_body().request_shutdown_from_non_rt();
  r.run_cycles(2);
  r.stop();
  r.run_cycles(1);
  EXPECT_EQ(r.body().outputs().command, control::DriveCommand::kQuickStop);
  EXPECT_EQ(r.left().last_controlword(), fw::controlword::kCmdQuickStop);
  EXPECT_EQ(r.right().last_controlword(), fw::controlword::kCmdQuickStop);
}

// The daemon's RT loop body on the host: InProcessBus + hil_sim's simulated drives, the REAL
// predictor (handmade model with a known comfort distance), mailboxes fed from a separate
// "comms" thread. Checks the DESIGN §3 promise (zero heap allocations and zero minor page faults
// per cycle in steady state, over >= 10,000 cycles, with a hot swap in the middle) and that the
// base halts at the predicted comfort distance.
#include <gtest/gtest.h>

#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "proxbase/daemon/loop_body.hpp"
#include "sim_fixture.hpp"
#include "test_model.hpp"
#include "../support/limit_malloc.hpp"

namespace {

using namespace proxbase;
using daemon::testing::InProcessRig;

control::RobotConfig test_config() {
  return daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml",
                             {"loop.rate_hz=1000", "model.path=/dev/null"});
}

void sleep_until(timespec& t, long period_ns) {
  t.tv_nsec += period_ns;
  while (t.tv_nsec >= 1'000'000'000) {
    t.tv_nsec -= 1'000'000'000;
    ++t.tv_sec;
  }
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
}

TEST(DaemonLoop, steady_state_cycles_make_no_allocation_and_no_page_fault_with_hot_swap) {
  const control::RobotConfig cfg = test_config();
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

}  // namespace

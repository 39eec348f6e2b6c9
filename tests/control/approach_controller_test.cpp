#include "proxbase/control/approach_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "harness.hpp"

namespace proxbase::control::test {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Case {
  double bearing_deg;
  double heading_offset_deg;
};

class ApproachFromBearing : public ::testing::TestWithParam<Case> {};

TEST_P(ApproachFromBearing, halts_within_2cm_of_comfort_distance) {
  const Case c = GetParam();
  Harness h = make_harness(c.bearing_deg * kDeg, c.heading_offset_deg * kDeg);
  // The prediction changes with the geometry (as the real one does with wall distances).
  h.comfort = [](const Pose2d& base, const Pose2d& person) {
    return 0.7 + 0.1 * std::sin(std::atan2(base.y - person.y, base.x - person.x)) +
           0.02 * std::hypot(base.x - person.x, base.y - person.y);
  };
  h.approach();
  h.run_until_event();
  ASSERT_EQ(h.events, 1);
  const StopEvent& e = h.last_event;
  EXPECT_EQ(e.reason, StopReason::kComfortDistanceReached);
  EXPECT_EQ(e.category, StopCategory::kCategory2);
  const double comfort = h.comfort(h.plant.true_pose(), h.in.person.pose);
  const double error = h.distance() - comfort;
  std::printf("bearing %6.1f deg, heading offset %6.1f deg: comfort %.4f m, halt %.4f m, "
              "error %+.4f m\n",
              c.bearing_deg, c.heading_offset_deg, comfort, h.distance(), error);
  EXPECT_LT(std::abs(error), 0.02);
  EXPECT_NEAR(e.stop_distance, h.distance(), 0.005);  // odometry agrees with the truth
  // Drives stay enabled (category 2) and the base stays put afterwards.
  EXPECT_EQ(h.out.command, DriveCommand::kHalt);
  EXPECT_TRUE(h.plant.enabled(0) && h.plant.enabled(1));
  const double d_rest = h.distance();
  for (int i = 0; i < 200; ++i) h.cycle();
  EXPECT_NEAR(h.distance(), d_rest, 1e-3);
  EXPECT_EQ(h.out.mode, ControllerMode::kHalted);
}

INSTANTIATE_TEST_SUITE_P(Bearings, ApproachFromBearing,
                         ::testing::Values(Case{-90, 0}, Case{-45, 0}, Case{0, 0}, Case{45, 0},
                                           Case{90, 0}, Case{180, 0}, Case{30, 60},
                                           Case{-60, -150}, Case{120, 15}));

TEST(ApproachController, turns_in_place_first_when_far_off_heading) {
  Harness h = make_harness(0.0, 120 * kDeg);
  h.approach();
  bool saw_turning = false;
  for (int i = 0; i < 60; ++i) {
    h.cycle();
    if (h.out.mode == ControllerMode::kTurning) {
      saw_turning = true;
      EXPECT_NEAR(h.out.left_velocity + h.out.right_velocity, 0.0, 1e-12);  // no translation
    }
  }
  EXPECT_TRUE(saw_turning);
  h.run_until_event();
  EXPECT_EQ(h.last_event.reason, StopReason::kComfortDistanceReached);
}

TEST(ApproachController, respects_speed_and_acceleration_limits) {
  Harness h = make_harness(0.0, 0.0, 2.5);
  h.approach(0.25);
  double prev_v = 0.0;
  double peak = 0.0;
  const ApproachControllerParams p;
  for (int i = 0; i < 3000 && h.events == 0; ++i) {
    h.cycle();
    const double v = 0.5 * (h.out.left_velocity + h.out.right_velocity);
    peak = std::max(peak, v);
    EXPECT_LE(v, 0.25 + 1e-9);
    EXPECT_LE(v - prev_v, p.accel * kPeriod + 1e-9);
    // While following targets; the final zero target goes with the Halt bit (drive's 0x6084 ramp).
    if (h.out.command == DriveCommand::kEnable) {
      EXPECT_GE(v - prev_v, -p.max_decel * kPeriod - 1e-9);
    }
    prev_v = v;
  }
  EXPECT_GT(peak, 0.24);  // it did reach the requested speed
}

TEST(ApproachController, person_inside_comfort_distance_halts_without_moving) {
  Harness h = make_harness(0.0, 0.0, 0.6);  // comfort is 0.8
  h.approach();
  for (int i = 0; i < 100; ++i) {
    h.cycle();
    EXPECT_EQ(h.out.left_velocity, 0.0);
    EXPECT_EQ(h.out.right_velocity, 0.0);
  }
  EXPECT_EQ(h.events, 1);
  EXPECT_EQ(h.last_event.reason, StopReason::kComfortDistanceReached);
}

TEST(ApproachController, no_motion_without_an_approach_command) {
  Harness h = make_harness(0.0, 0.0);
  for (int i = 0; i < 200; ++i) h.cycle();
  EXPECT_NEAR(h.distance(), 2.0, 1e-9);
  EXPECT_EQ(h.out.mode, ControllerMode::kIdle);
  EXPECT_EQ(h.events, 0);
}

TEST(ApproachController, stop_signal_quick_stops_at_once_and_stays_latched) {
  Harness h = make_harness(0.0, 0.0);
  h.approach();
  for (int i = 0; i < 300; ++i) h.cycle();  // 1.5 s: cruising
  ASSERT_EQ(h.out.mode, ControllerMode::kApproaching);
  h.signals.stop_asserted = true;
  h.signals.stop_sequence++;
  h.cycle();
  EXPECT_EQ(h.out.command, DriveCommand::kQuickStop);  // the very cycle it arrives
  EXPECT_EQ(h.out.left_velocity, 0.0);
  EXPECT_EQ(h.out.stop_reason, StopReason::kStopSignal);
  h.run_until_event();
  EXPECT_EQ(h.last_event.reason, StopReason::kStopSignal);
  EXPECT_EQ(h.last_event.category, StopCategory::kCategory1);
  // Approach commands during the latch are discarded; stop released but no reset: still stopped.
  h.signals.stop_asserted = false;
  h.approach();
  const double d = h.distance();
  for (int i = 0; i < 200; ++i) h.cycle();
  EXPECT_NEAR(h.distance(), d, 1e-4);
  EXPECT_EQ(h.out.mode, ControllerMode::kQuickStopping);
  // Reset: zero target goes out (Disable), then the drives re-enable; no motion without a new
  // approach command.
  h.signals.reset_sequence++;
  bool saw_disable = false;
  for (int i = 0; i < 100; ++i) {
    h.cycle();
    if (h.out.command == DriveCommand::kDisable) {
      saw_disable = true;
      EXPECT_EQ(h.out.left_velocity, 0.0);
    }
  }
  EXPECT_TRUE(saw_disable);
  EXPECT_EQ(h.latch.state(), StopLatchState::kClear);
  EXPECT_NEAR(h.distance(), d, 1e-4);
  EXPECT_TRUE(h.plant.enabled(0));
  h.approach();
  h.run_until_event();
  EXPECT_EQ(h.last_event.reason, StopReason::kComfortDistanceReached);
  EXPECT_LT(std::abs(h.distance() - 0.8), 0.02);
}

TEST(ApproachController, stale_pose_halts_the_approach_and_needs_a_new_command) {
  Harness h = make_harness(0.0, 0.0);
  h.approach();
  for (int i = 0; i < 200; ++i) h.cycle();
  h.pose_updates = false;
  h.run_until_event(5.0);
  EXPECT_EQ(h.last_event.reason, StopReason::kPersonPoseStale);
  EXPECT_EQ(h.last_event.category, StopCategory::kCategory2);
  h.pose_updates = true;
  const double d = h.distance();
  for (int i = 0; i < 200; ++i) h.cycle();
  EXPECT_NEAR(h.distance(), d, 1e-4);  // fresh pose alone does not resume
}

TEST(ApproachController, drive_fault_quick_stops_and_recovers_only_after_reset) {
  Harness h = make_harness(0.0, 0.0);
  h.approach();
  for (int i = 0; i < 200; ++i) h.cycle();
  h.wd_in.drive_fault[1] = true;
  h.cycle();
  EXPECT_EQ(h.out.command, DriveCommand::kQuickStop);
  h.run_until_event(5.0);
  // Latched through the stop latch, but the event names the watchdog that tripped it.
  EXPECT_EQ(h.last_event.reason, StopReason::kDriveFault);
  h.wd_in.drive_fault[1] = false;
  for (int i = 0; i < 100; ++i) h.cycle();
  EXPECT_EQ(h.watchdogs.status().reason, StopReason::kDriveFault);  // still latched
  EXPECT_EQ(h.out.command, DriveCommand::kQuickStop);
  h.watchdogs.reset();
  h.signals.reset_sequence++;
  for (int i = 0; i < 100; ++i) h.cycle();
  EXPECT_EQ(h.latch.state(), StopLatchState::kClear);
  EXPECT_TRUE(h.watchdogs.status().ok());
}

TEST(ApproachController, halt_on_user_stop_drives_past_comfort_until_stopped) {
  Harness h = make_harness(0.0, 0.0);
  h.approach();
  h.in.approach.halt_at_comfort = false;
  h.in.approach.min_distance = 0.3;
  int cycles = 0;
  while (h.distance() > 0.6 && cycles++ < 4000) h.cycle();  // well inside comfort (0.8 m)
  EXPECT_EQ(h.events, 0);
  EXPECT_EQ(h.out.mode, ControllerMode::kApproaching);
  h.signals.stop_sequence++;  // the person presses stop
  h.run_until_event(5.0);
  EXPECT_EQ(h.last_event.reason, StopReason::kStopSignal);
  // Without a stop it halts by itself at the minimum distance.
  Harness g = make_harness(0.0, 0.0);
  g.approach();
  g.in.approach.halt_at_comfort = false;
  g.in.approach.min_distance = 0.45;
  g.run_until_event();
  EXPECT_EQ(g.last_event.reason, StopReason::kMinDistanceReached);
  EXPECT_LT(std::abs(g.distance() - 0.45), 0.02);
}

TEST(ApproachController, a_preference_trial_drives_its_last_stretch_slowly_and_only_that) {
  // Comfort is 0.8 m; the slow stretch starts 0.4 m beyond it, at 1.2 m.
  Harness h = make_harness(0.0, 0.0, 2.5);
  h.in.approach.halt_at_comfort = false;
  h.in.approach.min_distance = 0.3;
  h.in.approach.slow_zone = 0.4;
  h.in.approach.slow_speed = 0.12;
  h.approach(0.3);
  double peak_outside = 0.0, peak_inside = 0.0;
  for (int i = 0; i < 6000 && h.events == 0 && h.distance() > 0.5; ++i) {
    h.cycle();
    const double v = 0.5 * (h.out.left_velocity + h.out.right_velocity);
    // The command slews down at the drive's decel once the stretch begins: judge it after 0.1 m.
    if (h.distance() > 1.25) peak_outside = std::max(peak_outside, v);
    if (h.distance() < 1.1) peak_inside = std::max(peak_inside, v);
  }
  EXPECT_GT(peak_outside, 0.29);
  EXPECT_LE(peak_inside, 0.12 + 1e-9);
  EXPECT_EQ(h.events, 0);
  // The comfort halt (the daemon's own approach) never slows: the stretch is for presses only.
  Harness g = make_harness(0.0, 0.0, 2.5);
  g.in.approach.slow_zone = 0.4;
  g.in.approach.slow_speed = 0.12;
  g.approach(0.3);
  double peak = 0.0;
  for (int i = 0; i < 6000 && g.events == 0; ++i) {
    g.cycle();
    if (g.distance() < 1.1 && g.distance() > 1.0) {
      peak = std::max(peak, 0.5 * (g.out.left_velocity + g.out.right_velocity));
    }
  }
  EXPECT_GT(peak, 0.2);
}

TEST(ApproachController, no_command_or_margin_brings_the_base_inside_the_distance_floor) {
  // An ApproachCommand asking for 0.01 m (the case that once got through): the floor (0.35 m) holds.
  Harness g = make_harness(0.0, 0.0);
  g.approach();
  g.in.approach.halt_at_comfort = false;
  g.in.approach.min_distance = 0.01;
  g.run_until_event();
  EXPECT_EQ(g.last_event.reason, StopReason::kSafetyFloorReached);
  EXPECT_GE(g.distance(), g.controller.params().min_person_distance - 0.005);
  EXPECT_LT(g.distance(), g.controller.params().min_person_distance + 0.02);
}

TEST(ApproachController, withdrawn_approach_halts_on_the_ramp) {
  Harness h = make_harness(0.0, 0.0);
  h.approach();
  for (int i = 0; i < 300; ++i) h.cycle();
  h.in.approach.sequence++;
  h.in.approach.active = false;
  h.cycle();
  EXPECT_EQ(h.out.command, DriveCommand::kHalt);
  h.run_until_event(5.0);
  EXPECT_EQ(h.last_event.reason, StopReason::kApproachCancelled);
}

}  // namespace
}  // namespace proxbase::control::test

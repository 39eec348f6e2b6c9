#include "proxbase/control/watchdogs.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace proxbase::control {
namespace {

constexpr TimeNs kMs = 1'000'000;

WatchdogInputs healthy(TimeNs now) {
  WatchdogInputs in;
  in.have_person_pose = true;
  in.person_pose_received = now;
  return in;
}

TEST(Watchdogs, healthy_inputs_are_ok) {
  Watchdogs w({0.5, true, 5});
  EXPECT_TRUE(w.update(kMs, healthy(kMs)).ok());
}

TEST(Watchdogs, no_person_pose_yet_means_no_motion) {
  Watchdogs w({0.5, false, 5});
  WatchdogInputs in;
  EXPECT_EQ(w.update(0, in).reason, StopReason::kNoPersonPose);
  EXPECT_EQ(w.status().category, StopCategory::kCategory2);
}

TEST(Watchdogs, pose_older_than_max_age_by_own_receive_time_halts) {
  Watchdogs w({0.5, false, 5});
  WatchdogInputs in = healthy(0);
  EXPECT_TRUE(w.update(500 * kMs, in).ok());
  EXPECT_EQ(w.update(501 * kMs, in).reason, StopReason::kPersonPoseStale);
  in.person_pose_received = 501 * kMs;  // pose trips clear by themselves
  EXPECT_TRUE(w.update(502 * kMs, in).ok());
}

struct TripCase {
  const char* name;
  void (*apply)(WatchdogInputs&);
  StopReason reason;
};

class WatchdogTrip : public ::testing::TestWithParam<TripCase> {};

TEST_P(WatchdogTrip, trips_quick_stop_names_reason_and_latches_until_reset) {
  Watchdogs w({0.5, true, 5});
  WatchdogInputs in = healthy(0);
  GetParam().apply(in);
  const WatchdogStatus& s = w.update(0, in);
  EXPECT_EQ(s.reason, GetParam().reason);
  EXPECT_EQ(s.category, StopCategory::kCategory1);
  EXPECT_FALSE(std::string(to_string(s.reason)).empty());
  const WatchdogInputs good = healthy(kMs);
  EXPECT_EQ(w.update(kMs, good).reason, GetParam().reason);  // condition gone: still latched
  w.reset();
  EXPECT_TRUE(w.update(2 * kMs, healthy(2 * kMs)).ok());
}

INSTANTIATE_TEST_SUITE_P(
    Reasons, WatchdogTrip,
    ::testing::Values(
        TripCase{"heartbeat", [](WatchdogInputs& i) { i.drive_heartbeat_ok[0] = false; },
                 StopReason::kDriveHeartbeatLost},
        TripCase{"emcy", [](WatchdogInputs& i) { i.drive_emergency[1] = true; },
                 StopReason::kDriveEmergency},
        TripCase{"fault", [](WatchdogInputs& i) { i.drive_fault[0] = true; },
                 StopReason::kDriveFault},
        TripCase{"can_error", [](WatchdogInputs& i) { i.can_error = true; },
                 StopReason::kCanError},
        TripCase{"bus_off", [](WatchdogInputs& i) { i.can_bus_off = true; },
                 StopReason::kCanError},
        TripCase{"liveliness", [](WatchdogInputs& i) { i.stop_publisher_alive = false; },
                 StopReason::kStopLivelinessLost},
        TripCase{"overruns", [](WatchdogInputs& i) { i.consecutive_overruns = 6; },
                 StopReason::kLoopOverrun}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(Watchdogs, reset_while_condition_persists_trips_again) {
  Watchdogs w({0.5, false, 5});
  WatchdogInputs in = healthy(0);
  in.drive_fault[1] = true;
  w.update(0, in);
  w.reset();
  EXPECT_EQ(w.update(kMs, in).reason, StopReason::kDriveFault);
  EXPECT_EQ(w.status().drive_index, 1);
}

TEST(Watchdogs, liveliness_ignored_when_dead_man_is_off) {
  Watchdogs w({0.5, false, 5});
  WatchdogInputs in = healthy(0);
  in.stop_publisher_alive = false;
  EXPECT_TRUE(w.update(0, in).ok());
}

TEST(Watchdogs, overruns_up_to_the_configured_count_are_tolerated) {
  Watchdogs w({0.5, false, 5});
  WatchdogInputs in = healthy(0);
  in.consecutive_overruns = 5;
  EXPECT_TRUE(w.update(0, in).ok());
}

TEST(Watchdogs, every_reason_has_a_distinct_name) {
  std::set<std::string> names;
  for (int r = 0; r <= static_cast<int>(kLastStopReason); ++r) {
    names.insert(to_string(static_cast<StopReason>(r)));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(kLastStopReason) + 1);
}

}  // namespace
}  // namespace proxbase::control

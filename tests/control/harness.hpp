// Wires StopLatch + Watchdogs + ApproachController + the test Plant the way the daemon does.
#pragma once

#include <cmath>
#include <functional>

#include "plant.hpp"
#include "proxbase/control/stop_latch.hpp"
#include "proxbase/control/watchdogs.hpp"

namespace proxbase::control::test {

inline constexpr double kPeriod = 0.005;  // s, 200 Hz

struct Harness {
  explicit Harness(Pose2d start, Pose2d person, PlantParams plant_params = {},
                   ApproachControllerParams params = {})
      : plant(plant_params, start), controller(params), latch({0.1}), watchdogs({0.5, false, 5}) {
    in.person.valid = true;
    in.person.pose = person;
  }

  // Comfort distance the "predictor" gives for the current geometry (default: fixed 0.8 m).
  std::function<double(const Pose2d& base, const Pose2d& person)> comfort =
      [](const Pose2d&, const Pose2d&) { return 0.8; };
  bool pose_updates = true;  // the person pose keeps arriving

  void cycle() {
    now += s_to_ns(kPeriod);
    if (pose_updates) in.person.received = now;
    plant.feedback(in);
    const bool zero_written = out.left_velocity == 0.0 && out.right_velocity == 0.0;
    latch.update(now, signals, zero_written);
    const WatchdogStatus& wd = watchdogs.update(now, wd_in_with_pose());
    if (wd.category == StopCategory::kCategory1) latch.trigger(now);
    in.latch = latch.state();
    in.watchdog = wd;
    in.comfort.valid = true;
    in.comfort.distance = comfort(in.base_pose, in.person.pose);
    controller.update(now, kPeriod, in, out);
    if (out.stop_event_ready) {
      ++events;
      last_event = out.stop_event;
    }
    plant.step(out, kPeriod);
  }

  WatchdogInputs wd_in_with_pose() {
    WatchdogInputs w = wd_in;
    w.have_person_pose = in.person.valid;
    w.person_pose_received = in.person.received;
    return w;
  }

  void approach(double speed = 0.33) {
    in.approach.sequence++;
    in.approach.active = true;
    in.approach.speed_limit = speed;
  }

  // Runs until at rest after a stop event, or max_s elapses. Returns cycles run.
  int run_until_event(double max_s = 30.0) {
    const int start_events = events;
    int n = 0;
    while (events == start_events && n * kPeriod < max_s) {
      cycle();
      ++n;
    }
    return n;
  }

  double distance() const {
    const Pose2d& b = plant.true_pose();
    return std::hypot(in.person.pose.x - b.x, in.person.pose.y - b.y);
  }

  TimeNs now = 1'000'000'000;
  Plant plant;
  ApproachController controller;
  StopLatch latch;
  Watchdogs watchdogs;
  StopSignals signals{};
  WatchdogInputs wd_in{};
  ControllerInputs in{};
  ControllerOutputs out{};
  int events = 0;
  StopEvent last_event{};
};

// Base `start_distance` from the person on the ray at world bearing `bearing` (person -> base),
// with its heading offset `heading_offset` from facing the person.
inline Harness make_harness(double bearing, double heading_offset, double start_distance = 2.0) {
  const Pose2d person{1.0, 0.5, 0.0};
  Pose2d base{person.x + start_distance * std::cos(bearing),
              person.y + start_distance * std::sin(bearing), 0.0};
  base.yaw = wrap_angle(bearing + M_PI + heading_offset);
  return Harness(base, person);
}

}  // namespace proxbase::control::test

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "proxbase/hil_sim/diff_drive_base.hpp"

namespace proxbase::hil_sim {
namespace {

BaseGeometry geometry() {
  BaseGeometry g;
  g.left_wheel = {.gear_ratio = 10, .encoder_counts_per_rev = 4096, .wheel_radius_m = 0.05, .inverted = false};
  g.right_wheel = g.left_wheel;
  g.track_width_m = 0.3;
  return g;
}

TEST(DiffDriveBase, equal_wheel_speeds_drive_a_straight_line_along_heading) {
  DiffDriveBase base(geometry(), {0.0, 0.0, std::numbers::pi / 2});
  for (int i = 0; i < 100; ++i) base.integrate_wheel_distances(0.01, 0.01);
  EXPECT_NEAR(base.pose().x_m, 0.0, 1e-12);
  EXPECT_NEAR(base.pose().y_m, 1.0, 1e-12);  // facing +y (left)
  EXPECT_NEAR(base.pose().yaw_rad, std::numbers::pi / 2, 1e-12);
}

TEST(DiffDriveBase, opposite_wheel_speeds_spin_in_place_counter_clockwise) {
  DiffDriveBase base(geometry());
  // A full turn: each wheel travels pi * track.
  const double per_step = std::numbers::pi * 0.3 / 1000;
  for (int i = 0; i < 500; ++i) base.integrate_wheel_distances(-per_step, per_step);
  EXPECT_NEAR(base.pose().x_m, 0.0, 1e-12);
  EXPECT_NEAR(base.pose().y_m, 0.0, 1e-12);
  EXPECT_NEAR(std::fabs(base.pose().yaw_rad), std::numbers::pi, 1e-9);  // half a turn
}

TEST(DiffDriveBase, arc_is_exact_for_any_step_size) {
  // Right wheel faster: a left turn on a circle of radius R about (0, R).
  const double r = 1.0, track = 0.3, quarter = std::numbers::pi / 2;
  const double left = (r - track / 2) * quarter, right = (r + track / 2) * quarter;
  for (int steps : {1, 7, 1000}) {
    DiffDriveBase base(geometry());
    for (int i = 0; i < steps; ++i) base.integrate_wheel_distances(left / steps, right / steps);
    EXPECT_NEAR(base.pose().x_m, 1.0, 1e-12) << steps;
    EXPECT_NEAR(base.pose().y_m, 1.0, 1e-12) << steps;
    EXPECT_NEAR(base.pose().yaw_rad, quarter, 1e-12) << steps;
  }
}

TEST(DiffDriveBase, encoder_counts_convert_through_wheel_circumference) {
  DiffDriveBase base(geometry());
  base.update_from_encoders(1000, 1000);  // reference only
  base.update_from_encoders(1000 + 40960, 1000 + 40960);
  EXPECT_NEAR(base.pose().x_m, 2 * std::numbers::pi * 0.05, 1e-12);
  EXPECT_NEAR(base.travelled_m(), 2 * std::numbers::pi * 0.05, 1e-12);
}

TEST(DiffDriveBase, mirrored_right_motor_sign_is_applied) {
  BaseGeometry g = geometry();
  g.right_wheel.inverted = true;
  DiffDriveBase base(g);
  base.update_from_encoders(0, 0);
  base.update_from_encoders(4096, -4096);
  EXPECT_GT(base.pose().x_m, 0.0);
  EXPECT_NEAR(base.pose().yaw_rad, 0.0, 1e-12);
}

}  // namespace
}  // namespace proxbase::hil_sim

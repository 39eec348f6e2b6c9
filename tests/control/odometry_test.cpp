#include "proxbase/control/odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace proxbase::control {
namespace {

TEST(Odometry, straight_line) {
  Odometry odom({0.3});
  odom.reset({0, 0, M_PI / 2}, 0, 0);
  odom.update(1.0, 1.0, 1.0);
  EXPECT_NEAR(odom.pose().x, 0.0, 1e-12);
  EXPECT_NEAR(odom.pose().y, 1.0, 1e-12);
  EXPECT_NEAR(odom.linear_velocity(), 1.0, 1e-12);
}

TEST(Odometry, turn_in_place_keeps_position) {
  Odometry odom({0.3});
  odom.reset({1, 2, 0}, 0, 0);
  odom.update(-0.15 * M_PI / 2, 0.15 * M_PI / 2, 1.0);  // +90 deg
  EXPECT_NEAR(odom.pose().x, 1.0, 1e-12);
  EXPECT_NEAR(odom.pose().y, 2.0, 1e-12);
  EXPECT_NEAR(odom.pose().yaw, M_PI / 2, 1e-12);
}

TEST(Odometry, arc_is_exact_even_in_one_big_step) {
  // Quarter circle of radius 1 m to the left, track 0.3 m, in ONE update.
  const double r = 1.0, b = 0.3, phi = M_PI / 2;
  Odometry odom({b});
  odom.reset({0, 0, 0}, 0, 0);
  odom.update((r - b / 2) * phi, (r + b / 2) * phi, 1.0);
  EXPECT_NEAR(odom.pose().x, 1.0, 1e-12);
  EXPECT_NEAR(odom.pose().y, 1.0, 1e-12);
  EXPECT_NEAR(odom.pose().yaw, phi, 1e-12);
}

TEST(Odometry, first_update_only_takes_the_reference) {
  Odometry odom({0.3});
  odom.update(5.0, 5.0, 0.01);
  EXPECT_EQ(odom.pose().x, 0.0);
  odom.update(5.1, 5.1, 0.01);
  EXPECT_NEAR(odom.pose().x, 0.1, 1e-12);
}

TEST(Odometry, non_finite_positions_are_ignored) {
  Odometry odom({0.3});
  odom.reset({}, 0, 0);
  odom.update(NAN, 1.0, 0.01);
  EXPECT_EQ(odom.pose().x, 0.0);
  odom.update(0.1, 0.1, 0.01);
  EXPECT_NEAR(odom.pose().x, 0.1, 1e-12);
}

}  // namespace
}  // namespace proxbase::control

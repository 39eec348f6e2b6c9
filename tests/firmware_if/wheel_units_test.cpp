// Wheel units: counts <-> metres through gear ratio, encoder resolution and wheel radius.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "proxbase/firmware_if/wheel_units.hpp"

namespace proxbase::firmware_if {
namespace {

constexpr WheelGeometry kGeom{10.0, 4000.0, 0.1, false};  // 10:1, 4000 counts/rev, r = 0.1 m

TEST(WheelUnits, one_wheel_revolution_is_gear_times_counts_and_two_pi_r_metres) {
  const double circumference = 2 * std::numbers::pi * 0.1;
  EXPECT_NEAR(counts_to_metres(kGeom, 40000), circumference, 1e-12);
  EXPECT_EQ(metres_to_counts(kGeom, circumference), 40000);
}

TEST(WheelUnits, velocity_round_trips_within_one_count) {
  const std::int32_t c = mps_to_counts_per_s(kGeom, 0.3);
  EXPECT_EQ(c, static_cast<std::int32_t>(std::lround(0.3 * 40000 / (2 * std::numbers::pi * 0.1))));
  EXPECT_NEAR(counts_per_s_to_mps(kGeom, c), 0.3, 1.0 / counts_per_metre(kGeom));
}

TEST(WheelUnits, inverted_wheel_flips_sign_of_velocity_and_position_but_not_acceleration) {
  WheelGeometry g = kGeom;
  g.inverted = true;
  EXPECT_EQ(mps_to_counts_per_s(g, 0.3), -mps_to_counts_per_s(kGeom, 0.3));
  EXPECT_NEAR(counts_to_metres(g, -40000), 2 * std::numbers::pi * 0.1, 1e-12);
  EXPECT_EQ(mps2_to_counts_per_s2(g, 0.5), mps2_to_counts_per_s2(kGeom, 0.5));
  EXPECT_NEAR(counts_per_s2_to_mps2(g, mps2_to_counts_per_s2(g, 0.5)), 0.5, 1e-4);
}

TEST(WheelUnits, nan_and_huge_values_fail_safe) {
  EXPECT_EQ(mps_to_counts_per_s(kGeom, std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(mps_to_counts_per_s(kGeom, 1e12), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(mps_to_counts_per_s(kGeom, -1e12), std::numeric_limits<std::int32_t>::min());
  EXPECT_FALSE(is_valid(WheelGeometry{0.0, 4000, 0.1, false}));
  EXPECT_TRUE(is_valid(kGeom));
}

}  // namespace
}  // namespace proxbase::firmware_if

#include "proxbase/personalize/labels.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "proxbase/personalize/scenario.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;

TEST(Labels, score_is_50_at_the_stop_and_saturates_away_from_it) {
  EXPECT_DOUBLE_EQ(pp::label_score(1.0, 1.0, 0.1), 50.0);
  EXPECT_GT(pp::label_score(1.5, 1.0, 0.1), 99.0);
  EXPECT_LT(pp::label_score(0.5, 1.0, 0.1), 1.0);
}

TEST(Labels, points_along_the_ray_carry_the_features_of_that_robot_position) {
  const auto room = pp::rectangular_room_scene(-3, -3, 3, 3, {0.0, 0.0}, 0.0);
  const auto examples = pp::labels_from_stop(room, pp::deg_to_rad(30), 0.9);
  ASSERT_EQ(examples.size(), 46u);  // 0.25 .. 2.5 m every 5 cm
  for (const auto& e : examples) {
    EXPECT_NEAR(e.features[static_cast<int>(pr::Feature::kHrDist)], e.distance_m, 1e-4);
    EXPECT_NEAR(e.score, pp::label_score(e.distance_m, 0.9, 0.1), 1e-3);
    // |hr_sin| = sin 30 deg whatever the feature code's sign convention.
    EXPECT_NEAR(std::abs(e.features[static_cast<int>(pr::Feature::kHrSin)]), 0.5, 1e-4);
    EXPECT_NEAR(e.features[static_cast<int>(pr::Feature::kHrCos)], std::cos(M_PI / 6), 1e-4);
  }
  // Monotone: comfortable beyond d*, not closer.
  for (std::size_t i = 1; i < examples.size(); ++i)
    EXPECT_GT(examples[i].score, examples[i - 1].score);
}

TEST(Labels, points_outside_the_room_are_skipped) {
  // Person 1 m from the east wall, approached from the east: the ray leaves the room at 1 m.
  const auto room = pp::rectangular_room_scene(-3, -3, 1, 3, {0.0, 0.0}, M_PI / 2);
  const auto examples = pp::labels_from_stop(room, 0.0, 0.6);
  ASSERT_FALSE(examples.empty());
  for (const auto& e : examples) EXPECT_LE(e.distance_m, 1.0 + 1e-9);
}

TEST(Scenario, json_round_trip_keeps_the_scene) {
  const auto base = pp::rectangular_room_scene(-2, -1, 4, 3, {0.5, 0.25}, 1.0);
  const auto s = pp::scene_on_ray(base, 0.4, 1.3);
  const auto back = pp::scene_from_json(pp::scene_to_json(s));
  EXPECT_DOUBLE_EQ(back.robot.x, s.robot.x);
  EXPECT_DOUBLE_EQ(back.robot_orientation, s.robot_orientation);
  EXPECT_EQ(back.room.count, 4);
  EXPECT_DOUBLE_EQ(back.room.vertices[2].x, 4.0);
}

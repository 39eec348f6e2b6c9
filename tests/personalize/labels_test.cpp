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

TEST(Labels, the_label_is_the_press_distance_plus_speed_times_reaction_time) {
  EXPECT_DOUBLE_EQ(pp::corrected_preference_m(1.0, 0.3, 0.6), 1.18);
  EXPECT_DOUBLE_EQ(pp::corrected_preference_m(1.0, -0.1, 0.6), 1.0);  // never nearer than the press
  // A press before the base has travelled a second's worth says "more room than this".
  EXPECT_EQ(pp::press_censoring(3.0, 2.8, 0.3), pp::Censoring::kFartherThan);
  EXPECT_EQ(pp::press_censoring(3.0, 2.6, 0.3), pp::Censoring::kNone);
}

TEST(Labels, a_censored_trial_labels_only_the_side_it_knows) {
  const auto room = pp::rectangular_room_scene(-3, -3, 3, 3, {0, 0}, 0);
  // Halted at the floor: comfortable from the bound outwards, nothing said nearer in.
  const auto closer = pp::labels_from_observation(room, 0.0, 0.5, pp::Censoring::kCloserThan);
  ASSERT_FALSE(closer.empty());
  for (const auto& e : closer) {
    EXPECT_GE(e.distance_m, 0.5 - 1e-9);
    EXPECT_GT(e.score, 50.0f);  // the crossing is inside the bound
    EXPECT_FLOAT_EQ(e.weight, 1.0f);
  }
  // Pressed at once: uncomfortable up to the bound, nothing said farther out.
  const auto farther = pp::labels_from_observation(room, 0.0, 2.2, pp::Censoring::kFartherThan);
  ASSERT_FALSE(farther.empty());
  for (const auto& e : farther) {
    EXPECT_LE(e.distance_m, 2.2 + 1e-9);
    EXPECT_LT(e.score, 50.0f);
    EXPECT_FLOAT_EQ(e.weight, 1.0f);
  }
  // Uncensored: the exact label on the whole ray.
  const auto exact = pp::labels_from_observation(room, 0.0, 1.0, pp::Censoring::kNone);
  EXPECT_EQ(exact.size(), pp::labels_from_stop(room, 0.0, 1.0).size());
}

TEST(Scenario, an_approach_starts_as_far_as_the_room_allows_up_to_3_m) {
  // Person in the middle of a 7 x 5 m room facing the long side (-y).
  const auto room = pp::rectangular_room_scene(-3.5, -2.5, 3.5, 2.5, {0, 0}, 0);
  EXPECT_NEAR(pp::start_distance_in_room(room, 0.0), 2.5 - pp::kStartClearanceM, 0.011);
  EXPECT_NEAR(pp::start_distance_in_room(room, pp::deg_to_rad(90)), pp::kMaxStartDistanceM, 0.011);
  // A small room: never below the minimum asked for.
  const auto tiny = pp::rectangular_room_scene(-1, -1, 1, 1, {0, 0}, 0);
  EXPECT_DOUBLE_EQ(pp::start_distance_in_room(tiny, 0.0, 3.0, 1.0), 1.0);
}

#include "proxbase/hil_sim/simulated_person.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ph = proxbase::hil_sim;

TEST(Population, profiles_stay_in_the_documented_range_with_a_wider_front) {
  const auto people = ph::draw_population(200, 1);
  int asymmetric = 0;
  for (const auto& p : people) {
    for (double deg = -180; deg <= 180; deg += 5) {
      const double d = p.preferred_distance_m(deg * M_PI / 180);
      EXPECT_GE(d, 0.45);
      EXPECT_LE(d, 1.5);
    }
    EXPECT_GE(p.preferred_distance_m(0),
              std::min(p.preferred_distance_m(M_PI / 2), p.preferred_distance_m(-M_PI / 2)));
    if (std::abs(p.preferred_distance_m(M_PI / 2) - p.preferred_distance_m(-M_PI / 2)) > 0.05)
      ++asymmetric;
  }
  EXPECT_GT(asymmetric, 50);
}

TEST(Population, same_seed_same_people) {
  const auto a = ph::draw_population(5, 9), b = ph::draw_population(5, 9), c = ph::draw_population(5, 10);
  EXPECT_EQ(a[3].front_m, b[3].front_m);
  EXPECT_NE(a[3].front_m, c[3].front_m);
}

TEST(VirtualUser, sends_stop_once_after_the_reaction_delay) {
  ph::PersonProfile p;
  p.outlier_probability = 0;
  ph::VirtualUser user(p, 3);
  user.begin_trial(0.0);
  const double intended = user.intended_stop_m();
  bool sent = false;
  double sent_at = -1, crossed_at = -1;
  for (int i = 0; i < 2000 && !sent; ++i) {
    const double t = i * 0.01, d = 2.0 - 0.3 * t;
    if (crossed_at < 0 && d <= intended) crossed_at = t;
    if (user.update(t, d)) {
      sent = true;
      sent_at = t;
    }
  }
  ASSERT_TRUE(sent);
  EXPECT_NEAR(sent_at - crossed_at, user.reaction_delay_s(), 0.011);
  EXPECT_FALSE(user.update(sent_at + 1, 0.1));  // once per trial
}

TEST(VirtualUser, approach_stops_short_of_the_intended_distance_by_delay_and_braking) {
  ph::PersonProfile p;
  p.outlier_probability = 0;
  p.front_m = 1.2;
  p.stop_noise_sd_m = 0.0;
  ph::VirtualUser user(p, 4);
  const auto out = ph::simulate_approach(user, 0.0);
  ASSERT_TRUE(out.stopped_by_person);
  const double expected = 1.2 - 0.3 * user.reaction_delay_s() - 0.3 * 0.3 / (2 * 1.0);
  EXPECT_NEAR(out.stop_distance_m, expected, 0.01);
}

TEST(VirtualUser, outlier_stops_happen_at_the_configured_rate) {
  ph::PersonProfile p;
  p.outlier_probability = 0.2;
  ph::VirtualUser user(p, 5);
  int outliers = 0;
  for (int i = 0; i < 2000; ++i) {
    user.begin_trial(0.3);
    outliers += user.outlier_trial() ? 1 : 0;
  }
  EXPECT_NEAR(outliers / 2000.0, 0.2, 0.03);
}

TEST(Population, virtual_distortion_is_drawn_per_person_in_the_documented_range) {
  const auto people = ph::draw_population(300, 2);
  double scale = 0, offset = 0;
  for (const auto& p : people) {
    EXPECT_GE(p.virtual_scale, 0.7);
    EXPECT_LE(p.virtual_scale, 1.0);
    EXPECT_GE(p.virtual_offset_m, -0.25);
    EXPECT_LE(p.virtual_offset_m, 0.05);
    scale += p.virtual_scale / 300;
    offset += p.virtual_offset_m / 300;
  }
  EXPECT_NEAR(scale, 0.85, 0.01);
  EXPECT_NEAR(offset, -0.10, 0.006);
  EXPECT_NE(people[0].virtual_scale, people[1].virtual_scale);
}

TEST(Population, the_virtual_draws_leave_every_physical_trait_as_it_was) {
  ph::PopulationOptions other;
  other.virtual_scale_mean = 0.5;
  other.virtual_offset_mean_m = 0.3;
  const auto a = ph::draw_population(20, 4), b = ph::draw_population(20, 4, other);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].front_m, b[i].front_m);
    EXPECT_EQ(a[i].side_m, b[i].side_m);
    EXPECT_EQ(a[i].asymmetry_m, b[i].asymmetry_m);
    EXPECT_EQ(a[i].stop_noise_sd_m, b[i].stop_noise_sd_m);
    EXPECT_EQ(a[i].reaction_delay_mean_s, b[i].reaction_delay_mean_s);
    EXPECT_EQ(a[i].outlier_probability, b[i].outlier_probability);
    EXPECT_NE(a[i].virtual_scale, b[i].virtual_scale);
  }
}

TEST(VirtualUser, virtual_robot_stops_at_scale_times_preference_plus_offset_without_braking) {
  ph::PersonProfile p;
  p.outlier_probability = 0;
  p.stop_noise_sd_m = 1e-6;
  p.reaction_delay_sd_s = 1e-6;
  p.virtual_scale = 0.8;
  p.virtual_offset_m = -0.1;
  ph::VirtualUser physical(p, 5), virtual_user(p, 5);
  const ph::ApproachOptions o;
  const auto real = ph::simulate_approach(physical, 0.0, o);
  const auto tablet = ph::simulate_virtual_approach(virtual_user, 0.0, o);
  ASSERT_TRUE(real.stopped_by_person);
  ASSERT_TRUE(tablet.stopped_by_person);
  EXPECT_NEAR(virtual_user.intended_stop_m(), 0.8 * p.preferred_distance_m(0.0) - 0.1, 1e-4);
  // Reaction travel only: the virtual robot halts where the touch reaches it.
  EXPECT_NEAR(tablet.stop_distance_m, tablet.stop_command_m, 1e-12);
  EXPECT_NEAR(tablet.stop_distance_m,
              virtual_user.intended_stop_m() - o.speed_mps * p.reaction_delay_mean_s, 0.01);
  // The base also brakes: v^2 / 2a beyond the reaction travel.
  EXPECT_NEAR(real.stop_command_m - real.stop_distance_m,
              o.speed_mps * o.speed_mps / (2 * o.decel_mps2), 0.005);
}

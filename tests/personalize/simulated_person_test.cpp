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

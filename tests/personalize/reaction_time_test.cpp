// The reaction-time task's summary (personalize/reaction_time.hpp): anticipations and lapses
// dropped, outliers beyond 3 scaled MADs dropped, the median of the rest, and too few kept taps
// make the test not valid (the prior stands).
#include "proxbase/personalize/reaction_time.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace pp = proxbase::personalize;

TEST(ReactionTime, five_good_taps_give_their_median_and_keep_every_tap) {
  const auto s = pp::summarise_reaction_taps({0.52, 0.47, 0.61, 0.49, 0.55});
  ASSERT_TRUE(s.reaction_time_s);
  EXPECT_DOUBLE_EQ(*s.reaction_time_s, 0.52);
  EXPECT_EQ(s.kept, (std::vector<bool>{true, true, true, true, true}));
  EXPECT_EQ(s.anticipations + s.lapses + s.outliers, 0);
}

TEST(ReactionTime, an_even_number_of_kept_taps_gives_the_mean_of_the_middle_two) {
  const auto s = pp::summarise_reaction_taps({0.40, 0.50, 0.44, 0.46});
  ASSERT_TRUE(s.reaction_time_s);
  EXPECT_DOUBLE_EQ(*s.reaction_time_s, 0.45);
}

TEST(ReactionTime, anticipations_and_lapses_are_dropped_before_the_median) {
  // Before the target (negative), faster than a person can react, after looking away, not a number.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto s = pp::summarise_reaction_taps({-1.2, 0.42, 0.1, 0.5, 2.5, 0.47, nan});
  ASSERT_TRUE(s.reaction_time_s);
  EXPECT_DOUBLE_EQ(*s.reaction_time_s, 0.47);
  EXPECT_EQ(s.kept, (std::vector<bool>{false, true, false, true, false, true, false}));
  EXPECT_EQ(s.anticipations, 2);
  EXPECT_EQ(s.lapses, 2);
  EXPECT_EQ(s.outliers, 0);
  // The bounds themselves are plausible.
  const auto edges = pp::summarise_reaction_taps({pp::kMinPlausibleReactionS, 0.16, 0.17});
  ASSERT_TRUE(edges.reaction_time_s);
  EXPECT_EQ(edges.anticipations, 0);
}

TEST(ReactionTime, a_tap_far_from_the_others_is_an_outlier) {
  // Plausible (under 2 s), but far more than 3 scaled MADs from the others' median.
  const auto s = pp::summarise_reaction_taps({0.45, 0.48, 0.50, 0.47, 1.6});
  ASSERT_TRUE(s.reaction_time_s);
  EXPECT_EQ(s.outliers, 1);
  EXPECT_EQ(s.kept, (std::vector<bool>{true, true, true, true, false}));
  EXPECT_DOUBLE_EQ(*s.reaction_time_s, 0.475);
}

TEST(ReactionTime, nearly_equal_taps_are_not_outliers_of_each_other) {
  // A MAD of a few ms would make a 40 ms difference "far": the 20 ms floor keeps it.
  const auto s = pp::summarise_reaction_taps({0.500, 0.501, 0.502, 0.501, 0.54});
  ASSERT_TRUE(s.reaction_time_s);
  EXPECT_EQ(s.outliers, 0);
  EXPECT_DOUBLE_EQ(*s.reaction_time_s, 0.501);
}

TEST(ReactionTime, fewer_than_three_kept_taps_are_not_a_valid_test) {
  for (const std::vector<double>& taps : std::vector<std::vector<double>>{
           {0.05, 3.0, 0.1}, {0.5, 0.52, 0.01, 2.4, -0.3}, {0.5, 0.52}, {}}) {
    const auto s = pp::summarise_reaction_taps(taps);
    EXPECT_FALSE(s.reaction_time_s) << taps.size() << " taps";
    EXPECT_EQ(s.kept, std::vector<bool>(taps.size(), false)) << "an invalid test keeps no tap";
  }
  EXPECT_DOUBLE_EQ(pp::reaction_time_or_prior(std::nullopt), pp::kReactionTimePriorS);
  EXPECT_DOUBLE_EQ(pp::reaction_time_or_prior(0.61), 0.61);
}

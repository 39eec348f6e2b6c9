#include "proxbase/proxemics/savitzky_golay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "limit_malloc.hpp"

namespace proxbase::proxemics {
namespace {

void expect_row(const SavitzkyGolay& sg, int position, const std::vector<double>& expected,
                double denominator) {
  ASSERT_EQ(static_cast<int>(expected.size()), sg.window());
  for (int j = 0; j < sg.window(); ++j) {
    EXPECT_NEAR(sg.coefficient(position, j), expected[static_cast<std::size_t>(j)] / denominator,
                1e-6)
        << "position " << position << " tap " << j;
  }
}

TEST(SavitzkyGolay, window5_order2_matches_the_classic_table) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(5, 2));
  expect_row(sg, 2, {-3, 12, 17, 12, -3}, 35);
  // End point of a quadratic fit over 5 samples (scipy savgol_coeffs(5, 2, pos=0)).
  expect_row(sg, 0, {31, 9, -3, -5, 3}, 35);
  expect_row(sg, 4, {3, -5, -3, 9, 31}, 35);
}

TEST(SavitzkyGolay, window7_order2_and_window9_order4_match_the_classic_tables) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(7, 2));
  expect_row(sg, 3, {-2, 3, 6, 7, 6, 3, -2}, 21);
  ASSERT_TRUE(sg.configure(9, 4));
  expect_row(sg, 4, {15, -55, 30, 135, 179, 135, 30, -55, 15}, 429);
  ASSERT_TRUE(sg.configure(5, 0));
  expect_row(sg, 2, {1, 1, 1, 1, 1}, 5);
}

TEST(SavitzkyGolay, reproduces_polynomials_up_to_its_order_exactly_including_edges) {
  for (int window : {3, 5, 11, 31, 61, 101}) {
    for (int order : {0, 1, 2, 3, 5}) {
      if (order >= window) continue;
      SavitzkyGolay sg;
      ASSERT_TRUE(sg.configure(window, order));
      std::vector<float> x(kScoreClasses), y(kScoreClasses);
      for (int k = 0; k < kScoreClasses; ++k) {
        const double t = (k - 50.0) / 50.0;  // in [-1, 1] keeps float round-off small
        double v = 0.0;
        for (int d = 0; d <= order; ++d) v += (d + 1) * std::pow(t, d);
        x[static_cast<std::size_t>(k)] = static_cast<float>(v);
      }
      sg.apply(x.data(), y.data(), kScoreClasses);
      for (int k = 0; k < kScoreClasses; ++k) {
        EXPECT_NEAR(y[static_cast<std::size_t>(k)], x[static_cast<std::size_t>(k)], 2e-4)
            << "window " << window << " order " << order << " k " << k;
      }
    }
  }
}

TEST(SavitzkyGolay, edges_evaluate_the_fit_of_the_first_and_last_full_window) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(5, 1));
  // A step: the first two outputs come from the line fitted to samples 0..4.
  std::vector<float> x = {0, 0, 0, 0, 10, 10, 10, 10, 10, 10};
  std::vector<float> y(x.size());
  sg.apply(x.data(), y.data(), static_cast<int>(x.size()));
  // Line fit over (0,0),(1,0),(2,0),(3,0),(4,10): slope 2, intercept -2.
  EXPECT_NEAR(y[0], -2.0f, 1e-5);
  EXPECT_NEAR(y[1], 0.0f, 1e-5);
  EXPECT_NEAR(y[2], 2.0f, 1e-5);  // interior: mean of samples 0..4
  EXPECT_NEAR(y[9], 10.0f, 1e-5);
}

TEST(SavitzkyGolay, in_place_apply_equals_out_of_place) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(11, 3));
  std::vector<float> x(kScoreClasses), y(kScoreClasses);
  for (int k = 0; k < kScoreClasses; ++k) x[static_cast<std::size_t>(k)] = std::sin(0.3f * static_cast<float>(k));
  sg.apply(x.data(), y.data(), kScoreClasses);
  sg.apply(x.data(), x.data(), kScoreClasses);
  for (int k = 0; k < kScoreClasses; ++k) EXPECT_FLOAT_EQ(x[k], y[k]);
}

TEST(SavitzkyGolay, rejects_even_too_wide_or_overfitted_windows_and_keeps_the_old_filter) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(7, 2));
  std::string why;
  EXPECT_FALSE(sg.configure(6, 2, &why));
  EXPECT_NE(why.find("odd"), std::string::npos);
  EXPECT_FALSE(sg.configure(103, 2, &why));
  EXPECT_FALSE(sg.configure(5, 5, &why));
  EXPECT_NE(why.find("order"), std::string::npos);
  EXPECT_FALSE(sg.configure(5, -1, &why));
  EXPECT_EQ(sg.window(), 7);
  EXPECT_EQ(sg.order(), 2);
}

TEST(SavitzkyGolay, shorter_input_than_window_passes_through_and_apply_does_not_allocate) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(61, 1));
  std::array<float, 10> x{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, y{};
  std::array<float, kScoreClasses> p{}, q{};
  p[40] = 1.0f;
  testing::AllocationGuard guard;
  sg.apply(x.data(), y.data(), 10);
  sg.apply(p.data(), q.data(), kScoreClasses);
  EXPECT_EQ(guard.counts().allocations, 0);
  EXPECT_EQ(x, y);
}

TEST(ScoreFromDistribution, expectation_is_the_signed_mean_clamped_and_argmax_the_first_peak) {
  std::array<float, kScoreClasses> p{};
  p[20] = 0.5f;
  p[80] = 0.5f;
  EXPECT_FLOAT_EQ(score_from_distribution(p, ScoreMode::kExpectation), 50.0f);
  EXPECT_FLOAT_EQ(score_from_distribution(p, ScoreMode::kArgmax), 20.0f);  // first maximum
  p[100] = -0.2f;  // an SG undershoot counts as it is: (10 + 40 - 20) / 0.8
  EXPECT_NEAR(score_from_distribution(p, ScoreMode::kExpectation), 37.5f, 1e-4);
  p[100] = 0.0f;
  p[0] = -0.9f;  // the signed mean leaves [0, 100]: clamped
  EXPECT_FLOAT_EQ(score_from_distribution(p, ScoreMode::kExpectation), 100.0f);
  std::array<float, kScoreClasses> empty{};
  EXPECT_TRUE(std::isnan(score_from_distribution(empty, ScoreMode::kExpectation)));
  p[3] = std::nanf("");
  EXPECT_TRUE(std::isnan(score_from_distribution(p, ScoreMode::kArgmax)));
}

TEST(SavitzkyGolay, expectation_weights_give_the_mass_and_mean_of_the_smoothed_distribution) {
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(61, 1));
  std::array<float, kScoreClasses> p{}, s{};
  for (int k = 0; k < kScoreClasses; ++k) {
    p[static_cast<std::size_t>(k)] = std::exp(-0.01f * static_cast<float>((k - 85) * (k - 85)));
  }
  sg.apply(p.data(), s.data(), kScoreClasses);
  std::array<double, kScoreClasses> mass{}, moment{};
  sg.expectation_weights(kScoreClasses, mass.data(), moment.data());
  double m0 = 0, m1 = 0, s0 = 0, s1 = 0;
  for (int k = 0; k < kScoreClasses; ++k) {
    m0 += mass[k] * p[k];
    m1 += moment[k] * p[k];
    s0 += s[k];
    s1 += static_cast<double>(k) * s[k];
  }
  EXPECT_NEAR(m0, s0, 1e-4);
  EXPECT_NEAR(m1, s1, 1e-3);
}

}  // namespace
}  // namespace proxbase::proxemics

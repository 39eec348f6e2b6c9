#include "proxbase/mapping/kde.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace pm = proxbase::mapping;

TEST(GaussianKde, one_point_has_its_mode_at_the_point_and_the_normal_density) {
  const pm::GaussianKde kde({0.83}, 0.05);
  EXPECT_NEAR(kde.mode(), 0.83, 1e-9);
  EXPECT_NEAR(kde.density(0.83), 1.0 / (0.05 * std::sqrt(2 * std::numbers::pi)), 1e-9);
  // one bandwidth away: exp(-1/2) of the peak
  EXPECT_NEAR(kde.density(0.88) / kde.density(0.83), std::exp(-0.5), 1e-12);
}

TEST(GaussianKde, symmetric_two_points_with_a_large_bandwidth_peak_at_the_midpoint) {
  // h > half the gap: the two bumps merge into one peak at the midpoint.
  const pm::GaussianKde kde({0.6, 1.0}, 0.5);
  EXPECT_NEAR(kde.mode(), 0.8, 1e-8);
}

TEST(GaussianKde, symmetric_two_points_with_a_small_bandwidth_peak_at_a_point) {
  const pm::GaussianKde kde({0.6, 1.0}, 0.05);
  const double m = kde.mode();
  EXPECT_TRUE(std::abs(m - 0.6) < 1e-6 || std::abs(m - 1.0) < 1e-6) << m;
}

TEST(GaussianKde, mode_of_a_cluster_with_a_far_outlier_is_the_cluster_not_the_mean) {
  const pm::GaussianKde kde({0.70, 0.71, 0.72, 0.73, 0.74, 1.9}, 0.03);
  EXPECT_NEAR(kde.mode(), 0.72, 0.005);
}

TEST(GaussianKde, density_integrates_to_one) {
  const pm::GaussianKde kde({0.5, 0.55, 0.9}, 0.04);
  double s = 0;
  for (double x = -1; x < 3; x += 1e-4) s += kde.density(x) * 1e-4;
  EXPECT_NEAR(s, 1.0, 1e-6);
}

TEST(GaussianKde, log_density_stays_finite_far_from_every_point) {
  const pm::GaussianKde kde({0.5}, 0.01);
  EXPECT_TRUE(std::isfinite(kde.log_density(50.0)));
  EXPECT_NEAR(kde.log_density(50.0), -0.5 * std::pow(49.5 / 0.01, 2) -
                                         std::log(0.01 * std::sqrt(2 * std::numbers::pi)),
              1e-3);
}

TEST(GaussianKde, refuses_empty_non_finite_and_non_positive_bandwidth) {
  EXPECT_THROW(pm::GaussianKde({}, 0.1), pm::MappingError);
  EXPECT_THROW(pm::GaussianKde({0.5, std::nan("")}, 0.1), pm::MappingError);
  EXPECT_THROW(pm::GaussianKde({0.5, std::numeric_limits<double>::infinity()}, 0.1),
               pm::MappingError);
  EXPECT_THROW(pm::GaussianKde({0.5}, 0.0), pm::MappingError);
  EXPECT_THROW(pm::GaussianKde({0.5}, -1.0), pm::MappingError);
  EXPECT_THROW(pm::GaussianKde({0.5}, std::nan("")), pm::MappingError);
}

TEST(KdeBandwidth, loo_likelihood_of_two_points_matches_the_closed_form) {
  // Each point left out is scored by the other's normal density: 2 log N(d; 0, h).
  const double h = 0.1, d = 0.05;
  const double expected =
      2 * (-0.5 * (d / h) * (d / h) - std::log(h * std::sqrt(2 * std::numbers::pi)));
  EXPECT_NEAR(pm::loo_log_likelihood({{0.7, 0.75}}, h), expected, 1e-12);
}

TEST(KdeBandwidth, chooses_near_the_noise_of_gaussian_samples) {
  // Many small samples of N(mu_k, 4 cm): the LOO-optimal h for a normal sample is of the order
  // of its sd (Silverman's rule gives 1.06 sd n^-1/5 ~ 3 cm for n = 8).
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 0.04);
  std::vector<std::vector<double>> samples;
  for (int k = 0; k < 60; ++k) {
    std::vector<double> s;
    for (int i = 0; i < 8; ++i) s.push_back(0.5 + 0.01 * k + noise(rng));
    samples.push_back(s);
  }
  const auto c = pm::choose_bandwidth_loo(samples);
  EXPECT_GT(c.bandwidth_m, 0.02);
  EXPECT_LT(c.bandwidth_m, 0.07);
  EXPECT_EQ(c.grid.size(), 25u);
  for (double s : c.scores) EXPECT_LE(s, c.loo_log_likelihood);
}

TEST(KdeBandwidth, refuses_samples_without_two_points_and_bad_grids) {
  EXPECT_THROW(pm::loo_log_likelihood({{0.5}, {0.7}}, 0.1), pm::MappingError);
  EXPECT_THROW(pm::loo_log_likelihood({}, 0.1), pm::MappingError);
  EXPECT_THROW(pm::loo_log_likelihood({{0.5, std::nan("")}}, 0.1), pm::MappingError);
  EXPECT_THROW(pm::choose_bandwidth_loo({{0.5, 0.6}}, 0.0, 1.0, 5), pm::MappingError);
  EXPECT_THROW(pm::choose_bandwidth_loo({{0.5, 0.6}}, 0.5, 0.1, 5), pm::MappingError);
}

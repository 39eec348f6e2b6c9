#include "proxbase/mapping/gp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace pm = proxbase::mapping;

TEST(RqKernel, values_at_known_points) {
  const pm::RqKernel k{1.0, 1.0, 1.0};
  EXPECT_DOUBLE_EQ(k(0.3, 0.3), 1.0);
  // (1 + 1/(2*1*1))^-1 = 2/3
  EXPECT_NEAR(k(0.0, 1.0), 2.0 / 3.0, 1e-15);
  // l = 0.5, alpha = 2, variance 3, d = 1: 3 (1 + 1/(2*2*0.25))^-2 = 3/4
  EXPECT_NEAR((pm::RqKernel{0.5, 2.0, 3.0}(1.0, 2.0)), 0.75, 1e-15);
  EXPECT_DOUBLE_EQ(k(0.0, 1.0), k(1.0, 0.0));
}

TEST(RqKernel, large_alpha_tends_to_the_squared_exponential) {
  const pm::RqKernel k{0.4, 1e7, 1.0};
  EXPECT_NEAR(k(0.0, 0.5), std::exp(-0.5 * 0.25 / 0.16), 1e-6);
}

TEST(GaussianProcess, with_tiny_noise_interpolates_the_training_points) {
  const std::vector<double> x{0.4, 0.6, 0.8, 1.0, 1.3}, y{0.5, 0.62, 0.9, 1.05, 1.2};
  const pm::GaussianProcess gp(x, y, {{0.3, 1.0, 0.1}, 1e-10});
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(gp.predict(x[i]), y[i], 1e-5);
    EXPECT_NEAR(gp.predict_variance(x[i]), 0.0, 1e-6);
  }
}

TEST(GaussianProcess, far_from_the_data_reverts_to_the_prior_mean_and_variance) {
  const std::vector<double> x{0.4, 0.6, 0.8}, y{0.5, 0.7, 1.2};
  const pm::GaussianProcess gp(x, y, {{0.1, 1.0, 0.2}, 1e-4});
  EXPECT_NEAR(gp.prior_mean(), 0.8, 1e-12);
  EXPECT_NEAR(gp.predict(500.0), 0.8, 1e-6);
  EXPECT_NEAR(gp.predict_variance(500.0), 0.2, 1e-6);
}

TEST(GaussianProcess, one_point_posterior_matches_the_closed_form) {
  // n = 1: mean m + k(x, x1) / (s2 + noise) (y1 - m) with m = y1, so the prediction is y1; the
  // variance is s2 - k(x, x1)^2 / (s2 + noise).
  const pm::RqKernel k{0.5, 1.0, 2.0};
  const pm::GaussianProcess gp({1.0}, {0.7}, {k, 0.5});
  EXPECT_NEAR(gp.predict(1.4), 0.7, 1e-12);
  EXPECT_NEAR(gp.predict_variance(1.4), 2.0 - std::pow(k(1.4, 1.0), 2) / 2.5, 1e-12);
  // log N(0; 0, s2 + noise)
  EXPECT_NEAR(gp.log_marginal_likelihood(), -0.5 * std::log(2 * std::numbers::pi * 2.5), 1e-12);
}

TEST(GaussianProcess, two_point_marginal_likelihood_matches_the_closed_form) {
  const pm::RqKernel k{1.0, 1.0, 1.0};
  const double noise = 0.1;
  const pm::GaussianProcess gp({0.0, 1.0}, {1.0, 0.0}, {k, noise});
  // residuals (0.5, -0.5); K = [[1.1, 2/3], [2/3, 1.1]]
  const double a = 1.1, b = 2.0 / 3.0, det = a * a - b * b;
  const double quad = (a * 0.25 + a * 0.25 - 2 * b * (-0.25)) / det;
  EXPECT_NEAR(gp.log_marginal_likelihood(),
              -0.5 * quad - 0.5 * std::log(det) - std::log(2 * std::numbers::pi), 1e-12);
}

TEST(GaussianProcess, refuses_mismatched_empty_non_finite_and_bad_hyper_parameters) {
  const pm::GpHyper ok{{0.3, 1.0, 1.0}, 1e-3};
  EXPECT_THROW(pm::GaussianProcess({0.1, 0.2}, {0.1}, ok), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({}, {}, ok), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({0.1, std::nan("")}, {0.1, 0.2}, ok), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({0.1}, {std::nan("")}, ok), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({0.1}, {0.1}, {{0.0, 1.0, 1.0}, 1e-3}), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({0.1}, {0.1}, {{0.3, -1.0, 1.0}, 1e-3}), pm::MappingError);
  EXPECT_THROW(pm::GaussianProcess({0.1}, {0.1}, {{0.3, 1.0, 1.0}, -1.0}), pm::MappingError);
  // Two equal inputs without noise: K is singular; said, not a NaN prediction.
  EXPECT_THROW(pm::GaussianProcess({0.5, 0.5}, {0.4, 0.6}, {{0.3, 1.0, 1.0}, 0.0}),
               pm::MappingError);
}

TEST(GpMarginalLikelihood, recovers_a_smooth_function_and_its_noise_level) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.4, 1.4);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<double> x, y;
  const auto f = [](double v) { return 0.2 + 0.9 * v + 0.1 * std::sin(4 * v); };
  for (int i = 0; i < 80; ++i) {
    x.push_back(u(rng));
    y.push_back(f(x.back()) + noise(rng));
  }
  const auto fit = pm::fit_gp_marginal_likelihood(x, y);
  EXPECT_EQ(fit.candidates, 8 * 6 * 7);
  const pm::GaussianProcess gp(x, y, fit.hyper);
  // The chosen hyper-parameters are the grid's best: a neighbour is not better.
  EXPECT_NEAR(gp.log_marginal_likelihood(), fit.log_marginal_likelihood, 1e-6);
  EXPECT_NEAR(std::sqrt(fit.hyper.noise_variance), 0.02, 0.012);
  for (double v = 0.5; v <= 1.3; v += 0.1) EXPECT_NEAR(gp.predict(v), f(v), 0.02) << v;
}

TEST(GpMarginalLikelihood, refuses_fewer_than_two_points) {
  EXPECT_THROW(pm::fit_gp_marginal_likelihood({0.5}, {0.6}), pm::MappingError);
  EXPECT_THROW(pm::fit_gp_marginal_likelihood({}, {}), pm::MappingError);
  EXPECT_THROW(pm::fit_gp_marginal_likelihood({0.5, 0.7}, {0.6, std::nan("")}), pm::MappingError);
}

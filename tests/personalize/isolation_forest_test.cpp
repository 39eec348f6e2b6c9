#include "proxbase/personalize/isolation_forest.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pp = proxbase::personalize;

namespace {
pp::IsolationForestOptions seeded(std::uint64_t seed, std::optional<double> contamination = {}) {
  pp::IsolationForestOptions o;
  o.seed = seed;
  o.contamination = contamination;
  return o;
}

std::vector<double> normal_sample(int n, double mean, double sd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> d(mean, sd);
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(d(rng));
  return v;
}
}  // namespace

TEST(IsolationForest, average_path_length_matches_the_paper) {
  EXPECT_DOUBLE_EQ(pp::isolation_average_path_length(1), 0.0);
  EXPECT_DOUBLE_EQ(pp::isolation_average_path_length(2), 1.0);
  // c(256) = 2 (ln 255 + gamma) - 2 * 255 / 256 ~= 10.2448
  EXPECT_NEAR(pp::isolation_average_path_length(256), 10.2448, 1e-3);
}

TEST(IsolationForest, planted_outlier_stops_score_above_every_inlier_and_are_flagged) {
  auto values = normal_sample(60, 0.9, 0.05, 1);
  const std::vector<double> planted = {0.15, 2.4, 1.9};
  values.insert(values.end(), planted.begin(), planted.end());
  pp::IsolationForest forest(seeded(7));
  forest.fit(values);
  const auto scores = forest.anomaly_scores(values);
  double max_inlier = 0;
  int inliers_kept = 0;
  for (int i = 0; i < 60; ++i) {
    max_inlier = std::max(max_inlier, scores[i]);
    inliers_kept += forest.is_outlier(&values[i]) ? 0 : 1;
  }
  for (int i = 60; i < 63; ++i) {
    EXPECT_GT(scores[i], max_inlier) << "planted " << values[i];
    EXPECT_TRUE(forest.is_outlier(&values[i])) << "planted " << values[i];
  }
  EXPECT_GE(inliers_kept, 36);  // "auto" (s > 0.5) also trims tail points: measured ~27% at n = 60
}

TEST(IsolationForest, contamination_flags_that_fraction) {
  auto values = normal_sample(100, 1.0, 0.1, 3);
  pp::IsolationForest forest(seeded(5, 0.1));
  forest.fit(values);
  int flagged = 0;
  for (const double& v : values) flagged += forest.is_outlier(&v) ? 1 : 0;
  EXPECT_NEAR(flagged, 10, 1);
}

TEST(IsolationForest, same_seed_same_scores_other_seed_other_scores) {
  const auto values = normal_sample(40, 1.0, 0.2, 9);
  pp::IsolationForest a(seeded(11)), b(seeded(11)), c(seeded(12));
  a.fit(values);
  b.fit(values);
  c.fit(values);
  EXPECT_EQ(a.anomaly_scores(values), b.anomaly_scores(values));
  EXPECT_NE(a.anomaly_scores(values), c.anomaly_scores(values));
}

TEST(IsolationForest, two_dimensional_outlier_is_isolated_first) {
  std::vector<double> pts;
  const auto xs = normal_sample(50, 0.0, 1.0, 21), ys = normal_sample(50, 0.0, 1.0, 22);
  for (int i = 0; i < 50; ++i) {
    pts.push_back(xs[i]);
    pts.push_back(ys[i]);
  }
  pts.push_back(6.0);
  pts.push_back(-6.0);
  pp::IsolationForest forest(seeded(1));
  forest.fit(pts, 2);
  EXPECT_TRUE(forest.is_outlier(&pts[100]));
}

TEST(StopOutliers, per_bin_where_dense_and_global_where_thin) {
  // Dense bin near 0 rad: stops ~0.8 m with one planted 2.0 m stop. Thin bins elsewhere:
  // stops ~1.2 m with one planted 0.2 m stop, judged against everything.
  std::vector<double> bearings, dists;
  const auto dense = normal_sample(30, 0.8, 0.04, 31);
  for (double d : dense) {
    bearings.push_back(0.1);
    dists.push_back(d);
  }
  bearings.push_back(0.1);
  dists.push_back(2.0);
  const auto sparse = normal_sample(8, 1.2, 0.04, 32);
  for (int i = 0; i < 8; ++i) {
    bearings.push_back(-1.5 + 0.35 * i);
    dists.push_back(sparse[i]);
  }
  bearings.push_back(1.4);
  dists.push_back(0.2);
  pp::StopOutlierOptions options;
  options.forest.seed = 3;
  options.forest.contamination = 0.05;  // "auto" trims ~30% of a small Gaussian sample
  const auto flags = pp::flag_outlier_stops(bearings, dists, options);
  EXPECT_TRUE(flags[30]) << "planted 2.0 m stop in the dense bin";
  EXPECT_TRUE(flags.back()) << "planted 0.2 m stop in a thin bin";
  int false_alarms = 0;
  for (std::size_t i = 0; i + 1 < flags.size(); ++i)
    if (i != 30 && flags[i]) ++false_alarms;
  EXPECT_LE(false_alarms, 4);
}

TEST(StopOutliers, too_few_stops_removes_nothing) {
  const auto flags = pp::flag_outlier_stops({0, 0.1, 0.2}, {0.8, 0.9, 3.0});
  EXPECT_EQ(flags, std::vector<bool>(3, false));
}

#include "proxbase/personalize/isolation_forest.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// The project default (score > 0.6) on session-sized samples of one person's stops: clean stops
// N(0.9 m, 5 cm) with planted gross outliers (distracted presses far from the person's distance).
TEST(StopOutliers, project_default_keeps_90_percent_of_clean_stops_and_catches_gross_outliers) {
  int clean = 0, clean_kept = 0, planted = 0, caught = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    for (int n : {18, 30, 51}) {
      auto dists = normal_sample(n, 0.9, 0.05, seed * 100 + static_cast<std::uint64_t>(n));
      const std::vector<double> gross = {0.3, 1.7, 2.0};
      dists.insert(dists.end(), gross.begin(), gross.end());
      std::vector<double> bearings;
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> u(-1.5, 1.5);
      for (std::size_t i = 0; i < dists.size(); ++i) bearings.push_back(u(rng));
      pp::StopOutlierOptions options;
      options.forest.seed = seed;
      const auto flags = pp::flag_outlier_stops(bearings, dists, options);
      for (int i = 0; i < n; ++i) {
        ++clean;
        clean_kept += flags[static_cast<std::size_t>(i)] ? 0 : 1;
      }
      for (std::size_t i = static_cast<std::size_t>(n); i < flags.size(); ++i) {
        ++planted;
        caught += flags[i] ? 1 : 0;
      }
    }
  }
  const double kept = static_cast<double>(clean_kept) / clean;
  const double recall = static_cast<double>(caught) / planted;
  std::printf("[figures] default threshold %.2f: clean kept %.3f, planted gross caught %.3f\n",
              pp::kStopOutlierScoreThreshold, kept, recall);
  EXPECT_GE(kept, 0.90);
  EXPECT_GE(recall, 0.95);
}

TEST(StopOutliers, the_studys_auto_threshold_stays_available_and_flags_more) {
  auto dists = normal_sample(30, 0.9, 0.05, 77);
  dists.push_back(2.0);
  std::vector<double> bearings(dists.size(), 0.0);
  for (std::size_t i = 0; i < bearings.size(); ++i) bearings[i] = -1.5 + 0.1 * static_cast<double>(i);
  auto study = pp::StopOutlierOptions::study_auto();
  EXPECT_DOUBLE_EQ(study.forest.score_threshold, 0.5);
  EXPECT_FALSE(study.forest.contamination.has_value());
  study.forest.seed = 4;
  pp::StopOutlierOptions project;
  project.forest.seed = 4;
  const auto a = pp::flag_outlier_stops(bearings, dists, study);
  const auto p = pp::flag_outlier_stops(bearings, dists, project);
  EXPECT_TRUE(a.back());
  EXPECT_TRUE(p.back());
  EXPECT_GT(std::count(a.begin(), a.end(), true), std::count(p.begin(), p.end(), true));
}

TEST(IsolationForest, score_threshold_outside_0_1_is_refused) {
  pp::IsolationForestOptions o;
  o.score_threshold = 1.0;
  pp::IsolationForest forest(o);
  EXPECT_THROW(forest.fit(normal_sample(10, 1.0, 0.1, 1)), std::invalid_argument);
}

// Grouped cross-validation folds (10-fold CV grouped by scenario identifier).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <utility>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "proxbase/learn/evaluate.hpp"

namespace pl = proxbase::learn;

namespace {

std::vector<std::string> ids_with_repeats(int scenarios, int copies) {
  std::vector<std::string> ids;
  for (int c = 0; c < copies; ++c) {
    for (int s = 0; s < scenarios; ++s) ids.push_back("scene-" + std::to_string(s * 7 % scenarios));
  }
  return ids;
}

TEST(GroupFolds, every_identifier_gets_exactly_one_fold_in_range) {
  const auto ids = ids_with_repeats(743, 2);
  const auto folds = pl::group_folds(ids, 10, 1);
  EXPECT_EQ(folds.size(), 743u);
  for (const auto& id : ids) {
    ASSERT_EQ(folds.count(id), 1u) << id;
    EXPECT_GE(folds.at(id), 0);
    EXPECT_LT(folds.at(id), 10);
  }
}

TEST(GroupFolds, fold_sizes_differ_by_at_most_one_identifier) {
  const auto folds = pl::group_folds(ids_with_repeats(743, 3), 10, 5);
  std::map<int, int> size;
  for (const auto& [id, f] : folds) ++size[f];
  ASSERT_EQ(size.size(), 10u);
  int lo = 1 << 30, hi = 0;
  for (const auto& [f, n] : size) {
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  EXPECT_LE(hi - lo, 1);
}

TEST(GroupFolds, is_deterministic_in_the_seed_and_shuffles_with_it) {
  const auto ids = ids_with_repeats(200, 1);
  EXPECT_EQ(pl::group_folds(ids, 10, 3), pl::group_folds(ids, 10, 3));
  EXPECT_NE(pl::group_folds(ids, 10, 3), pl::group_folds(ids, 10, 4));
}

TEST(GroupFolds, does_not_depend_on_the_order_of_the_items) {
  auto ids = ids_with_repeats(100, 2);
  const auto a = pl::group_folds(ids, 10, 9);
  std::reverse(ids.begin(), ids.end());
  EXPECT_EQ(a, pl::group_folds(ids, 10, 9));
}

}  // namespace

TEST(Evaluate, unseen_scene_columns_are_the_items_whose_scene_no_training_item_shares) {
  proxbase::learn::SocNavDataset ds;
  for (const char* id : {"00001 A", "00002 A", "00002 A"}) {  // a scene and its mirror share an id
    proxbase::learn::SocNavItem item;
    item.identifier = id;
    ds.train.push_back(item);
  }
  proxbase::learn::Examples ex;
  ex.identifiers = {"00001 A", "00003 B", "00002 A", "00004 A"};
  ex.y = Eigen::VectorXd::Zero(4);
  ex.x = Eigen::MatrixXd::Zero(proxbase::proxemics::kFeatureCount, 4);
  EXPECT_EQ(proxbase::learn::unseen_scene_columns(ex, ds), (std::vector<int>{1, 3}));
}

namespace {

pl::SocNavItem one_person(const std::string& id, int score, double x_cm, double y_cm, bool mirrored = false) {
  pl::SocNavItem item;
  item.identifier = id;
  item.score = score;
  item.humans = {{1, x_cm, y_cm, 30.0}};
  item.room_cm = {{-500.0, -500.0}, {500.0, -500.0}, {500.0, 500.0}, {-500.0, 500.0}};
  item.mirrored = mirrored;
  return item;
}

// A distribution over the 101 classes with the given (class, mass) spikes.
Eigen::VectorXd spikes(std::initializer_list<std::pair<int, double>> s) {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(proxbase::proxemics::kScoreClasses);
  for (const auto& [k, m] : s) p(k) += m;
  return p / p.sum();
}

}  // namespace

// Selection is made on TuningData; it must carry the training split and nothing of dev or test
// (which share scenes with training and would reward remembering them).
TEST(ModelSelection, tuning_data_holds_the_training_scenes_and_their_mirrors_and_no_dev_or_test_item) {
  pl::SocNavDataset ds;
  for (int i = 0; i < 3; ++i) ds.train.push_back(one_person("0000" + std::to_string(i) + " A", 10 + i, 100.0 * i + 50.0, -150.0));
  for (int i = 0; i < 3; ++i) ds.train.push_back(pl::mirror(ds.train[static_cast<std::size_t>(i)]));
  ds.dev.push_back(one_person("00000 B", 77, 60.0, -120.0));   // shares a scene with training
  ds.test.push_back(one_person("00009 A", 88, -60.0, -220.0));
  const pl::TuningData d = pl::tuning_data(ds);
  EXPECT_EQ(d.scenes.size(), 3);
  EXPECT_EQ(d.mirrors.size(), 3);
  EXPECT_EQ(d.train.size(), 6);
  for (int i = 0; i < d.train.size(); ++i) {
    EXPECT_NE(d.train.y(i), 77.0);
    EXPECT_NE(d.train.y(i), 88.0);
    EXPECT_NE(d.train.identifiers[static_cast<std::size_t>(i)], "00000 B");
  }
  // A mirror keeps its scene's identifier, so grouped folds never split a scene from its mirror.
  EXPECT_EQ(d.mirrors.identifiers, d.scenes.identifiers);
  EXPECT_NE(d.mirrors.x, d.scenes.x);
}

TEST(ModelSelection, choose_smoothing_picks_the_unsmoothed_argmax_when_a_far_lump_biases_the_expectation) {
  const int n = 40;
  Eigen::MatrixXd p(proxbase::proxemics::kScoreClasses, n);
  Eigen::VectorXd y(n);
  for (int j = 0; j < n; ++j) {
    y(j) = 20 + j;
    p.col(j) = spikes({{20 + j, 0.6}, {100 - (20 + j) / 4, 0.4}});
  }
  const pl::SmoothingChoice c = pl::choose_smoothing(p, y);
  EXPECT_EQ(c.score_mode, proxbase::proxemics::ScoreMode::kArgmax);
  EXPECT_EQ(c.sg_window, 1);  // wider filters also find the peak: the tie keeps the simplest
  EXPECT_NEAR(c.mae, 0.0, 1e-9);
}

// Peaks 70 classes apart: even the widest filter cannot merge them into one at the score (as it
// can for nearer peaks, which is why the filter is chosen and not fixed).
TEST(ModelSelection, choose_smoothing_picks_the_expectation_when_two_far_near_equal_peaks_straddle_the_score) {
  const int n = 30;
  Eigen::MatrixXd p(proxbase::proxemics::kScoreClasses, n);
  Eigen::VectorXd y(n);
  for (int j = 0; j < n; ++j) {
    y(j) = 35 + j;
    p.col(j) = spikes({{35 + j - 35, 0.49}, {35 + j + 35, 0.51}});  // argmax 35 off, the mean 0.7
  }
  const pl::SmoothingChoice c = pl::choose_smoothing(p, y);
  EXPECT_EQ(c.score_mode, proxbase::proxemics::ScoreMode::kExpectation);
  EXPECT_LT(c.mae, 1.0);
}

TEST(ModelSelection, select_on_out_of_fold_picks_the_checkpoint_with_the_lowest_pooled_error) {
  pl::OutOfFold oof;
  oof.epochs = {20, 40, 60};
  oof.y = Eigen::VectorXd::LinSpaced(9, 10, 90);
  // Epoch 20 is untrained (uniform), 40 peaks on the score (Gaussian, sd 3), 60 peaks on its
  // mirror 100 - y. (No head is asked to undo a plain shift: a wide filter's edge fit, scipy's
  // mode=interp, moves mass towards the ends and can.)
  auto gaussians = [&](auto centre) {
    Eigen::MatrixXd p(proxbase::proxemics::kScoreClasses, oof.y.size());
    for (Eigen::Index j = 0; j < oof.y.size(); ++j) {
      for (int k = 0; k < proxbase::proxemics::kScoreClasses; ++k) {
        const double d = k - centre(oof.y(j));
        p(k, j) = std::exp(-d * d / 18.0);
      }
      p.col(j) /= p.col(j).sum();
    }
    return p;
  };
  oof.distributions.push_back(Eigen::MatrixXd::Constant(proxbase::proxemics::kScoreClasses, oof.y.size(), 1.0 / 101));
  oof.distributions.push_back(gaussians([](double y) { return y; }));
  oof.distributions.push_back(gaussians([](double y) { return 100.0 - y; }));
  const pl::Selection s = pl::select_on_out_of_fold(oof);
  EXPECT_EQ(s.epochs, 40);
  EXPECT_NEAR(s.smoothing.mae, 0.0, 0.05);
  ASSERT_EQ(s.mae_by_checkpoint.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(s.mae_by_checkpoint[k], pl::choose_smoothing(oof.distributions[k], oof.y).mae);
  }
  EXPECT_GT(s.mae_by_checkpoint[0], 1.0);
  EXPECT_GT(s.mae_by_checkpoint[2], 1.0);
}

// Scores that are noise per scene can be memorised but not predicted: if a fold ever trained on
// the scenes it scores (or on their mirrors), its out-of-fold error would fall towards the
// in-sample one.
TEST(ModelSelection, out_of_fold_scores_each_scene_with_a_network_that_never_saw_it_or_its_mirror) {
  const int scenes = 60;
  pl::TuningData d;
  d.scenes.x = Eigen::MatrixXd(proxbase::proxemics::kFeatureCount, scenes);
  d.scenes.y = Eigen::VectorXd(scenes);
  std::uint64_t s = 12345;
  auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < scenes; ++i) {
    for (int k = 0; k < proxbase::proxemics::kFeatureCount; ++k) d.scenes.x(k, i) = uniform();
    d.scenes.y(i) = std::floor(100.0 * uniform());
    d.scenes.identifiers.push_back("scene-" + std::to_string(i));
  }
  d.mirrors = d.scenes;
  d.mirrors.x.array() += 1e-3;
  d.train = pl::concat(d.scenes, d.mirrors);
  pl::TrainConfig c;
  c.hidden = {64, 64};
  c.optimizer = pl::OptimizerKind::kAdamW;
  c.learning_rate = 3e-3;
  c.weight_decay = 1e-4;
  c.batch_size = 16;
  c.max_epochs = 150;
  c.sord_scale = 0.01;
  c.sg_window = 1;
  c.sg_order = 0;
  c.score_mode = proxbase::proxemics::ScoreMode::kExpectation;
  const double mean_mae = (d.scenes.y.array() - d.scenes.y.mean()).abs().mean();
  const pl::TrainResult all = pl::train_on_training_items(d, c);
  const double in_sample = pl::mean_absolute_error(pl::model_scores(all.model, d.scenes.x), d.scenes.y);
  const pl::OutOfFold oof = pl::out_of_fold(d, c, 5, 50);
  ASSERT_EQ(oof.epochs, (std::vector<int>{50, 100, 150}));
  const double out_of_fold = pl::mean_absolute_error(
      pl::scores_from_distributions(oof.distributions.back(), 1, 0, c.score_mode), oof.y);
  EXPECT_LT(in_sample, 0.5 * mean_mae);
  EXPECT_GT(out_of_fold, 0.8 * mean_mae);
}

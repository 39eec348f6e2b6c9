// The fixed-memory RT engine must compute what the trainer's own forward pass computes: the
// committed default model, and a model fresh from train_model(), through both.
#pragma GCC diagnostic ignored "-Wpsabi"
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "proxbase/proxemics/engine.hpp"
#include "proxbase/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"
#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

// Largest |engine - trainer| over random geometries, for distributions and for scores / 100.
void expect_agreement(const ModelData& model) {
  auto engine = std::make_unique<DefaultEngine>();
  std::string error;
  ASSERT_TRUE(engine->load(model, &error)) << error;
  std::mt19937 rng(11);
  constexpr int kItems = 300;
  Eigen::MatrixXd x(kFeatureCount, kItems);
  std::vector<FeatureVector> features(kItems);
  for (int j = 0; j < kItems; ++j) {
    features[j] = testing::random_features(rng);
    for (int k = 0; k < kFeatureCount; ++k) x(k, j) = features[j][k];
  }
  const Eigen::MatrixXd p_trainer = learn::model_distributions(model, x);
  const Eigen::VectorXd s_trainer = learn::model_scores(model, x);
  // The engine hands out the smoothed distribution: smooth the trainer's the same way.
  SavitzkyGolay sg;
  ASSERT_TRUE(sg.configure(model.sg_window, model.sg_order));
  double worst_p = 0, worst_score = 0;
  for (int j = 0; j < kItems; ++j) {
    std::array<float, kScoreClasses> p{}, raw{}, smoothed{};
    const Prediction pred = engine->predict(features[j], &p);
    ASSERT_TRUE(pred.ok);
    for (int c = 0; c < kScoreClasses; ++c) raw[c] = static_cast<float>(p_trainer(c, j));
    sg.apply(raw.data(), smoothed.data(), kScoreClasses);
    for (int c = 0; c < kScoreClasses; ++c) {
      worst_p = std::max(worst_p, static_cast<double>(std::abs(p[c] - smoothed[c])));
    }
    if (model.score_mode == ScoreMode::kExpectation) {
      worst_score = std::max(worst_score, std::abs(pred.score - s_trainer(j)) / 100.0);
    }
  }
  EXPECT_LT(worst_p, 1e-5);
  EXPECT_LT(worst_score, 1e-5);
}

TEST(EngineTrainerAgreement, committed_default_model_gives_the_trainers_distribution_to_1e_5) {
  ModelData model = load_model_file(std::string(PROXBASE_SOURCE_DIR) + "/models/default.pxbm");
  expect_agreement(model);
  model.score_mode = ScoreMode::kExpectation;  // scores too, not only the argmax class
  expect_agreement(model);
}

TEST(EngineTrainerAgreement, freshly_trained_model_gives_the_trainers_distribution_to_1e_5) {
  std::mt19937 rng(5);
  learn::Examples train, dev;
  const int n = 120;
  train.x.resize(kFeatureCount, n);
  train.y.resize(n);
  for (int j = 0; j < n; ++j) {
    const FeatureVector f = testing::random_features(rng);
    for (int k = 0; k < kFeatureCount; ++k) train.x(k, j) = f[k];
    train.y(j) = std::clamp(100.0 * (f[0] - 0.25) / 2.5, 0.0, 100.0);  // farther = more comfortable
  }
  dev = train;
  learn::TrainConfig config;
  config.max_epochs = 5;
  config.sg_window = 11;
  config.sg_order = 2;
  config.score_mode = ScoreMode::kExpectation;
  const learn::TrainResult result = learn::train_model(train, dev, config);
  expect_agreement(result.model);
}

}  // namespace
}  // namespace proxbase::proxemics

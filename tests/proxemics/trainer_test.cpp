// Trainer: SORD targets, analytical gradients against finite differences, determinism.
#include "proxbase/learn/trainer.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pl = proxbase::learn;
namespace pp = proxbase::proxemics;

namespace {

pl::Examples synthetic(int n, std::uint64_t seed) {
  // A smooth function of the features, so a network can learn it.
  pl::Examples e;
  e.x.resize(pp::kFeatureCount, n);
  e.y.resize(n);
  std::uint64_t s = seed;
  auto u = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < pp::kFeatureCount; ++k) e.x(k, j) = 4.0 * u();
    e.y(j) = std::round(std::clamp(20.0 * e.x(0, j) + 5.0 * std::sin(e.x(1, j)), 0.0, 100.0));
    e.identifiers.push_back(std::to_string(j));
  }
  return e;
}

}  // namespace

TEST(Sord, labels_sum_to_one_and_peak_at_the_score) {
  Eigen::VectorXd y(4);
  y << 0, 37, 62.5, 100;
  for (auto metric : {pl::SordMetric::kSquared, pl::SordMetric::kAbsolute}) {
    const Eigen::MatrixXd t = pl::sord_labels(y, metric, 0.05);
    ASSERT_EQ(t.rows(), pp::kScoreClasses);
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(t.col(j).sum(), 1.0, 1e-12);
      EXPECT_GE(t.col(j).minCoeff(), 0.0);
    }
    Eigen::Index arg;
    t.col(1).maxCoeff(&arg);
    EXPECT_EQ(arg, 37);
    t.col(3).maxCoeff(&arg);
    EXPECT_EQ(arg, 100);
    EXPECT_NEAR(t(62, 2), t(63, 2), 1e-12);  // symmetric around 62.5
  }
}

TEST(Sord, squared_metric_matches_the_closed_form) {
  Eigen::VectorXd y(1);
  y << 50;
  const Eigen::MatrixXd t = pl::sord_labels(y, pl::SordMetric::kSquared, 0.01);
  double z = 0.0;
  for (int k = 0; k <= 100; ++k) z += std::exp(-0.01 * (50 - k) * (50 - k));
  EXPECT_NEAR(t(40, 0), std::exp(-1.0) / z, 1e-12);
}

TEST(Trainer, analytical_gradient_matches_finite_differences) {
  pl::Mlp net(pp::kFeatureCount, {7, 5}, pp::kScoreClasses, 3);
  for (auto& b : net.b) b.setConstant(0.05);  // move pre-activations off ReLU kinks' symmetry
  const pl::Examples e = synthetic(6, 11);
  const pl::Standardiser s = pl::Standardiser::fit(e.x);
  const Eigen::MatrixXd x = s.apply(e.x);
  const Eigen::MatrixXd t = pl::sord_labels(e.y, pl::SordMetric::kSquared, 0.01);
  for (auto red : {pl::Reduction::kMean, pl::Reduction::kSum}) {
    pl::MlpGradients g;
    const double l0 = net.loss_and_gradient(x, t, red, g);
    EXPECT_NEAR(l0, net.loss(x, t, red), 1e-12);
    const double h = 1e-6;
    double worst = 0.0;
    for (std::size_t l = 0; l < net.w.size(); ++l) {
      for (Eigen::Index i = 0; i < net.w[l].size(); i += 3) {
        pl::Mlp p = net, m = net;
        p.w[l].data()[i] += h;
        m.w[l].data()[i] -= h;
        const double fd = (p.loss(x, t, red) - m.loss(x, t, red)) / (2 * h);
        const double an = g.dw[l].data()[i];
        worst = std::max(worst, std::fabs(fd - an) / std::max(1.0, std::fabs(fd)));
      }
      for (Eigen::Index i = 0; i < net.b[l].size(); ++i) {
        pl::Mlp p = net, m = net;
        p.b[l](i) += h;
        m.b[l](i) -= h;
        const double fd = (p.loss(x, t, red) - m.loss(x, t, red)) / (2 * h);
        worst = std::max(worst, std::fabs(fd - g.db[l](i)) / std::max(1.0, std::fabs(fd)));
      }
    }
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(Trainer, same_seed_gives_bit_identical_models_and_different_seeds_differ) {
  const pl::Examples train = synthetic(200, 1), dev = synthetic(40, 2);
  pl::TrainConfig c;
  c.hidden = {16, 16};
  c.max_epochs = 15;
  c.seed = 42;
  const auto a = pl::train_model(train, dev, c);
  const auto b = pl::train_model(train, dev, c);
  ASSERT_EQ(a.model.layers.size(), b.model.layers.size());
  for (std::size_t l = 0; l < a.model.layers.size(); ++l) {
    EXPECT_EQ(a.model.layers[l].weight, b.model.layers[l].weight);
    EXPECT_EQ(a.model.layers[l].bias, b.model.layers[l].bias);
  }
  EXPECT_EQ(a.best_epoch, b.best_epoch);
  c.seed = 43;
  const auto d = pl::train_model(train, dev, c);
  EXPECT_NE(a.model.layers[0].weight, d.model.layers[0].weight);
}

TEST(Trainer, learns_a_smooth_function_and_beats_predicting_the_mean) {
  const pl::Examples train = synthetic(600, 5), dev = synthetic(100, 6);
  pl::TrainConfig c;
  c.hidden = {32, 32};
  c.max_epochs = 80;
  c.optimizer = pl::OptimizerKind::kAdamW;
  c.learning_rate = 1e-3;
  c.weight_decay = 1e-4;
  c.sg_window = 1;
  c.sg_order = 0;
  c.score_mode = pp::ScoreMode::kExpectation;
  const auto r = pl::train_model(train, dev, c);
  const double baseline = (dev.y.array() - train.y.mean()).abs().mean();
  EXPECT_LT(r.dev_mae, 0.5 * baseline);
  // The exported float model scores like the double network it came from.
  const Eigen::VectorXd from_file = pl::model_scores(r.model, dev.x);
  EXPECT_NEAR(pl::mean_absolute_error(from_file, dev.y), r.dev_mae, 1e-3);
}

TEST(Trainer, exported_model_has_the_engine_shape_and_training_statistics) {
  const pl::Examples train = synthetic(100, 7), dev = synthetic(20, 8);
  pl::TrainConfig c;
  c.max_epochs = 2;
  const auto r = pl::train_model(train, dev, c);
  ASSERT_EQ(r.model.layers.size(), 4u);
  EXPECT_EQ(r.model.layers[0].in, 14);
  EXPECT_EQ(r.model.layers[0].out, 64);
  EXPECT_EQ(r.model.layers[3].out, 101);
  EXPECT_EQ(r.model.layers[3].activation, pp::Activation::kIdentity);
  EXPECT_NEAR(r.model.feature_mean[0], train.x.row(0).mean(), 1e-5);
  EXPECT_NO_THROW(pp::serialize_model(r.model));
}

TEST(Trainer, weight_averaging_returns_the_mean_of_the_weights_after_each_averaged_epoch) {
  const pl::Examples train = synthetic(64, 3);
  pl::TrainConfig c;
  c.hidden = {8};
  c.max_epochs = 4;
  // The plain run's weights after each epoch (the hook sees them as they are).
  std::vector<pl::Mlp> after;
  pl::train_model(train, {}, c, [&](int, const pl::Mlp& net, const pl::Standardiser&) {
    after.push_back(net);
  });
  ASSERT_EQ(after.size(), 4u);
  c.average_from_epoch = 2;
  const auto averaged = pl::train_model(train, {}, c);
  for (std::size_t l = 0; l < after[0].w.size(); ++l) {
    const Eigen::MatrixXd mean_w = (after[1].w[l] + after[2].w[l] + after[3].w[l]) / 3.0;
    const Eigen::VectorXd mean_b = (after[1].b[l] + after[2].b[l] + after[3].b[l]) / 3.0;
    EXPECT_LT((averaged.network.w[l] - mean_w).cwiseAbs().maxCoeff(), 1e-12) << "layer " << l;
    EXPECT_LT((averaged.network.b[l] - mean_b).cwiseAbs().maxCoeff(), 1e-12) << "layer " << l;
  }
  c.average_from_epoch = 4;  // averaging only the last epoch: the plain result
  EXPECT_EQ(pl::train_model(train, {}, c).network.w[0], after[3].w[0]);
}

TEST(Trainer, distillation_with_teacher_weight_zero_is_plain_training_and_otherwise_changes_it) {
  const pl::Examples train = synthetic(64, 4);
  pl::TrainConfig c;
  c.hidden = {8};
  c.max_epochs = 5;
  const auto plain = pl::train_model(train, {}, c);
  c.teachers = 2;
  c.teacher_weight = 0.0;
  EXPECT_EQ(pl::train_model(train, {}, c).network.w[0], plain.network.w[0]);
  c.teacher_weight = 0.5;
  const auto distilled = pl::train_model(train, {}, c);
  EXPECT_GT((distilled.network.w[0] - plain.network.w[0]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NE(c.describe().find("teachers=2:0.5"), std::string::npos) << c.describe();
}

TEST(Trainer, a_prior_of_weight_one_teaches_the_priors_scores_instead_of_the_labels) {
  const pl::Examples train = synthetic(300, 9);
  pl::TrainConfig c;
  c.hidden = {16};
  c.max_epochs = 60;
  c.optimizer = pl::OptimizerKind::kAdamW;
  c.learning_rate = 3e-3;
  c.sg_window = 1;
  c.sg_order = 0;
  c.score_mode = pp::ScoreMode::kExpectation;
  int fits = 0;
  c.prior = [&fits](const pl::Examples& items) {
    ++fits;
    return Eigen::VectorXd(Eigen::VectorXd::Constant(items.size(), 80.0));
  };
  c.prior_weight = 1.0;
  const auto r = pl::train_model(train, {}, c);
  EXPECT_EQ(fits, 1);  // fitted once, on the training items it was given
  const Eigen::VectorXd s = pl::model_scores(r.model, train.x);
  EXPECT_NEAR(s.mean(), 80.0, 3.0);           // the prior's answer, not the labels' (mean ~40)
  EXPECT_LT((s.array() - 80.0).abs().maxCoeff(), 10.0);
  EXPECT_NE(c.describe().find("prior=1"), std::string::npos) << c.describe();
  c.prior_weight = 1.5;
  EXPECT_THROW(pl::train_model(train, {}, c), std::invalid_argument);
}

// A prior whose phase would start after the last epoch is never fitted (its GA costs time), and
// distillation teachers learn the labels alone: the prior is fitted once, for this model only.
TEST(Trainer, a_prior_is_fitted_only_when_its_phase_starts_and_only_for_the_model_itself) {
  const pl::Examples train = synthetic(96, 11);
  pl::TrainConfig c;
  c.hidden = {8};
  c.max_epochs = 4;
  int fits = 0;
  c.prior = [&fits](const pl::Examples& items) {
    ++fits;
    return Eigen::VectorXd(Eigen::VectorXd::Constant(items.size(), 80.0));
  };
  c.prior_weight = 0.5;
  c.prior_from_epoch = 4;  // = max_epochs: the phase never starts
  const auto never = pl::train_model(train, {}, c);
  EXPECT_EQ(fits, 0);
  c.prior_weight = 0.0;
  const auto plain = pl::train_model(train, {}, c);
  EXPECT_EQ(pl::model_scores(never.model, train.x), pl::model_scores(plain.model, train.x));
  c.prior_weight = 0.5;
  c.prior_from_epoch = 2;
  c.teachers = 2;
  pl::train_model(train, {}, c);
  EXPECT_EQ(fits, 1);
}

TEST(Trainer, a_head_only_prior_leaves_the_layers_before_the_last_hidden_as_the_labels_trained_them) {
  const pl::Examples train = synthetic(96, 10);
  pl::TrainConfig c;
  c.hidden = {8, 8, 8};
  c.max_epochs = 6;
  const auto labels_only = pl::train_model(train, {}, c);  // the first 6 epochs of the recipe
  c.prior = [](const pl::Examples& items) {
    return Eigen::VectorXd(Eigen::VectorXd::Constant(items.size(), 90.0));
  };
  c.prior_weight = 0.5;
  c.prior_from_epoch = 6;
  c.prior_head_only = true;
  c.max_epochs = 10;
  const auto with_prior = pl::train_model(train, {}, c);
  for (std::size_t l = 0; l + 2 < with_prior.network.w.size(); ++l) {
    EXPECT_EQ(with_prior.network.w[l], labels_only.network.w[l]) << "layer " << l;
    EXPECT_EQ(with_prior.network.b[l], labels_only.network.b[l]) << "layer " << l;
  }
  for (std::size_t l = with_prior.network.w.size() - 2; l < with_prior.network.w.size(); ++l) {
    EXPECT_GT((with_prior.network.w[l] - labels_only.network.w[l]).cwiseAbs().maxCoeff(), 1e-9) << "layer " << l;
  }
  // Without head_only every layer goes on learning after epoch 6.
  c.prior_head_only = false;
  const auto all_layers = pl::train_model(train, {}, c);
  EXPECT_GT((all_layers.network.w[0] - labels_only.network.w[0]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NE(with_prior.model.layers.size(), 0u);
}

TEST(Trainer, a_feature_left_out_has_a_zero_first_layer_column_and_cannot_change_a_prediction) {
  const pl::Examples train = synthetic(200, 9), dev = synthetic(40, 10);
  pl::TrainConfig c;
  c.hidden = {16, 16};
  c.max_epochs = 5;
  c.input_noise = 0.1;  // noise is drawn for every input, the left-out ones included
  c.features = {0, 1, 2};
  for (pl::OptimizerKind opt : {pl::OptimizerKind::kSgd, pl::OptimizerKind::kAdamW}) {
    c.optimizer = opt;
    const auto r = pl::train_model(train, dev, c);
    const auto& w = r.model.layers[0];
    for (int i = 0; i < w.out; ++i) {
      for (int f = 3; f < pp::kFeatureCount; ++f) {
        ASSERT_EQ(w.weight[static_cast<std::size_t>(i * w.in + f)], 0.0f) << "row " << i << " feature " << f;
      }
    }
    pl::Examples moved = dev;
    moved.x.bottomRows(pp::kFeatureCount - 3).array() += 7.5;  // the room, far away
    EXPECT_EQ(pl::model_scores(r.model, dev.x), pl::model_scores(r.model, moved.x));
    EXPECT_NE(r.model.layers[0].weight[0], 0.0f);  // the features it reads still count
  }
  EXPECT_NE(c.describe().find("features=hr_dist,hr_sin,hr_cos"), std::string::npos);
  c.features = {pp::kFeatureCount};
  EXPECT_THROW(pl::train_model(train, dev, c), std::invalid_argument);
}

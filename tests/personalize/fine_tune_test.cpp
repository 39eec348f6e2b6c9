#include "proxbase/personalize/fine_tune.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "proxbase/personalize/offline_model.hpp"
#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pt = proxbase::personalize::testing;

namespace {

double comfort_error_m(const pp::OfflineModel& model, double (*preferred)(double)) {
  double sum = 0;
  int n = 0;
  for (double deg = -90; deg <= 90; deg += 15) {
    const double b = pp::deg_to_rad(deg);
    sum += std::abs(pp::comfort_distance(model, pt::test_room(), b) - preferred(b));
    ++n;
  }
  return sum / n;
}

// The synthetic models' hidden layers are random, unlike the trained model's: at 1e-3 the
// default three trained layers diverge on them (a second hidden layer's gradient is large), so
// the tests of fine-tuning's mechanics train the last hidden and the output layer.
pp::FineTuneOptions tuned() {
  pp::FineTuneOptions o;
  o.learning_rate = 1e-3;
  o.epochs = 50;
  o.trained_layers = 2;
  return o;
}

}  // namespace

TEST(FineTune, sord_target_peaks_at_the_score_and_sums_to_one) {
  const auto t = pp::sord_target(37.0f, 5.0);
  double sum = 0;
  for (float v : t) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-5);
  EXPECT_EQ(std::max_element(t.begin(), t.end()) - t.begin(), 37);
}

TEST(FineTune, planted_preference_of_1_2_m_is_learnt_from_18_trials) {
  const auto general = pt::default_shape_model(5);
  const auto train = pt::person_examples(&pt::planted_person, 18, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  const auto test = pt::person_examples(&pt::planted_person, 10, 300, 3000);

  const auto result = pp::fine_tune_model(general, train, val, tuned());
  const pp::OfflineModel before(general), after(result.model);
  const double mae_before = pp::mean_absolute_error(before.scores([&] {
    std::vector<proxbase::proxemics::FeatureVector> f;
    for (const auto& e : test) f.push_back(e.features);
    return f;
  }()), test);
  std::vector<proxbase::proxemics::FeatureVector> f;
  for (const auto& e : test) f.push_back(e.features);
  const double mae_after = pp::mean_absolute_error(after.scores(f), test);
  const double cm_before = 100 * comfort_error_m(before, &pt::planted_person);
  const double cm_after = 100 * comfort_error_m(after, &pt::planted_person);
  std::printf("[figures] test MAE %.2f -> %.2f; comfort-distance error %.1f -> %.1f cm; "
              "best epoch %d; %.3f s\n",
              mae_before, mae_after, cm_before, cm_after, result.report.best_epoch,
              result.report.seconds);
  EXPECT_LT(mae_after, 0.5 * mae_before);
  EXPECT_LT(cm_after, 0.5 * cm_before);
  EXPECT_EQ(result.model.model_version_id, general.model_version_id + 1);
  // By default only the last hidden layer and the output layer moved.
  for (std::size_t l = 0; l + 2 < general.layers.size(); ++l)
    EXPECT_EQ(result.model.layers[l].weight, general.layers[l].weight);
  EXPECT_NE(result.model.layers.back().weight, general.layers.back().weight);
}

TEST(FineTune, never_returns_a_model_worse_on_validation_than_the_base) {
  const auto general = pt::random_hidden_model(16, 8);
  const auto train = pt::person_examples(&pt::planted_person, 5, 1, 0);
  const auto val = pt::person_examples(&pt::general_person, 5, 2, 100);  // contradicts training
  pp::FineTuneOptions o = tuned();
  const auto result = pp::fine_tune_model(general, train, val, o);
  EXPECT_LE(result.report.validation_mae_after, result.report.validation_mae_before + 1e-9);
}

// The study's 50 epochs at 5e-5: a measurement, printed; the assertion is only that the call
// works and keeps the best validation epoch.
TEST(FineTune, study_defaults_measured_on_the_planted_preference) {
  const auto general = pt::random_hidden_model(32, 5);
  const auto train = pt::person_examples(&pt::planted_person, 50, 400, 0);
  const auto val = pt::person_examples(&pt::planted_person, 10, 500, 100);
  const auto study = pp::fine_tune_model(general, train, val, pp::FineTuneOptions{});
  const auto ours = pp::fine_tune_model(general, train, val, tuned());
  std::printf("[figures] 50 trials (%d examples): study lr 5e-5 val MAE %.2f -> %.2f (%.3f s); "
              "lr 1e-3 %.2f -> %.2f (%.3f s)\n",
              study.report.train_examples, study.report.validation_mae_before,
              study.report.validation_mae_after, study.report.seconds,
              ours.report.validation_mae_before, ours.report.validation_mae_after,
              ours.report.seconds);
  EXPECT_LE(study.report.validation_mae_after, study.report.validation_mae_before);
  EXPECT_EQ(static_cast<int>(study.report.validation_mae.size()), 51);
}

TEST(FineTune, crossing_error_of_the_labels_themselves_is_zero_and_of_a_shifted_curve_its_shift) {
  const auto room = pt::test_room();
  std::vector<pp::LabelledExample> examples;
  for (int t = 0; t < 4; ++t) {
    const auto e = pp::labels_from_stop(room, -1.0 + 0.6 * t, 0.7 + 0.1 * t, {}, t);
    examples.insert(examples.end(), e.begin(), e.end());
  }
  std::vector<float> exact, shifted;
  for (const auto& e : examples) {
    exact.push_back(e.score);
    shifted.push_back(static_cast<float>(pp::label_score(e.distance_m, e.stop_distance_m + 0.1, 0.1)));
  }
  EXPECT_NEAR(pp::mean_crossing_error_cm(exact, examples), 0.0, 0.2);
  EXPECT_NEAR(pp::mean_crossing_error_cm(shifted, examples), 10.0, 0.3);
}

TEST(FineTune, loss_weight_peaks_at_the_stop) {
  pp::LabelOptions o;
  o.near_weight = 10;
  o.near_width_m = 0.1;
  const auto e = pp::labels_from_stop(pt::test_room(), 0.0, 1.0, o);
  for (const auto& x : e) {
    if (std::abs(x.distance_m - 1.0) < 1e-9) {
      EXPECT_NEAR(x.weight, 11.0f, 1e-4);
    }
    if (std::abs(x.distance_m - 1.0) > 0.5) {
      EXPECT_NEAR(x.weight, 1.0f, 1e-3);
    }
    EXPECT_DOUBLE_EQ(x.stop_distance_m, 1.0);
  }
  o.near_width_m = 0;
  EXPECT_THROW(pp::labels_from_stop(pt::test_room(), 0.0, 1.0, o), std::invalid_argument);
}

TEST(FineTune, selecting_on_the_crossing_keeps_the_epoch_with_the_lowest_crossing_error) {
  const auto general = pt::random_hidden_model(32, 5);
  const auto train = pt::person_examples(&pt::planted_person, 12, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  pp::FineTuneOptions o = tuned();
  o.select_by = pp::ValidationMetric::kCrossing;
  o.learning_rates = {3e-4, 3e-3};
  const auto r = pp::fine_tune_model(general, train, val, o);
  EXPECT_DOUBLE_EQ(r.report.validation_objective_after, r.report.validation_crossing_cm_after);
  EXPECT_LE(r.report.validation_crossing_cm_after, r.report.validation_crossing_cm_before);
  EXPECT_TRUE(r.report.learning_rate == 3e-4 || r.report.learning_rate == 3e-3);
  o.learning_rates = {r.report.learning_rate == 3e-4 ? 3e-3 : 3e-4};  // the other one alone
  const auto other = pp::fine_tune_model(general, train, val, o);
  EXPECT_LE(r.report.validation_objective_after, other.report.validation_objective_after);
}

TEST(FineTune, training_the_last_hidden_layer_moves_only_it_and_the_output_layer) {
  const auto general = pt::random_hidden_model(32, 5, 3);
  const auto train = pt::person_examples(&pt::planted_person, 12, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  pp::FineTuneOptions o = tuned();
  o.trained_layers = 1;  // the study's recipe: every hidden layer frozen
  const auto frozen = pp::fine_tune_model(general, train, val, o);
  for (std::size_t l = 0; l + 1 < general.layers.size(); ++l)
    EXPECT_EQ(frozen.model.layers[l].weight, general.layers[l].weight);
  o.trained_layers = 2;
  const auto r = pp::fine_tune_model(general, train, val, o);
  std::printf("[figures] planted 1.2 m, 12 trials: validation MAE %.2f -> %.2f (output layer only "
              "%.2f); crossing %.1f -> %.1f cm (output layer only %.1f)\n",
              r.report.validation_mae_before, r.report.validation_mae_after,
              frozen.report.validation_mae_after, r.report.validation_crossing_cm_before,
              r.report.validation_crossing_cm_after, frozen.report.validation_crossing_cm_after);
  ASSERT_EQ(r.model.layers.size(), 4u);
  EXPECT_EQ(r.model.layers[0].weight, general.layers[0].weight);
  EXPECT_EQ(r.model.layers[1].weight, general.layers[1].weight);
  EXPECT_EQ(r.model.layers[1].bias, general.layers[1].bias);
  EXPECT_NE(r.model.layers[2].weight, general.layers[2].weight);
  EXPECT_NE(r.model.layers[3].weight, general.layers[3].weight);
  EXPECT_LT(r.report.validation_mae_after, r.report.validation_mae_before);
  // The returned model is the one the report describes.
  const pp::OfflineModel m(r.model);
  std::vector<proxbase::proxemics::FeatureVector> f;
  for (const auto& e : val) f.push_back(e.features);
  EXPECT_NEAR(pp::mean_absolute_error(m.scores(f), val), r.report.validation_mae_after, 1e-3);
}

// The robot's acceptance check (on the robot: the daemon's plausibility gate) decides which
// epochs may be kept; a refused epoch is counted and its reason reported.
TEST(FineTune, an_epoch_the_gate_refuses_is_never_kept) {
  const auto general = pt::default_shape_model(5);
  const auto train = pt::person_examples(&pt::planted_person, 18, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  const auto free_run = pp::fine_tune_model(general, train, val, tuned());
  ASSERT_GT(free_run.report.best_epoch, 3) << "the planted person needs several epochs";

  // Refuses every model whose output layer is the free run's best (the same seed gives the same
  // epochs): that epoch must not come back, and the kept one is accepted by the gate.
  pp::FineTuneOptions o = tuned();
  const auto refused_bias = free_run.model.layers.back().bias;
  int calls = 0;
  o.gate = [&](const proxbase::proxemics::ModelData& m) -> std::string {
    ++calls;
    return m.layers.back().bias == refused_bias ? "refused for the test" : "";
  };
  const auto gated = pp::fine_tune_model(general, train, val, o);
  EXPECT_GT(calls, 0);
  EXPECT_EQ(gated.report.gate_refusals, 1);
  EXPECT_EQ(gated.report.gate_refusal, "refused for the test");
  EXPECT_NE(gated.report.best_epoch, free_run.report.best_epoch);
  EXPECT_NE(gated.model.layers.back().bias, refused_bias);
  EXPECT_EQ(o.gate(gated.model), "");
  EXPECT_GE(gated.report.validation_objective_after, free_run.report.validation_objective_after);
}

// A gate that accepts only models near the base (here: output bias within a radius) refuses
// the better epochs; the line search then keeps the farthest accepted point towards the best
// refused one, which fits validation better than the best accepted epoch.
TEST(FineTune, the_gate_line_search_keeps_the_farthest_accepted_point_towards_a_refused_better_epoch) {
  const auto general = pt::default_shape_model(5);
  const auto train = pt::person_examples(&pt::planted_person, 18, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  const auto free_run = pp::fine_tune_model(general, train, val, tuned());
  auto distance = [&](const proxbase::proxemics::ModelData& m) {
    double d = 0;
    for (std::size_t k = 0; k < m.layers.back().bias.size(); ++k) {
      d = std::max(d, static_cast<double>(std::abs(m.layers.back().bias[k] - general.layers.back().bias[k])));
    }
    return d;
  };
  const double radius = 0.5 * distance(free_run.model);
  ASSERT_GT(radius, 0.0);
  pp::FineTuneOptions o = tuned();
  o.gate = [&](const proxbase::proxemics::ModelData& m) {
    return distance(m) <= radius ? std::string() : std::string("too far from the base");
  };
  o.gate_line_search = false;
  const auto without = pp::fine_tune_model(general, train, val, o);
  o.gate_line_search = true;
  const auto with = pp::fine_tune_model(general, train, val, o);
  EXPECT_GT(with.report.gate_refusals, 0);
  EXPECT_EQ(without.report.gate_blend, 0.0);
  EXPECT_GT(with.report.gate_blend, 0.0);
  EXPECT_LE(with.report.gate_blend, 1.0);
  EXPECT_EQ(o.gate(with.model), "");  // the gate decided the kept point too
  EXPECT_LT(with.report.validation_objective_after, without.report.validation_objective_after);
  // The report describes the returned model.
  const pp::OfflineModel m(with.model);
  std::vector<proxbase::proxemics::FeatureVector> f;
  for (const auto& e : val) f.push_back(e.features);
  EXPECT_NEAR(pp::mean_absolute_error(m.scores(f), val), with.report.validation_mae_after, 1e-3);
}

TEST(FineTune, a_gate_that_refuses_everything_keeps_the_base_model) {
  const auto general = pt::default_shape_model(5);
  const auto train = pt::person_examples(&pt::planted_person, 18, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  pp::FineTuneOptions o = tuned();
  o.gate = [](const proxbase::proxemics::ModelData&) { return std::string("never"); };
  const auto r = pp::fine_tune_model(general, train, val, o);
  EXPECT_EQ(r.report.best_epoch, 0);
  EXPECT_GT(r.report.gate_refusals, 0);
  for (std::size_t l = 0; l < general.layers.size(); ++l) {
    EXPECT_EQ(r.model.layers[l].weight, general.layers[l].weight) << "layer " << l;
    EXPECT_EQ(r.model.layers[l].bias, general.layers[l].bias) << "layer " << l;
  }
  EXPECT_EQ(r.report.validation_objective_after, r.report.validation_objective_before);
}

// trained_layers counts from the output layer backwards; the layers before them keep the base's
// weights bit for bit, and a count outside 1..layers is refused.
TEST(FineTune, trained_layers_counts_the_layers_that_learn_from_the_output_backwards) {
  const auto general = pt::default_shape_model(5);  // 14-64-64-64-101: four layers
  const auto train = pt::person_examples(&pt::planted_person, 12, 100, 1000);
  const auto val = pt::person_examples(&pt::planted_person, 6, 200, 2000);
  const std::size_t layers = general.layers.size();
  ASSERT_EQ(layers, 4u);
  for (int count = 1; count <= 4; ++count) {
    pp::FineTuneOptions o = tuned();
    o.learning_rate = 1e-4;  // every count learns at this rate on the synthetic model
    o.trained_layers = count;
    const auto r = pp::fine_tune_model(general, train, val, o);
    ASSERT_GT(r.report.best_epoch, 0) << count;
    for (std::size_t l = 0; l < layers; ++l) {
      const bool trained = l + static_cast<std::size_t>(count) >= layers;
      EXPECT_EQ(r.model.layers[l].weight != general.layers[l].weight, trained) << count << " " << l;
      EXPECT_EQ(r.model.layers[l].bias != general.layers[l].bias, trained) << count << " " << l;
    }
    EXPECT_LT(r.report.validation_mae_after, r.report.validation_mae_before) << count;
    // The report describes the returned model.
    const pp::OfflineModel m(r.model);
    std::vector<proxbase::proxemics::FeatureVector> f;
    for (const auto& e : val) f.push_back(e.features);
    EXPECT_NEAR(pp::mean_absolute_error(m.scores(f), val), r.report.validation_mae_after, 1e-3) << count;
  }
  pp::FineTuneOptions o = tuned();
  for (int bad : {0, 5}) {
    o.trained_layers = bad;
    EXPECT_THROW(pp::fine_tune_model(general, train, val, o), std::invalid_argument) << bad;
  }
}

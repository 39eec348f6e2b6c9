#include "proxbase/personalize/offline_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "proxbase/personalize/scenario.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace pt = proxbase::personalize::testing;

// The offline evaluation is the robot's comfort-distance search, not a copy of it: on every
// bearing it returns what a ComfortPredictor configured the same way returns on an engine
// loaded from the same model file.
TEST(OfflineModel, comfort_distance_is_the_robots_predictor_on_the_same_model) {
  const auto fitted = pp::fine_tune_model(
      pt::default_shape_model(5), pt::person_examples(&pt::planted_person, 12, 7, 0), {});
  const pp::OfflineModel model(fitted.model);
  ASSERT_NE(model.engine(), nullptr) << model.engine_error();
  pr::DefaultEngine engine;
  ASSERT_TRUE(engine.load(fitted.model));
  auto predictor = std::make_unique<pr::ComfortPredictor>();
  pp::ComfortOptions options;
  options.smooth_half_window = 3;
  options.step_m = 0.02;
  ASSERT_TRUE(predictor->configure(options));
  const auto room = pt::test_room();
  int compared = 0;
  for (double deg = -180; deg < 180; deg += 7.5) {
    const double b = pp::deg_to_rad(deg);
    const auto want = predictor->comfort_distance(engine, room.person, room.person_orientation,
                                                  room.room, b);
    const auto got = pp::comfort_result(model, room, b, options);
    EXPECT_EQ(got.flag, want.flag) << deg;
    EXPECT_EQ(got.distance_m, want.distance_m) << deg;
    if (want.flag == pr::ComfortFlag::kOk) {
      EXPECT_EQ(pp::comfort_distance(model, room, b, options), want.distance_m) << deg;
      ++compared;
    }
  }
  EXPECT_GT(compared, 20);
}

TEST(OfflineModel, offline_scores_agree_with_the_engine) {
  const auto data = pt::default_shape_model(9);
  const pp::OfflineModel model(data);
  ASSERT_NE(model.engine(), nullptr);
  const auto examples = pt::person_examples(&pt::planted_person, 3, 11, 0);
  std::vector<pr::FeatureVector> f;
  for (const auto& e : examples) f.push_back(e.features);
  const auto offline = model.scores(f);
  for (std::size_t i = 0; i < f.size(); ++i)
    // The engine folds standardisation and smoothing into its weights and uses a fast exp.
    EXPECT_NEAR(offline[i], model.engine()->predict(f[i]).score, 0.5) << i;
}

TEST(OfflineModel, a_model_the_engine_cannot_run_gets_no_comfort_distance_but_a_clear_error) {
  const pp::OfflineModel small(pt::random_hidden_model(16, 3));
  EXPECT_EQ(small.engine(), nullptr);
  EXPECT_FALSE(small.engine_error().empty());
  try {
    pp::comfort_distance(small, pt::test_room(), 0.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("layer"), std::string::npos) << e.what();
  }
}

TEST(OfflineModel, comfort_options_refused_by_the_predictor_are_an_error) {
  const pp::OfflineModel model(pt::default_shape_model(5));
  pp::ComfortOptions bad;
  bad.step_m = 0.0;
  EXPECT_THROW(pp::comfort_distance(model, pt::test_room(), 0.0, bad), std::invalid_argument);
}

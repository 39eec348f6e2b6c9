// `proxbase predict`'s per-line work (learn/predict_line.hpp): a scored line's keys, and bad
// lines reported as results (never thrown) so the next line still runs.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include "proxbase/learn/predict_line.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

const std::string kGoodLine =
    R"({"score": 50, "identifier": "t1", "links": [], "objects": [], )"
    R"("room": [[-300, -300], [-300, 300], [300, 300], [300, -300], [-300, -300]], )"
    R"("humans": [{"xPos": 0, "yPos": 100, "id": 1, "orientation": 0}]})";

class PredictLine : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(engine_->load(testing::random_model({14, 64, 64, 64, 101}, 3), &error)) << error;
    ASSERT_TRUE(predictor_->configure(ComfortConfig{}, &error)) << error;
  }
  learn::PredictLineResult run(const std::string& line, int n) {
    return learn::predict_jsonl_line(line, n, "<stdin>", *engine_, *predictor_);
  }
  std::unique_ptr<DefaultEngine> engine_ = std::make_unique<DefaultEngine>();
  std::unique_ptr<ComfortPredictor> predictor_ = std::make_unique<ComfortPredictor>();
};

TEST_F(PredictLine, a_scenario_gives_the_score_features_and_comfort_distance) {
  const auto r = run(kGoodLine, 1);
  ASSERT_TRUE(r.ok) << r.error;
  const auto j = nlohmann::json::parse(r.json);
  for (const char* key : {"line", "identifier", "score", "features", "bearing_deg",
                          "comfort_distance_m", "comfort_flag", "comfort_reached_near_limit"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["line"], 1);
  EXPECT_EQ(j["identifier"], "t1");
  EXPECT_EQ(j["features"].size(), static_cast<std::size_t>(kFeatureCount));
}

TEST_F(PredictLine, a_line_with_invalid_utf8_is_a_result_and_the_next_line_still_scores) {
  // Before the fix the error object's dump() threw (nlohmann quotes the bad bytes in its parse
  // error) outside the per-line catch, and `proxbase predict` stopped at this line.
  const auto bad = run("{\"score\": 50, \"identifier\": \"bad\xff\xfe\", \"room\": []}", 2);
  ASSERT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("<stdin>:2: malformed JSON"), std::string::npos) << bad.error;
  const auto j = nlohmann::json::parse(bad.json);  // valid JSON and UTF-8
  EXPECT_EQ(j["line"], 2);
  EXPECT_EQ(j["error"], bad.error);
  EXPECT_EQ(j.size(), 2u);
  EXPECT_TRUE(run(kGoodLine, 3).ok);
}

TEST_F(PredictLine, missing_fields_and_a_scene_without_a_person_are_refused_with_a_reason) {
  const auto missing = run(R"({"score": 50})", 4);
  EXPECT_FALSE(missing.ok);
  EXPECT_NE(missing.error.find("identifier"), std::string::npos) << missing.error;
  const auto nobody = run(R"({"score": 50, "identifier": "x", "links": [], "objects": [], )"
                          R"("room": [], "humans": []})",
                          5);
  EXPECT_FALSE(nobody.ok);
  EXPECT_NE(nobody.error.find("no human"), std::string::npos) << nobody.error;
}

}  // namespace
}  // namespace proxbase::proxemics

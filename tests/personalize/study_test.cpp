#include "proxbase/hil_sim/study.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace pt = proxbase::personalize::testing;

namespace {
std::vector<pr::FeatureVector> front_training_domain() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<pr::FeatureVector> out;
  const auto base = pp::rectangular_room_scene(-2, -2, 2, 2, {0, 0}, 0);
  for (int i = 0; i < 44; ++i) {
    pr::FeatureVector f{};
    if (pr::compute_features(pp::scene_on_ray(base, (u(rng) - 0.5), 1.0 + u(rng)), f) ==
        pr::FeatureStatus::kOk)
      out.push_back(f);
  }
  return out;
}

proxbase::hil_sim::StudyOptions small_study() {
  proxbase::hil_sim::StudyOptions o;
  o.people = 5;
  o.seed = 11;
  o.learning_rates = {1e-3, 3e-3};
  return o;
}
}  // namespace

TEST(Study, fine_tuning_beats_the_general_model_on_simulated_people) {
  const auto general = pt::default_shape_model(5);
  const auto result = proxbase::hil_sim::run_study(general, front_training_domain(), small_study());
  ASSERT_EQ(result.people.size(), 5u);
  const auto& s = result.summary;
  std::printf("[figures] MAE general %.2f, FT-ATL %.2f, FT-RS %.2f; median cm %.1f / %.1f / %.1f;"
              " p(RS<general) %.4f; slowest fine-tune %.3f s\n",
              s.mean_mae_general, s.mean_mae_atl, s.mean_mae_rs, s.median_cm_general,
              s.median_cm_atl, s.median_cm_rs, s.rs_vs_general.p_lower, s.max_fine_tune_seconds);
  EXPECT_LT(s.mean_mae_rs, s.mean_mae_general);
  EXPECT_LT(s.mean_mae_atl, s.mean_mae_general);
  EXPECT_EQ(s.rs_vs_general.df, 4);
  for (const auto& p : result.people) {
    EXPECT_EQ(p.atl_train.size(), p.rs_train.size());  // equal-size training sets
    EXPECT_FALSE(p.test.empty());
  }
}

TEST(Study, same_seed_same_report) {
  const auto general = pt::default_shape_model(6);
  auto o = small_study();
  o.people = 3;
  const auto a = proxbase::hil_sim::run_study(general, front_training_domain(), o);
  const auto b = proxbase::hil_sim::run_study(general, front_training_domain(), o);
  const auto strip = [](std::string j) {  // wall-clock seconds differ run to run
    return j.substr(0, j.find("\"max_fine_tune_seconds\""));
  };
  EXPECT_EQ(strip(proxbase::hil_sim::summary_json(a)), strip(proxbase::hil_sim::summary_json(b)));
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_study_test";
  proxbase::hil_sim::write_study_report(a, dir);
  for (const char* f : {"report.md", "people.csv", "summary.json"})
    EXPECT_GT(std::filesystem::file_size(dir / f), 100u) << f;
}

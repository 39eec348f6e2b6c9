#include "proxbase/hil_sim/study.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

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

TEST(Study, virtual_condition_adds_its_trials_and_changes_no_physical_figure) {
  const auto general = pt::default_shape_model(6);
  auto o = small_study();
  o.people = 3;
  const auto with = proxbase::hil_sim::run_study(general, front_training_domain(), o);
  o.virtual_condition = false;
  const auto without = proxbase::hil_sim::run_study(general, front_training_domain(), o);
  const auto& a = with.summary;
  const auto& b = without.summary;
  EXPECT_EQ(a.mean_mae_general, b.mean_mae_general);
  EXPECT_EQ(a.mean_mae_atl, b.mean_mae_atl);
  EXPECT_EQ(a.mean_mae_rs, b.mean_mae_rs);
  EXPECT_EQ(a.median_cm_rs, b.median_cm_rs);
  EXPECT_EQ(a.spread_vs_mae.r, b.spread_vs_mae.r);
  EXPECT_EQ(b.people_with_both_conditions, 0);
  EXPECT_EQ(a.people_with_both_conditions, 3);
  for (std::size_t i = 0; i < with.people.size(); ++i) {
    const auto& p = with.people[i];
    EXPECT_TRUE(without.people[i].virtual_trials.empty());
    std::size_t physical = 0;  // the physical trials the person stopped (not floor halts)
    for (const auto* set : {&p.validation, &p.test, &p.rs_train, &p.atl_train})
      for (const auto& t : *set) physical += t.press_distance_m ? 1 : 0;
    // People let the virtual robot 15-40 cm nearer, so it halts at the robot's 0.35 m floor more
    // often than the base does; those are not stops.
    EXPECT_GE(p.virtual_trials.size(), physical / 2);
    EXPECT_LE(p.virtual_trials.size(), physical);
    const auto c = proxbase::hil_sim::compare_conditions(p);
    std::printf("[figures] person %d: scale %.2f offset %+.3f m; |mean virtual - mean physical| "
                "%.1f -> %.1f cm; virtual sd %.1f -> %.1f cm\n",
                p.profile.id, p.profile.virtual_scale, p.profile.virtual_offset_m,
                100 * c.abs_mean_diff_before_m, 100 * c.abs_mean_diff_after_m,
                100 * c.virtual_sd_before_m, 100 * c.virtual_sd_after_m);
    // Virtual preference = scale * d + offset with scale <= 1 and offset <= 5 cm: closer.
    EXPECT_GT(c.abs_mean_diff_before_m, 0.03);
    EXPECT_EQ(c.virtual_outliers, p.virtual_outliers_removed);
    EXPECT_LE(c.virtual_sd_after_m, c.virtual_sd_before_m + 0.02);
  }
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_study_virtual_test";
  std::filesystem::remove_all(dir);
  proxbase::hil_sim::write_study_report(with, dir);
  for (const char* f : {"conditions.csv", "bearing_spread_chart.svg"})
    EXPECT_GT(std::filesystem::file_size(dir / f), 100u) << f;
  std::ifstream md(dir / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("## Virtual vs physical condition"), std::string::npos);
  EXPECT_NE(report.find("## Bearing spread and fine-tuned error"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Study, records_both_conditions_in_a_preference_store) {
  const auto general = pt::default_shape_model(6);
  auto o = small_study();
  o.people = 2;
  const auto result = proxbase::hil_sim::run_study(general, front_training_domain(), o);
  const auto path = std::filesystem::temp_directory_path() /
                    ("proxbase_study_store_test_" + std::to_string(::getpid()) + ".db");
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + s);
  int recorded = 0;
  {
    pp::PreferenceStore store(path);
    recorded = proxbase::hil_sim::record_study_trials(result, store);
  }
  const pp::PreferenceStore store(path);
  int total = 0;
  for (const auto& p : result.people) {
    const auto person = store.find_person("sim-" + std::to_string(p.profile.id));
    ASSERT_TRUE(person);
    std::size_t virt = 0, phys = 0;
    for (const auto& t : store.trials_for_person(person->id)) {
      (t.condition == pp::Condition::kVirtual ? virt : phys) += 1;
      EXPECT_EQ(t.stop_source, pp::StopSource::kPerson);
      ASSERT_TRUE(t.stop_distance_m);
      ++total;
    }
    EXPECT_EQ(virt, p.virtual_trials.size());
    EXPECT_EQ(phys, p.validation.size() + p.test.size() + p.rs_train.size() + p.atl_train.size());
  }
  EXPECT_EQ(total, recorded);
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + s);
}

TEST(Study, people_who_want_the_robot_nearer_than_the_floor_or_farther_than_the_start_are_data_not_faults) {
  auto o = small_study();
  o.people = 8;  // one of each kind of the extended population
  o.population_kind = "extended";
  o.virtual_condition = false;
  o.start_from_room = false;  // the old constant 2 m start: the roomy person wants more
  o.approach.start_m = 2.0;
  const auto result = proxbase::hil_sim::run_study(pt::default_shape_model(5), front_training_domain(), o);
  ASSERT_EQ(result.people.size(), 8u);
  int floor_halts = 0, early_presses = 0;
  for (const auto& p : result.people) {
    // Every planned approach is a trial: none dropped, none ends the person's sessions.
    EXPECT_EQ(p.validation.size(), static_cast<std::size_t>(o.validation_trials)) << p.profile.kind;
    EXPECT_EQ(p.test.size(), static_cast<std::size_t>(o.test_trials)) << p.profile.kind;
    EXPECT_EQ(p.rs_train.size(), static_cast<std::size_t>(o.training_trials)) << p.profile.kind;
    for (const auto* set : {&p.validation, &p.test, &p.rs_train, &p.atl_train})
      for (const auto& t : *set) {
        floor_halts += t.censoring == pp::Censoring::kCloserThan;
        early_presses += t.censoring == pp::Censoring::kFartherThan;
        if (t.censoring == pp::Censoring::kCloserThan) {
          EXPECT_FALSE(t.press_distance_m);
        }
      }
    EXPECT_TRUE(p.reaction_measured || p.reaction_time_s == pp::kReactionTimePriorS);
  }
  EXPECT_GT(floor_halts, 0);     // the close person
  EXPECT_GT(early_presses, 0);   // the roomy person
  EXPECT_EQ(result.summary.kinds.size(), 8u);
  EXPECT_EQ(result.summary.censored_trials, floor_halts + early_presses);
}

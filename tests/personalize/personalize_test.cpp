#include "proxbase/personalize/personalize.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "damaged_store.hpp"
#include "proxbase/hil_sim/simulated_person.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace ph = proxbase::hil_sim;
namespace pt = proxbase::personalize::testing;
namespace fs = std::filesystem;

namespace {
// Runs a session of simulated approaches and records it the way the session command will.
void record_session(pp::PreferenceStore& store, std::int64_t person, const char* sampler,
                    ph::VirtualUser& user, int trials, std::uint64_t seed) {
  const auto session = store.begin_session(person, sampler, trials);
  pp::RandomSampler bearings({}, seed);
  int index = 0;
  for (double b : bearings.next_batch(trials)) {
    const auto out = ph::simulate_approach(user, b);
    pp::TrialRecord t;
    t.session_id = session;
    t.trial_index = index++;
    t.bearing_rad = b;
    t.start_distance_m = 2.0;
    t.speed_mps = 0.3;
    t.stop_distance_m = out.stop_distance_m;
    t.stop_source = out.stopped_by_person ? pp::StopSource::kPerson : pp::StopSource::kComfortHalt;
    const auto scene = pp::scene_on_ray(pt::test_room(), b, out.stop_distance_m);
    t.scenario_json = pp::scene_to_json(scene);
    pr::compute_features(scene, t.features);
    store.record_trial(t);
  }
  store.end_session(session, "completed");
}
}  // namespace

TEST(Personalize, writes_a_better_model_and_its_version_from_the_stored_stops) {
  const fs::path dir = fs::temp_directory_path() / ("proxbase_personalize_" + std::to_string(getpid()));
  fs::create_directories(dir);
  pp::PreferenceStore store(dir / "prefs.sqlite");
  const auto person = store.ensure_person("p1");
  ph::PersonProfile profile;
  profile.front_m = 1.3;
  profile.side_m = 1.1;
  profile.outlier_probability = 0.1;
  ph::VirtualUser user(profile, 17);
  record_session(store, person.id, "atl", user, 12, 1);
  record_session(store, person.id, "rs", user, 12, 2);

  const auto general = pt::random_hidden_model(32, 5);
  const auto result =
      pp::personalize_person(store, "p1", general, std::nullopt, dir / "p1.pxbm");
  EXPECT_LT(result.report.validation_mae_after, result.report.validation_mae_before);
  EXPECT_EQ(result.model.model_version_id, general.model_version_id + 1);
  EXPECT_FALSE(result.validation_trial_ids.empty());
  EXPECT_EQ(result.training_trial_ids.size() + result.validation_trial_ids.size() +
                result.outlier_trial_ids.size(),
            24u);

  const auto stored = store.latest_model_version(person.id);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->id, result.model_version_row);
  EXPECT_EQ(stored->file_sha256, pp::sha256_file_hex(dir / "p1.pxbm"));
  EXPECT_EQ(stored->validation_trial_ids.size(), result.validation_trial_ids.size());
  const auto reloaded = pr::load_model_file(dir / "p1.pxbm");
  EXPECT_EQ(reloaded.model_version_id, result.model.model_version_id);
  EXPECT_EQ(reloaded.layers.back().weight, result.model.layers.back().weight);
}

TEST(Personalize, refuses_an_unknown_person) {
  const fs::path dir = fs::temp_directory_path() / ("proxbase_personalize_u" + std::to_string(getpid()));
  fs::create_directories(dir);
  pp::PreferenceStore store(dir / "prefs.sqlite");
  EXPECT_THROW(pp::personalize_person(store, "nobody", pt::random_hidden_model(8, 1), std::nullopt,
                                      dir / "x.pxbm"),
               std::runtime_error);
}

TEST(Personalize, refuses_a_store_that_fails_its_integrity_check) {
  const fs::path dir = fs::temp_directory_path() / ("proxbase_personalize_i" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path db = dir / "prefs.sqlite";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  fs::remove(dir / "i.pxbm");
  {
    pp::PreferenceStore store(db);
    const auto person = store.ensure_person("p1");
    ph::VirtualUser user(ph::PersonProfile{}, 3);
    record_session(store, person.id, "rs", user, 8, 1);
  }
  ASSERT_EQ(pt::orphan_pages_in(db), "");
  pp::PreferenceStore store(db);
  try {
    pp::personalize_person(store, "p1", pt::random_hidden_model(8, 1), std::nullopt, dir / "i.pxbm");
    FAIL() << "a damaged store was used";
  } catch (const pp::StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("failed its integrity check"), std::string::npos) << what;
    EXPECT_NE(what.find(db.string()), std::string::npos) << what;
    EXPECT_NE(what.find("never used"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir / "i.pxbm"));
}

TEST(Personalize, learns_from_physical_stops_only_never_from_the_tablets_virtual_robot) {
  const fs::path db = fs::temp_directory_path() / ("proxbase_conditions_" + std::to_string(::getpid()) + ".db");
  fs::remove(db);
  pp::PreferenceStore store(db);
  const auto person = store.ensure_person("vera").id;
  std::vector<std::int64_t> physical_ids;
  for (const auto condition : {pp::Condition::kPhysical, pp::Condition::kVirtual}) {
    const auto session = store.begin_session(person, "rs", 3);
    for (int i = 0; i < 3; ++i) {
      pp::TrialRecord t;
      t.session_id = session;
      t.trial_index = i;
      t.start_distance_m = 2.0;
      t.stop_distance_m = condition == pp::Condition::kVirtual ? 0.5 : 0.9;
      t.scenario_json = "{}";
      t.condition = condition;
      const auto id = store.record_trial(t);
      if (condition == pp::Condition::kPhysical) physical_ids.push_back(id);
    }
  }
  const auto stops = pp::person_stops(store, person);
  ASSERT_EQ(stops.size(), 3u);
  for (std::size_t i = 0; i < stops.size(); ++i) {
    EXPECT_EQ(stops[i].id, physical_ids[i]);
    EXPECT_EQ(stops[i].condition, pp::Condition::kPhysical);
  }
  fs::remove(db);
}

// `proxbase personalize`'s personal model takes the person's halts at the floor into its bearing
// correction as bounds (bearing_correction.hpp), training and validation ones alike, and says
// so in the model version's metrics.
TEST(Personalize, the_bearing_correction_takes_the_persons_floor_halts_as_bounds) {
  const fs::path dir = fs::temp_directory_path() / ("proxbase_personalize_f" + std::to_string(getpid()));
  fs::create_directories(dir);
  pp::PreferenceStore store(dir / "prefs.sqlite");
  const auto person = store.ensure_person("flo");
  ph::PersonProfile profile;
  profile.front_m = 0.9;
  profile.side_m = 0.8;
  ph::VirtualUser user(profile, 23);
  record_session(store, person.id, "atl", user, 10, 3);
  record_session(store, person.id, "rs", user, 8, 4);
  // Four halts at the floor straight ahead, before the person's press arrived.
  const auto session = store.begin_session(person.id, "rs", 4);
  for (int i = 0; i < 4; ++i) {
    pp::TrialRecord t;
    t.session_id = session;
    t.trial_index = i;
    t.bearing_rad = pp::deg_to_rad(-6.0 + 4.0 * i);
    t.start_distance_m = 2.0;
    t.speed_mps = 0.3;
    t.stop_distance_m = 0.35;
    t.stop_source = pp::StopSource::kComfortHalt;
    t.censoring = pp::Censoring::kCloserThan;
    const auto scene = pp::scene_on_ray(pt::test_room(), t.bearing_rad, 0.35);
    t.scenario_json = pp::scene_to_json(scene);
    pr::compute_features(scene, t.features);
    store.record_trial(t);
  }
  store.end_session(session, "completed");

  const auto result =
      pp::personalize_person(store, "flo", pt::default_shape_model(5), std::nullopt, dir / "flo.pxbm");
  EXPECT_EQ(result.correction.floor_halts, 4);
  const auto stored = store.latest_model_version(person.id);
  ASSERT_TRUE(stored);
  EXPECT_NE(stored->metrics_json.find("\"floor_halts\":4"), std::string::npos) << stored->metrics_json;
  fs::remove_all(dir);
}

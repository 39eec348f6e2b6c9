// The model plausibility gate (model_gate.hpp) and the watcher that applies it at load and at
// every hot swap: a well-formed but harmful model never reaches the loop.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <unistd.h>

#include "proxbase/daemon/daemon.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "test_model.hpp"

namespace {

using namespace proxbase;
using daemon::testing::comfort_test_model;
using daemon::testing::TestModelShape;

const daemon::ModelGateParams kGate{0.4, 3.0};

TEST(ModelGate, the_committed_default_model_passes) {
  const auto model = proxemics::load_model_file(PROXBASE_SOURCE_DIR "/models/default.pxbm");
  EXPECT_EQ(daemon::check_model_plausibility(model, {}, kGate), "");
}

TEST(ModelGate, a_model_with_a_plausible_comfort_distance_passes) {
  EXPECT_EQ(daemon::check_model_plausibility(comfort_test_model(1), {}, kGate), "");
}

TEST(ModelGate, comfortable_everywhere_is_refused_naming_the_probe) {
  // Valid file, valid shape: comfortable at every distance (a harmful hot-swapped model).
  const auto why =
      daemon::check_model_plausibility(comfort_test_model(2, TestModelShape{0.0, 0.0, 0.0, 12}), {}, kGate);
  EXPECT_NE(why.find("probe 'bearing"), std::string::npos) << why;
  EXPECT_NE(why.find("near limit"), std::string::npos) << why;
}

TEST(ModelGate, comfort_closer_than_the_plausible_minimum_is_refused) {
  const auto why =
      daemon::check_model_plausibility(comfort_test_model(3, TestModelShape{0.30, 0.0, 0.0, 12}), {}, kGate);
  EXPECT_NE(why.find("below the plausible minimum 0.40 m"), std::string::npos) << why;
}

TEST(ModelGate, never_comfortable_is_refused) {
  const auto why =
      daemon::check_model_plausibility(comfort_test_model(4, TestModelShape{4.0, 0.0, 0.0, 12}), {}, kGate);
  EXPECT_NE(why.find("no comfort distance"), std::string::npos) << why;
}

// What personalisation checks its epochs with: the gate of a configuration, its own limits.
TEST(ModelGate, the_gate_of_a_configuration_applies_its_model_comfort_limits) {
  const auto model = comfort_test_model(5, TestModelShape{0.55, 0.0, 0.0, 12});
  const auto lenient = daemon::model_gate(daemon::load_config(
      PROXBASE_SOURCE_DIR "/config/robot.yaml", {"safety.model_min_comfort_m=0.4"}));
  const auto strict_config = daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml",
                                                 {"safety.model_min_comfort_m=0.7"});
  const auto strict = daemon::model_gate(strict_config);
  EXPECT_EQ(lenient(model), "");
  const std::string why = strict(model);
  EXPECT_NE(why.find("below the plausible minimum 0.70 m"), std::string::npos) << why;
  EXPECT_EQ(why, daemon::check_model_plausibility(model, daemon::comfort_config(strict_config),
                                                  daemon::ModelGateParams{0.7, 3.0}));
}

TEST(ModelWatcher, a_harmful_hot_swap_is_refused_and_the_running_model_kept) {
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_model_gate_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "model.pxbm";
  daemon::testing::write_test_model(path, 7);
  proxemics::ModelSwap<> models;
  daemon::ModelWatcher watcher(path, "", models, {}, kGate);
  ASSERT_EQ(watcher.reload(), "");
  EXPECT_EQ(models.version(), 7u);
  daemon::testing::write_test_model(path, 8, TestModelShape{0.0, 0.0, 0.0, 12});
  const std::string err = watcher.reload();
  EXPECT_NE(err.find("refused as implausible"), std::string::npos) << err;
  EXPECT_EQ(models.version(), 7u) << "the old model keeps running";
  std::filesystem::remove_all(dir);
}

TEST(ModelWatcher, a_personal_model_file_v2_hot_swaps_and_its_bearing_correction_is_gated_too) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("proxbase_model_gate_v2_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "model.pxbm";
  daemon::testing::write_test_model(path, 7);
  proxemics::ModelSwap<> models;
  daemon::ModelWatcher watcher(path, "", models, {}, kGate);
  ASSERT_EQ(watcher.reload(), "");
  // A personal model: the same network with a small bearing correction (format v2) swaps in.
  auto personal = comfort_test_model(9);
  personal.bearing_correction_m.assign(proxemics::kBearingCorrectionKnots, 0.05f);
  proxemics::save_model_file(personal, path);
  ASSERT_EQ(watcher.reload(), "");
  EXPECT_EQ(models.version(), 9u);
  EXPECT_TRUE(models.acquire()->has_bearing_correction());
  // A correction that brings the robot nearer than the plausible minimum is refused like any
  // harmful model, and the running one stays.
  auto harmful = comfort_test_model(10);
  harmful.bearing_correction_m.assign(proxemics::kBearingCorrectionKnots, -0.9f);
  proxemics::save_model_file(harmful, path);
  const std::string err = watcher.reload();
  EXPECT_NE(err.find("refused as implausible"), std::string::npos) << err;
  EXPECT_EQ(models.version(), 9u) << "the personal model keeps running";
  std::filesystem::remove_all(dir);
}

// ---- per-person models ---------------------------------------------------------------------

struct PeopleModels : ::testing::Test {
  void SetUp() override {
    dir = std::filesystem::temp_directory_path() /
          ("proxbase_people_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "people" / "alice");
    proxemics::save_model_file(comfort_test_model(1), dir / "general.pxbm");
    proxemics::save_model_file(comfort_test_model(2, TestModelShape{1.0, 0.4, 0.15, 12}),
                               dir / "people" / "alice" / "model.pxbm");
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  // Waits until the live engine is `version` labelled `label`.
  bool wait_for(std::uint32_t version, const std::string& label) {
    for (int i = 0; i < 200; ++i) {
      {
        const auto h = swap.acquire();
        if (h->model_version_id() == version && label == h.label()) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const auto h = swap.acquire();
    ADD_FAILURE() << "live model v" << h->model_version_id() << " '" << h.label() << "', wanted v"
                  << version << " '" << label << "'";
    return false;
  }
  std::filesystem::path dir;
  proxemics::ModelSwap<> swap;
};

TEST_F(PeopleModels, the_person_the_tracker_names_gets_their_own_model_and_strangers_the_general_one) {
  daemon::ModelWatcher w(dir / "general.pxbm", dir / "people", swap, {}, kGate);
  ASSERT_EQ(w.reload(), "");
  EXPECT_TRUE(wait_for(1, "general"));
  w.start(0.01);
  w.select_person_from_non_rt("alice");
  EXPECT_TRUE(wait_for(2, "alice"));
  w.select_person_from_non_rt("bob");  // no model of their own
  EXPECT_TRUE(wait_for(1, "general"));
  w.select_person_from_non_rt("alice");
  EXPECT_TRUE(wait_for(2, "alice"));
  // Forgotten (`proxbase person forget alice`): the general model answers for her again.
  std::filesystem::remove_all(dir / "people" / "alice");
  EXPECT_TRUE(wait_for(1, "general"));
  w.stop();
}

TEST_F(PeopleModels, a_harmful_or_broken_own_model_is_refused_and_the_general_one_answers) {
  std::filesystem::create_directories(dir / "people" / "carol");
  // Comfortable at every distance: passes the file checks, fails the plausibility gate.
  proxemics::save_model_file(comfort_test_model(3, TestModelShape{0.0, 0.0, 0.0, 12}),
                             dir / "people" / "carol" / "model.pxbm");
  std::filesystem::create_directories(dir / "people" / "dave");
  std::ofstream(dir / "people" / "dave" / "model.pxbm") << "not a model";
  daemon::ModelWatcher w(dir / "general.pxbm", dir / "people", swap, {}, kGate);
  ASSERT_EQ(w.reload(), "");
  w.start(0.01);
  for (const char* who : {"carol", "dave", "../people/alice", "alice/../alice"}) {
    w.select_person_from_non_rt(who);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_TRUE(wait_for(1, "general")) << who;
  }
  // A re-personalised, plausible file replaces the refused one.
  proxemics::save_model_file(comfort_test_model(4), dir / "people" / "carol" / "model.pxbm");
  w.select_person_from_non_rt("carol");
  EXPECT_TRUE(wait_for(4, "carol"));
  w.stop();
}

TEST_F(PeopleModels, without_a_people_dir_everyone_has_the_general_model) {
  daemon::ModelWatcher w(dir / "general.pxbm", "", swap, {}, kGate);
  ASSERT_EQ(w.reload(), "");
  w.start(0.01);
  w.select_person_from_non_rt("alice");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(wait_for(1, "general"));
  w.stop();
}

}  // namespace

// The model plausibility gate (model_gate.hpp) and the watcher that applies it at load and at
// every hot swap: a well-formed but harmful model never reaches the loop.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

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

TEST(ModelWatcher, a_harmful_hot_swap_is_refused_and_the_running_model_kept) {
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_model_gate_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "model.pxbm";
  daemon::testing::write_test_model(path, 7);
  proxemics::ModelSwap<> models;
  daemon::ModelWatcher watcher(path, models, {}, kGate);
  ASSERT_EQ(watcher.reload(), "");
  EXPECT_EQ(models.version(), 7u);
  daemon::testing::write_test_model(path, 8, TestModelShape{0.0, 0.0, 0.0, 12});
  const std::string err = watcher.reload();
  EXPECT_NE(err.find("refused as implausible"), std::string::npos) << err;
  EXPECT_EQ(models.version(), 7u) << "the old model keeps running";
  std::filesystem::remove_all(dir);
}

}  // namespace

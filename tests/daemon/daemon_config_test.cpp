// `proxbase run` refuses to start on a malformed configuration, naming the key; and on a
// missing CAN interface / model file with a clear message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "proxbase/daemon/daemon.hpp"
#include "test_model.hpp"
#include "test_pki.hpp"

namespace {

using namespace proxbase;
const std::string kConfig = PROXBASE_SOURCE_DIR "/config/robot.yaml";

std::string config_error(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    daemon::load_config(path, overrides);
  } catch (const control::ConfigError& e) {
    std::string all;
    for (const auto& m : e.errors()) all += m + "\n";
    return all;
  }
  return "";
}

TEST(DaemonConfig, unknown_key_refused_with_the_key_named) {
  EXPECT_NE(config_error(kConfig, {"loop.rate_hzz=100"}).find("loop.rate_hzz"), std::string::npos);
}

TEST(DaemonConfig, bad_values_refused_with_the_key_named) {
  const std::string e = config_error(kConfig, {"limits.max_speed=fast", "loop.rate_hz=5000"});
  EXPECT_NE(e.find("limits.max_speed"), std::string::npos) << e;
  EXPECT_NE(e.find("loop.rate_hz"), std::string::npos) << e;
}

TEST(DaemonConfig, malformed_file_key_refused_with_the_key_named) {
  const auto path = std::filesystem::temp_directory_path() / "daemon_config_test_bad.yaml";
  std::ofstream(path) << "watchdog:\n  pose_max_age_s: -1\n  dead_mann: true\n";
  const std::string e = config_error(path.string(), {});
  EXPECT_NE(e.find("watchdog.pose_max_age_s"), std::string::npos) << e;
  EXPECT_NE(e.find("watchdog.dead_mann"), std::string::npos) << e;
}

TEST(DaemonConfig, malformed_override_refused) {
  EXPECT_NE(config_error(kConfig, {"loop.rate_hz"}).find("key=value"), std::string::npos);
}

TEST(DaemonConfig, overrides_apply_and_are_validated_like_the_file) {
  const auto c = daemon::load_config(kConfig, {"loop.rate_hz=100", "watchdog.dead_man=true"});
  EXPECT_DOUBLE_EQ(c.loop_rate_hz, 100.0);
  EXPECT_TRUE(c.watchdog.dead_man);
}

TEST(DaemonConfig, missing_model_file_refuses_configure_naming_the_file) {
  auto c = daemon::load_config(kConfig, {"model.path=/nonexistent/model.pxbm"});
  daemon::Daemon d(c);
  const std::string err = d.configure();
  EXPECT_NE(err.find("/nonexistent/model.pxbm"), std::string::npos) << err;
}

TEST(DaemonConfig, missing_can_interface_refuses_configure_naming_the_interface) {
  const auto model = std::filesystem::temp_directory_path() / "daemon_config_test.pxbm";
  daemon::testing::write_test_model(model, 1);
  // Valid credentials: the security check (before the bus) passes and the bus is what fails.
  auto c = daemon::load_config(kConfig, {"model.path=" + model.string(), "can.interface=nocan7",
                                         "dds.security.pki=" + proxbase::testing::test_pki()});
  daemon::Daemon d(c);
  const std::string err = d.configure();
  EXPECT_NE(err.find("nocan7"), std::string::npos) << err;
  EXPECT_NE(err.find("can.interface"), std::string::npos) << err;
}

}  // namespace

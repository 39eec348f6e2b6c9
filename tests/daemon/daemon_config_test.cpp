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

// The ramps each drive gets (config/README.md, "Drive ramps"): 0x6083 = limits.accel alone (the
// drive never speeds a wheel up faster than the daemon plans to), 0x6084 = limits.max_decel (the
// Halt ramp never binds before the plan), 0x6085 = limits.quick_stop_decel.
TEST(DaemonConfig, drive_ramps_are_accel_max_decel_and_quick_stop_decel) {
  const auto c = daemon::load_config(kConfig, {"limits.accel=0.4", "limits.max_decel=0.9"});
  for (bool left : {true, false}) {
    const auto d = daemon::drive_config(c, left);
    EXPECT_DOUBLE_EQ(d.profile_acceleration_mps2, 0.4) << "0x6083: accel alone, not max(accel, max_decel)";
    EXPECT_DOUBLE_EQ(d.profile_deceleration_mps2, 0.9);
    EXPECT_DOUBLE_EQ(d.quick_stop_deceleration_mps2, c.quick_stop_decel);
  }
}

TEST(DaemonConfig, the_drive_data_reaches_each_drive) {
  const auto c = daemon::load_config(kConfig, {"drives.right.vendor_id=0xAB", "drives.right.sdo_timeout_s=0.25",
                                               "drives.right.sdo_retries=5", "drives.right.pdo_mapping=verify"});
  const auto r = daemon::drive_config(c, false);
  EXPECT_EQ(r.expected_identity.vendor_id, 0xABu);
  EXPECT_EQ(r.expected_identity.device_type, 0x00020192u);
  EXPECT_EQ(r.sdo_timeout.count(), 250);
  EXPECT_EQ(r.sdo_retries, 5);
  EXPECT_EQ(r.pdo_mapping, firmware_if::PdoMappingMode::kVerify);
  const auto l = daemon::drive_config(c, true);
  EXPECT_EQ(l.expected_identity.vendor_id, 0x00505842u) << "per drive";
  EXPECT_EQ(l.sdo_timeout.count(), 1000);
  EXPECT_EQ(l.pdo_mapping, firmware_if::PdoMappingMode::kWrite);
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

#include "proxbase/control/config.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>

namespace proxbase::control {
namespace {

// Parses and expects exactly one error that names `key` and contains `what`.
void expect_error(const std::string& yaml, const std::string& key, const std::string& what) {
  try {
    parse_robot_config(yaml);
    FAIL() << "accepted: " << yaml;
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.errors().size(), 1u) << e.what();
    EXPECT_NE(e.errors()[0].find("key '" + key + "'"), std::string::npos) << e.what();
    EXPECT_NE(e.errors()[0].find(what), std::string::npos) << e.what();
  }
}

TEST(RobotConfig, empty_file_gives_the_documented_defaults) {
  const RobotConfig c = parse_robot_config("");
  EXPECT_DOUBLE_EQ(c.max_speed, 0.33);
  EXPECT_DOUBLE_EQ(c.loop_rate_hz, 200.0);
  EXPECT_EQ(c.left.node_id, 1);
  EXPECT_EQ(c.right.node_id, 2);
  EXPECT_EQ(c.can_interface, "vcan0");
  EXPECT_DOUBLE_EQ(c.comfort_threshold, 50.0);
  EXPECT_TRUE(c.watchdog.dead_man) << "the dead-man is on unless switched off explicitly";
}

TEST(RobotConfig, every_key_is_declared_once) {
  std::set<std::string> keys;
  for (const auto& p : parameter_table()) {
    EXPECT_TRUE(keys.insert(std::string(p.key)).second) << p.key;
    EXPECT_FALSE(p.description.empty()) << p.key;
  }
}

TEST(RobotConfig, committed_robot_yaml_loads_and_matches_the_table_defaults) {
  const RobotConfig file = load_robot_config(PROXBASE_SOURCE_DIR "/config/robot.yaml");
  const RobotConfig defaults = parse_robot_config("");
  EXPECT_DOUBLE_EQ(file.wheel_radius, defaults.wheel_radius);
  EXPECT_DOUBLE_EQ(file.max_decel, defaults.max_decel);
  EXPECT_EQ(file.can_interface, defaults.can_interface);
  EXPECT_EQ(file.fifo_priority, defaults.fifo_priority);
}

TEST(RobotConfig, overrides_apply) {
  const RobotConfig c = parse_robot_config(
      "limits:\n  max_speed: 0.2\nloop:\n  rate_hz: 1000\nwatchdog:\n  dead_man: true\n"
      "drives:\n  left:\n    node_id: 5\ncan:\n  interface: can1\n");
  EXPECT_DOUBLE_EQ(c.max_speed, 0.2);
  EXPECT_DOUBLE_EQ(c.loop_rate_hz, 1000.0);
  EXPECT_TRUE(c.watchdog.dead_man);
  EXPECT_EQ(c.left.node_id, 5);
  EXPECT_EQ(c.can_interface, "can1");
  EXPECT_DOUBLE_EQ(c.controller_params().max_speed, 0.2);
  EXPECT_DOUBLE_EQ(c.loop_params().rate_hz, 1000.0);
}

TEST(RobotConfig, unknown_key_is_named) {
  expect_error("limits:\n  max_sped: 0.2\n", "limits.max_sped", "unknown key");
  expect_error("lmits:\n  max_speed: 0.2\n", "lmits", "unknown key");
}

TEST(RobotConfig, wrong_type_is_named) {
  expect_error("limits:\n  max_speed: fast\n", "limits.max_speed", "expected a number");
  expect_error("watchdog:\n  dead_man: maybe\n", "watchdog.dead_man", "true or false");
  expect_error("drives:\n  left:\n    node_id: 1.5\n", "drives.left.node_id", "integer");
  expect_error("limits: 3\n", "limits", "expected a mapping");
  expect_error("limits:\n  max_speed: [1, 2]\n", "limits.max_speed", "a list");
}

TEST(RobotConfig, out_of_range_is_named_with_the_range_and_unit) {
  expect_error("limits:\n  max_speed: 5\n", "limits.max_speed", "out of range [0.01, 1] m/s");
  expect_error("loop:\n  rate_hz: 2000\n", "loop.rate_hz", "out of range");
  expect_error("drives:\n  right:\n    node_id: 128\n", "drives.right.node_id", "out of range");
}

TEST(RobotConfig, bad_choice_is_named) {
  expect_error("drives:\n  velocity_unit: furlongs\n", "drives.velocity_unit", "not one of");
  expect_error("model:\n  precision: fp16\n", "model.precision", "not one of");
  expect_error("model:\n  search: binary\n", "model.search", "not one of");
}

TEST(RobotConfig, the_drive_data_defaults_are_todays_drive_and_the_simulators_identity) {
  const RobotConfig c = parse_robot_config("");
  for (const WheelDriveConfig* w : {&c.left, &c.right}) {
    EXPECT_DOUBLE_EQ(w->sdo_timeout_s, 1.0);
    EXPECT_EQ(w->sdo_retries, 2);
    EXPECT_EQ(w->device_type, 0x00020192u) << "CiA 402 servo drive";
    EXPECT_EQ(w->vendor_id, 0x00505842u);
    EXPECT_EQ(w->product_code, 0x00000402u);
    EXPECT_EQ(w->pdo_mapping, "write");
  }
}

TEST(RobotConfig, a_drive_identity_is_read_in_hex_or_decimal_per_drive) {
  const RobotConfig c = parse_robot_config(
      "drives:\n  left:\n    vendor_id: 0x000000AB\n    product_code: 4660\n    sdo_timeout_s: 0.5\n"
      "  right:\n    vendor_id: 0xFFFFFFFF\n    device_type: 0\n    pdo_mapping: verify\n");
  EXPECT_EQ(c.left.vendor_id, 0xABu);
  EXPECT_EQ(c.left.product_code, 4660u);
  EXPECT_DOUBLE_EQ(c.left.sdo_timeout_s, 0.5);
  EXPECT_EQ(c.right.vendor_id, 0xFFFFFFFFu);
  EXPECT_EQ(c.right.device_type, 0u) << "0 = not checked";
  EXPECT_EQ(c.right.pdo_mapping, "verify");
  EXPECT_EQ(c.right.product_code, 0x402u) << "the other keys keep their defaults";
}

TEST(RobotConfig, bad_drive_data_is_named) {
  expect_error("drives:\n  left:\n    vendor_id: 0x1FFFFFFFF\n", "drives.left.vendor_id", "out of range");
  expect_error("drives:\n  right:\n    product_code: 0xZZ\n", "drives.right.product_code", "expected an integer");
  expect_error("drives:\n  left:\n    sdo_retries: 11\n", "drives.left.sdo_retries", "out of range");
  expect_error("drives:\n  right:\n    sdo_timeout_s: 0\n", "drives.right.sdo_timeout_s", "out of range");
  expect_error("drives:\n  left:\n    pdo_mapping: guess\n", "drives.left.pdo_mapping", "not one of");
}

TEST(RobotConfig, pdo_layouts_default_to_todays_layout_and_take_another_makers_per_drive) {
  const RobotConfig d = parse_robot_config("");
  for (const WheelDriveConfig* w : {&d.left, &d.right}) {
    EXPECT_EQ(w->rpdo_layout, "1: 0x6040 0x60FF");
    EXPECT_EQ(w->tpdo_layout, "1: 0x6041 0x606C; 2: 0x6064");
    EXPECT_EQ(w->pdo_layout, firmware_if::PdoLayout::defaults());
  }
  const RobotConfig c = parse_robot_config(
      "drives:\n  right:\n    pdo_mapping: verify\n    rpdo_layout: '2: 0x6040 0x60FF'\n"
      "    tpdo_layout: \"1: 0x6041 0x6061 0x606C; 3: 0x2010:1/16 0x6064\"\n");
  EXPECT_EQ(c.left.pdo_layout, firmware_if::PdoLayout::defaults()) << "per drive";
  firmware_if::PdoPlan p;
  ASSERT_TRUE(firmware_if::resolve_pdo_plan(c.right.pdo_layout, p));
  EXPECT_EQ(p.command_rpdo, 2);
  EXPECT_EQ(p.feedback_tpdo, 1);
  EXPECT_EQ(p.position_tpdo, 3);
  EXPECT_EQ(c.right.pdo_layout.tpdo.pdo[2].entries[0], (firmware_if::PdoEntry{0x2010, 1, 16}));
}

TEST(RobotConfig, a_pdo_layout_that_cannot_work_is_refused_naming_the_key) {
  expect_error("drives:\n  left:\n    tpdo_layout: '1: 0x6041; 2: 0x606C 0x6064'\n", "drives.left.tpdo_layout",
               "0x6041 and 0x606C must be on the same TPDO (its age is the supervised feedback age)");
  expect_error("drives:\n  right:\n    rpdo_layout: '1: 0x6040'\n", "drives.right.rpdo_layout",
               "0x60FF (target velocity) must be mapped exactly once");
  expect_error("drives:\n  right:\n    tpdo_layout: '1: 0x6041 0x606C 0x2000; 2: 0x6064'\n",
               "drives.right.tpdo_layout", "give its bit length");
  // Given as a YAML mapping (unquoted on its own line), the message says to quote it.
  expect_error("drives:\n  left:\n    rpdo_layout:\n      1: 0x6040 0x60FF\n", "drives.left.rpdo_layout",
               "quote the layout");
}

TEST(RobotConfig, inconsistent_pairs_name_the_key_to_change) {
  expect_error("drives:\n  right:\n    node_id: 1\n", "drives.right.node_id", "must differ");
  expect_error("limits:\n  decel: 2.0\n", "limits.decel", "limits.max_decel");
}

TEST(RobotConfig, unsafe_combinations_are_refused) {
  // The case that once got through: a quick stop weaker than the normal deceleration.
  expect_error("limits:\n  quick_stop_decel: 0.6\n", "limits.quick_stop_decel",
               "at least limits.max_decel");
  expect_error("controller:\n  stop_margin: -0.1\n", "controller.stop_margin", "out of range");
  expect_error("drives:\n  abort_connection_option: 0\n", "drives.abort_connection_option",
               "out of range");
  expect_error("loop:\n  rate_hz: 10\ndrives:\n  heartbeat_timeout_s: 0.2\n"
               "watchdog:\n  feedback_max_age_periods: 2\n",
               "drives.heartbeat_timeout_s", "three loop periods");
  expect_error("safety:\n  model_min_comfort_m: 0.2\n", "safety.model_min_comfort_m",
               "distance floor");
}

TEST(RobotConfig, a_key_given_twice_is_refused_not_last_wins) {
  // The case that once got through: max_speed 0.15, then 0.9 in the same section.
  expect_error("limits:\n  max_speed: 0.15\n  max_speed: 0.9\n", "limits.max_speed",
               "given twice");
  expect_error("limits:\n  max_speed: 0.15\nlimits:\n  accel: 0.4\n", "limits", "given twice");
}

TEST(RobotConfig, distance_floor_is_the_sum_of_the_radii_and_the_margin) {
  const RobotConfig c = parse_robot_config(
      "safety:\n  person_radius: 0.2\n  robot_radius: 0.25\n  margin: 0.05\n  model_min_comfort_m: 0.5\n");
  EXPECT_NEAR(c.safety.floor(), 0.5, 1e-12);
  EXPECT_NEAR(c.controller_params().min_person_distance, 0.5, 1e-12);
  EXPECT_NEAR(c.controller_params().quick_stop_decel, c.quick_stop_decel, 1e-12);
}

TEST(RobotConfig, all_errors_are_reported_together) {
  try {
    parse_robot_config("limits:\n  max_speed: x\n  bogus: 1\nloop:\n  rate_hz: 0\n");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.errors().size(), 3u) << e.what();
  }
}

TEST(RobotConfig, yaml_syntax_error_and_missing_file_are_config_errors) {
  EXPECT_THROW(parse_robot_config("limits: [\n"), ConfigError);
  EXPECT_THROW(load_robot_config("/nonexistent/robot.yaml"), ConfigError);
}

TEST(RobotConfig, relative_model_path_resolves_against_the_file) {
  const RobotConfig c = load_robot_config(PROXBASE_SOURCE_DIR "/config/robot.yaml");
  EXPECT_EQ(c.model_path.front(), '/');
}

TEST(RobotConfig, dds_security_is_on_by_default_and_off_only_when_the_file_says_so) {
  const RobotConfig d = parse_robot_config("");
  EXPECT_TRUE(d.dds_security);
  EXPECT_EQ(d.dds_security_pki, "/etc/proxbase/pki");
  EXPECT_EQ(d.dds_security_identity, "daemon");
  EXPECT_FALSE(parse_robot_config("dds:\n  security: off\n").dds_security);
  const RobotConfig m = parse_robot_config("dds:\n  security:\n    pki: /srv/pki\n    identity: d2\n");
  EXPECT_TRUE(m.dds_security);
  EXPECT_EQ(m.dds_security_pki, "/srv/pki");
  EXPECT_EQ(m.dds_security_identity, "d2");
  expect_error("dds:\n  security: maybe\n", "dds.security", "is not one of on|off");
  expect_error("dds:\n  security:\n    pkey: x\n", "dds.security.pkey", "unknown key");
}

TEST(RobotConfig, the_committed_robot_yaml_runs_secured_on_the_installed_pki) {
  const RobotConfig c = load_robot_config(PROXBASE_SOURCE_DIR "/config/robot.yaml");
  EXPECT_TRUE(c.dds_security);
  EXPECT_EQ(c.dds_security_pki, "/etc/proxbase/pki");
  EXPECT_EQ(c.dds_security_identity, "daemon");
}

TEST(RobotConfig, unit_conversions) {
  const RobotConfig c = parse_robot_config(
      "geometry:\n  wheel_radius: 0.1\ndrives:\n  gear_ratio: 2\n  encoder_counts_per_rev: 1000\n");
  EXPECT_NEAR(c.metres_per_count(), 2 * std::numbers::pi * 0.1 / 2 / 1000, 1e-15);
  EXPECT_NEAR(c.metres_per_second_per_velocity_unit(), c.metres_per_count(), 1e-15);
}

TEST(RobotConfig, config_value_text_reads_the_file_then_the_table_default) {
  const auto dir = std::filesystem::temp_directory_path() / ("proxbase_cfg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = (dir / "robot.yaml").string();
  std::ofstream(file) << "can:\n  interface: can0\n  bitrate: 250000\nmodel:\n  people_dir: people\n";
  EXPECT_EQ(config_value_text(file, "can.interface"), "can0");
  EXPECT_EQ(config_value_text(file, "can.bitrate"), "250000");
  EXPECT_EQ(config_value_text(file, "can.restart_ms"), "100") << "absent: the table's default";
  EXPECT_EQ(config_value_text(file, "dds.security.identity"), "daemon");
  try {
    config_value_text(file, "can.speed");
    ADD_FAILURE() << "an unknown key was answered";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'can.speed': unknown key"), std::string::npos) << e.what();
  }
  // A relative people_dir is relative to the file, like model.path.
  EXPECT_EQ(load_robot_config(file).model_people_dir, (dir / "people").lexically_normal().string());
  // A helper never reads a key of an invalid file.
  std::ofstream(file) << "can:\n  interface: can0\n  bitrate: 5\n";
  EXPECT_THROW(config_value_text(file, "can.interface"), ConfigError);
}

}  // namespace
}  // namespace proxbase::control

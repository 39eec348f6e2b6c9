// The robot configuration: one YAML file (config/robot.yaml), every parameter declared ONCE in a
// table (key, type, default, unit, range, description; PX4 style) and validated at start-up.
// Errors name the key: unknown key, wrong type, out of range, bad choice, inconsistent pair.
// Non-RT (yaml-cpp, exceptions); the RT side only sees the plain parameter structs it produces.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/odometry.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/control/stop_latch.hpp"
#include "proxbase/control/watchdogs.hpp"
#include "proxbase/firmware_if/pdo_layout.hpp"

namespace proxbase::control {

enum class ParamType { kDouble, kInt, kBool, kString };

struct ParamSpec {
  std::string_view key;            // dotted path in the YAML file, e.g. "limits.max_speed"
  ParamType type;
  std::string_view default_value;  // YAML text, parsed like the file
  std::string_view unit;           // "" for unitless
  double min;                      // inclusive range for numbers (ignored otherwise)
  double max;
  std::string_view choices;        // '|'-separated allowed strings, "" = any
  std::string_view description;
};

// The one declaration of every parameter.
std::span<const ParamSpec> parameter_table() noexcept;
const char* to_string(ParamType type) noexcept;

// The table as Markdown (for config/README.md and `proxbase run --print-params`).
std::string parameter_table_markdown();

// All problems found in one file, each message starting with "key '<dotted.key>': ".
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<std::string> errors);
  const std::vector<std::string>& errors() const noexcept { return errors_; }

 private:
  std::vector<std::string> errors_;
};

struct WheelDriveConfig {
  int node_id = 1;        // CANopen node id 1..127
  bool inverted = false;  // true: positive motor velocity drives the wheel backward
  // The drive data (drives.<side>.*; the table in robot_config.cpp holds the defaults).
  double sdo_timeout_s = 0.0;       // s, per start-up SDO attempt
  int sdo_retries = 0;              // further attempts after a timeout
  std::uint32_t device_type = 0;    // expected 0x1000 (0 = not checked)
  std::uint32_t vendor_id = 0;      // expected 0x1018:01 (0 = not checked)
  std::uint32_t product_code = 0;   // expected 0x1018:02 (0 = not checked)
  std::string pdo_mapping;          // write | verify
  std::string rpdo_layout;          // text of drives.<side>.rpdo_layout (pdo_layout.hpp)
  std::string tpdo_layout;          // text of drives.<side>.tpdo_layout
  firmware_if::PdoLayout pdo_layout{};  // both parsed and validated
};

// The hard physical envelope (safety.*): what no model, command or margin can lower.
struct SafetyEnvelope {
  double person_radius = 0.15;  // m
  double robot_radius = 0.17;   // m
  double margin = 0.03;         // m
  double model_min_comfort_m = 0.4;  // m, probe-set plausibility bounds of a model
  double model_max_comfort_m = 3.0;  // m
  // Minimum centre-to-centre person distance, m.
  double floor() const noexcept { return person_radius + robot_radius + margin; }
};

// Every value comes from the parameter table (robot_config.cpp: type, default, unit, range, one
// declaration per key) through parse_robot_config() / load_robot_config(); the members are
// value-initialised only, so a default stated here can never disagree with the table.
struct RobotConfig {
  // geometry
  double wheel_radius{};   // m
  double track_width{};   // m
  // drives
  WheelDriveConfig left{};
  WheelDriveConfig right{};
  double gear_ratio{};               // motor turns per wheel turn
  int encoder_counts_per_rev{};     // counts per motor turn (position actual 0x6064)
  std::string velocity_unit{};  // unit of 0x60FF/0x606C: counts_per_s | rpm
  double heartbeat_period_s{};      // s, drives' producer period (0x1017)
  double heartbeat_timeout_s{};      // s, consumer timeout both ways (0x1016)
  int abort_connection_option{};       // 0x6007 (1 fault, 2 disable voltage, 3 quick stop)
  // limits
  double max_speed{};               // m/s
  double max_wheel_speed{};          // m/s
  double accel{};                    // m/s^2
  double decel{};                    // m/s^2
  double max_decel{};                // m/s^2 (0x6084)
  double quick_stop_decel{};         // m/s^2 (0x6085)
  double max_angular_speed{};        // rad/s
  double angular_accel{};            // rad/s^2
  // controller
  ApproachControllerParams controller{};  // the remaining controller fields
  // loop
  double loop_rate_hz{};
  int fifo_priority{};
  bool lock_memory{};
  // can / dds / model
  std::string can_interface{};
  int can_bitrate{};     // bit/s, set by the bring-up helper (not the daemon)
  int can_restart_ms{};  // ms, bus-off restart set by the bring-up helper
  int dds_domain{};
  // dds.security: on or off, a PKI folder (relative to the YAML file) and the identity this
  // process runs as; off only when the file says so (announced).
  bool dds_security{};
  std::string dds_security_pki;
  std::string dds_security_identity;
  std::string model_path{};  // relative to the YAML file
  std::string model_people_dir{};  // "" = off; <dir>/<person_id>/model.pxbm
  double comfort_threshold{};       // tau, score 0..100
  std::string comfort_search{};  // coarse_to_fine | exhaustive
  int coarse_stride{};                 // candidates (cm) between coarse samples
  std::string engine_precision{}; // fp32 | int8
  // watchdogs
  WatchdogParams watchdog{};
  double stop_release_debounce_s{};  // s
  SafetyEnvelope safety{};

  // Derived parameter structs for the RT parts.
  ApproachControllerParams controller_params() const;
  WatchdogParams watchdog_params() const { return watchdog; }
  StopLatchParams stop_latch_params() const { return {stop_release_debounce_s}; }
  OdometryParams odometry_params() const { return {track_width}; }
  RtLoopParams loop_params() const;
  // Wheel rim speed (m/s) per drive velocity unit, and rim metres per position count.
  double metres_per_second_per_velocity_unit() const;
  double metres_per_count() const;
};

// Parses YAML text (an empty document gives all defaults). Throws ConfigError.
RobotConfig parse_robot_config(const std::string& yaml_text);
// Reads and parses a file; a missing or unreadable file is a ConfigError too. Relative paths
// (model.path, dds.security.pki) are resolved against the file's folder.
RobotConfig load_robot_config(const std::string& path);
// ... with `key=value` overrides (dotted keys, YAML values; `--set` on the command lines) applied
// before the validation, so an override is checked like the file. A relative path given as an
// override is relative to the working directory, not to the file.
RobotConfig load_robot_config(const std::string& path, const std::vector<std::string>& overrides);
// Resolves the relative path keys of `config` against the folder of `config_path`, except those
// in `keep` (e.g. a path given on the command line, already relative to the working directory).
void resolve_relative_paths(RobotConfig& config, const std::string& config_path,
                            std::span<const std::string_view> keep = {});

// The text of one key of a valid file (what the file says, else the table's default), for shell
// helpers such as the CAN bring-up. Throws ConfigError: the file is invalid (every problem), or
// the key is unknown.
std::string config_value_text(const std::string& path, std::string_view key);

}  // namespace proxbase::control

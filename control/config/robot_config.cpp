// robot.yaml: the parameter table (each parameter declared once) and its validation.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "proxbase/control/config.hpp"
#include "proxbase/common/angles.hpp"

namespace proxbase::control {
namespace {

// clang-format off
constexpr ParamSpec kTable[] = {
  {"geometry.wheel_radius", ParamType::kDouble, "0.05", "m", 0.01, 1.0, "", "wheel rim radius (Kuri-class: ~10 cm wheels)"},
  {"geometry.track_width", ParamType::kDouble, "0.28", "m", 0.05, 2.0, "", "distance between the two wheel contact points"},
  {"drives.left.node_id", ParamType::kInt, "1", "", 1, 127, "", "CANopen node id of the left wheel drive"},
  {"drives.left.inverted", ParamType::kBool, "true", "", 0, 0, "", "left motor mounted mirrored: + motor velocity drives the wheel backward"},
  {"drives.right.node_id", ParamType::kInt, "2", "", 1, 127, "", "CANopen node id of the right wheel drive"},
  {"drives.right.inverted", ParamType::kBool, "false", "", 0, 0, "", "right motor mounted mirrored"},
  // The drive data (issue 28): per drive, what configure() expects and how long it waits.
  {"drives.left.sdo_timeout_s", ParamType::kDouble, "1.0", "s", 0.01, 10.0, "", "start-up SDO: time the left drive has to answer each expedited transfer before it is aborted (0x05040000) and tried again (CiA 301 sets no limit; drives answering in 0.1..0.4 s exist)"},
  {"drives.left.sdo_retries", ParamType::kInt, "2", "", 0, 10, "", "start-up SDO: further attempts after a timeout (a late answer to an earlier attempt counts)"},
  {"drives.left.device_type", ParamType::kInt, "0x00020192", "", 0, 4294967295.0, "", "expected 0x1000 device type of the left drive (EDS [1000] DefaultValue; 0x00020192 = CiA 402 servo drive); a mismatch refuses start; 0 = not checked"},
  {"drives.left.vendor_id", ParamType::kInt, "0x00505842", "", 0, 4294967295.0, "", "expected 0x1018 sub 1 vendor id (EDS [1018sub1]); the default is hil_sim's simulated drive: set your drive's (proxbase drives import FILE.eds); 0 = not checked"},
  {"drives.left.product_code", ParamType::kInt, "0x00000402", "", 0, 4294967295.0, "", "expected 0x1018 sub 2 product code (EDS [1018sub2]); the default is hil_sim's simulated drive; 0 = not checked"},
  {"drives.left.pdo_mapping", ParamType::kString, "write", "", 0, 0, "write|verify", "how the left drive gets its PDO layout (drives.left.rpdo_layout / tpdo_layout): write it by the CiA 301 mapping procedure, or verify that a drive's fixed (read-only) mapping is exactly it (a mismatch refuses start naming node, PDO and what was found)"},
  {"drives.left.rpdo_layout", ParamType::kString, "'1: 0x6040 0x60FF'", "", 0, 0, "", "RPDO layout of the left drive: 'N: entries' per RPDO (1..4), ';' between PDOs, an entry 0xIIII[:sub][/bits]; 0x6040 controlword and 0x60FF target velocity exactly once, on the same RPDO, nothing else (quote it in YAML)"},
  {"drives.left.tpdo_layout", ParamType::kString, "'1: 0x6041 0x606C; 2: 0x6064'", "", 0, 0, "", "TPDO layout of the left drive: 0x6041 statusword and 0x606C velocity actual on the same TPDO (its age is the supervised feedback age, watchdog.feedback_max_age_periods), 0x6064 position actual on any; other objects allowed and skipped by their length (unknown ones need /bits, e.g. 0x2010/16); sizes as the object dictionary's, at most 64 bits per PDO"},
  {"drives.right.sdo_timeout_s", ParamType::kDouble, "1.0", "s", 0.01, 10.0, "", "as drives.left.sdo_timeout_s, for the right drive"},
  {"drives.right.sdo_retries", ParamType::kInt, "2", "", 0, 10, "", "as drives.left.sdo_retries"},
  {"drives.right.device_type", ParamType::kInt, "0x00020192", "", 0, 4294967295.0, "", "as drives.left.device_type"},
  {"drives.right.vendor_id", ParamType::kInt, "0x00505842", "", 0, 4294967295.0, "", "as drives.left.vendor_id"},
  {"drives.right.product_code", ParamType::kInt, "0x00000402", "", 0, 4294967295.0, "", "as drives.left.product_code"},
  {"drives.right.pdo_mapping", ParamType::kString, "write", "", 0, 0, "write|verify", "as drives.left.pdo_mapping"},
  {"drives.right.rpdo_layout", ParamType::kString, "'1: 0x6040 0x60FF'", "", 0, 0, "", "as drives.left.rpdo_layout"},
  {"drives.right.tpdo_layout", ParamType::kString, "'1: 0x6041 0x606C; 2: 0x6064'", "", 0, 0, "", "as drives.left.tpdo_layout"},
  {"drives.gear_ratio", ParamType::kDouble, "10.0", "motor rev / wheel rev", 0.01, 1000.0, "", "gearbox reduction between motor and wheel"},
  {"drives.encoder_counts_per_rev", ParamType::kInt, "4096", "counts / motor rev", 1, 1e9, "", "position actual (0x6064) counts per motor turn"},
  {"drives.velocity_unit", ParamType::kString, "counts_per_s", "", 0, 0, "counts_per_s|rpm", "unit of target velocity 0x60FF and velocity actual 0x606C (motor side)"},
  {"drives.heartbeat_period_s", ParamType::kDouble, "0.05", "s", 0.005, 1.0, "", "drives' heartbeat producer period (0x1017)"},
  {"drives.heartbeat_timeout_s", ParamType::kDouble, "0.2", "s", 0.01, 5.0, "", "heartbeat consumer timeout, master on drives and drives on master (0x1016)"},
  {"drives.abort_connection_option", ParamType::kInt, "3", "", 1, 3, "", "0x6007 abort connection option code written to both drives: what a drive does by itself on CiA 402's abort-connection events - master heartbeat lost, NMT Stopped, NMT reset, bus-off; not NMT pre-operational, where the daemon's SDO quick stop stops it (1 fault, 2 disable voltage, 3 quick stop; 0 = no action is refused)"},
  {"limits.max_speed", ParamType::kDouble, "0.33", "m/s", 0.01, 1.0, "", "linear speed limit (approach commands may ask less)"},
  {"limits.max_wheel_speed", ParamType::kDouble, "0.5", "m/s", 0.01, 2.0, "", "per-wheel rim speed limit"},
  {"limits.accel", ParamType::kDouble, "0.5", "m/s^2", 0.05, 5.0, "", "speed-up limit; also each drive's profile acceleration 0x6083 (accel alone: a drive never speeds a wheel up faster than the daemon plans; slowing down is 0x6084's)"},
  {"limits.decel", ParamType::kDouble, "0.5", "m/s^2", 0.05, 5.0, "", "deceleration the approach profile plans with"},
  {"limits.max_decel", ParamType::kDouble, "0.8", "m/s^2", 0.05, 10.0, "", "hard deceleration bound; drives' profile deceleration 0x6084 (Halt bit ramp)"},
  {"limits.quick_stop_decel", ParamType::kDouble, "1.5", "m/s^2", 0.1, 10.0, "", "category 1 quick-stop ramp (0x6085)"},
  {"limits.max_angular_speed", ParamType::kDouble, "1.2", "rad/s", 0.05, 6.0, "", "yaw rate limit"},
  {"limits.angular_accel", ParamType::kDouble, "3.0", "rad/s^2", 0.1, 20.0, "", "yaw acceleration limit"},
  {"controller.heading_gain", ParamType::kDouble, "2.5", "1/s", 0.1, 20.0, "", "yaw rate per radian of bearing error"},
  {"controller.turn_in_place_enter_deg", ParamType::kDouble, "20", "deg", 1.0, 180.0, "", "bearing error above which the base turns in place"},
  {"controller.turn_in_place_exit_deg", ParamType::kDouble, "5", "deg", 0.1, 90.0, "", "bearing error below which translation resumes"},
  {"controller.stop_margin", ParamType::kDouble, "0.0", "m", 0.0, 0.5, "", "halt this far outside the comfort distance"},
  {"controller.lag_compensation_s", ParamType::kDouble, "0.03", "s", 0.0, 0.5, "", "drive velocity lag time constant the profile looks ahead by"},
  {"controller.lookahead_periods", ParamType::kDouble, "1.0", "periods", 0.0, 10.0, "", "command pipeline delay (RPDO acts at the next SYNC)"},
  {"controller.arrive_tolerance", ParamType::kDouble, "0.002", "m", 0.0001, 0.05, "", "remaining look-ahead error at which the halt is commanded"},
  {"controller.creep_speed", ParamType::kDouble, "0.02", "m/s", 0.001, 0.1, "", "minimum speed while short of the comfort distance"},
  {"controller.standstill_speed", ParamType::kDouble, "0.002", "m/s", 0.0001, 0.05, "", "all wheels below this = at rest (stop event)"},
  {"loop.rate_hz", ParamType::kDouble, "200", "Hz", 1.0, 1000.0, "", "control loop and SYNC rate"},
  {"loop.fifo_priority", ParamType::kInt, "80", "", 0, 99, "", "SCHED_FIFO priority of the RT thread (when permitted); 0 = no SCHED_FIFO (default scheduler: single-CPU guests such as the UML HIL harness, where an RT thread would starve the simulator and DDS)"},
  {"loop.lock_memory", ParamType::kBool, "true", "", 0, 0, "", "mlockall(MCL_CURRENT|MCL_FUTURE) before the loop"},
  {"can.interface", ParamType::kString, "vcan0", "", 0, 0, "", "SocketCAN interface of the drive bus; missing, down or bus-off refuses start (at run time: a latched stop naming it)"},
  {"can.bitrate", ParamType::kInt, "500000", "bit/s", 10000, 1000000, "", "bit rate the robot package's bring-up (proxbase-can-setup) sets on can.interface; the drives must use the same"},
  {"can.restart_ms", ParamType::kInt, "100", "ms", 0, 60000, "", "controller restart after bus-off set by the bring-up (0 = stays bus-off until restarted by hand); the daemon latches a stop on bus-off either way"},
  {"dds.domain", ParamType::kInt, "0", "", 0, 230, "", "DDS domain id (Cyclone DDS: 0..230)"},
  {"dds.security", ParamType::kString, "on", "", 0, 0, "on|off", "DDS Security (authentication, access control, encryption of a person's data); off lets any participant on the network command the base and is announced at start and in BaseState.dds_security. A mapping with the two keys below means on"},
  {"dds.security.pki", ParamType::kString, "/etc/proxbase/pki", "", 0, 0, "", "PKI folder made by `proxbase security init`; relative paths are relative to this YAML file's folder"},
  {"dds.security.identity", ParamType::kString, "daemon", "", 0, 0, "", "participant of that PKI this process authenticates as (`proxbase security add`); tools default to their own role"},
  {"model.path", ParamType::kString, "../models/default.pxbm", "", 0, 0, "", "the general proxemics model file (everyone without a model of their own); relative paths are relative to this YAML file's folder"},
  {"model.people_dir", ParamType::kString, "\"\"", "", 0, 0, "", "folder of the per-person models, <dir>/<person_id>/model.pxbm, loaded for the person PersonPose names (hot-swapped; ComfortRadius.model_owner says whose answered); empty = the general model for everyone; relative to this YAML file's folder"},
  {"model.comfort_threshold", ParamType::kDouble, "50", "score 0..100", 0.0, 100.0, "", "tau: comfort distance = nearest distance whose score is still >= tau"},
  {"model.search", ParamType::kString, "coarse_to_fine", "", 0, 0, "coarse_to_fine|exhaustive", "comfort-distance search along a ray: every model.coarse_stride-th candidate, then the crossing refined (the exhaustive answer on 99.9 % of SocNav1 scenes, ~1/5 of the evaluations), or every 1 cm candidate"},
  {"model.coarse_stride", ParamType::kInt, "8", "candidates (cm)", 1, 64, "", "spacing of the coarse samples of model.search = coarse_to_fine"},
  {"model.precision", ParamType::kString, "fp32", "", 0, 0, "fp32|int8", "inference engine precision; int8 (AVX512-VNNI kernels, fp32 where the CPU lacks them) is ~1.6x faster per ray and moves the comfort distance on ~38 % of scenes (mean 0.7 cm)"},
  {"watchdog.pose_max_age_s", ParamType::kDouble, "0.5", "s", 0.01, 10.0, "", "person pose older than this (own receive time) halts the base"},
  {"watchdog.max_consecutive_overruns", ParamType::kInt, "5", "cycles", 0, 1000, "", "more overruns in a row than this quick-stops the base"},
  {"watchdog.dead_man", ParamType::kBool, "true", "", 0, 0, "", "treat lost liveliness of the stop publisher as a stop (off: announced at start and in BaseState)"},
  {"watchdog.stop_release_debounce_s", ParamType::kDouble, "0.1", "s", 0.02, 5.0, "", "after the last Stop sample, this long must pass before a Reset is honoured (an earlier Reset is refused, with the reason in BaseState)"},
  {"watchdog.feedback_max_age_periods", ParamType::kDouble, "10", "SYNC periods", 1.5, 200.0, "", "a drive whose latest feedback TPDO (the one with statusword + velocity actual: TPDO1 by default, drives.<side>.tpdo_layout) is older than this many loop periods is a category 1 fault"},
  {"watchdog.feedback_mismatch_mps", ParamType::kDouble, "0.05", "m/s", 0.01, 1.0, "", "a wheel whose velocity differs from what its command and the drive's ramps explain by more than this ..."},
  {"watchdog.feedback_mismatch_s", ParamType::kDouble, "0.2", "s", 0.02, 5.0, "", "... for longer than this is a category 1 fault (feedback contradicts the command)"},
  {"watchdog.max_person_speed_mps", ParamType::kDouble, "3.0", "m/s", 0.5, 20.0, "", "a tracked person whose pose moves faster than this once an approach is under way (watchdog.pose_jump_grace_s after it began) jumped (tracker fault): category 2 halt; a non-finite pose always is one"},
  {"watchdog.pose_jump_grace_s", ParamType::kDouble, "1.0", "s", 0.1, 30.0, "", "the tracker may still be settling on the person this long after an approach began (a scenario places the person as it sends the command): no jump check meanwhile"},
  {"safety.person_radius", ParamType::kDouble, "0.15", "m", 0.05, 1.0, "", "radius of the person's body around their tracked centre"},
  {"safety.robot_radius", ParamType::kDouble, "0.17", "m", 0.05, 1.0, "", "radius of the base around its odometry origin"},
  {"safety.margin", ParamType::kDouble, "0.03", "m", 0.0, 1.0, "", "clearance kept between the two; floor = person_radius + robot_radius + margin, which no model, command or stop_margin can lower"},
  {"safety.model_min_comfort_m", ParamType::kDouble, "0.4", "m", 0.1, 5.0, "", "a model (at load or hot swap) whose comfort distance on the fixed probe set falls below this is refused"},
  {"safety.model_max_comfort_m", ParamType::kDouble, "3.0", "m", 0.5, 10.0, "", "... or rises above this"},
};
// clang-format on

struct Value {
  double number = 0.0;
  bool flag = false;
  std::string text;
};

using Values = std::map<std::string, Value, std::less<>>;

const ParamSpec* find_spec(std::string_view key) {
  for (const auto& spec : kTable) {
    if (spec.key == key) return &spec;
  }
  return nullptr;
}

bool is_prefix_of_a_key(std::string_view prefix) {
  for (const auto& spec : kTable) {
    if (spec.key.size() > prefix.size() && spec.key.substr(0, prefix.size()) == prefix &&
        spec.key[prefix.size()] == '.') {
      return true;
    }
  }
  return false;
}

std::string key_error(std::string_view key, const std::string& what) {
  return "key '" + std::string(key) + "': " + what;
}

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

std::string range_text(const ParamSpec& spec) {
  std::ostringstream s;
  s << "[" << spec.min << ", ";
  if (spec.max == 4294967295.0) {
    s << "0xffffffff";
  } else {
    s << spec.max;
  }
  s << "]" << (spec.unit.empty() ? "" : " ") << spec.unit;
  return s.str();
}

// Converts one scalar per its spec; returns an error message or "".
std::string convert(const ParamSpec& spec, const YAML::Node& node, Value& out) {
  if (!node.IsScalar()) {
    const bool layout = spec.key.ends_with("_layout");
    return key_error(spec.key, std::string("expected ") + to_string(spec.type) + ", got " +
                                   describe(node) +
                                   (layout && node.IsMap() ? " (quote the layout, e.g. '1: 0x6041 0x606C; 2: 0x6064')" : ""));
  }
  const std::string& text = node.Scalar();
  switch (spec.type) {
    case ParamType::kBool: {
      bool b = false;
      if (!YAML::convert<bool>::decode(node, b)) {
        return key_error(spec.key, "expected true or false, got '" + text + "'");
      }
      out.flag = b;
      return "";
    }
    case ParamType::kString: {
      if (!spec.choices.empty()) {
        const std::string bar = "|" + std::string(spec.choices) + "|";
        if (bar.find("|" + text + "|") == std::string::npos) {
          return key_error(spec.key, "'" + text + "' is not one of " + std::string(spec.choices));
        }
      }
      // An empty string is a typo everywhere but where "" is the documented "off".
      if (text.empty() && spec.key != "model.people_dir") return key_error(spec.key, "must not be empty");
      out.text = text;
      return "";
    }
    case ParamType::kDouble:
    case ParamType::kInt: {
      double d = 0.0;
      // Integers may be written in hex (0x...), as EDS files and data sheets give identities.
      const bool hex = spec.type == ParamType::kInt && text.size() > 2 && text[0] == '0' &&
                       (text[1] == 'x' || text[1] == 'X') &&
                       text.find_first_not_of("0123456789abcdefABCDEF", 2) == std::string::npos &&
                       text.size() <= 18;
      if (hex) {
        d = static_cast<double>(std::stoull(text.substr(2), nullptr, 16));
      } else if (!YAML::convert<double>::decode(node, d) || !std::isfinite(d)) {
        return key_error(spec.key, std::string("expected ") + to_string(spec.type) + " (" +
                                       std::string(spec.unit) + "), got '" + text + "'");
      }
      if (spec.type == ParamType::kInt && d != std::floor(d)) {
        return key_error(spec.key, "expected an integer, got '" + text + "'");
      }
      if (d < spec.min || d > spec.max) {
        return key_error(spec.key, text + " is out of range " + range_text(spec));
      }
      out.number = d;
      return "";
    }
  }
  return key_error(spec.key, "unsupported type");
}

void walk(const YAML::Node& map, const std::string& prefix, Values& values,
          std::vector<std::string>& errors) {
  std::vector<std::string> seen;  // yaml-cpp keeps every pair of a key given twice
  for (const auto& item : map) {
    const std::string name = item.first.IsScalar() ? item.first.Scalar() : std::string("<non-scalar>");
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) {
      errors.push_back(key_error(key, "given twice (line " + std::to_string(item.first.Mark().line + 1) +
                                          "); each key may appear once"));
      continue;
    }
    seen.push_back(name);
    const ParamSpec* spec = find_spec(key);
    // A key that is also a section (dds.security) takes a scalar or a mapping of its sub-keys.
    if (spec != nullptr && item.second.IsMap() && is_prefix_of_a_key(key)) spec = nullptr;
    if (spec != nullptr) {
      Value v;
      const std::string err = convert(*spec, item.second, v);
      if (err.empty()) {
        values[key] = v;
      } else {
        errors.push_back(err);
      }
    } else if (is_prefix_of_a_key(key)) {
      if (item.second.IsMap()) {
        walk(item.second, key, values, errors);
      } else if (!item.second.IsNull()) {
        errors.push_back(key_error(key, "expected a mapping, got " + describe(item.second)));
      }
    } else {
      errors.push_back(key_error(key, "unknown key"));
    }
  }
}

Values defaults() {
  Values values;
  for (const auto& spec : kTable) {
    Value v;
    const std::string err = convert(spec, YAML::Load(std::string(spec.default_value)), v);
    if (!err.empty()) throw std::logic_error("parameter table default invalid: " + err);
    values[std::string(spec.key)] = v;
  }
  return values;
}

double num(const Values& v, std::string_view key) { return v.find(key)->second.number; }
int integer(const Values& v, std::string_view key) {
  return static_cast<int>(v.find(key)->second.number);
}
std::uint32_t u32(const Values& v, std::string_view key) {
  return static_cast<std::uint32_t>(v.find(key)->second.number);
}
bool flag(const Values& v, std::string_view key) { return v.find(key)->second.flag; }
const std::string& text(const Values& v, std::string_view key) {
  return v.find(key)->second.text;
}

RobotConfig build(const Values& v) {
  RobotConfig c;
  c.wheel_radius = num(v, "geometry.wheel_radius");
  c.track_width = num(v, "geometry.track_width");
  for (const char* side : {"left", "right"}) {
    WheelDriveConfig& w = std::string_view(side) == "left" ? c.left : c.right;
    const std::string k = std::string("drives.") + side + ".";
    w.node_id = integer(v, k + "node_id");
    w.inverted = flag(v, k + "inverted");
    w.sdo_timeout_s = num(v, k + "sdo_timeout_s");
    w.sdo_retries = integer(v, k + "sdo_retries");
    w.device_type = u32(v, k + "device_type");
    w.vendor_id = u32(v, k + "vendor_id");
    w.product_code = u32(v, k + "product_code");
    w.pdo_mapping = text(v, k + "pdo_mapping");
    w.rpdo_layout = text(v, k + "rpdo_layout");
    w.tpdo_layout = text(v, k + "tpdo_layout");
  }
  c.gear_ratio = num(v, "drives.gear_ratio");
  c.encoder_counts_per_rev = integer(v, "drives.encoder_counts_per_rev");
  c.velocity_unit = text(v, "drives.velocity_unit");
  c.heartbeat_period_s = num(v, "drives.heartbeat_period_s");
  c.heartbeat_timeout_s = num(v, "drives.heartbeat_timeout_s");
  c.max_speed = num(v, "limits.max_speed");
  c.max_wheel_speed = num(v, "limits.max_wheel_speed");
  c.accel = num(v, "limits.accel");
  c.decel = num(v, "limits.decel");
  c.max_decel = num(v, "limits.max_decel");
  c.quick_stop_decel = num(v, "limits.quick_stop_decel");
  c.max_angular_speed = num(v, "limits.max_angular_speed");
  c.angular_accel = num(v, "limits.angular_accel");
  constexpr double kDeg = deg_to_rad(1.0);
  auto& k = c.controller;
  k.heading_gain = num(v, "controller.heading_gain");
  k.turn_in_place_enter_rad = num(v, "controller.turn_in_place_enter_deg") * kDeg;
  k.turn_in_place_exit_rad = num(v, "controller.turn_in_place_exit_deg") * kDeg;
  k.stop_margin = num(v, "controller.stop_margin");
  k.lag_compensation_s = num(v, "controller.lag_compensation_s");
  k.lookahead_periods = num(v, "controller.lookahead_periods");
  k.arrive_tolerance = num(v, "controller.arrive_tolerance");
  k.creep_speed = num(v, "controller.creep_speed");
  k.standstill_speed = num(v, "controller.standstill_speed");
  c.loop_rate_hz = num(v, "loop.rate_hz");
  c.fifo_priority = integer(v, "loop.fifo_priority");
  c.lock_memory = flag(v, "loop.lock_memory");
  c.can_interface = text(v, "can.interface");
  c.can_bitrate = integer(v, "can.bitrate");
  c.can_restart_ms = integer(v, "can.restart_ms");
  c.dds_domain = integer(v, "dds.domain");
  c.dds_security = text(v, "dds.security") == "on";
  c.dds_security_pki = text(v, "dds.security.pki");
  c.dds_security_identity = text(v, "dds.security.identity");
  c.model_path = text(v, "model.path");
  c.model_people_dir = text(v, "model.people_dir");
  c.comfort_threshold = num(v, "model.comfort_threshold");
  c.comfort_search = text(v, "model.search");
  c.coarse_stride = integer(v, "model.coarse_stride");
  c.engine_precision = text(v, "model.precision");
  c.watchdog.pose_max_age_s = num(v, "watchdog.pose_max_age_s");
  c.watchdog.max_consecutive_overruns = integer(v, "watchdog.max_consecutive_overruns");
  c.watchdog.dead_man = flag(v, "watchdog.dead_man");
  c.stop_release_debounce_s = num(v, "watchdog.stop_release_debounce_s");
  c.watchdog.feedback_max_age_periods = num(v, "watchdog.feedback_max_age_periods");
  c.watchdog.feedback_mismatch_mps = num(v, "watchdog.feedback_mismatch_mps");
  c.watchdog.feedback_mismatch_s = num(v, "watchdog.feedback_mismatch_s");
  c.watchdog.max_person_speed_mps = num(v, "watchdog.max_person_speed_mps");
  c.watchdog.pose_jump_grace_s = num(v, "watchdog.pose_jump_grace_s");
  c.abort_connection_option = integer(v, "drives.abort_connection_option");
  c.safety.person_radius = num(v, "safety.person_radius");
  c.safety.robot_radius = num(v, "safety.robot_radius");
  c.safety.margin = num(v, "safety.margin");
  c.safety.model_min_comfort_m = num(v, "safety.model_min_comfort_m");
  c.safety.model_max_comfort_m = num(v, "safety.model_max_comfort_m");
  return c;
}

// Rules that tie two keys together; each error names the key to change.
void cross_check(const RobotConfig& c, std::vector<std::string>& errors) {
  auto require = [&errors](bool ok, std::string_view key, const std::string& why) {
    if (!ok) errors.push_back(key_error(key, why));
  };
  require(c.left.node_id != c.right.node_id, "drives.right.node_id",
          "must differ from drives.left.node_id");
  require(c.decel <= c.max_decel, "limits.decel", "must not exceed limits.max_decel");
  // A Stop must brake at least as hard as a planned halt: a weaker quick stop ends inside the
  // distance the approach planned to keep.
  require(c.quick_stop_decel >= c.max_decel, "limits.quick_stop_decel",
          "must be at least limits.max_decel (a quick stop weaker than the normal deceleration "
          "stops the base closer to the person than a planned halt)");
  require(c.accel <= c.quick_stop_decel, "limits.accel",
          "must not exceed limits.quick_stop_decel");
  require(c.heartbeat_timeout_s >= 3.0 / c.loop_rate_hz, "drives.heartbeat_timeout_s",
          "must cover at least three loop periods (1 / loop.rate_hz): the master heartbeat the "
          "drives consume goes out from the loop");
  require(c.watchdog.feedback_max_age_periods / c.loop_rate_hz <= c.heartbeat_timeout_s,
          "watchdog.feedback_max_age_periods",
          "must not exceed drives.heartbeat_timeout_s in time (feedback age is the faster check)");
  require(c.safety.model_min_comfort_m >= c.safety.floor(), "safety.model_min_comfort_m",
          "must be at least the distance floor (safety.person_radius + robot_radius + margin)");
  require(c.safety.model_min_comfort_m < c.safety.model_max_comfort_m, "safety.model_max_comfort_m",
          "must exceed safety.model_min_comfort_m");
  require(c.max_speed <= c.max_wheel_speed, "limits.max_speed",
          "must not exceed limits.max_wheel_speed");
  require(c.controller.turn_in_place_exit_rad < c.controller.turn_in_place_enter_rad,
          "controller.turn_in_place_exit_deg", "must be below controller.turn_in_place_enter_deg");
  require(c.controller.creep_speed < c.max_speed, "controller.creep_speed",
          "must be below limits.max_speed");
  require(c.heartbeat_timeout_s >= 2.0 * c.heartbeat_period_s, "drives.heartbeat_timeout_s",
          "must be at least twice drives.heartbeat_period_s");
  require(c.watchdog.pose_max_age_s >= 2.0 / c.loop_rate_hz, "watchdog.pose_max_age_s",
          "must cover at least two loop periods (1 / loop.rate_hz)");
}

// drives.<side>.rpdo_layout / tpdo_layout: text -> PdoLayout, each error naming its key.
void parse_layouts(RobotConfig& c, std::vector<std::string>& errors) {
  namespace fw = firmware_if;
  for (const char* side : {"left", "right"}) {
    WheelDriveConfig& w = std::string_view(side) == "left" ? c.left : c.right;
    const std::string k = std::string("drives.") + side + ".";
    for (const auto d : {fw::PdoDirection::kRpdo, fw::PdoDirection::kTpdo}) {
      const bool r = d == fw::PdoDirection::kRpdo;
      const std::string key = k + (r ? "rpdo_layout" : "tpdo_layout");
      fw::PdoSet& set = r ? w.pdo_layout.rpdo : w.pdo_layout.tpdo;
      std::string err = fw::parse_pdo_set(r ? w.rpdo_layout : w.tpdo_layout, set);
      if (err.empty()) err = fw::validate_pdo_set(set, d);
      if (!err.empty()) errors.push_back(key_error(key, "'" + (r ? w.rpdo_layout : w.tpdo_layout) + "': " + err));
    }
  }
}

RobotConfig parse_node(const YAML::Node& root) {
  std::vector<std::string> errors;
  Values values = defaults();
  if (root.IsMap()) {
    walk(root, "", values, errors);
  } else if (!root.IsNull()) {
    errors.push_back("key '<root>': expected a mapping of sections, got " + describe(root));
  }
  if (!errors.empty()) throw ConfigError(std::move(errors));
  RobotConfig config = build(values);
  parse_layouts(config, errors);
  cross_check(config, errors);
  if (!errors.empty()) throw ConfigError(std::move(errors));
  return config;
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(key);
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

// Sets root[a][b]... = value, creating maps on the way. Throws ConfigError on a bad override.
void apply_override(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(
        {"key '" + assignment + "': --set expects key=value (e.g. loop.rate_hz=100)"});
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const auto parts = split_key(key);
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node parent = chain.back();
    if (parent[parts[i]] && !parent[parts[i]].IsMap()) {
      throw ConfigError({"key '" + key + "': '" + parts[i] + "' is not a section"});
    }
    chain.push_back(parent[parts[i]]);
  }
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError({"key '" + key + "': value '" + text + "' is not YAML: " + e.msg});
  }
  chain.back()[parts.back()] = value;
}

std::string join(const std::vector<std::string>& errors) {
  std::string s = "invalid configuration:";
  for (const auto& e : errors) s += "\n  " + e;
  return s;
}

}  // namespace

const char* to_string(ParamType type) noexcept {
  switch (type) {
    case ParamType::kDouble: return "a number";
    case ParamType::kInt: return "an integer";
    case ParamType::kBool: return "a boolean";
    case ParamType::kString: return "a string";
  }
  return "?";
}

std::span<const ParamSpec> parameter_table() noexcept { return kTable; }

ConfigError::ConfigError(std::vector<std::string> errors)
    : std::runtime_error(join(errors)), errors_(std::move(errors)) {}

std::string parameter_table_markdown() {
  std::ostringstream s;
  s << "| key | type | default | unit | range / choices | description |\n"
    << "| --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : kTable) {
    const char* type = p.type == ParamType::kDouble ? "double"
                       : p.type == ParamType::kInt  ? "int"
                       : p.type == ParamType::kBool ? "bool"
                                                    : "string";
    std::string range;
    if (p.type == ParamType::kDouble || p.type == ParamType::kInt) {
      std::ostringstream r;
      if (p.max == 4294967295.0) {
        r << p.min << " .. 0xffffffff";
      } else {
        r << p.min << " .. " << p.max;
      }
      range = r.str();
    } else if (!p.choices.empty()) {
      range = std::string(p.choices);
      for (auto& ch : range) {
        if (ch == '|') ch = ',';
      }
    }
    std::string description(p.description);  // a '|' would end the Markdown cell
    for (std::size_t at = description.find('|'); at != std::string::npos;
         at = description.find('|', at + 2)) {
      description.replace(at, 1, "\\|");
    }
    s << "| `" << p.key << "` | " << type << " | `" << p.default_value << "` | " << p.unit
      << " | " << range << " | " << description << " |\n";
  }
  return s.str();
}

ApproachControllerParams RobotConfig::controller_params() const {
  ApproachControllerParams p = controller;
  p.track_width = track_width;
  p.max_speed = max_speed;
  p.max_wheel_speed = max_wheel_speed;
  p.accel = accel;
  p.decel = decel;
  p.max_decel = max_decel;
  p.max_angular_speed = max_angular_speed;
  p.angular_accel = angular_accel;
  p.quick_stop_decel = quick_stop_decel;
  p.min_person_distance = safety.floor();
  return p;
}

RtLoopParams RobotConfig::loop_params() const {
  RtLoopParams p;
  p.rate_hz = loop_rate_hz;
  p.fifo_priority = fifo_priority;
  p.lock_memory = lock_memory;
  return p;
}

double RobotConfig::metres_per_second_per_velocity_unit() const {
  const double rim_per_motor_rev = 2.0 * std::numbers::pi * wheel_radius / gear_ratio;  // m
  if (velocity_unit == "rpm") return rim_per_motor_rev / 60.0;
  return rim_per_motor_rev / encoder_counts_per_rev;  // counts_per_s
}

double RobotConfig::metres_per_count() const {
  return 2.0 * std::numbers::pi * wheel_radius / gear_ratio / encoder_counts_per_rev;
}

RobotConfig parse_robot_config(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError({"key '<file>': YAML syntax error at line " +
                       std::to_string(e.mark.line + 1) + ", column " +
                       std::to_string(e.mark.column + 1) + ": " + e.msg});
  }
  return parse_node(root);
}

RobotConfig load_robot_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError({"key '<file>': cannot read config file '" + path + "'"});
  std::ostringstream text;
  text << in.rdbuf();
  RobotConfig config = parse_robot_config(text.str());
  resolve_relative_paths(config, path);
  return config;
}

void resolve_relative_paths(RobotConfig& config, const std::string& config_path,
                            std::span<const std::string_view> keep) {
  const std::filesystem::path base = std::filesystem::path(config_path).parent_path();
  const auto resolve = [&](std::string_view key, std::string& value) {
    if (std::find(keep.begin(), keep.end(), key) != keep.end()) return;
    const std::filesystem::path p(value);
    if (!value.empty() && p.is_relative()) value = (base / p).lexically_normal().string();
  };
  resolve("model.path", config.model_path);
  resolve("model.people_dir", config.model_people_dir);
  resolve("dds.security.pki", config.dds_security_pki);
}

RobotConfig load_robot_config(const std::string& path, const std::vector<std::string>& overrides) {
  if (overrides.empty()) return load_robot_config(path);
  std::ifstream in(path);
  if (!in) throw ConfigError({"key '<file>': cannot read config file '" + path + "'"});
  std::ostringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    throw ConfigError({"key '<file>': YAML syntax error at line " +
                                std::to_string(e.mark.line + 1) + ": " + e.msg});
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  // A path given with --set is relative to the working directory, not to the file.
  std::vector<std::string_view> keep;
  for (const auto& o : overrides) {
    apply_override(root, o);
    for (std::string_view key : {"model.path", "model.people_dir", "dds.security.pki"}) {
      if (o.rfind(std::string(key) + "=", 0) == 0) keep.push_back(key);
    }
  }
  YAML::Emitter out;
  out << root;
  RobotConfig config = parse_robot_config(out.c_str());
  resolve_relative_paths(config, path, keep);
  return config;
}

std::string config_value_text(const std::string& path, std::string_view key) {
  (void)load_robot_config(path);  // the whole file valid first: a helper never acts on a bad one
  const auto spec = std::find_if(std::begin(kTable), std::end(kTable),
                                 [&](const ParamSpec& s) { return s.key == key; });
  if (spec == std::end(kTable)) throw ConfigError({key_error(key, "unknown key")});
  YAML::Node node = YAML::LoadFile(path);
  for (const auto& part : split_key(std::string(key))) {
    if (!node || !node.IsMap()) {
      node = YAML::Node();
      break;
    }
    node = node[part];
  }
  // "dds.security: on" is a scalar where dds.security.pki would be a child: fall back alike.
  if (node && node.IsScalar()) return node.Scalar();
  return std::string(spec->default_value);
}

}  // namespace proxbase::control

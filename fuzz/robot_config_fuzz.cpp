// libFuzzer harness: control::parse_robot_config() (config.hpp) on arbitrary YAML text.
// Oracles: the only exception is ConfigError, with at least one message naming a key; an
// accepted configuration has every number finite and yields the RT parameter structs.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"
#include "proxbase/control/config.hpp"

namespace pc = proxbase::control;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pc::RobotConfig config;
  try {
    config = pc::parse_robot_config(text);
  } catch (const pc::ConfigError& e) {
    FUZZ_CHECK(!e.errors().empty(), "ConfigError without a message");
    for (const std::string& m : e.errors()) {
      FUZZ_CHECK(m.rfind("key '", 0) == 0, m.c_str());
    }
    return 0;
  }
  // Anything else escaping (YAML::Exception, std::out_of_range, ...) ends the run as a crash.
  for (const double v : {config.wheel_radius, config.track_width, config.max_speed, config.accel,
                         config.decel, config.loop_rate_hz, config.comfort_threshold}) {
    FUZZ_CHECK(std::isfinite(v), "an accepted configuration has a non-finite number");
  }
  (void)config.controller_params();
  (void)config.loop_params();
  FUZZ_CHECK(std::isfinite(config.metres_per_second_per_velocity_unit()) &&
                 std::isfinite(config.metres_per_count()),
             "unit conversion not finite");
  return 0;
}

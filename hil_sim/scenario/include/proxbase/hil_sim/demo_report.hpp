// The HIL demo's report: the approach table (text and JSON) and an SVG plot of the trajectories
// over the comfort-radius profile, all in the person's frame (x = the person's facing direction,
// y = the person's left; bearings CCW from the facing direction, as in comms' IDL).
#pragma once

#include <array>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace proxbase::hil_sim {

struct PersonFramePoint {
  double x = 0.0;  // m, along the person's facing direction
  double y = 0.0;  // m, to the person's left
};

struct ApproachResult {
  std::string kind;                    // "comfort_halt" or "user_stop"
  double bearing_deg = 0.0;            // commanded approach bearing
  double predicted_comfort_m = 0.0;    // the daemon's prediction along this bearing
  double user_preferred_m = 0.0;       // the virtual user's distance (user_stop only), else 0
  double halt_distance_m = 0.0;        // true person-robot distance at rest (simulator pose)
  double odometry_halt_distance_m = 0.0;  // the daemon's own figure (StopEvent.stop_distance)
  double error_m = 0.0;                // halt - target (target = prediction or user preference)
  double stop_latency_ms = -1.0;       // Stop written -> base quick-stopping (user_stop), else -1
  std::string stop_reason;             // StopEvent reason as text
  bool ok = false;                     // the approach ended with the expected reason
  std::vector<PersonFramePoint> trajectory;
};

struct DemoReport {
  std::array<float, 36> profile_m{};   // comfort radius every 10° (ComfortRadius.profile)
  double tau = 50.0;
  std::vector<ApproachResult> approaches;
};

void print_table(const DemoReport& report, std::ostream& out);
nlohmann::json to_json(const DemoReport& report);
std::string render_svg(const DemoReport& report);

}  // namespace proxbase::hil_sim

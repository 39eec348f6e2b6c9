// The HIL demo (the README's main job): the simulated drives (proxbase_hil_sim on vcan), the
// robot daemon (`proxbase run`) and a simulated person + virtual user on DDS, all real
// processes talking over a real CAN bus and real Cyclone DDS. The base approaches the person
// from the study's 9 bearings (-90°..90°, 2 m start), once halting by itself at the predicted
// comfort distance and once stopped by the virtual user; the report has the table and a plot.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "proxbase/hil_sim/demo_report.hpp"

namespace proxbase::hil_sim {

struct DemoOptions {
  std::string iface = "vcan0";
  std::string config_path;                  // robot.yaml (default: config/robot.yaml of the tree)
  std::vector<std::string> daemon_overrides;  // extra `--set key=value` for the daemon
  double loop_rate_hz = 100.0;              // Hz; UML cannot keep 1 kHz (docs/design.md §9)
  std::vector<double> bearings_deg = {-90, -67.5, -45, -22.5, 0, 22.5, 45, 67.5, 90};
  double start_distance_m = 2.0;
  double speed_mps = 0.33;
  double user_front_m = 1.45;               // virtual user's preferred distance straight ahead
  double user_side_m = 1.2;                 // ... at +-90°
  double reaction_delay_s = 0.3;            // s between the crossing and the Stop press
  double room_half_size_m = 3.0;            // square room around the person
  bool user_stops = true;                   // also run the virtual-user approaches
  std::uint32_t domain = 0;                 // DDS domain (0 = pick one from the pid)
  std::string out_dir = "demo_out";         // bus.log, trajectories.svg, demo.json
  bool verbose = false;                     // echo the children's output
};

// Runs the demo; prints progress and the table to stdout. Returns the process exit code:
// 0 when every comfort halt is within 2 cm and every approach ended the expected way.
int run_demo(const DemoOptions& options, DemoReport& report);

}  // namespace proxbase::hil_sim

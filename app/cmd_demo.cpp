// `proxbase-sim demo`: the HIL demo (README's main job). Logic: hil_sim/scenario/hil_demo.hpp.
#include <cstdio>
#include <filesystem>

#include <proxbase/hil_sim/hil_demo.hpp>

#include "command_registry.hpp"

namespace {

void add_demo(CLI::App& root) {
  auto options = std::make_shared<proxbase::hil_sim::DemoOptions>();
  options->config_path = std::string(PROXBASE_SOURCE_DIR) + "/config/robot.yaml";
  auto* cmd = root.add_subcommand(
      "demo",
      "HIL demo: simulated CiA 402 drives on vcan + the daemon + a simulated person on DDS; "
      "approaches from 9 bearings, halting at the predicted comfort distance and by the virtual "
      "user's stop; prints a table, writes an SVG plot and a JSON table");
  cmd->add_option("--iface", options->iface, "CAN interface")->capture_default_str();
  cmd->add_option("--config", options->config_path, "robot configuration (YAML)")->capture_default_str();
  cmd->add_option("--set", options->daemon_overrides, "extra daemon parameter, key=value");
  cmd->add_option("--rate-hz", options->loop_rate_hz, "daemon loop rate, Hz")->capture_default_str();
  cmd->add_option("--bearings", options->bearings_deg, "approach bearings, degrees")->delimiter(',');
  cmd->add_option("--start", options->start_distance_m, "start distance, m")->capture_default_str();
  cmd->add_option("--speed", options->speed_mps, "approach speed limit, m/s")->capture_default_str();
  cmd->add_option("--user-front", options->user_front_m, "virtual user's preferred distance in front, m")->capture_default_str();
  cmd->add_option("--user-side", options->user_side_m, "virtual user's preferred distance at +-90 deg, m")->capture_default_str();
  cmd->add_option("--reaction-delay", options->reaction_delay_s, "virtual user's reaction delay, s")->capture_default_str();
  cmd->add_flag("!--no-user-stops", options->user_stops, "skip the virtual-user approaches");
  cmd->add_option("--out", options->out_dir, "output folder (bus.log, trajectories.svg, demo.json)")->capture_default_str();
  auto* json_path = new std::string;  // lives as long as the process
  cmd->add_option("--json", *json_path, "also write the table as JSON to this file");
  cmd->add_flag("-v,--verbose", options->verbose, "echo the simulator's and daemon's output");
  cmd->callback([options, json_path] {
    proxbase::hil_sim::DemoReport report;
    proxbase::app::exit_code() = proxbase::hil_sim::run_demo(*options, report);
    if (!json_path->empty()) {
      std::FILE* f = std::fopen(json_path->c_str(), "w");
      if (f == nullptr) {
        std::fprintf(stderr, "proxbase demo: cannot write %s\n", json_path->c_str());
        proxbase::app::exit_code() = 1;
        return;
      }
      const std::string text = proxbase::hil_sim::to_json(report)["approaches"].dump(2);
      std::fputs(text.c_str(), f);
      std::fputs("\n", f);
      std::fclose(f);
    }
  });
}

const proxbase::app::CommandRegistrar registrar{add_demo};

}  // namespace

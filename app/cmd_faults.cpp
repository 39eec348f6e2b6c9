// `proxbase-sim faults`: the fault campaign on the HIL rig. Logic: hil_sim/scenario/fault_campaign.hpp.
#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include <proxbase/hil_sim/fault_campaign.hpp>

#include "command_registry.hpp"

namespace {

void add_faults(CLI::App& root) {
  auto o = std::make_shared<proxbase::hil_sim::FaultCampaignOptions>();
  o->config_path = std::string(PROXBASE_SOURCE_DIR) + "/config/robot.yaml";
  o->default_model_path = std::string(PROXBASE_SOURCE_DIR) + "/models/default.pxbm";
  auto markdown = std::make_shared<std::string>();
  auto json = std::make_shared<std::string>();
  auto* cmd = root.add_subcommand(
      "faults",
      "fault campaign on the HIL rig: each fault injected from a fresh rig during an approach; "
      "prints one table (fault, reaction, reason, closest distance, data kept)");
  cmd->add_option("--iface", o->iface, "CAN interface")->capture_default_str();
  cmd->add_option("--config", o->config_path, "robot configuration (YAML)")->capture_default_str();
  cmd->add_option("--model", o->default_model_path, "model the daemon starts with")->capture_default_str();
  cmd->add_option("--rate-hz", o->loop_rate_hz, "daemon loop rate, Hz")->capture_default_str();
  cmd->add_option("--only", o->only, "run only these faults")->delimiter(',');
  cmd->add_option("--out", o->out_dir, "output folder (per-row bus logs)")->capture_default_str();
  cmd->add_option("--markdown", *markdown, "also write the table as Markdown to this file");
  cmd->add_option("--json", *json, "also write the rows as JSON to this file");
  cmd->add_flag("--list", [](std::int64_t) {
    for (const auto& n : proxbase::hil_sim::fault_names()) std::printf("%s\n", n.c_str());
    std::exit(0);
  }, "print the fault names and exit");
  cmd->add_flag("-v,--verbose", o->verbose, "echo the simulator's and daemon's output");
  cmd->callback([o, markdown, json] {
    std::vector<proxbase::hil_sim::FaultRow> rows;
    proxbase::app::exit_code() = proxbase::hil_sim::run_fault_campaign(*o, rows);
    const std::string table = proxbase::hil_sim::fault_table_markdown(rows);
    std::printf("\n%s", table.c_str());
    if (!markdown->empty()) std::ofstream(*markdown) << table;
    if (!json->empty()) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& r : rows) {
        j.push_back({{"fault", r.fault}, {"description", r.description}, {"reaction", r.reaction},
                     {"reason", r.reason}, {"expected", r.expected}, {"closest_m", r.closest_m},
                     {"floor_m", r.floor_m}, {"at_rest", r.at_rest}, {"data_kept", r.data_kept},
                     {"ok", r.ok}, {"note", r.note}});
      }
      std::ofstream(*json) << j.dump(2) << "\n";
    }
  });
}

const proxbase::app::CommandRegistrar registrar{add_faults};

}  // namespace

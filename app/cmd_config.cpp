// proxbase config check FILE | get FILE KEY: the robot configuration without CAN or DDS.
//   check: every error of the file with its key, then what the daemon would refuse before it
//          opens the bus: the general model (file, plausibility gate), the per-person models'
//          folder, the DDS Security credentials. Exit 0 (valid) or 2. proxbased.service runs
//          it as ExecStartPre=, so a bad configuration is reported before anything starts.
//   get:   one key's value (the file's, else the table default) of a valid file, for shell
//          helpers (proxbase-can-setup reads can.interface, can.bitrate, can.restart_ms).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "proxbase/comms/security.hpp"
#include "proxbase/control/config.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

// What configure() would refuse, found without opening CAN or DDS; each names its key.
std::vector<std::string> offline_problems(const control::RobotConfig& c) {
  std::vector<std::string> problems;
  try {
    const auto model = proxemics::load_model_file(c.model_path);
    const std::string why = daemon::model_gate(c)(model);
    if (!why.empty()) problems.push_back("key 'model.path': " + c.model_path + " refused as implausible: " + why);
  } catch (const std::exception& e) {
    problems.push_back("key 'model.path': " + std::string(e.what()));
  }
  std::error_code ec;
  if (!c.model_people_dir.empty() && !std::filesystem::is_directory(c.model_people_dir, ec)) {
    problems.push_back("key 'model.people_dir': " + c.model_people_dir + " is not a folder");
  }
  const comms::SecuritySettings security = daemon::dds_security(c);
  if (security.enabled) {
    if (std::string why = comms::check_security(security); !why.empty()) {
      problems.push_back("key 'dds.security.pki': " + why);
    }
  }
  return problems;
}

const CommandRegistrar registrar([](CLI::App& root) {
  struct Flags {
    std::string file;
    std::string key;
    std::vector<std::string> overrides;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = root.add_subcommand("config", "check the robot configuration (no CAN, no DDS) or read a key");
  cmd->require_subcommand(1);
  auto* check = cmd->add_subcommand("check", "validate FILE: every error with its key; exit 0 or 2");
  check->add_option("file", f->file, "robot configuration (robot.yaml)")->required();
  check->add_option("--set", f->overrides, "override a key as the daemon would: key=value");
  check->callback([f] {
    control::RobotConfig config;
    try {
      config = daemon::load_config(f->file, f->overrides);
    } catch (const control::ConfigError& e) {
      for (const auto& err : e.errors()) std::fprintf(stderr, "config check: error: %s\n", err.c_str());
      std::fprintf(stderr, "config check: %s: %zu error(s)\n", f->file.c_str(), e.errors().size());
      exit_code() = 2;
      return;
    }
    const auto problems = offline_problems(config);
    for (const auto& p : problems) std::fprintf(stderr, "config check: error: %s\n", p.c_str());
    if (!problems.empty()) {
      std::fprintf(stderr, "config check: %s: %zu error(s)\n", f->file.c_str(), problems.size());
      exit_code() = 2;
      return;
    }
    std::printf("config check: %s: ok (CAN %s, model %s%s, DDS Security %s)\n", f->file.c_str(),
                config.can_interface.c_str(), config.model_path.c_str(),
                config.model_people_dir.empty() ? "" : (", people " + config.model_people_dir).c_str(),
                comms::describe(daemon::dds_security(config)).c_str());
  });
  auto* get = cmd->add_subcommand("get", "print one key of a valid FILE (the table default if absent)");
  get->add_option("file", f->file, "robot configuration (robot.yaml)")->required();
  get->add_option("key", f->key, "dotted key, e.g. can.interface")->required();
  get->callback([f] {
    try {
      std::printf("%s\n", control::config_value_text(f->file, f->key).c_str());
    } catch (const control::ConfigError& e) {
      for (const auto& err : e.errors()) std::fprintf(stderr, "config get: error: %s\n", err.c_str());
      exit_code() = 2;
    }
  });
});

}  // namespace
}  // namespace proxbase::app

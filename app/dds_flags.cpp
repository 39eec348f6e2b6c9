#include "dds_flags.hpp"

#include <cstdio>

#include "proxbase/common/install_paths.hpp"
#include "proxbase/daemon/daemon.hpp"

namespace proxbase::app {

void add_dds_flags(CLI::App* cmd, DdsFlags& f, const std::string& identity) {
  f.identity = identity;
  cmd->add_option("--domain", f.domain, "DDS domain")->capture_default_str();
  cmd->add_option("--config", f.config,
                  "robot configuration whose dds.security this tool uses (default: the robot's)");
  cmd->add_option("--identity", f.identity, "participant of the PKI to run as")
      ->capture_default_str();
  cmd->add_option("--set", f.overrides,
                  "override a configuration key, e.g. dds.security.pki=DIR or dds.security=off");
}

comms::SecuritySettings tool_security(const DdsFlags& f, const char* tool) {
  const std::string path = f.config.empty() ? install::paths().robot_config().string() : f.config;
  const control::RobotConfig config = daemon::load_config(path, f.overrides);
  const comms::SecuritySettings s = daemon::dds_security(config, f.identity);
  if (!s.enabled) {
    std::fprintf(stderr, "%s: WARNING: DDS Security is OFF (dds.security: off)\n", tool);
  }
  return s;
}

}  // namespace proxbase::app

// The DDS options every `proxbase` tool that joins the domain shares: the robot configuration
// whose dds.security it uses (the robot's PKI), the identity it runs as (by default its own
// role), and `--set` overrides such as dds.security=off.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "proxbase/comms/security.hpp"

namespace proxbase::app {

struct DdsFlags {
  std::uint32_t domain = 0;
  std::string config;    // robot.yaml ("" = the default one)
  std::string identity;  // participant of the PKI
  std::vector<std::string> overrides;
};

// Adds --domain, --config, --identity (default `identity`) and --set to `cmd`.
void add_dds_flags(CLI::App* cmd, DdsFlags& flags, const std::string& identity);

// The tool's security settings from its configuration; throws control::ConfigError (naming the
// key) on a bad file. Prints the announcement when security is off.
comms::SecuritySettings tool_security(const DdsFlags& flags, const char* tool);

}  // namespace proxbase::app

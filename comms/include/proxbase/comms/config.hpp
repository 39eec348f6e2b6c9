// Where the project's Cyclone DDS configuration lives (config/dds/) and how a process picks it.
#pragma once

#include <string>

namespace proxbase::comms {

// Absolute path of config/dds/cyclonedds_loopback.xml (loopback-only unicast, 1 s participant
// lease; works on the host and inside User-Mode Linux). PROXBASE_DDS_CONFIG_DIR overrides the
// folder at run time.
std::string default_config_path();

// Sets CYCLONEDDS_URI to file://default_config_path() unless it is already set (an operator's
// choice wins). Call before the first Participant. Returns true if it set the variable.
bool use_default_config_if_unset();

}  // namespace proxbase::comms

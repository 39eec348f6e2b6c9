// Where the project's Cyclone DDS configuration lives (config/dds/) and how a process picks it.
#pragma once

#include <string>

namespace proxbase::comms {

// The DDS configuration a process joins with unless CYCLONEDDS_URI says otherwise:
//   installed (the Debian package): /etc/proxbase/cyclonedds.xml, the robot's network interface;
//   build tree: config/dds/cyclonedds_loopback.xml (loopback-only unicast, 1 s participant
//   lease; works on the host and inside User-Mode Linux).
// PROXBASE_DDS_CONFIG_DIR=<dir> picks <dir>/cyclonedds_loopback.xml at run time (tests).
std::string default_config_path();

// Sets CYCLONEDDS_URI to file://default_config_path() unless it is already set (an operator's
// choice wins). Call before the first Participant. Returns true if it set the variable.
bool use_default_config_if_unset();

}  // namespace proxbase::comms

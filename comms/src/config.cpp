#include "proxbase/comms/config.hpp"

#include <cstdlib>

#include "proxbase/common/install_paths.hpp"

namespace proxbase::comms {

std::string default_config_path() {
  const char* dir = std::getenv("PROXBASE_DDS_CONFIG_DIR");
  if (dir != nullptr && *dir != '\0') return std::string(dir) + "/cyclonedds_loopback.xml";
  return install::paths().dds_config().string();
}

bool use_default_config_if_unset() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') {
    return false;
  }
  return ::setenv("CYCLONEDDS_URI", ("file://" + default_config_path()).c_str(), 0) == 0;
}

}  // namespace proxbase::comms

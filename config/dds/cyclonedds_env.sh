# Source this file: selects the project's loopback Cyclone DDS config unless CYCLONEDDS_URI is
# already set (an explicit choice wins).   . config/dds/cyclonedds_env.sh
if [ -z "${CYCLONEDDS_URI:-}" ]; then
  CYCLONEDDS_URI="file://$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)/cyclonedds_loopback.xml"
  export CYCLONEDDS_URI
fi

// proxbase drives import FILE.eds [--side left|right|both] [--out FILE]: the drive data of
// robot.yaml (identity, PDO set-up) from a drive's EDS or DCF, as a YAML fragment to merge into
// the robot configuration (drives.<side>.*). It reads [1000], [1018sub1], [1018sub2] (or
// [DeviceInfo] VendorNumber / ProductNumber) and the mapping objects' AccessType, and says so
// (control/drive_eds.hpp). The SDO timing is not in an EDS: drives.<side>.sdo_timeout_s stays.
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "proxbase/control/drive_eds.hpp"

namespace proxbase::app {
namespace {

const CommandRegistrar registrar([](CLI::App& root) {
  struct Flags {
    std::string file;
    std::string side = "both";
    std::string out;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = root.add_subcommand("drives", "the drive data of robot.yaml");
  cmd->require_subcommand(1);
  auto* import = cmd->add_subcommand(
      "import", "read FILE.eds/.dcf ([1000], [1018sub1], [1018sub2], mapping AccessType) and write the "
                "drives.<side>.* fragment for robot.yaml");
  import->add_option("file", f->file, "the drive's EDS or DCF (CiA 306 INI)")->required();
  import->add_option("--side", f->side, "which drive(s) the file describes")
      ->check(CLI::IsMember({"left", "right", "both"}))->capture_default_str();
  import->add_option("--out", f->out, "write the fragment here instead of stdout");
  import->callback([f] {
    control::EdsDriveData data;
    try {
      data = control::read_drive_eds(f->file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "drives import: error: %s\n", e.what());
      exit_code() = 2;
      return;
    }
    for (const auto& r : data.read) std::fprintf(stderr, "drives import: read %s\n", r.c_str());
    for (const auto& m : data.missing) std::fprintf(stderr, "drives import: not in the file: %s\n", m.c_str());
    const std::vector<std::string> sides =
        f->side == "both" ? std::vector<std::string>{"left", "right"} : std::vector<std::string>{f->side};
    const std::string yaml = control::drive_data_yaml(data, sides, f->file);
    if (f->out.empty()) {
      std::fputs(yaml.c_str(), stdout);
      return;
    }
    std::ofstream out(f->out, std::ios::trunc);
    out << yaml;
    if (!out) {
      std::fprintf(stderr, "drives import: error: cannot write %s\n", f->out.c_str());
      exit_code() = 2;
      return;
    }
    std::fprintf(stderr, "drives import: wrote %s (merge it into robot.yaml's drives: section)\n", f->out.c_str());
  });
});

}  // namespace
}  // namespace proxbase::app

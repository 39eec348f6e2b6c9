// Commands of the two executables that are not on a robot, reachable from `proxbase` by name:
//   proxbase-sim  demo | drive-demo | rig | study | faults   the simulator side (the tools must
//                 not link the simulator);
//   proxbase-lab  train | search | select | eval | model | atl-domain | baseline   model making on SocNav1
//                 (the robot package ships neither the trainer's commands nor the data set).
// Each name is an alias that runs the sibling built (or installed) beside this executable with
// the same arguments.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "command_registry.hpp"

namespace {

std::filesystem::path sibling_executable(const char* sibling) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path("proxbase") : self).parent_path() / sibling;
}

[[noreturn]] void exec_sibling(const char* sibling, const std::string& command,
                               const std::vector<std::string>& args) {
  const std::string exe = sibling_executable(sibling).string();
  std::vector<std::string> all = {exe, command};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv(exe.c_str(), argv.data());
  std::fprintf(stderr, "proxbase: '%s' is a %s command, and %s cannot be run: %s\n",
               command.c_str(), sibling, exe.c_str(), std::strerror(errno));
  std::_Exit(127);
}

void add_aliases(CLI::App& root) {
  struct Sibling {
    const char* executable;
    const char* side;
    std::vector<const char*> commands;
  };
  const Sibling siblings[] = {
      {"proxbase-sim", "simulator side", {"demo", "drive-demo", "rig", "study", "faults"}},
      {"proxbase-lab", "model making on SocNav1, not on a robot",
       {"train", "search", "select", "eval", "model", "atl-domain", "baseline"}},
  };
  for (const auto& s : siblings) {
    for (const char* name : s.commands) {
      auto* cmd = root.add_subcommand(name, std::string("alias of `") + s.executable + " " + name +
                                                "` (" + s.side + "; see " + s.executable + " --help)");
      cmd->prefix_command();
      cmd->set_help_flag();  // --help goes to the sibling
      cmd->callback([cmd, exe = s.executable, command = std::string(name)] {
        exec_sibling(exe, command, cmd->remaining());
      });
    }
  }
}

const proxbase::app::CommandRegistrar registrar{add_aliases};

}  // namespace

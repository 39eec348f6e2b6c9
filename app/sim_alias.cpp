// `proxbase demo|drive-demo|rig|study|faults`: the simulator-side commands live in proxbase-sim
// (the tools must not link the simulator); these names stay as aliases that run the proxbase-sim
// built beside this executable with the same arguments.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "command_registry.hpp"

namespace {

std::filesystem::path sim_executable() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path("proxbase") : self).parent_path() / "proxbase-sim";
}

[[noreturn]] void exec_sim(const std::string& command, const std::vector<std::string>& args) {
  const std::string exe = sim_executable().string();
  std::vector<std::string> all = {exe, command};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv(exe.c_str(), argv.data());
  std::fprintf(stderr, "proxbase: '%s' is a proxbase-sim command, and %s cannot be run: %s\n",
               command.c_str(), exe.c_str(), std::strerror(errno));
  std::_Exit(127);
}

void add_aliases(CLI::App& root) {
  for (const char* name : {"demo", "drive-demo", "rig", "study", "faults"}) {
    auto* cmd = root.add_subcommand(name, std::string("alias of `proxbase-sim ") + name +
                                              "` (simulator side; see proxbase-sim --help)");
    cmd->prefix_command();
    cmd->set_help_flag();  // --help goes to proxbase-sim
    cmd->callback([cmd, command = std::string(name)] { exec_sim(command, cmd->remaining()); });
  }
}

const proxbase::app::CommandRegistrar registrar{add_aliases};

}  // namespace

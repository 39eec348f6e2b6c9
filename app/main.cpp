// proxbase and proxbase-sim: one subcommand per job; PROXBASE_PROGRAM says which executable.
#include <cstdio>
#include <exception>

#include "command_registry.hpp"

namespace proxbase::app {
std::vector<CommandAdder>& command_adders() {
  static std::vector<CommandAdder> adders;
  return adders;
}
int& exit_code() {
  static int code = 0;
  return code;
}
}  // namespace proxbase::app

int main(int argc, char** argv) {
  CLI::App root{PROXBASE_PROGRAM_ABOUT, PROXBASE_PROGRAM};
  root.require_subcommand(1);
  root.set_version_flag("--version", PROXBASE_PROGRAM " 0.1.0");
  for (auto& add : proxbase::app::command_adders()) add(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, PROXBASE_PROGRAM ": error: %s\n", e.what());
    return 1;
  }
  return proxbase::app::exit_code();
}

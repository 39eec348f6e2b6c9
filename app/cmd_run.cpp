// `proxbase run --config config/robot.yaml [--set key=value]...`: the robot daemon, the same as
// `proxbased` (daemon_main.hpp), from the tools' executable.
// Prints "proxbase run: active (...)" on stdout once the RT loop runs; any start-up failure
// exits non-zero with "proxbase run: error: ..." naming what failed (config key, DDS Security
// credential, CAN interface, model file, drive SDO/enable). SIGINT/SIGTERM: drives halted and
// disabled, exit 0 - or exit 5 when fresh drive feedback did not confirm it.
#include <memory>

#include "command_registry.hpp"
#include "daemon_main.hpp"

namespace {

const proxbase::app::CommandRegistrar kRegistrar([](CLI::App& root) {
  auto opts = std::make_shared<proxbase::app::RunOptions>();
  CLI::App* run = root.add_subcommand("run", "run the robot daemon (RT loop, drives on CAN, DDS)");
  proxbase::app::add_run_options(run, *opts);
  run->callback([opts] { proxbase::app::exit_code() = proxbase::app::run_daemon(*opts, "proxbase run"); });
});

}  // namespace

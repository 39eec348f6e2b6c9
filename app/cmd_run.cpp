// `proxbase run --config config/robot.yaml [--set key=value]...`: the robot daemon.
// Prints "proxbase run: active (...)" on stdout once the RT loop runs; any start-up failure
// exits non-zero with "proxbase run: error: ..." naming what failed (config key, CAN interface,
// model file, drive SDO/enable). SIGINT/SIGTERM: drives halted and disabled, exit 0 - or exit 5
// when fresh drive feedback did not confirm it (the message says which drive and why).
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <proxbase/control/config.hpp>
#include <proxbase/daemon/daemon.hpp>

#include "command_registry.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct RunOptions {
  std::string config_path;
  std::vector<std::string> overrides;
  bool print_params = false;
  double duration_s = 0.0;
};

int run_daemon(const RunOptions& o) {
  using namespace proxbase;
  if (o.print_params) {
    std::fputs(control::parameter_table_markdown().c_str(), stdout);
    return 0;
  }
  control::RobotConfig config;
  try {
    config = daemon::load_config(o.config_path, o.overrides);
  } catch (const control::ConfigError& e) {
    for (const auto& err : e.errors()) std::fprintf(stderr, "proxbase run: error: %s\n", err.c_str());
    std::fprintf(stderr, "proxbase run: start refused (config %s)\n", o.config_path.c_str());
    return 2;
  }
  if (!config.watchdog.dead_man) {
    std::fprintf(stderr,
                 "proxbase run: WARNING: watchdog.dead_man is off: losing the stop publisher "
                 "(tablet, operator) will NOT stop the base (BaseState.dead_man = false)\n");
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  daemon::Daemon d(config);
  if (std::string err = d.configure(); !err.empty()) {
    std::fprintf(stderr, "proxbase run: error: %s\n", err.c_str());
    return 3;
  }
  if (std::string err = d.activate(); !err.empty()) {
    std::fprintf(stderr, "proxbase run: error: %s\n", err.c_str());
    d.shutdown();
    return 4;
  }
  std::printf("proxbase run: active (%s)\n", d.describe().c_str());
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (o.duration_s > 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.duration_s)) {
      break;
    }
  }
  d.shutdown();
  const auto* stats = d.loop_stats();
  std::printf("proxbase run: stopped (%s; %llu cycles, %llu overruns)\n",
              d.shutdown_report().c_str(),
              stats ? static_cast<unsigned long long>(stats->cycles.load()) : 0ull,
              stats ? static_cast<unsigned long long>(stats->overruns.load()) : 0ull);
  return d.shutdown_report().find("NOT") == std::string::npos ? 0 : 5;
}

const proxbase::app::CommandRegistrar kRegistrar([](CLI::App& root) {
  auto opts = std::make_shared<RunOptions>();
  CLI::App* run = root.add_subcommand("run", "run the robot daemon (RT loop, drives on CAN, DDS)");
  run->add_option("--config", opts->config_path, "robot configuration YAML")
      ->default_val(std::string(PROXBASE_SOURCE_DIR) + "/config/robot.yaml");
  run->add_option("--set", opts->overrides, "override a parameter: key=value (repeatable)");
  run->add_flag("--print-params", opts->print_params, "print the parameter table and exit");
  run->add_option("--duration", opts->duration_s, "stop after this many seconds (0 = until signalled)");
  run->callback([opts] { proxbase::app::exit_code() = run_daemon(*opts); });
});

}  // namespace

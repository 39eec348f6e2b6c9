#include "daemon_main.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include <proxbase/control/config.hpp>
#include <proxbase/daemon/daemon.hpp>

namespace proxbase::app {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

void add_run_options(CLI::App* app, RunOptions& opts) {
  app->add_option("--config", opts.config_path, "robot configuration YAML")
      ->default_val(std::string(PROXBASE_DEFAULT_ROBOT_CONFIG));
  app->add_option("--set", opts.overrides, "override a parameter: key=value (repeatable)");
  app->add_flag("--print-params", opts.print_params, "print the parameter table and exit");
  app->add_option("--duration", opts.duration_s, "stop after this many seconds (0 = until signalled)");
}

int run_daemon(const RunOptions& o, const char* name) {
  if (o.print_params) {
    std::fputs(control::parameter_table_markdown().c_str(), stdout);
    return 0;
  }
  control::RobotConfig config;
  try {
    config = daemon::load_config(o.config_path, o.overrides);
  } catch (const control::ConfigError& e) {
    for (const auto& err : e.errors()) std::fprintf(stderr, "%s: error: %s\n", name, err.c_str());
    std::fprintf(stderr, "%s: start refused (config %s)\n", name, o.config_path.c_str());
    return 2;
  }
  if (!config.watchdog.dead_man) {
    std::fprintf(stderr,
                 "%s: WARNING: watchdog.dead_man is off: losing the stop publisher "
                 "(tablet, operator) will NOT stop the base (BaseState.dead_man = false)\n",
                 name);
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  daemon::Daemon d(config);
  if (std::string err = d.configure(); !err.empty()) {
    std::fprintf(stderr, "%s: error: %s\n", name, err.c_str());
    return 3;
  }
  if (std::string err = d.activate(); !err.empty()) {
    std::fprintf(stderr, "%s: error: %s\n", name, err.c_str());
    d.shutdown();
    return 4;
  }
  std::printf("%s: active (%s)\n", name, d.describe().c_str());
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
  std::printf("%s: stopped (%s; %llu cycles, %llu overruns)\n", name,
              d.shutdown_report().c_str(),
              stats ? static_cast<unsigned long long>(stats->cycles.load()) : 0ull,
              stats ? static_cast<unsigned long long>(stats->overruns.load()) : 0ull);
  return d.shutdown_report().find("NOT") == std::string::npos ? 0 : 5;
}


}  // namespace proxbase::app

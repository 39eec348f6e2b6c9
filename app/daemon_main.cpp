#include "daemon_main.hpp"

#include <systemd/sd-daemon.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include <proxbase/common/install_paths.hpp>
#include <proxbase/control/config.hpp>
#include <proxbase/daemon/daemon.hpp>

namespace proxbase::app {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// systemd's service watchdog (WatchdogSec= in proxbased.service), petted from this supervising
// thread only while the RT loop is alive: a pet needs loop cycles counted since the previous one.
// A loop that hangs (or a process that cannot reach this thread) stops the pets, and systemd
// kills the daemon; the drives' own heartbeat consumer (0x1016, abort connection 0x6007) then
// quick-stops the base. Outside systemd (no NOTIFY_SOCKET / WATCHDOG_USEC) every call is a no-op.
class ServiceWatchdog {
 public:
  ServiceWatchdog() {
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
      period_ = std::chrono::microseconds(usec / 2);  // sd_watchdog_enabled(3): pet at half
    }
  }
  void pet_if_alive(std::uint64_t cycles) {
    if (period_.count() == 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_pet_ < period_) return;
    if (cycles == last_cycles_) return;  // the loop has not run since the last pet: no pet
    sd_notify(0, "WATCHDOG=1");
    last_pet_ = now;
    last_cycles_ = cycles;
  }

 private:
  std::chrono::microseconds period_{0};
  std::chrono::steady_clock::time_point last_pet_{};
  std::uint64_t last_cycles_ = 0;
};

}  // namespace

void add_run_options(CLI::App* app, RunOptions& opts) {
  app->add_option("--config", opts.config_path, "robot configuration YAML")
      ->default_val(install::paths().robot_config().string());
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
    sd_notifyf(0, "STATUS=start refused: invalid configuration %s", o.config_path.c_str());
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
    sd_notifyf(0, "STATUS=start refused: %s", err.c_str());
    return 3;
  }
  if (std::string err = d.activate(); !err.empty()) {
    std::fprintf(stderr, "%s: error: %s\n", name, err.c_str());
    sd_notifyf(0, "STATUS=start refused: %s", err.c_str());
    d.shutdown();
    return 4;
  }
  std::printf("%s: active (%s)\n", name, d.describe().c_str());
  std::fflush(stdout);
  // Type=notify: ready once the drives are enabled and the RT loop runs, not before.
  sd_notifyf(0, "READY=1\nSTATUS=active: %s", d.describe().c_str());
  ServiceWatchdog service_watchdog;
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (const auto* stats = d.loop_stats()) service_watchdog.pet_if_alive(stats->cycles.load());
    if (o.duration_s > 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.duration_s)) {
      break;
    }
  }
  sd_notify(0, "STOPPING=1\nSTATUS=stopping: ramping the drives down");
  d.shutdown();
  const auto* stats = d.loop_stats();
  std::printf("%s: stopped (%s; %llu cycles, %llu overruns)\n", name,
              d.shutdown_report().c_str(),
              stats ? static_cast<unsigned long long>(stats->cycles.load()) : 0ull,
              stats ? static_cast<unsigned long long>(stats->overruns.load()) : 0ull);
  return d.shutdown_report().find("NOT") == std::string::npos ? 0 : 5;
}


}  // namespace proxbase::app

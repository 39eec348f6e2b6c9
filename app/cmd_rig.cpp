// `proxbase-sim rig`: the HIL rig kept up for outside clients (`proxbase session`, `proxbase
// personalize --out <the daemon's model file>`, `proxbase radius`, any DDS consumer) until
// Ctrl-C. The logic is hil_sim::serve_rig() (proxbase/hil_sim/rig_server.hpp).
#include <net/if.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include <proxbase/hil_sim/rig_server.hpp>

#include "command_registry.hpp"

namespace proxbase::app {
namespace {

std::atomic<bool> g_cancel{false};
static_assert(std::atomic<bool>::is_always_lock_free);  // safe to store from a signal handler
void on_signal(int) { g_cancel.store(true); }

int run_rig_command(hil_sim::RigServeOptions o) {
  if (::if_nametoindex(o.rig.iface.c_str()) == 0) {
    std::fprintf(stderr,
                 "proxbase rig: no CAN interface %s here; run it as `scripts/with_vcan.sh -- "
                 "build/app/proxbase-sim rig ...` (native vcan or User-Mode Linux)\n",
                 o.rig.iface.c_str());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  o.cancel = &g_cancel;
  return hil_sim::serve_rig(o);
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto o = std::make_shared<hil_sim::RigServeOptions>();
  o->rig.config_path = PROXBASE_SOURCE_DIR "/config/robot.yaml";
  o->rig.out_dir = "rig_out";
  o->base_model = PROXBASE_SOURCE_DIR "/models/default.pxbm";
  auto* cmd = root.add_subcommand(
      "rig",
      "keep the HIL rig up (simulated drives on vcan, the daemon, one simulated person on DDS) "
      "for `proxbase session` / `personalize` / `radius` until Ctrl-C; the person is placed for "
      "each ApproachCommand, presses Stop at their preferred distance and answers prompts");
  cmd->add_option("--iface", o->rig.iface, "CAN interface")->capture_default_str();
  cmd->add_option("--config", o->rig.config_path, "robot configuration (YAML)")->capture_default_str();
  cmd->add_option("--set", o->rig.daemon_overrides, "extra daemon parameter, key=value");
  cmd->add_option("--rate-hz", o->rig.loop_rate_hz, "daemon loop rate, Hz")->capture_default_str();
  cmd->add_option("--domain", o->rig.domain, "DDS domain (0 = pick one from the pid)")->capture_default_str();
  cmd->add_option("--out", o->rig.out_dir, "output folder (bus.log, the daemon's model file)")->capture_default_str();
  cmd->add_option("--model", o->base_model, "model the daemon starts on (copied to its model file)")->capture_default_str();
  cmd->add_option("--model-path", o->rig.model_path,
                  "the daemon's model file, which it hot-swaps (default <out>/daemon_model.pxbm)");
  cmd->add_option("--person", o->person, "which simulated person of the population (0-based)")->capture_default_str();
  cmd->add_option("--population-seed", o->population_seed, "population draw (as study --seed)")->capture_default_str();
  cmd->add_option("--ready-file", o->ready_file, "written with the DDS domain once serving");
  cmd->add_option("--seconds", o->serve_seconds, "serve this long, s (0 = until Ctrl-C)")->capture_default_str();
  cmd->add_flag("--person-on-tablet", o->person_on_tablet,
                "the simulated person only stands and is tracked; a real person presses Stop and "
                "answers on the companion (scripts/companion_demo.sh --rig)");
  cmd->add_flag("-v,--verbose", o->rig.verbose, "echo the simulator's and daemon's output");
  cmd->callback([o] { exit_code() = run_rig_command(*o); });
});

}  // namespace
}  // namespace proxbase::app

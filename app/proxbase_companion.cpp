// proxbase-companion: the tablet companion service (companion/companion.hpp), and its pairing.
//   proxbase-companion serve --config robot.yaml [--listen ADDR --port N] [--state DIR] ...
//   proxbase-companion pair --state DIR [--url URL] [--qr FILE.svg]
//   proxbase-companion unpair --state DIR [--device NAME]
//   proxbase-companion list --state DIR
// pair/unpair change the pairing file under its lock while the service runs; the service closes
// a revoked tablet's connections at once (pairing.hpp).
//
// Ending: SIGTERM/SIGINT are taken by a thread of their own (sigwait; blocked in every other
// thread), so they are seen however wedged the rest is; an orderly stop gets kShutdownGrace,
// then the process ends anyway. systemd (Type=notify): READY=1 once serving, WATCHDOG=1 from the
// I/O loop (CompanionOptions::on_alive), so a hung loop is killed and restarted.
#include <CLI/CLI.hpp>
#include <pthread.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <thread>

#include "proxbase/common/install_paths.hpp"
#include "proxbase/companion/companion.hpp"
#include "proxbase/companion/pairing.hpp"
#include "proxbase/control/config.hpp"

namespace {

std::atomic<bool> g_stop{false};
constexpr auto kShutdownGrace = std::chrono::seconds(3);

// Blocks SIGTERM/SIGINT here (inherited by every thread made after) and waits for them on a
// thread of its own.
void take_signals() {
  static sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([] {
    int sig = 0;
    while (sigwait(&set, &sig) != 0) {
    }
    g_stop = true;
    sd_notify(0, "STOPPING=1");
    std::this_thread::sleep_for(kShutdownGrace);
    std::fprintf(stderr, "proxbase-companion: did not end within %lld s of signal %d: ending now\n",
                 static_cast<long long>(kShutdownGrace.count()), sig);
    std::fflush(stderr);
    ::_exit(1);
  }).detach();
}

}  // namespace

int main(int argc, char** argv) {
  namespace pc = proxbase::companion;
  CLI::App app{"proxbase-companion: the person's tablet app, served by the robot"};
  app.require_subcommand(1);
  pc::CompanionOptions o;
  const auto& where = proxbase::install::paths();
  o.config_path = where.robot_config().string();
  o.state_dir = where.state_dir / "companion";
  o.store_path = where.store();
  o.questions_path = where.questions();
  o.general_model = where.general_model();
  o.training_domain = where.atl_training_domain();
  o.web.web_root = where.web_root();
  bool plain = false;
  auto* serve = app.add_subcommand("serve", "run the companion: DDS on one side, the app on the other");
  serve->add_option("--config", o.config_path, "robot configuration (dds.*)")->capture_default_str();
  serve->add_option("--set", o.overrides, "configuration override, key=value");
  serve->add_option("--identity", o.identity, "participant of the robot's PKI")->capture_default_str();
  std::uint32_t domain = 0;
  auto* domain_option = serve->add_option("--domain", domain, "DDS domain (default: the configuration's dds.domain)");
  serve->add_option("--listen", o.web.address, "address to serve on")->capture_default_str();
  serve->add_option("--port", o.web.port, "port (0 = any free one)")->capture_default_str();
  serve->add_flag("--plain-http", plain, "no TLS (loopback addresses only: tests)");
  serve->add_option("--state", o.state_dir, "pairing and TLS files")->capture_default_str();
  serve->add_option("--store", o.store_path, "preference store (SQLite)")->capture_default_str();
  serve->add_option("--questions", o.questions_path, "dialogue")->capture_default_str();
  serve->add_option("--general-model", o.general_model, "general model (comfort picture, personalising)")->capture_default_str();
  serve->add_option("--model-out", o.model_out, "model file the daemon watches (personalising writes it)");
  serve->add_option("--web-root", o.web.web_root, "the app's files")->capture_default_str();
  serve->add_option("--training-domain", o.training_domain, "ATL's training domain (CSV)")->capture_default_str();
  serve->add_option("--link-timeout", o.link_timeout_s, "s of tablet silence mid-approach that stop the base")
      ->capture_default_str();
  std::string url;
  std::string qr_file;
  std::string state_for_pair = o.state_dir.string();
  auto* pair = app.add_subcommand("pair", "print a one-time pairing code (and write its QR code)");
  pair->add_option("--state", state_for_pair, "the companion's state folder")->capture_default_str();
  pair->add_option("--url", url, "the app's address, put into the QR code with the code");
  pair->add_option("--qr", qr_file, "write the QR code here (SVG)");
  auto* unpair = app.add_subcommand("unpair", "forget every paired tablet, or the ones named --device");
  unpair->add_option("--state", state_for_pair, "the companion's state folder")->capture_default_str();
  std::string device;
  unpair->add_option("--device", device, "only the tablets of this name (as `list` shows)");
  auto* list = app.add_subcommand("list", "the paired tablets");
  list->add_option("--state", state_for_pair, "the companion's state folder")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    if (*pair) {
      pc::PairingStore store(std::filesystem::path(state_for_pair) / "pairing.json");
      const std::string code = store.new_code();
      std::printf("pairing code: %s (valid %lld minutes, once)\n", code.c_str(),
                  static_cast<long long>(pc::PairingStore::kCodeLifetime.count()));
      if (!qr_file.empty()) {
        std::ofstream(qr_file) << pc::qr_svg(url.empty() ? code : url + "#pair=" + code);
        std::printf("QR code: %s\n", qr_file.c_str());
      }
      return 0;
    }
    if (*unpair) {
      pc::PairingStore store(std::filesystem::path(state_for_pair) / "pairing.json");
      if (device.empty()) {
        store.unpair_all();
        std::printf("every tablet unpaired\n");
        return 0;
      }
      const int n = store.unpair(device);
      std::printf("%d tablet(s) named '%s' unpaired\n", n, device.c_str());
      return n > 0 ? 0 : 3;
    }
    if (*list) {
      pc::PairingStore store(std::filesystem::path(state_for_pair) / "pairing.json");
      for (const auto& d : store.paired_devices()) std::printf("%s\n", d.c_str());
      return 0;
    }
    o.web.tls = !plain;
    if (domain_option->count() > 0) o.domain = domain;
    take_signals();
    o.on_alive = [] { sd_notify(0, "WATCHDOG=1"); };
    pc::Companion companion(o);
    sd_notify(0, "READY=1\nSTATUS=serving the tablet app");
    const int rc = companion.run(g_stop);
    std::fflush(stdout);
    return rc;
  } catch (const proxbase::control::ConfigError& e) {
    for (const auto& err : e.errors()) std::fprintf(stderr, "proxbase-companion: error: %s\n", err.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "proxbase-companion: error: %s\n", e.what());
    return 1;
  }
}

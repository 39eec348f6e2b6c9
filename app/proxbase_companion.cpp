// proxbase-companion: the tablet companion service (companion/companion.hpp), and its pairing.
//   proxbase-companion serve --config robot.yaml [--listen ADDR --port N] [--state DIR] ...
//   proxbase-companion pair --state DIR [--url URL] [--qr FILE.svg]
//   proxbase-companion unpair --state DIR
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>

#include "proxbase/common/install_paths.hpp"
#include "proxbase/companion/companion.hpp"
#include "proxbase/companion/pairing.hpp"
#include "proxbase/control/config.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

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
  auto* unpair = app.add_subcommand("unpair", "forget every paired tablet");
  unpair->add_option("--state", state_for_pair, "the companion's state folder")->capture_default_str();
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
      store.unpair_all();
      std::printf("every tablet unpaired\n");
      return 0;
    }
    o.web.tls = !plain;
    if (domain_option->count() > 0) o.domain = domain;
    pc::Companion companion(o);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    return companion.run(g_stop);
  } catch (const proxbase::control::ConfigError& e) {
    for (const auto& err : e.errors()) std::fprintf(stderr, "proxbase-companion: error: %s\n", err.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "proxbase-companion: error: %s\n", e.what());
    return 1;
  }
}

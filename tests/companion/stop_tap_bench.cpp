// Benchmark (not a test): a tap on the app's Stop -> the quick-stop RPDO on the drive bus.
// The tap is the app's WebSocket message {"type":"stop"} written by a WebSocket client on
// loopback (what the browser sends on pointerdown); the companion turns it into a DDS Stop, the
// daemon's stop thread wakes the RT loop, whose safety cycle hands the quick-stop RPDO to the CAN
// transport (a tap on CanBus::send, in-process bus). N taps, each followed by a Reset from the
// paired client and a wait for the drives to be enabled again. Also prints the app's size.
// In one process, so every participant runs as the test PKI's all-roles identity.
#include <CLI/CLI.hpp>

#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "proxbase/companion/companion.hpp"
#include "proxbase/companion/pairing.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"
#include "sim_fixture.hpp"
#include "test_pki.hpp"

namespace {

using namespace proxbase;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace msg = comms::msg;
using daemon::testing::drives_ready;
using daemon::testing::pct;
namespace beast = boost::beast;
namespace asio = boost::asio;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stop_tap_bench: a tap on the companion's Stop -> quick-stop RPDO"};
  int taps = 200;
  app.add_option("--taps", taps, "taps")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  comms::use_default_config_if_unset();
  const fs::path work = fs::temp_directory_path() / ("stop_tap_bench_" + std::to_string(getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::vector<std::string> sets = {"loop.rate_hz=200", "watchdog.stop_release_debounce_s=0.02",
                                         "dds.security.pki=" + proxbase::testing::test_pki(),
                                         "dds.security.identity=in-process", "dds.domain=7",
                                         "loop.fifo_priority=0", "loop.lock_memory=false"};
  const auto config = daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", sets);
  firmware_if::InProcessHub hub(2, 4096);
  daemon::testing::TapBus tap(hub.endpoint(0));
  hil_sim::SimBus sim(hub.endpoint(1), daemon::testing::sim_config_for(config), "inproc");
  sim.power_on(0.0);
  sim.start(2000.0);
  daemon::Daemon d(config, &tap);
  if (auto e = d.configure(); !e.empty()) { std::fprintf(stderr, "%s\n", e.c_str()); return 1; }
  if (auto e = d.activate(); !e.empty()) { std::fprintf(stderr, "%s\n", e.c_str()); return 1; }

  companion::CompanionOptions o;
  o.config_path = PROXBASE_SOURCE_DIR "/config/robot.yaml";
  o.overrides = sets;
  o.identity = "in-process";
  o.web.address = "127.0.0.1";
  o.web.port = 0;
  o.web.tls = false;
  o.web.web_root = PROXBASE_COMPANION_WEB_ROOT;
  o.state_dir = work / "state";
  o.store_path = work / "store.db";
  o.questions_path = PROXBASE_SOURCE_DIR "/data/questions.json";
  o.general_model = PROXBASE_SOURCE_DIR "/models/default.pxbm";
  fs::create_directories(o.state_dir);
  const std::string code = companion::PairingStore(o.state_dir / "pairing.json").new_code();
  companion::Companion c(o);
  std::atomic<bool> stop{false};
  std::thread service([&] { c.run(stop); });

  comms::Writer<msg::PersonPose> poses(d.participant());
  comms::Reader<msg::BaseState> states(d.participant());
  std::atomic<bool> feeding{true};
  std::thread feed([&] {
    msg::PersonPose p{};
    p.x = 2.0;
    p.yaw = M_PI;
    while (feeding) {
      p.stamp = comms::now_stamp();
      poses.write(p);
      std::this_thread::sleep_for(33ms);
    }
  });

  asio::io_context io;
  beast::websocket::stream<beast::tcp_stream> ws(io);
  asio::ip::tcp::resolver resolver(io);
  beast::get_lowest_layer(ws).connect(resolver.resolve("127.0.0.1", std::to_string(c.port())));
  ws.handshake("127.0.0.1", "/ws");
  ws.text(true);
  const auto say = [&](const nlohmann::json& j) { ws.write(asio::buffer(j.dump())); };
  say({{"type", "pair"}, {"code", code}, {"device", "bench"}});
  // The server's replies and 10 Hz state messages are left unread: a run's worth fits in the
  // socket buffers, and one thread on the stream keeps Beast's synchronous calls safe.
  std::this_thread::sleep_for(1s);

  std::vector<std::int64_t> latency;
  for (int i = 0; i < taps; ++i) {
    const auto deadline = std::chrono::steady_clock::now() + 3s;
    while (!drives_ready(states) && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(2ms);
    std::this_thread::sleep_for(std::chrono::microseconds(300 + (i * 137) % 5000));
    tap.arm();
    const std::int64_t t0 = monotonic_now();
    say({{"type", "stop"}});
    while (tap.hit() == 0 && monotonic_now() - t0 < 1'000'000'000) std::this_thread::sleep_for(20us);
    if (tap.hit() != 0) latency.push_back(tap.hit() - t0);
    std::this_thread::sleep_for(40ms);  // past the release debounce
    say({{"type", "reset"}});
  }
  std::size_t bytes = 0;
  for (const auto& f : fs::directory_iterator(PROXBASE_COMPANION_WEB_ROOT)) bytes += fs::file_size(f.path());
  std::printf("tap on Stop (WebSocket message on loopback) -> quick-stop RPDO handed to the in-process bus\n");
  std::printf("| taps | p50 (ms) | p99 (ms) | max (ms) |\n|---|---|---|---|\n");
  std::printf("| %zu/%d | %.2f | %.2f | %.2f |\n", latency.size(), taps, 1e-6 * static_cast<double>(pct(latency, 0.5)),
              1e-6 * static_cast<double>(pct(latency, 0.99)),
              1e-6 * static_cast<double>(latency.empty() ? 0 : *std::max_element(latency.begin(), latency.end())));
  std::printf("app size (companion/web, uncompressed): %zu bytes\n", bytes);
  beast::error_code ec;
  beast::get_lowest_layer(ws).socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  feeding = false;
  feed.join();
  stop = true;
  service.join();
  d.shutdown();
  sim.stop();
  return 0;
}

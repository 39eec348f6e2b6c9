// Benchmark (not a test): a tap on the app's Stop -> its ack and the quick-stop RPDO on the drive
// bus, quiet and under each flood a stranger on the home network (or a misbehaving tablet) can
// make. The tap is the app's WebSocket message {"type":"stop"} from a raw client on loopback
// (what the browser sends on pointerdown); the companion turns it into a DDS Stop, the daemon's
// stop thread wakes the RT loop, whose safety cycle hands the quick-stop RPDO to the CAN
// transport (TapBus, in-process bus). Before each tap the base is released and both drives are
// enabled again (companion_rig.hpp). One process, the test PKI's all-roles identity; the floods
// run on the same two cores.
//
// Floods: wrong-codes (50 addresses, pairing attempts as fast as each connection may),
// sessions (a paired tablet bursting start_session/cancel_session), connections (1100 bare TCP
// connections held, and one more opened and closed without pause), slow-reader (a paired
// connection that never reads, asking for the comfort picture), garbage (malformed messages as
// fast as one client writes), big-frames (frames over the limit, reconnecting each time).
// Goals (issue 25): ack p99 within 2x the quiet one; tap -> quick stop p99 <= 50 ms.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <map>

#include "companion_rig.hpp"

namespace {

using namespace proxbase;
using namespace proxbase::companion::testing;

struct Row {
  std::string flood;
  std::vector<double> ack, rpdo;
  int taps = 0, lost = 0;
};

double q(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// Starts a flood against the rig; returns what ends it.
std::function<void()> start_flood(const std::string& kind, CompanionRig& rig) {
  auto running = std::make_shared<std::atomic<bool>>(true);
  auto threads = std::make_shared<std::vector<std::thread>>();
  std::vector<pid_t> children;
  const auto loop = [running](auto body) {
    return [running, body]() mutable {
      try {
        while (*running) body();
      } catch (const std::exception&) {
      }
    };
  };
  if (kind == "wrong-codes") {
    for (int a = 0; a < 50; ++a) {
      threads->emplace_back(loop([&rig, a, c = std::shared_ptr<RawClient>()]() mutable {
        if (!c || c->closed()) c = rig.client(at("127.0.4." + std::to_string(a + 1)));
        char code[8];
        std::snprintf(code, sizeof code, "%06d", std::rand() % 1000000);
        c->send({{"type", "pair"}, {"code", code}, {"device", "guesser"}});
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }));
    }
  } else if (kind == "sessions") {
    std::string token;
    auto tablet = std::shared_ptr<RawClient>(rig.paired_client("burst", &token, at("127.0.5.1")));
    tablet->send({{"type", "add_person"}, {"name", "Ada"}});
    tablet->wait_for("people");
    threads->emplace_back(loop([tablet, token] {
      tablet->send({{"type", "start_session"}, {"person", "ada"}, {"condition", "virtual"}, {"trials", 3}, {"token", token}});
      tablet->send({{"type", "cancel_session"}});
    }));
  } else if (kind == "connections") {
    children.push_back(hold_connections(rig.port(), 1000, 10, 6));
    children.push_back(hold_connections(rig.port(), 100, 100, 7));
    threads->emplace_back(loop([&rig] {
      asio::io_context io;
      asio::ip::tcp::socket s(io);
      s.open(asio::ip::tcp::v4());
      s.bind({asio::ip::make_address("127.0.8.1"), 0});
      boost::system::error_code ec;
      s.connect({asio::ip::make_address("127.0.0.1"), rig.port()}, ec);
      s.close(ec);
    }));
  } else if (kind == "slow-reader") {
    std::string token;
    auto paired = std::shared_ptr<RawClient>(rig.paired_client("slow", &token, at("127.0.9.1")));
    auto sink = std::shared_ptr<RawClient>(rig.client(never_reading("127.0.9.1", 4096)));
    sink->send({{"type", "hello"}, {"token", token}});
    threads->emplace_back(loop([&rig, sink, paired, token]() mutable {
      if (sink->closed() || !sink->send({{"type", "comfort"}, {"person", "nobody"}})) {
        sink = std::shared_ptr<RawClient>(rig.client(never_reading("127.0.9.1", 4096)));
        sink->send({{"type", "hello"}, {"token", token}});
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }));
  } else if (kind == "garbage") {
    threads->emplace_back(loop([&rig, c = std::shared_ptr<RawClient>()]() mutable {
      if (!c || c->closed()) c = rig.client(at("127.0.10.1"));
      c->send_text(R"({"type":"pair","code":123456,"device":null})");
    }));
  } else if (kind == "big-frames") {
    const std::string big = "{\"type\":\"add_person\",\"name\":\"" + std::string(20000, 'a') + "\"}";
    threads->emplace_back(loop([&rig, big] {
      auto c = rig.client(at("127.0.11.1"));
      c->send_text(big);
      for (int i = 0; i < 50 && !c->closed(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }));
  } else if (kind != "none") {
    throw std::invalid_argument("unknown flood '" + kind + "'");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the flood under way
  return [running, threads, children] {
    *running = false;
    for (auto& t : *threads) t.join();
    for (const pid_t p : children) end_child(p);
  };
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stop_tap_bench: a tap on the companion's Stop -> ack and quick-stop RPDO, quiet and under floods"};
  int taps = 100;
  std::vector<std::string> floods = {"none", "wrong-codes", "sessions", "connections", "slow-reader", "garbage",
                                     "big-frames"};
  app.add_option("--taps", taps, "taps per flood")->capture_default_str();
  app.add_option("--flood", floods, "floods to run (none = quiet)");
  CLI11_PARSE(app, argc, argv);
  std::vector<Row> rows;
  std::string pairing_after, store_after;
  for (const auto& kind : floods) {
    CompanionRig rig;
    std::string token;
    auto tablet = rig.paired_client("tablet", &token, at("127.0.0.2"));
    auto end = start_flood(kind, rig);
    Row row{kind, {}, {}, taps, 0};
    for (int i = 0; i < taps; ++i) {
      std::this_thread::sleep_for(std::chrono::microseconds(300 + (i * 137) % 5000));
      const auto t = rig.stop_from(*tablet);
      if (!t.acked || !t.landed) {
        ++row.lost;
        continue;
      }
      row.ack.push_back(t.ack_ms);
      row.rpdo.push_back(t.rpdo_ms);
    }
    end();
    // After the flood: the tablet is still paired and the store answers.
    tablet->clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    tablet->send({{"type", "hello"}, {"token", token}});
    const auto w = tablet->wait_for("welcome", std::chrono::milliseconds(5000));
    const bool paired = w && (*w)["paired"].get<bool>();
    const auto s = rig.companion().web_stats();
    std::fprintf(stderr, "%s: after it the tablet is %s; accepted %llu, evicted %llu, accept errors %llu, dropped %llu\n",
                 kind.c_str(), paired ? "still paired" : "NOT PAIRED", static_cast<unsigned long long>(s.accepted),
                 static_cast<unsigned long long>(s.evicted), static_cast<unsigned long long>(s.accept_errors),
                 static_cast<unsigned long long>(s.dropped_slow));
    if (!paired) row.lost += 1000;
    rows.push_back(row);
  }
  std::printf("tap on Stop (WebSocket on loopback) -> stop_ack, and -> quick-stop RPDO handed to the in-process bus\n");
  std::printf("| flood | taps ok | ack p50 (ms) | ack p99 | ack max | RPDO p50 (ms) | RPDO p99 | RPDO max |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::printf("| %s | %zu/%d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", r.flood.c_str(), r.ack.size(), r.taps,
                q(r.ack, 0.5), q(r.ack, 0.99), q(r.ack, 1.0), q(r.rpdo, 0.5), q(r.rpdo, 0.99), q(r.rpdo, 1.0));
  }
  std::size_t bytes = 0;
  for (const auto& f : std::filesystem::directory_iterator(PROXBASE_COMPANION_WEB_ROOT)) bytes += std::filesystem::file_size(f.path());
  std::printf("app size (companion/web, uncompressed): %zu bytes\n", bytes);
  return std::any_of(rows.begin(), rows.end(), [](const Row& r) { return r.lost > 0; }) ? 1 : 0;
}

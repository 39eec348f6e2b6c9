// The companion's Stop is a safety function: tried as a stranger on the home network would (raw
// WebSocket and TCP clients on loopback, each 127.x address another device), against the real
// daemon over the in-process bus with DDS Security on. Whatever else is sent, wedged or flooded,
// a Stop is acked and lands (the quick-stop RPDO on the bus), or, when the loop that carries
// Stops is itself wedged, the daemon's dead-man latches the base.
#include <signal.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <arpa/inet.h>
#include <fcntl.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <future>
#include <sstream>

#include "companion_rig.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace {

using namespace proxbase;
using namespace proxbase::companion::testing;
namespace pc = proxbase::companion;
namespace fs = std::filesystem;
namespace http = beast::http;

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::size_t rss_bytes() {
  std::ifstream in("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

int persons_in(const fs::path& store) {
  return static_cast<int>(proxbase::personalize::PreferenceStore(store).persons().size());
}

// One plain HTTP request, the status back (and the response into *out).
unsigned http_get(unsigned short port, const std::string& host, const std::string& origin, const std::string& target,
                  http::response<http::string_body>* out = nullptr) {
  asio::io_context io;
  beast::tcp_stream s(io);
  s.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, host);
  if (!origin.empty()) req.set(http::field::origin, origin);
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  if (out) *out = res;
  return res.result_int();
}

}  // namespace

TEST(CompanionStop, bad_input_gets_an_error_changes_nothing_and_a_stop_still_lands) {
  CompanionRig rig;
  std::string token;
  auto tablet = rig.paired_client("kitchen tablet", &token);
  tablet->send({{"type", "add_person"}, {"name", "Ada"}});
  ASSERT_TRUE(tablet->wait_for("people"));
  const std::string pairing_before = file_bytes(rig.pairing_file());
  const int persons_before = persons_in(rig.store_file());
  ASSERT_EQ(persons_before, 1);

  auto stranger = rig.client(at("127.0.0.66"));
  const std::vector<std::string> bad = {
      R"({"type":"pair","code":123456})",
      R"({"type":"hello","token":1})",
      R"({"type":"pair","device":null})",
      R"({"type":"pair","code":"12ab56"})",
      R"({"type":"hello","token":{"a":1}})",
      R"({"type":"hello","token":"../../etc"})",
      R"({"type":7})",
      R"({"type":"no_such_thing"})",
      R"({"type":"add_person","name":"x"})",  // unpaired: refused (after validation)
      R"([1,2,3])",
      R"("stop")",
      R"({"type":"pair","code":"123456","device":"ok","extra":1})",
      std::string(30, '['),
      R"({"type":"start_session","person":"ada","trials":1e400})",
      R"({"type":"answer","prompt_id":-1,"trial_id":1,"choice":0})",
  };
  for (const auto& m : bad) {
    ASSERT_TRUE(stranger->send_text(m)) << m;
    const auto reply = stranger->wait_for("error", 2000ms);
    ASSERT_TRUE(reply) << "no error for " << m;
    std::this_thread::sleep_for(30ms);  // within the per-connection budget
  }
  // Text frames that are not UTF-8 fail the WebSocket itself (RFC 6455: close 1007), before any
  // handler: that connection ends, nothing else does.
  for (const std::string m : {"{\"type\":\"pair\",\"code\":\"123456\",\"device\":\"caf\xc3\"}", "\xff\xfe{}"}) {
    auto c = rig.client(at("127.0.0.65"));
    c->send_text(m);
    for (int i = 0; i < 100 && !c->closed(); ++i) std::this_thread::sleep_for(20ms);
    EXPECT_TRUE(c->closed()) << "not UTF-8, yet the connection stayed";
  }
  // The same from the paired tablet: wrong types from a trusted sender are refused too.
  const std::vector<std::string> bad_paired = {
      R"({"type":"add_person","name":""})",
      R"({"type":"add_person","name":"abcdefghijklmnopqrstuvwxyzabcdefg"})",
      R"({"type":"add_person","name":"line\nbreak"})",
      R"({"type":"start_session","person":"ada/../../x","condition":"physical"})",
      R"({"type":"start_session","person":"ada","condition":"teleport"})",
      R"({"type":"start_session","person":"ada","trials":"6"})",
      R"({"type":"start_session","person":"ada","trials":61})",
      R"({"type":"sus","person":"ada","answers":[1,2,3]})",
      R"({"type":"sus","person":"ada","answers":[1,2,3,4,5,6,1,2,3,4]})",
      R"({"type":"comfort","person":7})",
      R"({"type":"personalize"})",
  };
  for (const auto& m : bad_paired) {
    ASSERT_TRUE(tablet->send_text(m)) << m;
    ASSERT_TRUE(tablet->wait_for("error", 2000ms)) << "no error for " << m;
    std::this_thread::sleep_for(30ms);
  }
  // Binary frames are not messages; a frame over the limit closes that connection (1009).
  ASSERT_TRUE(stranger->send_binary(std::string("\x00\x01\x02{\"type\":\"reset\"}", 19)));
  EXPECT_TRUE(stranger->wait_for("error", 2000ms));
  auto huge = rig.client(at("127.0.0.67"));
  huge->send_text("{\"type\":\"add_person\",\"name\":\"" + std::string(200000, 'a') + "\"}");
  for (int i = 0; i < 100 && !huge->closed(); ++i) std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(huge->closed());
  EXPECT_GE(rig.companion().web_stats().too_big, 1u);

  // Nothing changed; the Stop works from the stranger and from the tablet.
  EXPECT_EQ(file_bytes(rig.pairing_file()), pairing_before);
  EXPECT_EQ(persons_in(rig.store_file()), persons_before);
  for (auto* c : {stranger.get(), tablet.get()}) {
    const auto t = rig.stop_from(*c);
    EXPECT_TRUE(t.acked);
    EXPECT_TRUE(t.landed);
  }
  tablet->send({{"type", "hello"}, {"token", token}});
  const auto w = tablet->wait_for("welcome");
  ASSERT_TRUE(w);
  EXPECT_TRUE((*w)["paired"].get<bool>()) << "the pairing survived";
}

TEST(CompanionStop, a_stop_lands_while_a_tablet_bursts_start_and_cancel_and_the_server_stays_responsive) {
  CompanionRig rig;
  std::string token;
  auto tablet = rig.paired_client("tablet", &token);
  tablet->send({{"type", "add_person"}, {"name", "Ada"}});
  ASSERT_TRUE(tablet->wait_for("people"));
  std::atomic<bool> bursting{true};
  std::thread burst([&] {
    // 300 messages at once: read at the flow-control rate, they last the 15 Stops below.
    for (int i = 0; i < 150 && bursting; ++i) {
      tablet->send({{"type", "start_session"}, {"person", "ada"}, {"condition", "virtual"}, {"trials", 3}, {"token", token}});
      tablet->send({{"type", "cancel_session"}});
    }
  });
  auto other = rig.client(at("127.0.0.9"));
  std::vector<double> acks;
  for (int i = 0; i < 15; ++i) {
    const auto t = rig.stop_from(*other);
    ASSERT_TRUE(t.acked) << "Stop " << i << " got no ack while the sessions burst";
    ASSERT_TRUE(t.landed) << "Stop " << i;
    acks.push_back(t.ack_ms);
  }
  bursting = false;
  burst.join();
  std::sort(acks.begin(), acks.end());
  EXPECT_LT(acks.back(), 250.0) << "slowest Stop ack (ms)";
  // Not wedged: the same tablet on a new connection is answered at once (its flooded one is read
  // at the flow-control rate), and the companion ends at once.
  auto again = rig.client(at("127.0.0.10"));
  again->send({{"type", "hello"}, {"token", token}});
  const auto w = again->wait_for("welcome", 3000ms);
  ASSERT_TRUE(w);
  EXPECT_TRUE((*w)["paired"].get<bool>());
  EXPECT_GT(rig.companion().web_stats().paced, 0u) << "the flooding connection was paced";
  EXPECT_LT(rig.stop_companion().count(), 3000);
}

TEST(CompanionStop, a_stop_lands_while_the_worker_is_wedged_on_the_store_pairing_and_a_long_job) {
  CompanionRig rig;
  std::string token;
  auto tablet = rig.paired_client("tablet", &token);
  // The store locked by another process's writer, the pairing file by `pair` under its lock,
  // and a job that does not end: every part but the Stop path is stuck.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(rig.store_file().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const int lock_fd = ::open((rig.pairing_file().string() + ".lock").c_str(), O_RDWR | O_CREAT, 0600);
  ASSERT_GE(lock_fd, 0);
  ASSERT_EQ(::flock(lock_fd, LOCK_EX), 0);
  tablet->send({{"type", "add_person"}, {"name", "Ada"}});       // waits on the store
  auto newcomer = rig.client(at("127.0.0.5"));
  newcomer->send({{"type", "hello"}, {"token", token}});           // waits on the pairing lock
  std::this_thread::sleep_for(200ms);
  auto other = rig.client(at("127.0.0.6"));
  for (auto* c : {other.get(), tablet.get(), newcomer.get()}) {
    const auto t = rig.stop_from(*c);
    EXPECT_TRUE(t.acked);
    EXPECT_TRUE(t.landed);
    EXPECT_LT(t.ack_ms, 250.0);
  }
  ::flock(lock_fd, LOCK_UN);
  ::close(lock_fd);
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  // Once free, the queued work is done (the store's busy wait or an error, never lost silently).
  const auto w = newcomer->wait_for("welcome", 8000ms);
  ASSERT_TRUE(w);
  EXPECT_TRUE((*w)["paired"].get<bool>());
  EXPECT_TRUE(tablet->wait_for("people", 8000ms) || tablet->wait_for("error", 100ms));
  rig.companion().run_on_worker_for_testing([] { std::this_thread::sleep_for(2s); });
  const auto t = rig.stop_from(*other);
  EXPECT_TRUE(t.acked && t.landed);
  EXPECT_LT(t.ack_ms, 250.0);
}

TEST(CompanionStop, a_wedged_io_loop_lapses_the_stop_lease_and_the_daemon_latches_the_base) {
  CompanionRig rig;
  auto c = rig.client();
  ASSERT_TRUE(rig.release_base());
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(rig.release_base());
  const auto wedged_at = SteadyClock::now();
  rig.companion().run_on_io_thread_for_testing([] { std::this_thread::sleep_for(2500ms); });
  std::optional<comms::msg::BaseState> latched;
  while (SteadyClock::now() - wedged_at < 2000ms) {
    const auto b = rig.base_state(50ms);
    if (b && b->stop_latched) {
      latched = b;
      break;
    }
  }
  ASSERT_TRUE(latched) << "the daemon's dead-man did not trip";
  const double ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - wedged_at).count();
  EXPECT_EQ(latched->stop_reason, static_cast<std::uint8_t>(comms::msg::StopReason::kWatchdogStopPublisherLost));
  EXPECT_LT(ms, 1000.0) << "lease 500 ms after the last renewal";
  std::printf("dead-man latched %.0f ms after the I/O loop wedged\n", ms);
  // The loop back: its liveliness returns, and Stops work again.
  bool alive_again = false;
  while (!alive_again && SteadyClock::now() - wedged_at < 5000ms) {
    const auto b = rig.base_state(50ms);
    alive_again = b && b->stop_publisher_alive && SteadyClock::now() - wedged_at > 2500ms;
  }
  EXPECT_TRUE(alive_again) << "the Stop writer's liveliness did not come back";
  const auto t = rig.stop_from(*c, 4000ms);
  const auto b = rig.base_state();
  EXPECT_TRUE(t.acked && t.landed) << "acked " << t.acked << " landed " << t.landed << " latched "
                                   << (b ? int(b->stop_latched) : -1) << " reason " << (b ? int(b->stop_reason) : -1)
                                   << " refusal " << (b ? int(b->reset_refusal) : -1);
}

TEST(CompanionStop, a_flood_of_connections_is_capped_and_the_stop_pages_first_connection_gets_in) {
  CompanionRig rig;
  // 1100 bare connections: 1000 from 100 addresses, 100 from one.
  const pid_t many = hold_connections(rig.port(), 1000, 10, 1);
  const pid_t one = hold_connections(rig.port(), 100, 100, 2);
  std::this_thread::sleep_for(1500ms);
  const auto s = rig.companion().web_stats();
  EXPECT_LE(s.open_connections, 256u + 2u);
  EXPECT_GT(s.evicted + s.refused_per_address, 0u);
  // The Stop page, from an address with no connection yet, gets in at once.
  std::unique_ptr<RawClient> page;
  ASSERT_NO_THROW(page = rig.client(at("127.0.0.1")));
  const auto t = rig.stop_from(*page);
  EXPECT_TRUE(t.acked && t.landed);
  end_child(many);
  end_child(one);
  std::printf("connections: accepted %llu, evicted %llu, refused per address %llu, open %zu\n",
              static_cast<unsigned long long>(s.accepted), static_cast<unsigned long long>(s.evicted),
              static_cast<unsigned long long>(s.refused_per_address), s.open_connections);
}

TEST(CompanionStop, out_of_file_descriptors_the_accept_loop_backs_off_and_resumes) {
  CompanionRig rig;
  std::string token;
  auto tablet = rig.paired_client("tablet", &token);
  // The page's socket exists before the limit (in its own process it would); it connects once
  // the server is out of descriptors.
  RawClient::Options page_options = at("127.0.0.1");
  page_options.deferred = true;
  auto page = std::make_unique<RawClient>(rig.port(), page_options);
  rlimit saved{};
  ::getrlimit(RLIMIT_NOFILE, &saved);
  int open_fds = 0;
  for (const auto& e : fs::directory_iterator("/proc/self/fd")) (void)e, ++open_fds;
  rlimit low = saved;
  low.rlim_cur = static_cast<rlim_t>(open_fds + 24);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
  const pid_t holder = hold_connections(rig.port(), 300, 3, 3);
  std::this_thread::sleep_for(1500ms);
  const auto s = rig.companion().web_stats();
  // A hello meanwhile (the pairing file may not open): an answer, no crash.
  tablet->send({{"type", "hello"}, {"token", token}});
  EXPECT_TRUE(tablet->wait_for("welcome", 3000ms));
  const auto t = rig.stop_from(*tablet);
  EXPECT_TRUE(t.acked && t.landed);
  // A new page still gets in (an old connection is closed for it).
  bool page_in = false;
  try {
    page->connect();
    page_in = true;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "the page did not get in: " << e.what();
  }
  ::setrlimit(RLIMIT_NOFILE, &saved);
  end_child(holder);
  EXPECT_GT(s.accept_errors, 0u) << "the limit was never reached";
  ASSERT_TRUE(page_in);
  const auto t2 = rig.stop_from(*page);
  EXPECT_TRUE(t2.acked && t2.landed);
  std::printf("EMFILE: accept errors %llu, evicted %llu\n", static_cast<unsigned long long>(s.accept_errors),
              static_cast<unsigned long long>(s.evicted));
}

TEST(CompanionStop, a_client_that_never_reads_is_dropped_and_the_server_stays_small) {
  CompanionRig::Options ro;
  ro.limits.max_outbox_bytes = 64 * 1024;
  ro.limits.write_stall = 1000ms;
  CompanionRig rig(ro);
  auto tablet = rig.client(at("127.0.0.3"));
  std::string token;
  auto slow = rig.paired_client("slow", &token, at("127.0.0.4"));
  // A second connection of the same tablet that never reads, asking for the most output it can.
  auto sink = rig.client(never_reading("127.0.0.4", 4096));
  sink->send({{"type", "hello"}, {"token", token}});
  const std::size_t rss0 = rss_bytes();
  std::vector<double> acks;
  const auto until = SteadyClock::now() + 20s;
  while (rig.companion().web_stats().dropped_slow == 0 && SteadyClock::now() < until) {
    for (int i = 0; i < 20; ++i) sink->send({{"type", "comfort"}, {"person", "nobody"}});
    const auto t = rig.stop_from(*tablet);
    ASSERT_TRUE(t.acked && t.landed);
    acks.push_back(t.ack_ms);
  }
  const auto s = rig.companion().web_stats();
  EXPECT_GE(s.dropped_slow, 1u) << "the slow reader was never dropped";
  EXPECT_LT(rss_bytes(), rss0 + 40u * 1024 * 1024) << "the server grew";
  std::sort(acks.begin(), acks.end());
  ASSERT_FALSE(acks.empty());
  EXPECT_LT(acks.back(), 250.0);
  std::printf("slow reader dropped; %zu Stops meanwhile, slowest ack %.2f ms; RSS %+.1f MB\n", acks.size(),
              acks.back(), (static_cast<double>(rss_bytes()) - static_cast<double>(rss0)) / 1e6);
}

TEST(CompanionStop, pair_and_unpair_from_the_cli_race_the_server_and_lose_no_update) {
  CompanionRig rig;
  const std::string state = (rig.work() / "state").string();
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(PROXBASE_COMPANION_EXE) + " " + args + " --state " + state + " 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    std::string out;
    char buf[256];
    while (p && std::fgets(buf, sizeof buf, p)) out += buf;
    if (p) ::pclose(p);
    return out;
  };
  // Eight `pair`s at once, while tablets pair with the server.
  std::vector<std::future<std::string>> made;
  for (int i = 0; i < 8; ++i) made.push_back(std::async(std::launch::async, [&] { return run("pair"); }));
  std::vector<std::unique_ptr<RawClient>> tablets;
  std::vector<std::string> tokens(8);
  for (int i = 0; i < 8; ++i) {
    const std::string out = made[static_cast<std::size_t>(i)].get();
    const auto where = out.find("pairing code: ");
    ASSERT_NE(where, std::string::npos) << out;
    const std::string code = out.substr(where + 14, 6);
    auto c = rig.client(at("127.0.1." + std::to_string(i + 1)));
    c->send({{"type", "pair"}, {"code", code}, {"device", "t" + std::to_string(i)}});
    const auto paired = c->wait_for("paired", 5000ms);
    ASSERT_TRUE(paired) << "code " << i << " was lost";
    tokens[static_cast<std::size_t>(i)] = (*paired)["token"].template get<std::string>();
    tablets.push_back(std::move(c));
  }
  // Revoke t3 from the CLI while the server redeems a new code for t8.
  const std::string code8 = rig.new_code();
  auto t8 = rig.client(at("127.0.1.9"));
  auto revoke = std::async(std::launch::async, [&] { return run("unpair --device t3"); });
  t8->send({{"type", "pair"}, {"code", code8}, {"device", "t8"}});
  EXPECT_TRUE(t8->wait_for("paired", 5000ms));
  EXPECT_NE(revoke.get().find("1 tablet(s)"), std::string::npos);
  // t3's open connection is closed at once; the rest stay.
  for (int i = 0; i < 50 && !tablets[3]->closed(); ++i) std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(tablets[3]->closed()) << "the revoked tablet's connection stayed open";
  const std::string list = run("list");
  for (int i = 0; i <= 8; ++i) {
    EXPECT_EQ(list.find("t" + std::to_string(i) + "\n") != std::string::npos, i != 3) << list;
  }
  auto back = rig.client(at("127.0.1.4"));
  back->send({{"type", "hello"}, {"token", tokens[3]}});
  const auto w = back->wait_for("welcome");
  ASSERT_TRUE(w);
  EXPECT_FALSE((*w)["paired"].get<bool>());
  const auto t = rig.stop_from(*back);
  EXPECT_TRUE(t.acked && t.landed) << "a revoked tablet's Stop still works";
}

TEST(CompanionStop, a_foreign_origin_or_host_is_refused_and_the_robots_own_page_is_served) {
  CompanionRig rig;
  const std::string own = "127.0.0.1:" + std::to_string(rig.port());
  http::response<http::string_body> res;
  EXPECT_EQ(http_get(rig.port(), own, "", "/", &res), 200u);
  EXPECT_EQ(std::string(res["Referrer-Policy"]), "no-referrer");
  EXPECT_NE(std::string(res["Permissions-Policy"]).find("xr-spatial-tracking=(self)"), std::string::npos);
  EXPECT_EQ(std::string(res["Cross-Origin-Opener-Policy"]), "same-origin");
  EXPECT_EQ(http_get(rig.port(), "evil.example", "", "/"), 403u) << "a DNS-rebinding page's Host";
  EXPECT_EQ(http_get(rig.port(), own, "http://evil.example", "/app.js"), 403u);
  EXPECT_EQ(http_get(rig.port(), own, "http://127.0.0.1:1", "/"), 403u) << "another port is another origin";
  EXPECT_EQ(http_get(rig.port(), own, "https://127.0.0.1:" + std::to_string(rig.port()), "/"), 403u)
      << "another scheme is another origin";
  try {
    auto evil = rig.client(with_origin("http://evil.example"));
    FAIL() << "a foreign Origin opened a WebSocket";
  } catch (const boost::system::system_error& e) {
    EXPECT_EQ(e.code(), websocket::error::upgrade_declined) << e.what();
  }
  EXPECT_THROW(rig.client(with_host("evil.example")), boost::system::system_error);
  EXPECT_GE(rig.companion().web_stats().refused_origin, 1u);
  // The robot's own page, by its address or localhost, on any browser.
  for (const std::string& origin : std::vector<std::string>{"http://" + own, "http://localhost:" + std::to_string(rig.port())}) {
    auto page = rig.client(with_origin(origin));
    const auto t = rig.stop_from(*page);
    EXPECT_TRUE(t.acked && t.landed) << origin;
  }
}

TEST(CompanionStop, an_unpaired_browsers_stop_is_named_someone_elses_and_the_tablets_the_persons) {
  CompanionRig rig;
  comms::Reader<comms::msg::Stop> stops(rig.daemon().participant(), comms::qos::stop(), comms::topic::kStop);
  auto tablet = rig.paired_client("tablet");
  auto browser = rig.client(at("127.0.0.8"));
  auto source_of_next_stop = [&](RawClient& c) {
    comms::msg::Stop s{};
    while (stops.take(s)) {
    }
    c.send({{"type", "stop"}});
    c.wait_for("stop_ack");
    const auto deadline = SteadyClock::now() + 2s;
    while (SteadyClock::now() < deadline) {
      if (stops.take(s)) return std::string(comms::get_string(s.source));
      std::this_thread::sleep_for(5ms);
    }
    return std::string("(none)");
  };
  EXPECT_EQ(source_of_next_stop(*browser), "browser");
  EXPECT_EQ(source_of_next_stop(*tablet), "tablet");
}

// The process: systemd's watchdog is petted by the loop that carries Stops (WATCHDOG=1 stops when
// it is stopped), the daemon's dead-man trips when the process hangs, and SIGTERM ends it.
TEST(CompanionProcess, pets_the_watchdog_from_its_io_loop_trips_the_dead_man_when_hung_and_ends_on_sigterm) {
  RigOptions no_companion;
  no_companion.companion = false;
  CompanionRig rig(no_companion);
  const fs::path sock_path = rig.work() / "notify.sock";
  const int sock = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(sock, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock_path.c_str());
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  timeval tv{0, 100000};
  ::setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const auto o = rig.companion_options();
  std::vector<std::string> args = {PROXBASE_COMPANION_EXE, "serve", "--config", o.config_path, "--identity", "in-process",
                                   "--plain-http", "--listen", "127.0.0.1", "--port", "0", "--state",
                                   o.state_dir.string(), "--store", o.store_path.string(), "--web-root",
                                   o.web.web_root.string(), "--questions", o.questions_path.string(),
                                   "--general-model", o.general_model.string()};
  for (const auto& s : rig.sets()) args.insert(args.end(), {"--set", s});
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives a failed test
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::setenv("NOTIFY_SOCKET", sock_path.c_str(), 1);
    ::setenv("WATCHDOG_USEC", "2000000", 1);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  // Reads notifications for `for_ms`: how many WATCHDOG=1, and whether READY=1 came.
  auto listen = [&](int for_ms, bool* ready) {
    int pets = 0;
    const auto until = SteadyClock::now() + std::chrono::milliseconds(for_ms);
    while (SteadyClock::now() < until) {
      char buf[512];
      const ssize_t n = ::recv(sock, buf, sizeof buf - 1, 0);
      if (n <= 0) continue;
      const std::string m(buf, static_cast<std::size_t>(n));
      if (m.find("WATCHDOG=1") != std::string::npos) ++pets;
      if (ready && m.find("READY=1") != std::string::npos) *ready = true;
    }
    return pets;
  };
  bool ready = false;
  for (int i = 0; i < 100 && !ready; ++i) listen(100, &ready);
  ASSERT_TRUE(ready) << "no READY=1";
  const int pets = listen(1000, nullptr);
  EXPECT_GE(pets, 4) << "WATCHDOG=1 every ~125 ms";
  ASSERT_TRUE(rig.release_base()) << "the base is released while the companion is alive";
  ::kill(pid, SIGSTOP);  // hung: nothing of it runs
  const auto hung_at = SteadyClock::now();
  // Once it is stopped, forget the pets it sent before.
  for (int i = 0; i < 200; ++i) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string field, state;
    stat >> field >> field >> state;  // pid, (comm), state
    if (state == "T" || state == "t") break;
    std::this_thread::sleep_for(5ms);
  }
  char drain[512];
  while (::recv(sock, drain, sizeof drain, MSG_DONTWAIT) > 0) {
  }
  std::optional<comms::msg::BaseState> latched;
  while (SteadyClock::now() - hung_at < 2000ms && !latched) {
    const auto b = rig.base_state(50ms);
    if (b && b->stop_latched) latched = b;
  }
  EXPECT_EQ(listen(300, nullptr), 0) << "a hung process pets no watchdog";
  ASSERT_TRUE(latched) << "the daemon's dead-man did not trip";
  EXPECT_EQ(latched->stop_reason, static_cast<std::uint8_t>(comms::msg::StopReason::kWatchdogStopPublisherLost));
  ::kill(pid, SIGCONT);
  EXPECT_GE(listen(600, nullptr), 2) << "the watchdog is petted again";
  const auto term_at = SteadyClock::now();
  ::kill(pid, SIGTERM);
  int status = 0;
  pid_t done = 0;
  while ((done = ::waitpid(pid, &status, WNOHANG)) == 0 && SteadyClock::now() - term_at < 5s)
    std::this_thread::sleep_for(20ms);
  if (done == 0) end_child(pid);
  EXPECT_EQ(done, pid) << "SIGTERM did not end it";
  EXPECT_LT(std::chrono::duration<double>(SteadyClock::now() - term_at).count(), 3.5);
  ::close(sock);
}

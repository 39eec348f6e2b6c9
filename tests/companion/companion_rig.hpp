// The companion's attack tests' and flood bench's rig: the real daemon (proxbase_daemon) over the
// in-process CAN bus with hil_sim's simulated drives, the real companion (plain HTTP on
// loopback, DDS Security with the test PKI), and raw WebSocket clients as a stranger on the home
// network would write them (Beast, not our app). A Stop "lands" when the daemon's RT loop hands
// the quick-stop RPDO to the bus (TapBus) after the base was released.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <sys/socket.h>
#include <unistd.h>

#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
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

namespace proxbase::companion::testing {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using json = nlohmann::json;
using namespace std::chrono_literals;
using SteadyClock = std::chrono::steady_clock;

// A WebSocket client from a chosen loopback address (127.0.0.0/8: each is another "device"),
// with a thread that reads every message into a queue (unless it is a reader that never reads).
class RawClient {
 public:
  struct Options {
    std::string from = "127.0.0.1";
    std::string host;     // Host header; default 127.0.0.1:port
    std::string origin;   // Origin header; none when empty
    bool reads = true;    // false: never reads (a slow reader)
    int rcvbuf = 0;       // SO_RCVBUF before connecting (0: the default)
    bool deferred = false;  // the socket now, the connection at connect() (a page of another process)
  };
  RawClient(unsigned short port, Options o) : port_(port), options_(std::move(o)), ws_(io_) {
    auto& sock = beast::get_lowest_layer(ws_).socket();
    sock.open(asio::ip::tcp::v4());
    if (options_.rcvbuf > 0) sock.set_option(asio::socket_base::receive_buffer_size(options_.rcvbuf));
    sock.bind({asio::ip::make_address(options_.from), 0});
    if (!options_.deferred) connect();
  }
  // Throws boost::system::system_error when refused.
  void connect() {
    beast::get_lowest_layer(ws_).socket().connect({asio::ip::make_address("127.0.0.1"), port_});
    ws_.set_option(websocket::stream_base::decorator([o = options_](websocket::request_type& r) {
      if (!o.origin.empty()) r.set(beast::http::field::origin, o.origin);
    }));
    beast::get_lowest_layer(ws_).expires_after(5s);
    ws_.handshake(options_.host.empty() ? "127.0.0.1:" + std::to_string(port_) : options_.host, "/ws");
    beast::get_lowest_layer(ws_).expires_never();
    if (options_.reads) {
      reader_ = std::thread([this] { read_loop(); });
    }
  }
  ~RawClient() {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
    if (reader_.joinable()) reader_.join();
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  // false when the server closed the connection.
  bool send_text(const std::string& text) {
    std::lock_guard lock(write_mutex_);
    beast::error_code ec;
    ws_.text(true);
    ws_.write(asio::buffer(text), ec);
    return !ec;
  }
  bool send(const json& j) { return send_text(j.dump()); }
  bool send_binary(const std::string& bytes) {
    std::lock_guard lock(write_mutex_);
    beast::error_code ec;
    ws_.binary(true);
    ws_.write(asio::buffer(bytes), ec);
    ws_.text(true);
    return !ec;
  }
  // The next message of `type` (earlier ones of other types are dropped), within `within`.
  std::optional<json> wait_for(const std::string& type, std::chrono::milliseconds within = 3000ms) {
    std::unique_lock lock(mutex_);
    const auto deadline = SteadyClock::now() + within;
    while (true) {
      while (!inbox_.empty()) {
        json j = std::move(inbox_.front());
        inbox_.pop_front();
        if (j.value("type", "") == type) return j;
      }
      if (closed_ || cv_.wait_until(lock, deadline) == std::cv_status::timeout) {
        if (inbox_.empty()) return std::nullopt;
      }
    }
  }
  bool closed() {
    std::lock_guard lock(mutex_);
    return closed_;
  }
  void clear() {
    std::lock_guard lock(mutex_);
    inbox_.clear();
  }

 private:
  void read_loop() {
    while (true) {
      beast::flat_buffer b;
      beast::error_code ec;
      ws_.read(b, ec);
      std::lock_guard lock(mutex_);
      if (ec) {
        closed_ = true;
        cv_.notify_all();
        return;
      }
      json j = json::parse(beast::buffers_to_string(b.data()), nullptr, false);
      if (j.is_object() && j.value("type", "") != "state") inbox_.push_back(std::move(j));
      cv_.notify_all();
    }
  }

  unsigned short port_;
  Options options_;
  asio::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
  std::thread reader_;
  std::mutex write_mutex_, mutex_;
  std::condition_variable cv_;
  std::deque<json> inbox_;
  bool closed_ = false;
};

struct StopTiming {
  bool acked = false, landed = false;
  double ack_ms = 0, rpdo_ms = 0;
};

struct RigOptions {
  bool companion = true;  // false: only the daemon (a companion process of the test's own)
  WebLimits limits;
};

inline RawClient::Options at(std::string from) {
  RawClient::Options o;
  o.from = std::move(from);
  return o;
}
inline RawClient::Options with_origin(std::string origin) {
  RawClient::Options o;
  o.origin = std::move(origin);
  return o;
}
inline RawClient::Options with_host(std::string host) {
  RawClient::Options o;
  o.host = std::move(host);
  return o;
}
inline RawClient::Options never_reading(std::string from, int rcvbuf) {
  RawClient::Options o = at(std::move(from));
  o.reads = false;
  o.rcvbuf = rcvbuf;
  return o;
}

class CompanionRig {
 public:
  using Options = RigOptions;
  explicit CompanionRig(Options ro = {})
      : work_(std::filesystem::temp_directory_path() /
              ("proxbase_companion_rig_" + std::to_string(::getpid()) + "_" + std::to_string(++count()))),
        domain_(40 + static_cast<int>(::getpid() % 180)),
        sets_({"loop.rate_hz=200", "watchdog.stop_release_debounce_s=0.02",
               "dds.security.pki=" + proxbase::testing::test_pki(), "dds.security.identity=in-process",
               "dds.domain=" + std::to_string(domain_), "loop.fifo_priority=0", "loop.lock_memory=false"}),
        config_(daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", sets_)),
        hub_(2, 4096),
        tap_(hub_.endpoint(0)),
        sim_(hub_.endpoint(1), daemon::testing::sim_config_for(config_), "inproc"),
        daemon_(config_, &tap_) {
    comms::use_default_config_if_unset();
    std::filesystem::remove_all(work_);
    std::filesystem::create_directories(work_ / "state");
    sim_.power_on(0.0);
    sim_.start(2000.0);
    if (auto e = daemon_.configure(); !e.empty()) throw std::runtime_error("configure: " + e);
    if (auto e = daemon_.activate(); !e.empty()) throw std::runtime_error("activate: " + e);
    states_ = std::make_unique<comms::Reader<comms::msg::BaseState>>(daemon_.participant());
    resets_ = std::make_unique<comms::Writer<comms::msg::Reset>>(daemon_.participant(), comms::qos::reset(),
                                                                  comms::topic::kReset);
    feed_ = std::make_unique<daemon::testing::PersonFeed>(daemon_.participant());
    if (ro.companion) {
      options_ = companion_options();
      options_.web.limits = ro.limits;
      companion_ = std::make_unique<Companion>(options_);
      service_ = std::thread([this] { companion_->run(stop_service_); });
    }
  }
  ~CompanionRig() {
    stop_companion();
    feed_.reset();
    daemon_.shutdown();
    sim_.stop();
    std::error_code ec;
    std::filesystem::remove_all(work_, ec);
  }

  CompanionOptions companion_options() const {
    CompanionOptions o;
    o.config_path = PROXBASE_SOURCE_DIR "/config/robot.yaml";
    o.overrides = sets_;
    o.identity = "in-process";
    o.web.address = "127.0.0.1";
    o.web.port = 0;
    o.web.tls = false;
    o.web.web_root = PROXBASE_COMPANION_WEB_ROOT;
    o.state_dir = work_ / "state";
    o.store_path = work_ / "store.db";
    o.questions_path = PROXBASE_SOURCE_DIR "/data/questions.json";
    o.general_model = PROXBASE_SOURCE_DIR "/models/default.pxbm";
    return o;
  }
  // Ends the companion; how long its destructor took.
  std::chrono::milliseconds stop_companion() {
    const auto t0 = SteadyClock::now();
    if (companion_) {
      stop_service_ = true;
      service_.join();
      companion_.reset();
    }
    return std::chrono::duration_cast<std::chrono::milliseconds>(SteadyClock::now() - t0);
  }

  unsigned short port() const { return companion_->port(); }
  Companion& companion() { return *companion_; }
  const std::filesystem::path& work() const { return work_; }
  std::filesystem::path pairing_file() const { return work_ / "state" / "pairing.json"; }
  std::filesystem::path store_file() const { return work_ / "store.db"; }
  const std::vector<std::string>& sets() const { return sets_; }
  int domain() const { return domain_; }
  daemon::Daemon& daemon() { return daemon_; }

  std::string new_code() { return PairingStore(pairing_file()).new_code(); }

  std::unique_ptr<RawClient> client(RawClient::Options o = {}) { return std::make_unique<RawClient>(port(), o); }
  // A paired tablet: pairs with a fresh code; its token in *token.
  std::unique_ptr<RawClient> paired_client(const std::string& device = "tablet", std::string* token = nullptr,
                                           RawClient::Options o = {}) {
    auto c = client(o);
    c->send({{"type", "pair"}, {"code", new_code()}, {"device", device}});
    const auto paired = c->wait_for("paired", 5000ms);
    if (!paired) throw std::runtime_error("pairing failed");
    if (token) *token = (*paired)["token"].get<std::string>();
    c->wait_for("welcome");
    return c;
  }

  // The newest BaseState the daemon published (waits up to `within` for one).
  std::optional<comms::msg::BaseState> base_state(std::chrono::milliseconds within = 500ms) {
    comms::msg::BaseState b{};
    std::optional<comms::msg::BaseState> last;
    const auto deadline = SteadyClock::now() + within;
    do {
      while (states_->take(b)) last = b;
      if (last) return last;
      std::this_thread::sleep_for(5ms);
    } while (SteadyClock::now() < deadline);
    return last;
  }
  // Releases a latched base (a Reset of the test's own) and waits until both drives are enabled.
  bool release_base(std::chrono::milliseconds within = 5000ms) {
    const auto deadline = SteadyClock::now() + within;
    auto next_reset = SteadyClock::now();
    while (SteadyClock::now() < deadline) {
      if (daemon::testing::drives_ready(*states_)) return true;
      if (SteadyClock::now() >= next_reset) {
        comms::msg::Reset r{};
        r.stamp = comms::now_stamp();
        comms::set_string(r.source, "test");
        r.sequence_number = ++reset_seq_;
        resets_->write(r);
        next_reset = SteadyClock::now() + 60ms;
      }
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
  // Releases the base, then a Stop from `c`: its ack and the quick-stop RPDO, timed.
  StopTiming stop_from(RawClient& c, std::chrono::milliseconds within = 2000ms) {
    StopTiming t;
    if (!release_base()) return t;
    std::this_thread::sleep_for(30ms);  // past the release debounce
    c.clear();
    tap_.arm();
    const std::int64_t t0 = monotonic_now();
    c.send({{"type", "stop"}});
    const auto ack = c.wait_for("stop_ack", within);
    const std::int64_t t_ack = monotonic_now();
    t.acked = ack && (*ack)["sent"].get<bool>();
    t.ack_ms = 1e-6 * static_cast<double>(t_ack - t0);
    while (tap_.hit() == 0 && monotonic_now() - t0 < within.count() * 1'000'000) std::this_thread::sleep_for(50us);
    t.landed = tap_.hit() != 0;
    if (t.landed) t.rpdo_ms = 1e-6 * static_cast<double>(tap_.hit() - t0);
    return t;
  }

 private:
  static int& count() {
    static int n = 0;
    return n;
  }
  std::filesystem::path work_;
  int domain_;
  std::vector<std::string> sets_;
  control::RobotConfig config_;
  firmware_if::InProcessHub hub_;
  daemon::testing::TapBus tap_;
  hil_sim::SimBus sim_;
  daemon::Daemon daemon_;
  std::unique_ptr<comms::Reader<comms::msg::BaseState>> states_;
  std::unique_ptr<comms::Writer<comms::msg::Reset>> resets_;
  std::uint32_t reset_seq_ = 0;
  std::unique_ptr<daemon::testing::PersonFeed> feed_;
  CompanionOptions options_;
  std::unique_ptr<Companion> companion_;
  std::atomic<bool> stop_service_{false};
  std::thread service_;
};

// A child process holding `count` bare TCP connections to the port, from 127.`net`.x.y
// addresses, `per_address` per address, until killed. Only system calls after fork().
inline pid_t hold_connections(unsigned short port, int count, int per_address, int net) {
  std::vector<sockaddr_in> from(static_cast<std::size_t>((count + per_address - 1) / per_address));
  for (std::size_t i = 0; i < from.size(); ++i) {
    from[i] = {};
    from[i].sin_family = AF_INET;
    from[i].sin_addr.s_addr = htonl((127u << 24) | (static_cast<unsigned>(net) << 16) | static_cast<unsigned>(i + 1));
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // Dies with the test, and keeps none of its output pipes (ctest waits for those to close).
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  const int null = ::open("/dev/null", O_RDWR);
  ::dup2(null, 1);
  ::dup2(null, 2);
  rlimit r{};
  ::getrlimit(RLIMIT_NOFILE, &r);
  r.rlim_cur = r.rlim_max;
  ::setrlimit(RLIMIT_NOFILE, &r);
  for (int i = 0; i < count; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) break;
    const auto& a = from[static_cast<std::size_t>(i / per_address)];
    ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    ::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  while (true) ::pause();
}

inline void end_child(pid_t pid) {
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}


}  // namespace proxbase::companion::testing

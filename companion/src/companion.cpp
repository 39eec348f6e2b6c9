#include "proxbase/companion/companion.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <utility>  // Boost 1.74's asio/awaitable.hpp uses std::exchange without it

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <thread>
#include <tuple>

#include "proxbase/common/angles.hpp"
#include "proxbase/common/clock.hpp"
#include "proxbase/common/install_paths.hpp"
#include "proxbase/companion/messages.hpp"
#include "proxbase/companion/pairing.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/stop_publisher.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/personalize/personalize.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/personalize/questions.hpp"
#include "proxbase/personalize/reaction_time.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/pki/pki.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/world_frame.hpp"
#include "proxbase/session/session.hpp"
#include "token_bucket.hpp"

namespace proxbase::companion {

namespace msg = comms::msg;
namespace pp = personalize;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {
// The worker and session threads run at a lower priority (nice +10) than the I/O thread that
// carries Stops: on a loaded robot computer the Stop is scheduled first. Lowering needs no
// privilege; a refusal leaves the thread as it was.
void yield_to_the_stop_path() { (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10); }

// The person's frame of the virtual robot's picture: x to their left, y ahead (m), from a
// distance and a bearing in degrees CCW from their facing (as virtual_robot carries them).
std::pair<double, double> left_ahead(double distance_m, double bearing_deg) {
  const double b = deg_to_rad(bearing_deg);
  return {distance_m * std::sin(b), distance_m * std::cos(b)};
}
}  // namespace

std::vector<std::string> host_ipv4_addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET || (i->ifa_flags & IFF_LOOPBACK)) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (::inet_ntop(AF_INET, &in->sin_addr, text, sizeof text) != nullptr) out.emplace_back(text);
  }
  ::freeifaddrs(list);
  return out;
}

std::pair<std::string, std::string> ensure_tls_certificate(const std::filesystem::path& state_dir,
                                                           const std::vector<std::string>& addresses) {
  const auto dir = state_dir / "tls";
  const std::string cert = (dir / "cert.pem").string(), key = (dir / "key.pem").string();
  if (std::filesystem::exists(cert) && std::filesystem::exists(key)) return {cert, key};
  std::filesystem::create_directories(dir);
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const std::string name = host[0] ? std::string(host) : std::string("proxbase");
  // The tablet reaches the robot by its name, its mDNS name (name.local) or an address.
  std::vector<std::string> names = {name, name + ".local", "localhost"};
  std::vector<std::string> ips = {"127.0.0.1"};
  for (const auto& a : addresses) {
    if (a == "0.0.0.0") {
      // Serving on every interface: every IPv4 address the robot has now (a later DHCP lease
      // with another address needs a new certificate: remove <state>/tls).
      for (const auto& own : host_ipv4_addresses())
        if (std::find(ips.begin(), ips.end(), own) == ips.end()) ips.push_back(own);
    } else if (a != "127.0.0.1" && !a.empty()) {
      ips.push_back(a);
    }
  }
  pki::make_tls_certificate(cert, key, names, ips);
  std::printf("proxbase-companion: made a TLS certificate for %s (%s); the tablet accepts it once\n",
              names.front().c_str(), cert.c_str());
  return {cert, key};
}

class Companion::Impl : public session::VirtualPerson {
 public:
  explicit Impl(CompanionOptions o)
      : o_(std::move(o)),
        config_(daemon::load_config(o_.config_path, o_.overrides)),
        domain_(o_.domain.value_or(static_cast<std::uint32_t>(config_.dds_domain))),
        participant_((comms::use_default_config_if_unset(), domain_),
                     daemon::dds_security(config_, o_.identity)),
        stop_(participant_, {.source = kPersonSource, .liveliness = comms::StopPublisher::Liveliness::kByCaller}),
        answers_(participant_),
        states_(participant_),
        radius_(participant_),
        prompts_(participant_),
        poses_(participant_),
        rooms_(participant_),
        pairing_(o_.state_dir / "pairing.json"),
        questions_(pp::load_question_set(o_.questions_path)) {
    std::filesystem::create_directories(o_.state_dir);
    { pp::PreferenceStore check(o_.store_path); }  // creates / migrates, refuses a newer one
    if (o_.web.tls && (o_.web.cert_file.empty() || o_.web.key_file.empty())) {
      std::tie(o_.web.cert_file, o_.web.key_file) = ensure_tls_certificate(o_.state_dir, {o_.web.address});
    }
    if (!config_.dds_security) {
      std::fprintf(stderr, "proxbase-companion: WARNING: DDS Security is OFF (dds.security: off)\n");
    }
    general_profile_ = model_profile(o_.general_model, &general_version_);
    // The server first (it may refuse: port in use); what it hands the worker waits in the
    // worker's queue until the worker runs.
    web_ = std::make_unique<WebServer>(
        o_.web, WebHandlers{[this](ClientId c, const ClientInfo& i) { on_open(c, i); },
                            [this](ClientId c, std::string_view t, bool binary) { on_message(c, t, binary); },
                            [this](ClientId c) { on_close(c); }, [this] { on_tick(); }});
    worker_io_.post([this] { watch_pairing_file(); });
    worker_thread_ = std::thread([this] {
      yield_to_the_stop_path();
      worker_io_.run();
    });
  }

  ~Impl() override {
    cancel_ = true;
    answer_cv_.notify_all();
    if (web_) web_->stop();  // no handler runs after this
    worker_guard_.reset();
    worker_io_.stop();
    if (worker_thread_.joinable()) worker_thread_.join();
    if (session_thread_.joinable()) session_thread_.join();
  }

  WebServerStats web_stats() const { return web_->stats(); }
  void run_on_io_thread_for_testing(std::function<void()> fn) { web_->post(std::move(fn)); }
  void run_on_worker_for_testing(std::function<void()> fn) { worker_io_.post(std::move(fn)); }

  unsigned short port() const noexcept { return web_->port(); }

  int run(const std::atomic<bool>& stop) {
    std::printf("proxbase-companion: serving %s://%s:%u/ (DDS domain %u as '%s')\n",
                o_.web.tls ? "https" : "http", o_.web.address.c_str(), port(), domain_,
                o_.identity.c_str());
    std::fflush(stdout);
    auto next_state = Clock::now();
    while (!stop.load()) {
      std::this_thread::sleep_for(20ms);
      poll_dds();
      if (Clock::now() >= next_state) {
        next_state += 100ms;
        web_->broadcast(state_message().dump());
      }
    }
    return 0;
  }

  // --- session::VirtualPerson (the session thread) -------------------------------------------
  // approach_started and robot_at both run on the session thread: virtual_bearing_ is its own.
  void approach_started(int index, double bearing, double start_m) override {
    play_fetch(index, bearing, start_m);
    virtual_stop_ = false;
    virtual_bearing_ = bearing;
  }

  // The study's activity, before each virtual approach: the household object appears somewhere
  // in the room, the virtual robot drives there, takes it and goes to where the approach starts.
  // Positions are polar about the person (m, and bearing in degrees CCW from their facing, as
  // virtual_robot). Nothing is measured here: a Stop meanwhile (sent to the base as always)
  // makes the robot wait kFetchPauseOnStop where it is. A cancelled session ends it at once.
  void play_fetch(int index, double bearing, double start_m) {
    constexpr double kFetchSpeedMps = 1.0, kObjectMinM = 2.0, kObjectMaxM = 2.8;
    constexpr double kObjectMinApartDeg = 45.0;  // the object is not on the approach's own line
    constexpr auto kFetchPauseOnStop = std::chrono::milliseconds(1500);
    std::mt19937 rng(static_cast<std::uint32_t>(std::time(nullptr)) + static_cast<std::uint32_t>(index) * 7919u);
    const double approach_deg = rad_to_deg(-bearing);
    double object_deg = approach_deg;
    while (std::abs(wrap_angle(deg_to_rad(object_deg - approach_deg))) < deg_to_rad(kObjectMinApartDeg))
      object_deg = std::uniform_real_distribution<double>(-150.0, 150.0)(rng);
    const double object_m = std::uniform_real_distribution<double>(kObjectMinM, kObjectMaxM)(rng);
    auto send_robot = [&](std::pair<double, double> p, bool carrying) {
      send_to_paired(json{{"type", "virtual_robot"}, {"distance_m", std::hypot(p.first, p.second)},
                          {"bearing_deg", rad_to_deg(std::atan2(p.first, p.second))}, {"fetching", true},
                          {"carrying", carrying}});
    };
    send_to_paired(json{{"type", "virtual_object"}, {"distance_m", object_m}, {"bearing_deg", object_deg}});
    const std::pair<double, double> legs[2] = {left_ahead(object_m, object_deg), left_ahead(start_m, approach_deg)};
    auto at = virtual_robot_xy_;
    const double dt = std::chrono::duration<double>(session::kVirtualTick).count();
    for (int leg = 0; leg < 2; ++leg) {
      const auto to = legs[leg];
      while (true) {
        if (cancel_) return;
        if (virtual_stop_.exchange(false)) {
          for (auto waited = std::chrono::milliseconds(0); waited < kFetchPauseOnStop && !cancel_;
               waited += session::kVirtualTick)
            std::this_thread::sleep_for(session::kVirtualTick);
        }
        const double dx = to.first - at.first, dy = to.second - at.second, left = std::hypot(dx, dy);
        const double step = kFetchSpeedMps * dt;
        if (left <= step) {
          at = to;
          send_robot(at, leg == 1);
          break;
        }
        at = {at.first + dx * step / left, at.second + dy * step / left};
        send_robot(at, leg == 1);
        std::this_thread::sleep_for(session::kVirtualTick);
      }
    }
  }
  void robot_at(double d) override {
    virtual_robot_xy_ = left_ahead(d, rad_to_deg(-virtual_bearing_));
    send_to_paired(json{{"type", "virtual_robot"}, {"distance_m", d},
                        {"bearing_deg", rad_to_deg(-virtual_bearing_)}});
  }
  bool take_stop() override { return virtual_stop_.exchange(false); }
  std::optional<int> ask(const pp::DialogueItem& item, int index) override {
    std::unique_lock lock(mutex_);
    const std::uint32_t id = ++virtual_prompt_id_;
    pending_answer_.reset();
    send_to_paired(json{{"type", "prompt"}, {"prompt_id", id}, {"trial_id", index + 1},
                        {"object", item.object}, {"question", item.question},
                        {"answers", {item.answers[0], item.answers[1]}}, {"virtual", true}});
    virtual_prompt_open_ = id;
    // cancel_ is set without this mutex (the I/O thread takes none): look again now and then.
    while (!pending_answer_.has_value() && !cancel_.load()) answer_cv_.wait_for(lock, 100ms);
    virtual_prompt_open_ = 0;
    if (!pending_answer_) return std::nullopt;
    return *pending_answer_;
  }

 private:
  // What the I/O thread knows of a WebSocket client: its own, touched by no other thread.
  struct IoClient {
    std::string address;
    bool paired = false;
    Clock::time_point last_seen = Clock::now();
    Clock::time_point last_pair_attempt{};
    TokenBucket requests{kMessagesPerSecond, kMessageBurst};  // Stop and ping aside
    Clock::time_point last_throttled_reply{};
  };
  // The one person's Stop source (SessionOptions::person_stop_source); the others' Stops are
  // someone else's.
  static constexpr const char* kPersonSource = "tablet";
  static constexpr const char* kOtherTabletSource = "tablet-other";
  static constexpr const char* kBrowserSource = "browser";
  static constexpr const char* kStalledSource = "companion-stalled";
  static constexpr const char* kLinkLostSource = "link-lost";  // SessionOptions::link_loss_source
  static constexpr const char* kPairedOnly = "only a paired tablet may do that; Stop works everywhere";
  static constexpr double kMessageBurst = 40, kMessagesPerSecond = 20;
  static constexpr int kMaxQueuedJobs = 64;
  static constexpr auto kPairInterval = 500ms;  // pairing attempts per connection: two a second at most

  // --- web side: the web server's I/O thread. The Stop path lives here, and nothing here waits
  // on anything: no lock of the companion's, no file, no store, no other thread. The rest of a
  // message's work is handed to the worker (worker_io_), whose answers come back by
  // web_->send / web_->post. ------------------------------------------------------------------
  void on_open(ClientId c, const ClientInfo& info) { io_clients_[c].address = info.address; }

  void on_close(ClientId c) {
    io_clients_.erase(c);
    if (c == controller_.load() && approach_active_.load()) link_lost_io("the tablet's page was closed");
    worker_io_.post([this, c] { worker_paired_.erase(c); });
  }

  void reply(ClientId c, const json& j) { web_->send(c, j.dump()); }

  // What a session shows (where the approach is, the object, the question, how it ended) goes to
  // paired tablets only. Every other browser has the read-only view: the robot's state (the 10 Hz
  // `state`) and Stop. From any thread.
  void send_to_paired(const json& j) {
    web_->post([this, text = j.dump()] {
      for (const auto& [id, st] : io_clients_)
        if (st.paired) web_->send(id, text);
    });
  }

  void on_message(ClientId c, std::string_view text, bool binary) noexcept {
    try {
      const auto it = io_clients_.find(c);
      if (it == io_clients_.end()) return;
      IoClient& st = it->second;
      if (binary) {
        reply(c, {{"type", "error"}, {"message", "binary frames are not messages"}});
        return;
      }
      auto parsed = parse_message(text);
      // Stop first, from anyone, before anything that could fail or wait.
      if (parsed.message && parsed.message->type == MessageType::kStop) {
        st.last_seen = Clock::now();
        stop_from(c, st);
        return;
      }
      if (!parsed.message) {
        // A stranger learns nothing of the fields of what it may not send anyway.
        const bool stranger = parsed.spec && parsed.spec->needs_pairing && !st.paired;
        reply(c, {{"type", "error"}, {"message", stranger ? kPairedOnly : parsed.error}});
        return;
      }
      Message& m = *parsed.message;
      st.last_seen = Clock::now();
      if (m.type == MessageType::kPing) return;
      if (!st.requests.take()) {
        throttled_reply(c, st, {{"type", "error"}, {"message", "too many messages; slow down (Stop always works)"}});
        return;
      }
      if (m.spec->needs_pairing && !st.paired) {
        reply(c, {{"type", "error"}, {"message", kPairedOnly}});
        return;
      }
      if (m.type == MessageType::kCancelSession) {
        cancel_ = true;  // at once: a session thread stuck elsewhere sees it on its next look
        answer_cv_.notify_all();
        return;
      }
      if (m.type == MessageType::kPair) {
        const auto now = Clock::now();
        if (now - st.last_pair_attempt < kPairInterval) {
          throttled_reply(c, st, {{"type", "pair_refused"}, {"message", "Wait a moment, then type the code again."}});
          return;
        }
        st.last_pair_attempt = now;
      }
      to_worker(c, st, std::move(m));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "proxbase-companion: message from client %llu: %s\n",
                   static_cast<unsigned long long>(c), e.what());
    }
  }

  // The Stop: published before anything else is done with the message, then acked. The person's
  // (the session's tablet, or a paired one outside a session) is the session's to learn from; the
  // others' are Stops all the same, named as someone else's.
  void stop_from(ClientId c, const IoClient& st) {
    const bool running = session_running_.load();
    const char* source = st.paired ? ((!running || c == controller_.load()) ? kPersonSource : kOtherTabletSource)
                                   : kBrowserSource;
    const bool sent = stop_.stop(source);  // a sample renews the lease too
    if (std::string_view(source) == kPersonSource) virtual_stop_ = true;
    reply(c, {{"type", "stop_ack"}, {"sent", sent}});
  }

  // A refusal for going too fast: a flood of them gets one answer a second.
  void throttled_reply(ClientId c, IoClient& st, const json& j) {
    const auto now = Clock::now();
    if (now - st.last_throttled_reply < 1s) return;
    st.last_throttled_reply = now;
    reply(c, j);
  }

  void to_worker(ClientId c, const IoClient& st, Message m) {
    if (queued_jobs_.load() >= kMaxQueuedJobs) {
      reply(c, {{"type", "error"}, {"message", "the robot is busy; try again in a moment"}});
      return;
    }
    ++queued_jobs_;
    worker_io_.post([this, c, address = st.address, m = std::move(m)] {
      --queued_jobs_;
      try {
        handle(c, address, m);
      } catch (const std::exception& e) {
        reply(c, {{"type", "error"}, {"message", e.what()}});
      }
    });
  }

  // Every on_tick (the I/O thread's own timer): the proof that this thread, the one that would
  // carry a Stop, is alive: the Stop writer's liveliness (the daemon's dead-man) and the
  // caller's watchdog (systemd's); then the fail-safe link.
  //
  // A loop that was stalled for longer than the lease has let it lapse: the daemon's dead-man has
  // latched the base, and a lapsed writer's liveliness comes back only with a sample (Cyclone
  // does not revive it on an assertion). So the loop, back, sends a Stop of its own
  // (kStalledSource): it says why the base stopped, renews the lease, and leaves the latch for a
  // person to release.
  void on_tick() {
    const auto now = Clock::now();
    const auto lease = std::chrono::duration_cast<Clock::duration>(stop_.lease());
    if (now - last_alive_ >= lease / 4) {
      if (now - last_alive_ > lease) {
        const double ms = std::chrono::duration<double, std::milli>(now - last_alive_).count();
        const bool sent = stop_.stop(kStalledSource);
        std::fprintf(stderr,
                     "proxbase-companion: the Stop loop was stalled for %.0f ms (lease %.0f ms): the daemon's "
                     "dead-man has stopped the base; Stop '%s' %s\n",
                     ms, std::chrono::duration<double, std::milli>(lease).count(), kStalledSource,
                     sent ? "sent" : "NOT sent");
        virtual_stop_ = true;
      }
      last_alive_ = now;
      stop_.assert_alive();
      if (o_.on_alive) o_.on_alive();
    }
    watch_link();
  }

  // The fail-safe link: mid-approach, the session's tablet must keep talking.
  void watch_link() {
    if (!approach_active_.load()) return;
    const auto it = io_clients_.find(controller_.load());
    if (it == io_clients_.end()) {
      link_lost_io("the tablet's connection closed");
      return;
    }
    const double quiet = std::chrono::duration<double>(Clock::now() - it->second.last_seen).count();
    if (quiet > o_.link_timeout_s) {
      char why[128];
      std::snprintf(why, sizeof why, "no word from the tablet for %.1f s (Wi-Fi or a closed lid?)", quiet);
      link_lost_io(why);
    }
  }

  void link_lost_io(const std::string& why) {
    const bool sent = stop_.stop(kLinkLostSource);
    virtual_stop_ = true;
    cancel_ = true;
    approach_active_ = false;
    answer_cv_.notify_all();
    std::fprintf(stderr, "proxbase-companion: fail-safe link: %s: Stop %s\n", why.c_str(), sent ? "sent" : "NOT sent");
    worker_io_.post([this, why] {
      std::lock_guard lock(mutex_);
      link_notice_ = "The robot stopped because the tablet lost its connection during the approach: " + why + ".";
    });
  }

  // --- the worker thread: everything of a message but the Stop -----------------------------------
  // Pairing was checked on the I/O thread, before the message was handed here.
  void handle(ClientId c, const std::string& address, const Message& m) {
    const json& b = m.body;
    switch (m.type) {
      case MessageType::kHello: hello(c, b.at("token").get<std::string>()); break;
      case MessageType::kPair: pair(c, b.at("code").get<std::string>(), b.at("device").get<std::string>(), address); break;
      case MessageType::kReset:
        // During a session the session releases the base itself, after each stop's question.
        if (session_running_) throw std::runtime_error("a session is running; it lets the robot move again itself");
        reply(c, {{"type", "reset_ack"}, {"sent", stop_.reset()}});
        break;
      case MessageType::kAddPerson: add_person(c, b.at("name").get<std::string>()); break;
      case MessageType::kStartSession: start_session(c, b); break;
      case MessageType::kAnswer: answer(b); break;
      case MessageType::kSus: sus(c, b); break;
      case MessageType::kComfort: reply(c, comfort_message(b.at("person").get<std::string>())); break;
      case MessageType::kAckNotice: {
        std::lock_guard lock(mutex_);
        link_notice_.clear();
        break;
      }
      case MessageType::kPersonalize: start_personalize(c, b.at("person").get<std::string>()); break;
      case MessageType::kReactionTest: reaction_test(c, b); break;
      case MessageType::kStop:
      case MessageType::kPing:
      case MessageType::kCancelSession: break;  // the I/O thread's
    }
  }

  // The pairing's verdict for a client, on the I/O thread (its own state) and here (for
  // revocations).
  void set_paired(ClientId c, const std::string& token) {
    const bool ok = !token.empty();
    if (ok) worker_paired_[c] = PairingStore::token_hash(token);
    else worker_paired_.erase(c);
    web_->post([this, c, ok] {
      if (auto it = io_clients_.find(c); it != io_clients_.end()) it->second.paired = ok;
    });
  }

  void hello(ClientId c, const std::string& token) {
    bool ok = false;
    try {
      ok = pairing_.is_paired(token);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "proxbase-companion: pairing: %s\n", e.what());
      reply(c, {{"type", "error"}, {"message", "pairing is unavailable just now; Stop works"}});
    }
    set_paired(c, ok ? token : std::string());
    if (ok) {
      std::lock_guard lock(mutex_);
      // The tablet that ran the session is back: it continues to watch the link.
      if (session_running_ && token == controller_token_) controller_ = c;
    }
    reply(c, welcome(ok));
  }

  void pair(ClientId c, const std::string& code, const std::string& device, const std::string& address) {
    PairingStore::Refusal why = PairingStore::Refusal::kNone;
    const auto token = pairing_.redeem(code, device.empty() ? "tablet" : device, address, &why);
    if (!token) {
      std::fprintf(stderr, "proxbase-companion: pairing refused from %s (%s)\n", address.c_str(),
                   why == PairingStore::Refusal::kAddressBlocked ? "too many wrong codes from there" : "a wrong, used or expired code");
      reply(c, {{"type", "pair_refused"},
                {"message", why == PairingStore::Refusal::kAddressBlocked
                                ? "Too many wrong codes from this device. Make a new code on the robot."
                                : "That code is not valid. Ask for a new one."}});
      return;
    }
    set_paired(c, *token);
    reply(c, {{"type", "paired"}, {"token", *token}});
    reply(c, welcome(true));
  }

  // Revocations: `proxbase-companion unpair` (another process) rewrites the pairing file; a
  // tablet no longer in it is unpaired and its connections closed at once.
  void watch_pairing_file() {
    struct stat st {};
    const bool exists = ::stat(pairing_.file().c_str(), &st) == 0;
    const auto signature = std::make_tuple(exists, st.st_ino, st.st_size, st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
    if (signature != pairing_signature_ && !worker_paired_.empty()) {
      try {
        const auto hashes = pairing_.paired_token_hashes();
        std::vector<ClientId> revoked;
        for (const auto& [c, hash] : worker_paired_)
          if (std::find(hashes.begin(), hashes.end(), hash) == hashes.end()) revoked.push_back(c);
        for (const ClientId c : revoked) {
          std::fprintf(stderr, "proxbase-companion: a tablet was unpaired: its connection is closed\n");
          set_paired(c, std::string());
          web_->close(c);
        }
        pairing_signature_ = signature;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "proxbase-companion: pairing: %s\n", e.what());
      }
    } else {
      pairing_signature_ = signature;
    }
    pairing_timer_.expires_after(kPairingPoll);
    pairing_timer_.async_wait([this](boost::system::error_code ec) {
      if (!ec) watch_pairing_file();
    });
  }

  json people() const {
    pp::PreferenceStore store(o_.store_path);
    json list = json::array();
    for (const auto& p : store.persons()) {
      // The latest valid reaction-time test is the one the labels use; null: not measured yet
      // (the app names the prior, welcome's reaction_time_prior_s).
      const auto reaction = store.latest_reaction_test(p.id);
      list.push_back({{"id", p.external_id},
                      {"name", p.display_name.empty() ? p.external_id : p.display_name},
                      {"trials", store.trials_for_person(p.id).size()},
                      {"reaction_time_s", reaction ? json(reaction->reaction_time_s) : json(nullptr)}});
    }
    return list;
  }

  json welcome(bool paired) {
    json list = json::array();
    if (paired) {
      try {
        list = people();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "proxbase-companion: the store: %s\n", e.what());
      }
    }
    std::lock_guard lock(mutex_);
    return {{"type", "welcome"},
            {"paired", paired},
            {"people", list},
            {"session_running", session_running_.load()},
            {"link_notice", link_notice_},
            {"link_timeout_s", o_.link_timeout_s},
            {"reaction_taps", pp::kReactionTaps},
            {"reaction_max_taps", kMaxReactionTaps},
            {"reaction_time_prior_s", pp::kReactionTimePriorS}};
  }

  void add_person(ClientId c, const std::string& name) {  // name: validated (1 to 31 code points)
    std::string id;
    for (char ch : name) {
      if (std::isalnum(static_cast<unsigned char>(ch))) id += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    }
    if (id.empty()) id = "person";
    pp::PreferenceStore store(o_.store_path);
    const std::string base = id;
    for (int k = 2; store.find_person(id); ++k) id = base + std::to_string(k);
    store.ensure_person(id, name);
    reply(c, {{"type", "people"}, {"people", people()}, {"added", id}});
  }

  // The session thread is joined only once it said it is done (session_running_ false is its
  // last act), so this never waits on a session; a burst of starts and cancels gets "still
  // ending" until it is.
  void claim_session_thread() {
    if (session_running_) throw std::runtime_error("a session is running; wait until it has ended");
    if (session_thread_.joinable()) session_thread_.join();
  }

  void start_session(ClientId c, const json& m) {  // m: validated
    claim_session_thread();
    const std::string person = m.at("person").get<std::string>();
    const std::string condition = m.at("condition").get<std::string>();
    const std::string sampler = m.at("sampler").get<std::string>();
    const int trials = m.at("trials").get<int>();
    {
      std::lock_guard lock(mutex_);
      controller_token_ = m.at("token").get<std::string>();
    }
    cancel_ = false;
    controller_ = c;
    session_running_ = true;
    session_thread_ = std::thread([this, person, condition, sampler, trials] {
      yield_to_the_stop_path();
      run_session(person, condition, sampler, trials);
    });
  }

  // The study's two ways of choosing bearings: random sampling, or active transfer learning
  // (the bearings least like SocNav1's dev scenes in this room, from the installed training
  // domain file: no data set on a robot).
  std::unique_ptr<pp::BearingSampler> make_sampler(const std::string& name) {
    const auto seed = static_cast<std::uint64_t>(std::time(nullptr));
    if (name == "rs") return pp::make_random_sampler({}, seed);
    pp::AtlSampler::Options options;
    options.seed = seed;
    return std::make_unique<pp::AtlSampler>(room_scene(), pp::load_training_domain(o_.training_domain),
                                            options);
  }

  void run_session(const std::string& person, const std::string& condition,
                   const std::string& sampler_name, int trials) {
    std::string end = "completed";
    std::fprintf(stderr, "proxbase-companion: session for '%s' (%s, %s, %d trials) starting\n", person.c_str(),
                 condition.c_str(), sampler_name.c_str(), trials);
    try {
      pp::PreferenceStore store(o_.store_path);
      auto sampler = make_sampler(sampler_name);
      session::SessionOptions so;
      so.person = person;
      so.trials = trials;
      so.start_distance_m = o_.start_distance_m;
      so.speed_mps = o_.speed_mps;
      so.min_distance_m = o_.min_distance_m;
      so.answer_timeout = std::chrono::hours(24);  // no time limit on answers
      so.source = "tablet";
      so.person_stop_source = kPersonSource;
      so.link_loss_source = kLinkLostSource;
      so.cancel = &cancel_;
      so.virtual_decel_mps2 = config_.decel;
      if (condition != "virtual") so.room = room_scene();  // each approach starts as far as it allows
      so.before_approach = [&](int i, double bearing, double start_m) {
        send_to_paired(json{{"type", "trial"}, {"k", i + 1}, {"n", trials}, {"condition", condition},
                            {"bearing_deg", rad_to_deg(-bearing)}, {"start_m", start_m}});
        return true;
      };
      so.object_fetched = [&](int i, const pp::DialogueItem& item) {
        send_to_paired(json{{"type", "object"}, {"k", i + 1}, {"object", item.object}});
      };
      so.approach_sent = [&](int) {
        // The link is watched from now, counted from now (the I/O thread's own clock of the tablet).
        web_->post([this] {
          if (auto it = io_clients_.find(controller_.load()); it != io_clients_.end()) it->second.last_seen = Clock::now();
          if (!cancel_) approach_active_ = true;
        });
      };
      const auto progress = [&](const session::SessionTrialReport& r) {
        web_->post([this] { approach_active_ = false; });
        send_to_paired(json{{"type", "trial_result"}, {"k", r.index + 1}, {"n", r.planned},
                            {"source", pp::to_string(r.source)},
                            {"stop_distance_m", r.stop_distance_m ? json(*r.stop_distance_m) : json(nullptr)},
                            {"answer", r.answer}});
      };
      session::SessionResult result;
      if (condition == "virtual") {
        result = session::run_virtual_session(store, *sampler, questions_, so, room_scene(), *this, progress);
      } else {
        result = session::run_session(participant_, store, *sampler, questions_, so, progress);
      }
      end = result.end_reason;
    } catch (const std::exception& e) {
      end = std::string("error: ") + e.what();
    }
    web_->post([this] { approach_active_ = false; });
    std::fprintf(stderr, "proxbase-companion: session for '%s' ended: %s\n", person.c_str(), end.c_str());
    send_to_paired(json{{"type", "session_end"}, {"reason", end}});
    session_running_ = false;  // the last act: the worker may join this thread now
  }

  // The room and person the daemon sees, for the virtual condition's scene.
  proxemics::Scene room_scene() {
    std::lock_guard lock(mutex_);
    proxemics::Vec2 world[msg::kRoomMaxVertices];
    const int n = static_cast<int>(std::min<std::uint32_t>(room_.vertex_count, msg::kRoomMaxVertices));
    if (n < 3) return pp::rectangular_room_scene(-3.5, -2.5, 3.5, 2.5, {0.0, 0.0}, 0.0);
    for (int i = 0; i < n; ++i) world[i] = {room_.vertices[i].x, room_.vertices[i].y};
    const proxemics::WorldPose p{pose_.x, pose_.y, pose_.yaw};
    return proxemics::scene_from_world(p, p, proxemics::scene_room_from_world(world, n));
  }

  void answer(const json& m) {  // validated
    const auto prompt = m.at("prompt_id").get<std::uint32_t>();
    const int choice = m.at("choice").get<int>();
    {
      std::lock_guard lock(mutex_);
      if (virtual_prompt_open_ != 0 && prompt == virtual_prompt_open_) {
        pending_answer_ = choice;
        answer_cv_.notify_all();
        return;
      }
    }
    msg::SessionAnswer a{};
    a.stamp = comms::now_stamp();
    a.trial_id = m.at("trial_id").get<std::uint32_t>();
    a.prompt_id = prompt;
    a.answer_index = static_cast<std::int8_t>(choice);  // validated: 0 or 1
    comms::set_string(a.source, "tablet");
    answers_.write(a);
  }

  void sus(ClientId c, const json& m) {  // validated: 10 answers of 1 to 5
    const std::string person = m.at("person").get<std::string>();
    const auto& a = m.at("answers");
    pp::SusAnswers answers{};
    for (std::size_t i = 0; i < 10; ++i) answers[i] = a[i].get<int>();
    pp::PreferenceStore store(o_.store_path);
    const auto who = store.find_person(person);
    if (!who) throw std::invalid_argument("unknown person '" + person + "'");
    const auto sessions = store.sessions_for_person(who->id);
    std::optional<std::int64_t> session;
    if (!sessions.empty()) session = sessions.back().id;
    store.record_sus(who->id, session, answers);
    reply(c, {{"type", "sus_recorded"}, {"score", pp::sus_score(answers)}});
  }

  // The reaction-time task's taps (s, measured on the tablet; validated: 1 to kMaxReactionTaps
  // finite numbers): summarised (anticipations, lapses and outliers dropped), stored when valid,
  // and shown back tap by tap. An invalid test stores nothing: the person's last valid one (or
  // the prior) stands.
  static_assert(2 * pp::kReactionTaps <= static_cast<int>(kMaxReactionTaps),
                "the schema must let the task ask every tap again once");
  void reaction_test(ClientId c, const json& m) {
    const std::string person = m.at("person").get<std::string>();
    std::vector<double> taps;
    for (const auto& t : m.at("taps_s")) taps.push_back(t.get<double>());
    pp::PreferenceStore store(o_.store_path);
    const auto who = store.find_person(person);
    if (!who) throw std::invalid_argument("unknown person '" + person + "'");
    const auto summary = pp::summarise_reaction_taps(taps);
    // Why each tap counted or not, for the person's list of their taps.
    json kept = json::array(), why = json::array();
    for (std::size_t i = 0; i < taps.size(); ++i) {
      kept.push_back(static_cast<bool>(summary.kept[i]));
      if (summary.kept[i]) why.push_back("counted");
      else if (!std::isfinite(taps[i]) || taps[i] > pp::kMaxPlausibleReactionS) why.push_back("too_late");
      else if (taps[i] < pp::kMinPlausibleReactionS) why.push_back("too_early");
      else why.push_back(summary.reaction_time_s ? "unlike_the_others" : "too_few_counted");
    }
    json out = {{"type", "reaction_recorded"},
                {"person", person},
                {"taps_s", taps},
                {"kept", kept},
                {"why", why},
                {"valid", summary.reaction_time_s.has_value()},
                {"reaction_time_s", nullptr}};
    if (summary.reaction_time_s) {
      store.record_reaction_test(who->id, taps, summary.kept, *summary.reaction_time_s);
      out["reaction_time_s"] = *summary.reaction_time_s;
      std::fprintf(stderr, "proxbase-companion: reaction test for '%s': %.3f s from %zu taps\n", person.c_str(),
                   *summary.reaction_time_s, taps.size());
    } else {
      out["message"] = "Some taps were too early or too late; let's try again";
      std::fprintf(stderr, "proxbase-companion: reaction test for '%s': not valid (%zu taps)\n", person.c_str(),
                   taps.size());
    }
    reply(c, out);
    if (summary.reaction_time_s) reply(c, {{"type", "people"}, {"people", people()}});
  }

  // Where this person's fine-tuned model goes: their own file among the per-person models the
  // daemon loads for them (model.people_dir), else --model-out (one model for the home).
  std::filesystem::path personal_model_path(const std::string& person) const {
    if (!config_.model_people_dir.empty()) {
      const auto own = install::person_model(config_.model_people_dir, person);
      if (!own) {
        throw std::invalid_argument("person id '" + person + "' cannot name a model folder (" +
                                    install::kPersonIdRule + ")");
      }
      return *own;
    }
    if (o_.model_out.empty()) {
      throw std::runtime_error("personalising is not set up on this robot (model.people_dir or --model-out)");
    }
    return o_.model_out;
  }

  void start_personalize(ClientId c, const std::string& person) {
    const std::filesystem::path target = personal_model_path(person);
    claim_session_thread();
    session_running_ = true;
    session_thread_ = std::thread([this, c, person, target] {
      yield_to_the_stop_path();
      json out;
      try {
        pp::PreferenceStore store(o_.store_path);
        const auto base = proxemics::load_model_file(o_.general_model);
        std::filesystem::create_directories(target.parent_path());
        pp::PersonalizeOptions options;
        options.fine_tune.gate = daemon::model_gate(config_);  // what the daemon will accept
        const auto r = pp::personalize_person(store, person, base, std::nullopt, target, options);
        out = {{"type", "personalized"}, {"model_version", r.model.model_version_id}};
      } catch (const std::exception& e) {
        out = {{"type", "error"}, {"message", std::string("personalise: ") + e.what()}};
      }
      web_->send(c, out.dump());
      session_running_ = false;  // the last act: the worker may join this thread now
    });
  }

  // A model's comfort profile for a person at the origin of the default room (the general one
  // is the baseline of the comfort picture); empty, with a log line, when it cannot be had.
  std::vector<double> model_profile(const std::filesystem::path& file, std::uint32_t* version) const {
    std::vector<double> out;
    try {
      const auto model = proxemics::load_model_file(file);
      auto engine = std::make_unique<proxemics::DefaultEngine>();
      std::string error;
      if (!engine->load(model, &error)) throw std::runtime_error(error);
      proxemics::ComfortPredictor predictor;
      if (!predictor.configure(daemon::comfort_config(config_), &error)) throw std::runtime_error(error);
      const auto room = pp::rectangular_room_scene(-3.5, -2.5, 3.5, 2.5, {0.0, 0.0}, 0.0);
      proxemics::ComfortProfile scratch;
      float radius[proxemics::kProfileBearings];
      proxemics::comfort_profile_in_world(predictor, *engine, {0.0, 0.0, 0.0}, room.room, scratch, radius);
      for (float r : radius) out.push_back(r);
      *version = model.model_version_id;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "proxbase-companion: no comfort profile of %s: %s\n", file.c_str(), e.what());
    }
    return out;
  }

  // This person's comfort picture: the profile the daemon last published from THEIR model
  // (ComfortRadius.model_owner). When their own model file is newer than that (they have not been
  // in front of the robot since it learned) or the daemon never ran it, that file's profile in
  // the default room; with no model of their own, none, and the app says so. Never another
  // person's profile, nor the general model's passed off as theirs.
  json comfort_message(const std::string& person) {
    json profile = json::array();
    std::string source = "none";
    std::uint32_t version = 0;
    {
      std::lock_guard lock(mutex_);
      if (const auto it = radius_by_owner_.find(person); !person.empty() && it != radius_by_owner_.end()) {
        for (float r : it->second.profile) profile.push_back(r);
        version = it->second.model_version;
        source = "robot";
      }
    }
    if (!person.empty() && !config_.model_people_dir.empty()) {
      const auto own = install::person_model(config_.model_people_dir, person);
      std::error_code ec;
      if (own && std::filesystem::exists(*own, ec)) {
        std::uint32_t v = 0;
        const auto from_file = model_profile(*own, &v);
        if (!from_file.empty() && (source == "none" || v > version)) {
          profile = from_file;
          source = "model_file";
          version = v;
        }
      }
    }
    return {{"type", "comfort"},
            {"general", general_profile_},
            {"general_version", general_version_},
            {"person", profile},
            {"person_id", person},
            {"person_source", source},
            {"person_version", version}};
  }

  // --- DDS side (the run() thread) -------------------------------------------------------------
  void poll_dds() {
    msg::BaseState b{};
    msg::ComfortRadius r{};
    msg::SessionPrompt p{};
    msg::PersonPose pose{};
    msg::Room room{};
    std::vector<json> prompts;
    {
      std::lock_guard lock(mutex_);
      while (states_.take(b)) base_ = b, have_base_ = true;
      while (radius_.take(r)) {
        if (r.flags & proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PROFILE_VALID)
          radius_by_owner_[std::string(comms::get_string(r.model_owner))] = r;
      }
      while (poses_.take(pose)) pose_ = pose;
      while (rooms_.take(room)) room_ = room;
    }
    while (prompts_.take(p)) {
      if (p.prompt_id == 0) continue;
      prompts.push_back({{"type", "prompt"}, {"prompt_id", p.prompt_id}, {"trial_id", p.trial_id},
                         {"object", comms::get_string(p.object)}, {"question", comms::get_string(p.question)},
                         {"answers", {comms::get_string(p.answers[0]), comms::get_string(p.answers[1])}}});
    }
    for (const auto& j : prompts) send_to_paired(j);
  }

  json state_message() {
    std::lock_guard lock(mutex_);
    json room = json::array();
    for (std::uint32_t i = 0; i < std::min<std::uint32_t>(room_.vertex_count, msg::kRoomMaxVertices); ++i) {
      room.push_back({room_.vertices[i].x, room_.vertices[i].y});
    }
    json j = {{"type", "state"},
              {"base_seen", have_base_},
              {"person", {{"x", pose_.x}, {"y", pose_.y}, {"yaw", pose_.yaw}}},
              {"room", room},
              {"session_running", session_running_.load()},
              {"link_notice", link_notice_}};
    if (have_base_) {
      j["base"] = {{"x", base_.pose.x}, {"y", base_.pose.y}, {"yaw", base_.pose.theta},
                   {"mode", base_.mode}, {"latched", base_.stop_latched},
                   {"stop_reason", base_.stop_reason}, {"person_distance", base_.person_distance}};
    }
    return j;
  }

  CompanionOptions o_;
  control::RobotConfig config_;
  std::uint32_t domain_;
  comms::Participant participant_;
  comms::StopPublisher stop_;
  comms::Writer<msg::SessionAnswer> answers_;
  comms::Reader<msg::BaseState> states_;
  comms::Reader<msg::ComfortRadius> radius_;
  comms::Reader<msg::SessionPrompt> prompts_;
  comms::Reader<msg::PersonPose> poses_;
  comms::Reader<msg::Room> rooms_;
  PairingStore pairing_;
  std::vector<pp::DialogueItem> questions_;
  std::vector<double> general_profile_;
  std::uint32_t general_version_ = 0;

  // The I/O thread's own (no lock): its clients and when it last proved itself alive.
  std::map<ClientId, IoClient> io_clients_;
  Clock::time_point last_alive_ = Clock::now();  // the StopPublisher asserted at construction
  // Between the threads, lock-free: the session's tablet, whether an approach is under way (the
  // link watch), whether a session (or personalising) holds the session thread.
  std::atomic<ClientId> controller_{0};
  std::atomic<bool> approach_active_{false};
  std::atomic<bool> session_running_{false};
  std::atomic<int> queued_jobs_{0};
  // The worker's own: paired clients by token hash (revocations), the pairing file last seen.
  static constexpr auto kPairingPoll = 200ms;
  std::map<ClientId, std::string> worker_paired_;
  std::tuple<bool, ino_t, off_t, time_t, long> pairing_signature_{};
  // Held only for copies of plain data, never across I/O or a wait (the I/O thread takes none).
  mutable std::mutex mutex_;
  std::string controller_token_;
  std::string link_notice_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> virtual_stop_{false};
  double virtual_bearing_ = 0;  // the session thread's current virtual approach
  std::pair<double, double> virtual_robot_xy_{-2.5, 0.0};  // session thread: where it is (x left, y ahead), m
  std::uint32_t virtual_prompt_id_ = 1u << 30;  // apart from the daemon-side prompt ids
  std::uint32_t virtual_prompt_open_ = 0;
  std::optional<int> pending_answer_;
  std::condition_variable answer_cv_;
  msg::BaseState base_{};
  bool have_base_ = false;
  std::map<std::string, msg::ComfortRadius> radius_by_owner_;  // the last valid profile per model owner
  msg::PersonPose pose_{};
  msg::Room room_{};
  std::thread session_thread_;  // the worker starts and joins it
  boost::asio::io_context worker_io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> worker_guard_ =
      boost::asio::make_work_guard(worker_io_);
  boost::asio::steady_timer pairing_timer_{worker_io_};
  std::thread worker_thread_;
  std::unique_ptr<WebServer> web_;
};

Companion::Companion(CompanionOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Companion::~Companion() = default;
unsigned short Companion::port() const noexcept { return impl_->port(); }
WebServerStats Companion::web_stats() const { return impl_->web_stats(); }
void Companion::run_on_io_thread_for_testing(std::function<void()> fn) { impl_->run_on_io_thread_for_testing(std::move(fn)); }
void Companion::run_on_worker_for_testing(std::function<void()> fn) { impl_->run_on_worker_for_testing(std::move(fn)); }
int Companion::run(const std::atomic<bool>& stop) { return impl_->run(stop); }

}  // namespace proxbase::companion

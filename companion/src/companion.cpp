#include "proxbase/companion/companion.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <unistd.h>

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

#include "proxbase/common/angles.hpp"
#include "proxbase/common/clock.hpp"
#include "proxbase/common/install_paths.hpp"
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
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/pki/pki.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/world_frame.hpp"
#include "proxbase/session/session.hpp"

namespace proxbase::companion {

namespace msg = comms::msg;
namespace pp = personalize;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {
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
        stop_(participant_, {.source = "tablet"}),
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
    web_ = std::make_unique<WebServer>(
        o_.web, WebHandlers{[this](ClientId c) { on_open(c); },
                            [this](ClientId c, const std::string& t) { on_message(c, t); },
                            [this](ClientId c) { on_close(c); }});
  }

  ~Impl() override {
    cancel_ = true;
    answer_cv_.notify_all();
    if (session_thread_.joinable()) session_thread_.join();
    if (web_) web_->stop();
  }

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
      watch_link();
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
    const std::string text = json{{"type", "prompt"}, {"prompt_id", id}, {"trial_id", index + 1},
                                  {"object", item.object}, {"question", item.question},
                                  {"answers", {item.answers[0], item.answers[1]}}, {"virtual", true}}
                                 .dump();
    for (const ClientId to : paired_clients_locked()) web_->send(to, text);
    virtual_prompt_open_ = id;
    answer_cv_.wait(lock, [&] { return pending_answer_.has_value() || cancel_.load(); });
    virtual_prompt_open_ = 0;
    if (!pending_answer_) return std::nullopt;
    return *pending_answer_;
  }

 private:
  struct ClientState {
    bool paired = false;
    std::string device;
    Clock::time_point last_seen = Clock::now();
  };

  // --- web side (the web server's I/O thread) -------------------------------------------------
  void on_open(ClientId c) {
    std::lock_guard lock(mutex_);
    clients_[c] = {};
  }
  void on_close(ClientId c) {
    std::lock_guard lock(mutex_);
    clients_.erase(c);
    if (c == controller_ && approach_active_) {
      link_lost_locked("the tablet's page was closed");
    }
  }

  void reply(ClientId c, const json& j) { web_->send(c, j.dump()); }

  // What a session shows (where the approach is, the object, the question, how it ended) goes to
  // paired tablets only. Every other browser has the read-only view: the robot's state (the 10 Hz
  // `state`) and Stop.
  std::vector<ClientId> paired_clients_locked() const {
    std::vector<ClientId> out;
    for (const auto& [id, st] : clients_)
      if (st.paired) out.push_back(id);
    return out;
  }
  void send_to_paired(const json& j) {
    std::vector<ClientId> to;
    {
      std::lock_guard lock(mutex_);
      to = paired_clients_locked();
    }
    const std::string text = j.dump();
    for (const ClientId c : to) web_->send(c, text);
  }

  void on_message(ClientId c, const std::string& text) {
    const json m = json::parse(text, nullptr, false);
    if (!m.is_object() || !m.contains("type") || !m["type"].is_string()) {
      reply(c, {{"type", "error"}, {"message", "not a message object"}});
      return;
    }
    const std::string type = m["type"];
    bool paired = false;
    {
      std::lock_guard lock(mutex_);
      auto& st = clients_[c];
      st.last_seen = Clock::now();
      paired = st.paired;
    }
    // Stop first, from anyone, before anything that could fail.
    if (type == "stop") {
      const bool sent = stop_.stop();
      virtual_stop_ = true;
      reply(c, {{"type", "stop_ack"}, {"sent", sent}});
      return;
    }
    if (type == "ping") return;
    if (type == "hello") {
      const std::string token = m.value("token", "");
      const bool ok = pairing_.is_paired(token);
      {
        std::lock_guard lock(mutex_);
        clients_[c].paired = ok;
        // The tablet that ran the session is back: it continues to watch the link.
        if (ok && session_running_ && token == controller_token_) controller_ = c;
      }
      reply(c, welcome(ok));
      return;
    }
    if (type == "pair") {
      const auto token = pairing_.redeem(m.value("code", ""), m.value("device", "tablet"));
      if (!token) {
        std::fprintf(stderr, "proxbase-companion: pairing refused (a wrong, used or expired code)\n");
        reply(c, {{"type", "pair_refused"}, {"message", "That code is not valid. Ask for a new one."}});
        return;
      }
      {
        std::lock_guard lock(mutex_);
        clients_[c].paired = true;
      }
      reply(c, {{"type", "paired"}, {"token", *token}});
      reply(c, welcome(true));
      return;
    }
    if (!paired) {
      reply(c, {{"type", "error"}, {"message", "only a paired tablet may do that; Stop works everywhere"}});
      return;
    }
    try {
      if (type == "reset") {
        // During a session the session releases the base itself, after each stop's question.
        if (session_running()) throw std::runtime_error("a session is running; it lets the robot move again itself");
        reply(c, {{"type", "reset_ack"}, {"sent", stop_.reset()}});
      } else if (type == "add_person") {
        add_person(c, m.value("name", ""));
      } else if (type == "start_session") {
        start_session(c, m);
      } else if (type == "cancel_session") {
        cancel_ = true;
        answer_cv_.notify_all();
      } else if (type == "answer") {
        answer(m);
      } else if (type == "sus") {
        sus(c, m);
      } else if (type == "comfort") {
        reply(c, comfort_message(m.value("person", "")));
      } else if (type == "ack_notice") {
        std::lock_guard lock(mutex_);
        link_notice_.clear();
      } else if (type == "personalize") {
        start_personalize(c, m.value("person", ""));
      } else {
        reply(c, {{"type", "error"}, {"message", "unknown message type '" + type + "'"}});
      }
    } catch (const std::exception& e) {
      reply(c, {{"type", "error"}, {"message", e.what()}});
    }
  }

  json people() const {
    pp::PreferenceStore store(o_.store_path);
    json list = json::array();
    for (const auto& p : store.persons()) {
      list.push_back({{"id", p.external_id},
                      {"name", p.display_name.empty() ? p.external_id : p.display_name},
                      {"trials", store.trials_for_person(p.id).size()}});
    }
    return list;
  }

  json welcome(bool paired) {
    std::lock_guard lock(mutex_);
    return {{"type", "welcome"},
            {"paired", paired},
            {"people", paired ? people() : json::array()},
            {"session_running", session_running_},
            {"link_notice", link_notice_},
            {"link_timeout_s", o_.link_timeout_s}};
  }

  void add_person(ClientId c, const std::string& name) {
    if (name.empty() || name.size() > 31) throw std::invalid_argument("a name of 1 to 31 characters, please");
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

  void start_session(ClientId c, const json& m) {
    std::lock_guard lock(mutex_);
    if (session_running_) throw std::runtime_error("a session is already running");
    if (session_thread_.joinable()) session_thread_.join();
    const std::string person = m.value("person", "");
    const std::string condition = m.value("condition", "physical");
    const std::string sampler = m.value("sampler", "rs");
    const int trials = m.value("trials", 6);
    if (person.empty()) throw std::invalid_argument("pick a person first");
    if (condition != "physical" && condition != "virtual") throw std::invalid_argument("condition: physical or virtual");
    if (sampler != "rs" && sampler != "atl") throw std::invalid_argument("sampler: rs or atl");
    if (trials < 1 || trials > 60) throw std::invalid_argument("trials: 1 to 60");
    cancel_ = false;
    session_running_ = true;
    controller_ = c;
    controller_token_ = m.value("token", "");
    session_thread_ = std::thread(
        [this, person, condition, sampler, trials] { run_session(person, condition, sampler, trials); });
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
      so.cancel = &cancel_;
      so.virtual_decel_mps2 = config_.decel;
      so.before_approach = [&](int i, double bearing) {
        send_to_paired(json{{"type", "trial"}, {"k", i + 1}, {"n", trials}, {"condition", condition},
                            {"bearing_deg", rad_to_deg(-bearing)}});
        return true;
      };
      so.object_fetched = [&](int i, const pp::DialogueItem& item) {
        send_to_paired(json{{"type", "object"}, {"k", i + 1}, {"object", item.object}});
      };
      so.approach_sent = [&](int) {
        std::lock_guard lock(mutex_);
        approach_active_ = true;
        if (clients_.count(controller_)) clients_[controller_].last_seen = Clock::now();
      };
      const auto progress = [&](const session::SessionTrialReport& r) {
        {
          std::lock_guard lock(mutex_);
          approach_active_ = false;
        }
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
    {
      std::lock_guard lock(mutex_);
      session_running_ = false;
      approach_active_ = false;
    }
    std::fprintf(stderr, "proxbase-companion: session for '%s' ended: %s\n", person.c_str(), end.c_str());
    send_to_paired(json{{"type", "session_end"}, {"reason", end}});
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

  void answer(const json& m) {
    const auto prompt = m.value("prompt_id", 0u);
    const int choice = m.value("choice", -1);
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
    a.trial_id = m.value("trial_id", 0u);
    a.prompt_id = prompt;
    a.answer_index = static_cast<std::int8_t>(choice == 0 || choice == 1 ? choice : -1);
    comms::set_string(a.source, "tablet");
    answers_.write(a);
  }

  void sus(ClientId c, const json& m) {
    const std::string person = m.value("person", "");
    const auto& a = m.at("answers");
    if (!a.is_array() || a.size() != 10) throw std::invalid_argument("the SUS has 10 answers");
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
    std::lock_guard lock(mutex_);
    if (session_running_) throw std::runtime_error("a session is running");
    if (session_thread_.joinable()) session_thread_.join();
    session_running_ = true;
    session_thread_ = std::thread([this, c, person, target] {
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
      {
        std::lock_guard l(mutex_);
        session_running_ = false;
      }
      web_->send(c, out.dump());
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

  bool session_running() {
    std::lock_guard lock(mutex_);
    return session_running_;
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
              {"session_running", session_running_},
              {"link_notice", link_notice_}};
    if (have_base_) {
      j["base"] = {{"x", base_.pose.x}, {"y", base_.pose.y}, {"yaw", base_.pose.theta},
                   {"mode", base_.mode}, {"latched", base_.stop_latched},
                   {"stop_reason", base_.stop_reason}, {"person_distance", base_.person_distance}};
    }
    return j;
  }

  // The fail-safe link: mid-approach, the session's tablet must keep talking.
  void watch_link() {
    std::lock_guard lock(mutex_);
    if (!approach_active_) return;
    const auto it = clients_.find(controller_);
    if (it == clients_.end()) {
      link_lost_locked("the tablet's connection closed");
      return;
    }
    const double quiet = std::chrono::duration<double>(Clock::now() - it->second.last_seen).count();
    if (quiet > o_.link_timeout_s) {
      char why[128];
      std::snprintf(why, sizeof why, "no word from the tablet for %.1f s (Wi-Fi or a closed lid?)", quiet);
      link_lost_locked(why);
    }
  }

  void link_lost_locked(const std::string& why) {
    msg::Stop s{};
    s.stamp = comms::now_stamp();
    comms::set_string(s.source, "link-lost");
    const bool sent = stop_.stop_writer().write(s);
    virtual_stop_ = true;
    cancel_ = true;
    approach_active_ = false;
    answer_cv_.notify_all();
    link_notice_ = "The robot stopped because the tablet lost its connection during the approach: " + why + ".";
    std::fprintf(stderr, "proxbase-companion: fail-safe link: %s: Stop %s\n", why.c_str(),
                 sent ? "sent" : "NOT sent");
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

  mutable std::mutex mutex_;
  std::map<ClientId, ClientState> clients_;
  ClientId controller_ = 0;
  std::string controller_token_;
  bool session_running_ = false;
  bool approach_active_ = false;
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
  std::thread session_thread_;
  std::unique_ptr<WebServer> web_;
};

Companion::Companion(CompanionOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Companion::~Companion() = default;
unsigned short Companion::port() const noexcept { return impl_->port(); }
int Companion::run(const std::atomic<bool>& stop) { return impl_->run(stop); }

}  // namespace proxbase::companion

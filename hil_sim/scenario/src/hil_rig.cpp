#include "proxbase/hil_sim/hil_rig.hpp"

#include <signal.h>

#include <limits>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <proxbase/comms/config.hpp>
#include <proxbase/common/angles.hpp>
#include <proxbase/pki/pki.hpp>

namespace proxbase::hil_sim {
namespace {

using namespace std::chrono_literals;
namespace msg = comms::msg;

std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::vector<std::string> simulator_argv(const control::RobotConfig& rc, const RigOptions& o,
                                        const std::string& socket, const std::string& log) {
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  std::vector<std::string> argv = {sibling_executable("hil_sim", "proxbase_hil_sim"),
          "--iface", o.iface,
          "--nodes", std::to_string(rc.left.node_id) + "," + std::to_string(rc.right.node_id),
          "--control", socket, "--log", log,
          "--wheel-radius", num(rc.wheel_radius),
          "--track-width", num(rc.track_width),
          "--gear-ratio", num(rc.gear_ratio),
          "--encoder-cpr", num(rc.encoder_counts_per_rev)};
  // The simulated motors are mounted as the daemon believes (rc has the daemon's overrides).
  if (rc.left.inverted) argv.push_back("--left-inverted");
  if (rc.right.inverted) argv.push_back("--right-inverted");
  // The simulated drives have the daemon's PDO layout (drives.left.*: the simulator has one
  // layout for both); with pdo_mapping verify it is their fixed mapping, as on a drive of another
  // maker (`--set drives.left.pdo_mapping=verify --set "drives.left.tpdo_layout='1: ...'"`).
  argv.insert(argv.end(), {"--rpdo-layout", rc.left.rpdo_layout, "--tpdo-layout", rc.left.tpdo_layout});
  if (rc.left.pdo_mapping == "verify") argv.push_back("--fixed-pdo-mapping");
  return argv;
}

// The rig's own overrides of the daemon's configuration (the caller's come after them).
std::vector<std::string> rig_sets(const RigOptions& o, std::uint32_t domain) {
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", o.loop_rate_hz);
  std::vector<std::string> sets = {
      "can.interface=" + o.iface, std::string("loop.rate_hz=") + rate,
      "dds.domain=" + std::to_string(domain),
      // Under User-Mode Linux a process can be descheduled for several 100 ms (docs/design.md §9):
      // a 1 s heartbeat timeout keeps the runs about approaches, not about UML's scheduler.
      "drives.heartbeat_timeout_s=1.0"};
  if (!o.model_path.empty()) sets.push_back("model.path=" + o.model_path);
  return sets;
}

// The daemon as the rig starts it: the configuration file, the rig's overrides, the throw-away
// PKI (when security is on), then the caller's overrides.
std::vector<std::string> daemon_argv(const RigOptions& o, std::uint32_t domain,
                                     const comms::SecuritySettings& security) {
  // The robot's own executable, as deployed (proxbase run is the same daemon).
  std::vector<std::string> argv = {
      o.daemon_exe.empty() ? sibling_executable("app", "proxbased") : o.daemon_exe, "--config",
      o.config_path};
  std::vector<std::string> sets = rig_sets(o, domain);
  if (security.enabled) {
    sets.push_back("dds.security.pki=" + security.pki_dir);
    sets.push_back("dds.security.identity=daemon");
  }
  for (const auto& kv : sets) {
    argv.push_back("--set");
    argv.push_back(kv);
  }
  for (const auto& kv : o.daemon_overrides) {
    argv.push_back("--set");
    argv.push_back(kv);
  }
  return argv;
}

}  // namespace

const char* stop_reason_text(std::uint8_t r) {
  switch (static_cast<msg::StopReason>(r)) {
    case msg::StopReason::kNone: return "none";
    case msg::StopReason::kComfortDistance: return "comfort_distance";
    case msg::StopReason::kUserStop: return "user_stop";
    case msg::StopReason::kMinDistance: return "min_distance";
    case msg::StopReason::kCancelled: return "cancelled";
    case msg::StopReason::kWatchdogNoPose: return "watchdog_no_pose";
    case msg::StopReason::kWatchdogPoseStale: return "watchdog_pose_stale";
    case msg::StopReason::kWatchdogStopPublisherLost: return "watchdog_stop_publisher_lost";
    case msg::StopReason::kWatchdogLoopOverrun: return "watchdog_loop_overrun";
    case msg::StopReason::kDriveFault: return "drive_fault";
    case msg::StopReason::kDriveHeartbeatLost: return "drive_heartbeat_lost";
    case msg::StopReason::kCanError: return "can_error";
    case msg::StopReason::kCommandInvalid: return "command_invalid";
    case msg::StopReason::kDriveNmtState: return "drive_nmt_state";
    case msg::StopReason::kDriveFeedbackStale: return "drive_feedback_stale";
    case msg::StopReason::kDriveFeedbackMismatch: return "drive_feedback_mismatch";
    case msg::StopReason::kSafetyFloor: return "safety_floor";
    case msg::StopReason::kWatchdogPoseImplausible: return "watchdog_pose_implausible";
  }
  return "unknown";
}

// ---- PersonNode ------------------------------------------------------------------------------

PersonNode::PersonNode(const comms::Participant& dds, SimControlClient& sim, bool answer)
    : pose_writer_(dds),
      room_writer_(dds),
      stop_(std::make_unique<comms::StopPublisher>(
          dds, comms::StopPublisher::Options{.source = "virtual_user"})),
      sim_(sim) {
  if (answer) {
    prompts_ = std::make_unique<comms::Reader<msg::SessionPrompt>>(dds);
    answers_ = std::make_unique<comms::Writer<msg::SessionAnswer>>(dds);
  }
}

PersonNode::~PersonNode() { halt(); }

void PersonNode::start() {
  thread_ = std::thread([this] { loop(); });
  publisher_ = std::thread([this] { publish_loop(); });
}

void PersonNode::halt() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
  if (publisher_.joinable()) publisher_.join();
}

void PersonNode::place(double x, double y, double yaw, double half) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::vector<WorldPoint> room;
  for (const auto& k : {WorldPoint{-half, -half}, WorldPoint{half, -half}, WorldPoint{half, half},
                        WorldPoint{-half, half}}) {
    room.push_back({x + c * k.x - s * k.y, y + s * k.x + c * k.y});
  }
  place(x, y, yaw, std::move(room));
}

void PersonNode::place(double x, double y, double yaw, std::vector<WorldPoint> room,
                       const TrackerFrame& tracker) {
  for (auto& v : room) v = tracker.apply(v.x, v.y);
  const WorldPoint at = tracker.apply(x, y);
  double area2 = 0;  // shoelace: > 0 = counter-clockwise
  for (std::size_t i = 0; i < room.size(); ++i) {
    const auto& a = room[i];
    const auto& b = room[(i + 1) % room.size()];
    area2 += a.x * b.y - b.x * a.y;
  }
  if (area2 < 0) std::reverse(room.begin(), room.end());
  msg::Room m{};
  m.stamp = comms::now_stamp();
  m.vertex_count = static_cast<std::uint32_t>(std::min<std::size_t>(room.size(), msg::kRoomMaxVertices));
  for (std::uint32_t i = 0; i < m.vertex_count; ++i) {
    m.vertices[i].x = room[i].x;
    m.vertices[i].y = room[i].y;
  }
  std::lock_guard lock(mutex_);
  person_ = {x, y, yaw};
  tracked_ = {at.x, at.y, wrap_angle(yaw + tracker.dyaw)};
  placed_ = true;
  room_writer_.write(m);
  trajectory_.clear();
}

bool PersonNode::reset() {
  std::lock_guard lock(mutex_);
  return stop_ && stop_->reset();
}

void PersonNode::drop_stop_source() {
  std::lock_guard lock(mutex_);
  stop_.reset();
}

void PersonNode::set_tracker_fault(TrackerFault fault) {
  std::lock_guard lock(mutex_);
  tracker_fault_ = fault;
  if (fault == TrackerFault::kJump && robot_) {
    // 1.2 m from where the tracker has the person toward the robot (true frame: no tracker
    // offset in the campaign's rigs).
    const double dx = robot_->x - person_.x, dy = robot_->y - person_.y;
    const double d = std::max(1e-6, std::hypot(dx, dy));
    jump_to_ = {tracked_.x + 1.2 * dx / d, tracked_.y + 1.2 * dy / d};
  }
}

void PersonNode::arm(VirtualUser* user) {
  std::lock_guard lock(mutex_);
  user_ = user;
  stop_written_ns_ = -1;
}

void PersonNode::disarm() {
  std::lock_guard lock(mutex_);
  user_ = nullptr;
}

std::optional<TruePose> PersonNode::robot() {
  std::lock_guard lock(mutex_);
  return robot_;
}

std::vector<PersonFramePoint> PersonNode::trajectory() {
  std::lock_guard lock(mutex_);
  return trajectory_;
}

std::int64_t PersonNode::stop_written_ns() {
  std::lock_guard lock(mutex_);
  return stop_written_ns_;
}

double PersonNode::distance_to_robot() {
  std::lock_guard lock(mutex_);
  return robot_ ? std::hypot(robot_->x - person_.x, robot_->y - person_.y) : NAN;
}

std::pair<double, double> PersonNode::take_max_gaps() {
  std::lock_guard lock(mutex_);
  const std::pair<double, double> out{max_publish_gap_s_, max_query_s_};
  max_publish_gap_s_ = max_query_s_ = 0;
  return out;
}

void PersonNode::set_person_id(const std::string& id) {
  std::lock_guard lock(mutex_);
  person_id_ = id;
}

// Two threads: the tracker publishes the person's pose at 50 Hz whatever the simulator does (a
// pose query can take 0.5 s under UML; the daemon's pose watchdog must not see that); the
// watcher polls the simulator's TRUE base pose and plays the virtual user.
void PersonNode::publish_loop() {
  using Clock = std::chrono::steady_clock;
  auto next = Clock::now();
  std::optional<Clock::time_point> last_write;
  while (running_) {
    next += 20ms;
    {
      std::lock_guard lock(mutex_);
      if (placed_) {
        const auto now = Clock::now();
        if (last_write) {
          max_publish_gap_s_ =
              std::max(max_publish_gap_s_, std::chrono::duration<double>(now - *last_write).count());
        }
        last_write = now;
        msg::PersonPose p{};
        p.stamp = comms::now_stamp();
        comms::set_string(p.person_id, person_id_);
        p.x = tracked_.x;
        p.y = tracked_.y;
        p.yaw = tracked_.yaw;
        if (tracker_fault_ == TrackerFault::kNaN) p.x = p.y = std::numeric_limits<double>::quiet_NaN();
        if (tracker_fault_ == TrackerFault::kJump) {
          p.x = jump_to_.x;
          p.y = jump_to_.y;
        }
        if (tracker_fault_ != TrackerFault::kFrozen) pose_writer_.write(p);
      }
    }
    if (prompts_) answer_prompts();
    if (next < Clock::now()) next = Clock::now();
    std::this_thread::sleep_until(next);
  }
}

void PersonNode::loop() {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto next = t0;
  while (running_) {
    next += 20ms;
    const auto query = Clock::now();
    const auto pose = sim_.pose();
    const auto now = Clock::now();
    const double t = std::chrono::duration<double>(now - t0).count();
    {
      std::lock_guard lock(mutex_);
      max_query_s_ = std::max(max_query_s_, std::chrono::duration<double>(now - query).count());
      if (pose) robot_ = pose;
      if (placed_ && robot_) record(t);
    }
    if (next < Clock::now()) next = Clock::now();  // after a stall: no burst of catch-up queries
    std::this_thread::sleep_until(next);
  }
}

void PersonNode::record(double t) {
  const double dx = robot_->x - person_.x, dy = robot_->y - person_.y;
  const double c = std::cos(person_.yaw), s = std::sin(person_.yaw);
  trajectory_.push_back({c * dx + s * dy, -s * dx + c * dy});
  if (user_ != nullptr && user_->update(t, std::hypot(dx, dy)) && stop_) {
    stop_->stop();
    stop_written_ns_ = realtime_ns();
    user_ = nullptr;
  }
}

void PersonNode::answer_prompts() {
  msg::SessionPrompt p{};
  while (prompts_->take(p)) {
    if (answers_->write(comms::answer_to(p, 0, "sim_person"))) ++answered_;
  }
}

// ---- DaemonLink ------------------------------------------------------------------------------

DaemonLink::DaemonLink(const comms::Participant& dds)
    : commands_(dds), events_(dds), states_(dds), radius_(dds) {}

void DaemonLink::drain() {
  msg::BaseState s{};
  while (states_.take(s)) state_ = s, have_state_ = true;
  msg::ComfortRadius r{};
  while (radius_.take(r)) {
    model_version_ = r.model_version;
    if (r.flags & proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PROFILE_VALID) {
      radius_msg_ = r;
      have_radius_ = true;
    }
  }
}

void DaemonLink::discard_events() {
  msg::StopEvent e{};
  while (events_.take(e)) {
  }
}

bool DaemonLink::wait_ready(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    drain();
    if (have_state_ && !state_.stop_latched &&
        (state_.mode == proxbase_msgs_msg_dds__BaseState_Constants_MODE_IDLE ||
         state_.mode == proxbase_msgs_msg_dds__BaseState_Constants_MODE_HALTED)) {
      return true;
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

bool DaemonLink::wait_person_at(double distance_m, double tolerance_m,
                                std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (!wait_ready(std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()))) {
      return false;
    }
    if (std::abs(state_.person_distance - distance_m) <= tolerance_m) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

bool DaemonLink::wait_model_version(std::uint32_t version, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    drain();
    if (model_version_ && *model_version_ == version) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

std::uint32_t DaemonLink::approach(double bearing, double start, double speed,
                                   bool halt_at_comfort, std::uint32_t trial) {
  msg::ApproachCommand c{};
  c.stamp = comms::now_stamp();
  comms::set_string(c.person_id, "sim_person");
  c.bearing = static_cast<float>(bearing);
  c.start_distance = static_cast<float>(start);
  c.speed_limit = static_cast<float>(speed);
  c.min_distance = 0.3f;
  c.halt_policy = static_cast<std::uint8_t>(halt_at_comfort ? msg::HaltPolicy::kHaltAtComfortDistance
                                                            : msg::HaltPolicy::kHaltOnUserStop);
  c.trial_id = trial;
  c.sequence_number = ++sequence_;
  commands_.write(c);
  return sequence_;
}

std::optional<msg::StopEvent> DaemonLink::wait_event(std::uint32_t sequence,
                                                     std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  msg::StopEvent e{};
  while (std::chrono::steady_clock::now() < deadline) {
    while (events_.take(e)) {
      if (e.approach_sequence == sequence) return e;
    }
    drain();
    std::this_thread::sleep_for(10ms);
  }
  return std::nullopt;
}

// ---- HilRig ----------------------------------------------------------------------------------

HilRig::HilRig(RigOptions options) : options_(std::move(options)) {}

HilRig::~HilRig() { stop(); }

int HilRig::start() {
  namespace fs = std::filesystem;
  const char* p = options_.log_prefix.c_str();
  domain_ = options_.domain != 0 ? options_.domain
                                 : 1 + static_cast<std::uint32_t>(::getpid()) % 200;
  // The daemon's configuration as it will run (all but the throw-away PKI's location): the
  // simulator's geometry and mounting and the security choice come from it.
  std::vector<std::string> sets = rig_sets(options_, domain_);
  sets.insert(sets.end(), options_.daemon_overrides.begin(), options_.daemon_overrides.end());
  config_ = control::load_robot_config(options_.config_path, sets);
  fs::create_directories(options_.out_dir);
  const std::string out = fs::absolute(options_.out_dir).string();
  socket_ = "/tmp/proxbase_rig_" + std::to_string(::getpid()) + ".sock";
  comms::use_default_config_if_unset();
  if (!config_.dds_security) {
    security_ = comms::insecure();
    std::printf("%s: WARNING: DDS Security OFF (dds.security=off)\n", p);
  } else {
    // A throw-away PKI per start: nothing of an earlier run's identities is trusted.
    const std::string pki_dir = out + "/pki";
    fs::remove_all(pki_dir);
    pki::InitOptions init;
    init.identity.days = 2;
    init.ca_days = 2;
    pki::init_pki(pki_dir, init);
    pki::add_identity(pki_dir, kRigIdentity, {"companion", "tracker", "simulator"}, init.identity);
    security_ = {true, pki_dir, kRigIdentity};
    std::printf("%s: DDS Security on, throw-away PKI %s (daemon as 'daemon', rig as '%s')\n", p,
                pki_dir.c_str(), kRigIdentity);
  }
  dds_ = std::make_unique<comms::Participant>(domain_, security_);
  started_ = true;

  std::printf("%s: starting simulated drives on %s (bus log %s/bus.log, their output in "
              "%s/hil_sim.log)\n", p, options_.iface.c_str(), out.c_str(), out.c_str());
  if (auto err = sim_.start(simulator_argv(config_, options_, socket_, out + "/bus.log"),
                            "  [hil_sim] ", options_.verbose, out + "/hil_sim.log");
      !err.empty()) {
    std::fprintf(stderr, "%s: %s\n", p, err.c_str());
    return 3;
  }
  if (auto err = control_.connect(socket_, 10s); !err.empty()) {
    std::fprintf(stderr, "%s: %s\n", p, err.c_str());
    for (const auto& l : sim_.lines()) std::fprintf(stderr, "  [hil_sim] %s\n", l.c_str());
    return 3;
  }
  std::printf("%s: starting the daemon (proxbased, %.0f Hz loop, DDS domain %u; its output in "
              "%s/daemon.log)\n", p, options_.loop_rate_hz, domain_, out.c_str());
  if (auto err = daemon_.start(daemon_argv(options_, domain_, security_), "  [daemon] ",
                               options_.verbose, out + "/daemon.log");
      !err.empty()) {
    std::fprintf(stderr, "%s: %s\n", p, err.c_str());
    return 3;
  }
  if (!daemon_.wait_for_line("active", 90s)) {
    std::fprintf(stderr, "%s: the daemon did not become active; its output:\n", p);
    for (const auto& l : daemon_.lines()) std::fprintf(stderr, "  [daemon] %s\n", l.c_str());
    return 4;
  }
  std::fflush(stdout);

  person_ = std::make_unique<PersonNode>(*dds_, control_, options_.answer_prompts);
  person_->start();
  for (int i = 0; i < 250 && !person_->robot(); ++i) std::this_thread::sleep_for(20ms);
  link_ = std::make_unique<DaemonLink>(*dds_);
  const bool matched = link_->wait_commands_matched(20s);
  if (!matched || !link_->wait_ready(20s)) {
    std::fprintf(stderr,
                 "%s: the daemon is not ready (approach reader matched: %d, base state seen: %d, "
                 "mode %d, latched %d, stop reason %s)\n",
                 p, matched, link_->have_state(), link_->state().mode,
                 link_->state().stop_latched, stop_reason_text(link_->state().stop_reason));
    for (const auto& l : daemon_.lines()) std::fprintf(stderr, "  [daemon] %s\n", l.c_str());
    return 4;
  }
  return 0;
}

void HilRig::kill_daemon() {
  if (daemon_.pid() > 0) ::kill(daemon_.pid(), SIGKILL);
  daemon_.stop(std::chrono::milliseconds(500));
}

void HilRig::kill_simulator() {
  if (sim_.pid() > 0) ::kill(sim_.pid(), SIGKILL);
  sim_.stop(std::chrono::milliseconds(500));
}

std::string HilRig::daemon_model_path() const {
  return options_.model_path.empty() ? config_.model_path : options_.model_path;
}

void HilRig::end_trial(bool stopped_by_person) {
  person_->disarm();
  if (!stopped_by_person && person_->stop_written_ns() > 0) {
    late_stop_deadline_ = std::chrono::steady_clock::now() + kLateStopWait;
  }
}

void HilRig::release_late_stop(bool wait) {
  while (late_stop_deadline_ != std::chrono::steady_clock::time_point{}) {
    link_->drain();
    if (link_->state().stop_latched || std::chrono::steady_clock::now() > late_stop_deadline_) {
      late_stop_deadline_ = {};
      person_->reset();
      return;
    }
    if (!wait) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void HilRig::stop() {
  if (!started_) return;
  started_ = false;
  if (person_) person_->halt();
  daemon_.stop();
  control_.request("quit");
  sim_.stop();
}

bool HilRig::warm_up(double start_distance_m, const std::vector<WorldPoint>& room_in_person_frame,
                     std::chrono::milliseconds timeout) {
  if (!place_person_ahead(0.0, start_distance_m, room_in_person_frame) ||
      !link_->wait_person_at(start_distance_m, 0.05, timeout)) {
    return false;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!link_->have_radius() && std::chrono::steady_clock::now() < deadline) {
    link_->drain();
    std::this_thread::sleep_for(20ms);
  }
  return link_->have_radius();
}

bool HilRig::place_person_ahead(double idl_bearing_rad, double start_distance_m,
                                const std::vector<WorldPoint>& room_in_person_frame,
                                double room_half_size_m) {
  const auto robot = person_->robot();
  if (!robot) return false;
  const double px = robot->x + start_distance_m * std::cos(robot->yaw);
  const double py = robot->y + start_distance_m * std::sin(robot->yaw);
  const double yaw = wrap_angle(robot->yaw + std::numbers::pi - idl_bearing_rad);
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::vector<WorldPoint> room;
  if (room_in_person_frame.empty()) {
    const double h = room_half_size_m;
    for (const auto& k : {WorldPoint{-h, -h}, WorldPoint{h, -h}, WorldPoint{h, h}, WorldPoint{-h, h}})
      room.push_back({px + c * k.x - s * k.y, py + s * k.x + c * k.y});
  } else {
    for (const auto& v : room_in_person_frame)
      room.push_back({px + c * v.x - s * v.y, py + s * v.x + c * v.y});
  }
  // The base is at rest: its odometry pose and its true pose are of the same instant.
  TrackerFrame tracker;
  link_->drain();
  if (link_->have_state()) {
    const auto& odom = link_->state().pose;
    tracker.dyaw = wrap_angle(odom.theta - robot->yaw);
    tracker.c = std::cos(tracker.dyaw);
    tracker.s = std::sin(tracker.dyaw);
    tracker.tx = odom.x - (tracker.c * robot->x - tracker.s * robot->y);
    tracker.ty = odom.y - (tracker.s * robot->x + tracker.c * robot->y);
  }
  person_->place(px, py, yaw, std::move(room), tracker);
  return true;
}

}  // namespace proxbase::hil_sim

#include "proxbase/hil_sim/hil_demo.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include <proxbase/comms/config.hpp>
#include <proxbase/comms/endpoint.hpp>
#include <proxbase/comms/participant.hpp>
#include <proxbase/comms/stop_publisher.hpp>
#include <proxbase/comms/types.hpp>
#include <proxbase/control/config.hpp>

#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/hil_sim/sim_control_client.hpp"
#include "proxbase/hil_sim/simulated_person.hpp"

namespace proxbase::hil_sim {
namespace {

using namespace std::chrono_literals;
namespace msg = comms::msg;
constexpr double kPi = 3.14159265358979323846;

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}
double rad(double deg) { return deg * kPi / 180.0; }

std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const char* reason_text(std::uint8_t r) {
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
  }
  return "unknown";
}

// The simulated person: stands where the demo puts them, publishes PersonPose (30 Hz) and the
// room over DDS, watches the TRUE robot pose from the simulator and, when armed, plays the
// virtual user who presses Stop after crossing their preferred distance plus a reaction delay.
class PersonNode {
 public:
  PersonNode(const comms::Participant& dds, SimControlClient& sim)
      : pose_writer_(dds), room_writer_(dds), stop_(dds, {.source = "virtual_user"}), sim_(sim) {}
  ~PersonNode() { halt(); }

  void start() { thread_ = std::thread([this] { loop(); }); }
  void halt() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  // Places the person at (x, y) facing yaw (world frame) in a square room around them.
  void place(double x, double y, double yaw, double half) {
    std::lock_guard lock(mutex_);
    person_ = {x, y, yaw};
    placed_ = true;
    msg::Room room{};
    room.stamp = comms::now_stamp();
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double corners[4][2] = {{-half, -half}, {half, -half}, {half, half}, {-half, half}};
    room.vertex_count = 4;
    for (int i = 0; i < 4; ++i) {  // CCW in the person's frame = CCW in the world
      room.vertices[i].x = x + c * corners[i][0] - s * corners[i][1];
      room.vertices[i].y = y + s * corners[i][0] + c * corners[i][1];
    }
    room_writer_.write(room);
    trajectory_.clear();
  }
  void arm(VirtualUser* user) {
    std::lock_guard lock(mutex_);
    user_ = user;
    stop_written_ns_ = -1;
  }
  void disarm() {
    std::lock_guard lock(mutex_);
    user_ = nullptr;
  }
  bool reset() { return stop_.reset(); }
  std::optional<TruePose> robot() {
    std::lock_guard lock(mutex_);
    return robot_;
  }
  std::vector<PersonFramePoint> trajectory() {
    std::lock_guard lock(mutex_);
    return trajectory_;
  }
  std::int64_t stop_written_ns() {
    std::lock_guard lock(mutex_);
    return stop_written_ns_;
  }
  double distance_to_robot() {
    std::lock_guard lock(mutex_);
    return robot_ ? std::hypot(robot_->x - person_.x, robot_->y - person_.y) : NAN;
  }

 private:
  void loop() {
    const auto t0 = std::chrono::steady_clock::now();
    auto next = t0;
    while (running_) {
      next += 20ms;
      const auto pose = sim_.pose();
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard lock(mutex_);
      if (pose) robot_ = pose;
      if (placed_) {
        msg::PersonPose p{};
        p.stamp = comms::now_stamp();
        comms::set_string(p.person_id, "sim_person");
        p.x = person_.x;
        p.y = person_.y;
        p.yaw = person_.yaw;
        pose_writer_.write(p);
        if (robot_) record(t);
      }
      std::this_thread::sleep_until(next);
    }
  }
  void record(double t) {
    const double dx = robot_->x - person_.x, dy = robot_->y - person_.y;
    const double c = std::cos(person_.yaw), s = std::sin(person_.yaw);
    trajectory_.push_back({c * dx + s * dy, -s * dx + c * dy});
    if (user_ != nullptr && user_->update(t, std::hypot(dx, dy))) {
      stop_.stop();
      stop_written_ns_ = realtime_ns();
      user_ = nullptr;
    }
  }

  comms::Writer<msg::PersonPose> pose_writer_;
  comms::Writer<msg::Room> room_writer_;
  comms::StopPublisher stop_;
  SimControlClient& sim_;
  std::atomic<bool> running_{true};
  std::thread thread_;
  std::mutex mutex_;
  TruePose person_{};
  bool placed_ = false;
  std::optional<TruePose> robot_;
  std::vector<PersonFramePoint> trajectory_;
  VirtualUser* user_ = nullptr;
  std::int64_t stop_written_ns_ = -1;
};

// The demo's DDS client side: approach commands out; stop events, base state and comfort
// radius in.
class DaemonLink {
 public:
  explicit DaemonLink(const comms::Participant& dds)
      : commands_(dds), events_(dds), states_(dds), radius_(dds) {}

  void drain() {
    msg::BaseState s{};
    while (states_.take(s)) state_ = s, have_state_ = true;
    msg::ComfortRadius r{};
    while (radius_.take(r)) {
      if (r.flags & proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PROFILE_VALID) {
        radius_msg_ = r;
        have_radius_ = true;
      }
    }
  }
  bool wait_ready(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      drain();
      if (have_state_ && !state_.stop_latched &&
          (state_.mode == proxbase_msgs_msg_dds__BaseState_Constants_MODE_IDLE ||
           state_.mode == proxbase_msgs_msg_dds__BaseState_Constants_MODE_HALTED)) {
        return true;
      }
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  std::uint32_t approach(double bearing, double start, double speed, bool halt_at_comfort,
                         std::uint32_t trial) {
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
  std::optional<msg::StopEvent> wait_event(std::uint32_t sequence, std::chrono::milliseconds timeout) {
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
  bool have_radius() const { return have_radius_; }
  const msg::ComfortRadius& radius() const { return radius_msg_; }
  bool have_state() const { return have_state_; }
  const msg::BaseState& state() const { return state_; }
  bool wait_commands_matched(std::chrono::milliseconds timeout) {
    return commands_.wait_for_readers(1, timeout);
  }

 private:
  comms::Writer<msg::ApproachCommand> commands_;
  comms::Reader<msg::StopEvent> events_;
  comms::Reader<msg::BaseState> states_;
  comms::Reader<msg::ComfortRadius> radius_;
  msg::BaseState state_{};
  msg::ComfortRadius radius_msg_{};
  bool have_state_ = false, have_radius_ = false;
  std::uint32_t sequence_ = 0;
};

std::vector<std::string> simulator_argv(const control::RobotConfig& rc, const DemoOptions& o,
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
                                   "--encoder-cpr", num(rc.encoder_counts_per_rev),
                                   "--right-inverted"};
  return argv;
}

std::vector<std::string> daemon_argv(const DemoOptions& o, std::uint32_t domain) {
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", o.loop_rate_hz);
  std::vector<std::string> argv = {sibling_executable("app", "proxbase"), "run", "--config",
                                   o.config_path};
  // The simulator mounts the right motor mirrored (--right-inverted); say so to the daemon.
  for (const std::string& kv :
       {"can.interface=" + o.iface, std::string("loop.rate_hz=") + rate,
        "dds.domain=" + std::to_string(domain), std::string("drives.left.inverted=false"),
        std::string("drives.right.inverted=true"),
        // Under User-Mode Linux a process can be descheduled for several 100 ms (DESIGN §9):
        // a 1 s heartbeat timeout keeps the demo about approaches, not about UML's scheduler.
        std::string("drives.heartbeat_timeout_s=1.0")}) {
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

int run_demo(const DemoOptions& o, DemoReport& report) {
  namespace fs = std::filesystem;
  const control::RobotConfig rc = control::load_robot_config(o.config_path);
  fs::create_directories(o.out_dir);
  const std::string out = fs::absolute(o.out_dir).string();
  const std::uint32_t domain = o.domain != 0 ? o.domain : 1 + static_cast<std::uint32_t>(::getpid()) % 200;
  const std::string socket = "/tmp/proxbase_demo_" + std::to_string(::getpid()) + ".sock";
  report.tau = rc.comfort_threshold;

  comms::use_default_config_if_unset();
  comms::Participant dds(domain);

  std::printf("demo: starting simulated drives on %s (bus log %s/bus.log)\n", o.iface.c_str(), out.c_str());
  ChildProcess sim;
  if (auto err = sim.start(simulator_argv(rc, o, socket, out + "/bus.log"), "  [hil_sim] ", o.verbose); !err.empty()) {
    std::fprintf(stderr, "demo: %s\n", err.c_str());
    return 3;
  }
  SimControlClient control;
  if (auto err = control.connect(socket, 10s); !err.empty()) {
    std::fprintf(stderr, "demo: %s\n", err.c_str());
    for (const auto& l : sim.lines()) std::fprintf(stderr, "  [hil_sim] %s\n", l.c_str());
    return 3;
  }
  std::printf("demo: starting the daemon (proxbase run, %.0f Hz loop, DDS domain %u)\n", o.loop_rate_hz, domain);
  ChildProcess daemon;
  if (auto err = daemon.start(daemon_argv(o, domain), "  [daemon] ", o.verbose); !err.empty()) {
    std::fprintf(stderr, "demo: %s\n", err.c_str());
    return 3;
  }
  if (!daemon.wait_for_line("active", 90s)) {
    std::fprintf(stderr, "demo: the daemon did not become active; its output:\n");
    for (const auto& l : daemon.lines()) std::fprintf(stderr, "  [daemon] %s\n", l.c_str());
    return 4;
  }
  std::fflush(stdout);

  PersonNode person(dds, control);
  person.start();
  for (int i = 0; i < 250 && !person.robot(); ++i) std::this_thread::sleep_for(20ms);
  DaemonLink link(dds);
  const bool matched = link.wait_commands_matched(20s);
  if (!matched || !link.wait_ready(20s)) {
    std::fprintf(stderr,
                 "demo: the daemon is not ready (approach reader matched: %d, base state seen: %d, "
                 "mode %d, latched %d, stop reason %s)\n",
                 matched, link.have_state(), link.state().mode, link.state().stop_latched,
                 reason_text(link.state().stop_reason));
    for (const auto& l : daemon.lines()) std::fprintf(stderr, "  [daemon] %s\n", l.c_str());
    return 4;
  }

  PersonProfile profile;
  profile.front_m = o.user_front_m;
  profile.side_m = o.user_side_m;
  profile.asymmetry_m = 0.0;
  profile.stop_noise_sd_m = 0.0;
  profile.outlier_probability = 0.0;
  profile.reaction_delay_mean_s = o.reaction_delay_s;
  profile.reaction_delay_sd_s = 0.0;
  profile.min_m = 0.3;
  profile.max_m = 2.0;
  VirtualUser user(profile, 1);

  std::uint32_t trial = 0;
  int failures = 0;
  for (const bool user_stop : {false, true}) {
    if (user_stop && !o.user_stops) break;
    for (const double bearing_deg : o.bearings_deg) {
      ApproachResult r;
      r.kind = user_stop ? "user_stop" : "comfort_halt";
      r.bearing_deg = bearing_deg;
      if (!link.wait_ready(30s)) {
        std::fprintf(stderr, "demo: base not ready (mode %d, latched %d)\n", link.state().mode, link.state().stop_latched);
      }
      const auto robot = person.robot();
      if (!robot) {
        std::fprintf(stderr, "demo: no pose from the simulator\n");
        return 4;
      }
      const double theta = rad(bearing_deg);
      const double px = robot->x + o.start_distance_m * std::cos(robot->yaw);
      const double py = robot->y + o.start_distance_m * std::sin(robot->yaw);
      const double person_yaw = wrap(robot->yaw + kPi - theta);
      person.place(px, py, person_yaw, o.room_half_size_m);
      std::this_thread::sleep_for(700ms);  // pose + room reach the daemon, radius is published
      link.drain();
      if (user_stop) {
        user.begin_trial(theta);
        r.user_preferred_m = user.intended_stop_m();
        person.arm(&user);
      }
      const auto seq = link.approach(theta, o.start_distance_m, o.speed_mps, !user_stop, ++trial);
      const auto event = link.wait_event(seq, 60s);
      person.disarm();
      std::this_thread::sleep_for(300ms);  // let the simulator's motors settle
      r.halt_distance_m = person.distance_to_robot();
      r.trajectory = person.trajectory();
      if (!event) {
        r.stop_reason = "timeout";
      } else {
        r.stop_reason = reason_text(event->reason);
        r.predicted_comfort_m = event->predicted_comfort_distance;
        r.odometry_halt_distance_m = event->stop_distance;
        const auto expected = user_stop ? msg::StopReason::kUserStop : msg::StopReason::kComfortDistance;
        r.ok = event->reason == static_cast<std::uint8_t>(expected);
        if (user_stop && person.stop_written_ns() > 0) {
          r.stop_latency_ms =
              static_cast<double>(comms::to_nanoseconds(event->trigger_stamp) - person.stop_written_ns()) * 1e-6;
        }
      }
      r.error_m = r.halt_distance_m - (user_stop ? r.user_preferred_m : r.predicted_comfort_m);
      if (!user_stop && std::abs(r.error_m) > 0.02) r.ok = false;
      if (!r.ok) ++failures;
      std::printf("demo: %-12s bearing %+6.1f deg: %s at %.3f m (target %.3f m)\n", r.kind.c_str(),
                  bearing_deg, r.stop_reason.c_str(), r.halt_distance_m,
                  user_stop ? r.user_preferred_m : r.predicted_comfort_m);
      std::fflush(stdout);
      report.approaches.push_back(std::move(r));
      if (user_stop) {
        person.reset();
      }
    }
  }
  link.drain();
  if (link.have_radius()) {
    for (int k = 0; k < 36; ++k) report.profile_m[static_cast<std::size_t>(k)] = link.radius().profile[k];
  }
  person.halt();
  daemon.stop();
  control.request("quit");
  sim.stop();

  std::printf("\n");
  print_table(report, std::cout);
  std::ofstream(out + "/trajectories.svg") << render_svg(report);
  std::ofstream(out + "/demo.json") << to_json(report).dump(2) << "\n";
  int halts = 0, within = 0;
  for (const auto& a : report.approaches) {
    if (a.kind != "comfort_halt") continue;
    ++halts;
    within += std::abs(a.error_m) <= 0.02 && a.ok;
  }
  std::printf("\ndemo: %d/%d comfort halts within 2 cm of the predicted comfort distance; %d unexpected endings\n",
              within, halts, failures);
  std::printf("demo: wrote %s/trajectories.svg, %s/demo.json, %s/bus.log (candump format)\n",
              out.c_str(), out.c_str(), out.c_str());
  return failures == 0 ? 0 : 1;
}

}  // namespace proxbase::hil_sim

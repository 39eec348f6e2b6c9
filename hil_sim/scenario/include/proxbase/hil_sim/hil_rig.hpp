// The HIL rig shared by `proxbase-sim demo` and the HIL study (`proxbase-sim study`): the drive simulator
// (proxbase_hil_sim on vcan, a child process), the robot daemon (`proxbase run`, a child
// process), a simulated person on DDS (PersonNode) and the client side of the daemon's DDS
// interface (DaemonLink). Real processes, a real CAN bus, real Cyclone DDS.
//
// "Teleport": the simulator has no command to move the base, so a trial starts by placing the
// PERSON (PersonPose + Room on DDS) start_distance ahead of wherever the base stands, at the
// trial's bearing. The base never drives back: no travel time is spent between trials.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <proxbase/comms/endpoint.hpp>
#include <proxbase/comms/participant.hpp>
#include <proxbase/comms/stop_publisher.hpp>
#include <proxbase/comms/types.hpp>
#include <proxbase/control/config.hpp>

#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/hil_sim/demo_report.hpp"
#include "proxbase/hil_sim/sim_control_client.hpp"
#include "proxbase/hil_sim/simulated_person.hpp"

namespace proxbase::hil_sim {

const char* stop_reason_text(std::uint8_t reason);

struct WorldPoint {
  double x = 0.0;  // m, REP-103 world frame (the simulator's = the daemon's odometry frame)
  double y = 0.0;
};

// Simulator (true) world frame -> the daemon's odometry frame. An on-robot person tracker reports
// the person where the robot's odometry puts them; after a drive fault or a stalled guest the
// daemon's odometry can differ from the simulator's truth, so the person is published through
// this transform (identity while they agree).
struct TrackerFrame {
  double c = 1.0, s = 0.0;   // rotation
  double tx = 0.0, ty = 0.0; // translation
  double dyaw = 0.0;
  WorldPoint apply(double x, double y) const { return {c * x - s * y + tx, s * x + c * y + ty}; }
};

// The simulated person: stands where they are placed, publishes PersonPose (50 Hz, its own
// thread) and the room over DDS, watches the TRUE robot pose from the simulator (another thread)
// and, when armed, plays the virtual user who presses Stop after crossing their intended
// distance plus a reaction delay. With
// answer_prompts it also answers every SessionPrompt (answer 0), as a tablet would.
// What the tracker publishes instead of the person's pose (the fault campaign's tracker rows).
enum class TrackerFault : std::uint8_t {
  kNone = 0,
  kNaN,     // x, y = NaN
  kFrozen,  // nothing more is published (stale)
  kJump,    // the pose jumps 1.2 m toward the robot and stays there
};

class PersonNode {
 public:
  PersonNode(const comms::Participant& dds, SimControlClient& sim, bool answer_prompts = false);
  ~PersonNode();
  PersonNode(const PersonNode&) = delete;
  PersonNode& operator=(const PersonNode&) = delete;

  void start();
  void halt();

  // Places the person at (x, y) facing yaw (world frame) in a square room around them.
  void place(double x, double y, double yaw, double half);
  // ... in this room (world frame; made counter-clockwise as the Room topic requires), published
  // through `tracker` (the virtual user still sees the true distance).
  void place(double x, double y, double yaw, std::vector<WorldPoint> room,
             const TrackerFrame& tracker = {});
  void arm(VirtualUser* user);
  void disarm();
  bool reset();
  // The person's stop source goes away (its lease expires: the dead-man's case).
  void drop_stop_source();
  void set_tracker_fault(TrackerFault fault);
  // The id the tracker gives the person in PersonPose (default "sim_person"); a different id is
  // a different person to the daemon (their own model, when they have one).
  void set_person_id(const std::string& id);
  std::optional<TruePose> robot();
  std::vector<PersonFramePoint> trajectory();
  std::int64_t stop_written_ns();
  double distance_to_robot();
  int prompts_answered() const { return answered_.load(); }
  // Longest gap between two PersonPose writes, and the longest simulator pose query, since the
  // last call (s): a stalled person thread is what the daemon's pose watchdog would see.
  std::pair<double, double> take_max_gaps();

 private:
  void loop();
  void publish_loop();
  void record(double t);
  void answer_prompts();

  comms::Writer<comms::msg::PersonPose> pose_writer_;
  comms::Writer<comms::msg::Room> room_writer_;
  std::unique_ptr<comms::StopPublisher> stop_;
  TrackerFault tracker_fault_ = TrackerFault::kNone;
  WorldPoint jump_to_{};
  std::unique_ptr<comms::Reader<comms::msg::SessionPrompt>> prompts_;
  std::unique_ptr<comms::Writer<comms::msg::SessionAnswer>> answers_;
  SimControlClient& sim_;
  std::atomic<bool> running_{true};
  std::atomic<int> answered_{0};
  std::thread thread_, publisher_;
  std::mutex mutex_;
  TruePose person_{};   // true (simulator frame): what the virtual user measures against
  TruePose tracked_{};  // as published (the daemon's odometry frame)
  bool placed_ = false;
  std::string person_id_ = "sim_person";
  std::optional<TruePose> robot_;
  std::vector<PersonFramePoint> trajectory_;
  VirtualUser* user_ = nullptr;
  std::int64_t stop_written_ns_ = -1;
  double max_publish_gap_s_ = 0, max_query_s_ = 0;
};

// The client side of the daemon: approach commands out; stop events, base state and comfort
// radius in.
class DaemonLink {
 public:
  explicit DaemonLink(const comms::Participant& dds);

  void drain();            // latest BaseState / ComfortRadius
  void discard_events();   // StopEvents nobody waits for (keeps the reader's history empty)
  bool wait_ready(std::chrono::milliseconds timeout);
  // Ready (as wait_ready) and the daemon's person distance within tolerance of distance_m: the
  // person placed for this trial has reached the daemon.
  bool wait_person_at(double distance_m, double tolerance_m, std::chrono::milliseconds timeout);
  // ComfortRadius reports this model version (the daemon hot-swapped to it).
  bool wait_model_version(std::uint32_t version, std::chrono::milliseconds timeout);
  std::uint32_t approach(double bearing, double start, double speed, bool halt_at_comfort,
                         std::uint32_t trial);
  std::optional<comms::msg::StopEvent> wait_event(std::uint32_t sequence,
                                                   std::chrono::milliseconds timeout);
  bool have_radius() const { return have_radius_; }
  const comms::msg::ComfortRadius& radius() const { return radius_msg_; }
  std::optional<std::uint32_t> model_version() const { return model_version_; }
  bool have_state() const { return have_state_; }
  const comms::msg::BaseState& state() const { return state_; }
  bool wait_commands_matched(std::chrono::milliseconds timeout) {
    return commands_.wait_for_readers(1, timeout);
  }

 private:
  comms::Writer<comms::msg::ApproachCommand> commands_;
  comms::Reader<comms::msg::StopEvent> events_;
  comms::Reader<comms::msg::BaseState> states_;
  comms::Reader<comms::msg::ComfortRadius> radius_;
  comms::msg::BaseState state_{};
  comms::msg::ComfortRadius radius_msg_{};
  std::optional<std::uint32_t> model_version_;
  bool have_state_ = false, have_radius_ = false;
  std::uint32_t sequence_ = 0;
};

// Daemon overrides for long runs (the HIL study, `proxbase-sim rig`) in a User-Mode Linux guest: a
// guest starved by its host stalls every process for up to a second now and then; those runs are
// about preferences, not about the guest's scheduler.
// Their person is also placed anew as each approach command goes out, so the tracker "jumps"
// at the start of every approach: the jump check waits longer.
inline std::vector<std::string> starved_guest_overrides() {
  return {"drives.heartbeat_timeout_s=2.0", "watchdog.pose_max_age_s=1.0",
          "watchdog.feedback_max_age_periods=100", "watchdog.feedback_mismatch_s=1.0",
          "watchdog.pose_jump_grace_s=6.0"};
}

struct RigOptions {
  std::string iface = "vcan0";
  std::string config_path;                    // robot.yaml
  std::vector<std::string> daemon_overrides;  // extra `--set key=value` for the daemon
  double loop_rate_hz = 100.0;                // Hz; UML cannot keep 1 kHz (docs/design.md §9)
  std::uint32_t domain = 0;                   // DDS domain (0 = pick one from the pid)
  std::string out_dir = "demo_out";           // bus.log
  std::string model_path;                     // the daemon's model.path ("" = the config's)
  std::string daemon_exe;                     // "" = the proxbased built beside the rig
  bool answer_prompts = false;                // the person answers SessionPrompts
  bool verbose = false;                       // echo the children's output
  std::string log_prefix = "demo";            // progress lines start with "<prefix>: "
  // DDS Security (on unless the config or daemon_overrides say dds.security=off): a throw-away
  // PKI is made in <out_dir>/pki at every start; the daemon runs as 'daemon' and the rig (the
  // person, their tracker and their tablet) as 'rig' (roles companion + tracker + simulator).
  // Outside clients of the rig (`proxbase session`, `radius`) use <out_dir>/pki.
};

// The rig's identity in its throw-away PKI.
inline constexpr const char* kRigIdentity = "rig";

// Starts the simulator, the daemon and the person; stop() (or the destructor) ends them.
class HilRig {
 public:
  explicit HilRig(RigOptions options);
  ~HilRig();
  HilRig(const HilRig&) = delete;
  HilRig& operator=(const HilRig&) = delete;

  // Returns 0 when the daemon is active and ready, else the demo's exit codes (3: a child could
  // not start, 4: the daemon is not ready); the reason is printed to stderr.
  int start();
  void stop();

  const control::RobotConfig& robot_config() const { return config_; }
  std::uint32_t domain() const { return domain_; }
  // What the rig's participant runs as; pki_dir is where a test finds the other identities.
  const comms::SecuritySettings& security() const { return security_; }
  comms::Participant& dds() { return *dds_; }
  SimControlClient& control() { return control_; }
  PersonNode& person() { return *person_; }
  DaemonLink& link() { return *link_; }
  std::vector<std::string> daemon_lines() { return daemon_.lines(); }
  // The fault campaign's process faults: SIGKILL, then reap.
  void kill_daemon();
  void kill_simulator();
  bool daemon_running() { return daemon_.running(); }
  // The model file the daemon loads and watches.
  std::string daemon_model_path() const;

  // Places the person start_distance_m ahead of the base's true pose so that the base stands at
  // IDL bearing `idl_bearing_rad` of the person; room: vertices in the person's frame (x = the
  // facing direction, y = the person's left), empty = a square of room_half_size_m.
  bool place_person_ahead(double idl_bearing_rad, double start_distance_m,
                          const std::vector<WorldPoint>& room_in_person_frame,
                          double room_half_size_m = 3.0);
  // Before the first trial: places the person start_distance_m ahead (bearing 0, in this room)
  // and waits until the daemon sees them there and has published a comfort radius. Under UML the
  // daemon's first profile for a new person is slow (cold code and data) and its comms thread
  // takes no pose meanwhile, which the pose watchdog would take for a stale tracker in trial 1.
  bool warm_up(double start_distance_m, const std::vector<WorldPoint>& room_in_person_frame,
               std::chrono::milliseconds timeout);

  // The late-stop rule (the one implementation, for the study and the rig server): a person who
  // pressed Stop only after the base had halted by itself (comfort or minimum distance) latched
  // a stop after their trial ended. end_trial() after each trial's StopEvent (disarms the
  // person); release_late_stop() lets go of that Stop, as the person would, once the base
  // reports it latched or kLateStopWait after the trial; wait = true blocks until then, false
  // only checks. The operator's side (Reset before the next approach) is the session's.
  static constexpr std::chrono::seconds kLateStopWait{2};
  void end_trial(bool stopped_by_person);
  void release_late_stop(bool wait);

 private:
  RigOptions options_;
  control::RobotConfig config_;
  std::uint32_t domain_ = 0;
  comms::SecuritySettings security_;
  std::string socket_;
  std::unique_ptr<comms::Participant> dds_;
  ChildProcess sim_;
  SimControlClient control_;
  ChildProcess daemon_;
  std::chrono::steady_clock::time_point late_stop_deadline_{};  // {} = none pending
  std::unique_ptr<PersonNode> person_;
  std::unique_ptr<DaemonLink> link_;
  bool started_ = false;
};

}  // namespace proxbase::hil_sim

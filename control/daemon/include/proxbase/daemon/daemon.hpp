// The robot daemon (`proxbase run`): lifecycle, comms bridge and model watcher around the RT
// loop body (loop_body.hpp). ros2_control-style lifecycle:
//   configure(): config validated (by the caller: load_config), model loaded, CAN opened,
//                DDS entities created, drives configured over SDO          -> "" or the error
//   activate():  drives enabled (CiA 402 walk), RT thread, comms + watcher threads started
//   shutdown():  RT thread stopped, drives ramped to zero (Halt) and disabled, threads joined
// Threads: RT (DaemonLoop at loop.rate_hz), comms (DDS readers -> mailboxes; BaseState ~50 Hz,
// StopEvents as they come, ComfortRadius 25 Hz with its own predictor), model watcher (mtime
// poll, hot swap through ModelSwap). Only the RT thread touches the drives while active.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "proxbase/comms/participant.hpp"
#include "proxbase/control/config.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/daemon/loop_body.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/daemon/ports.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"
#include "proxbase/proxemics/model_swap.hpp"

namespace proxbase::daemon {

// control::load_robot_config(path, overrides): the robot.yaml with `--set key=value` overrides,
// validated together. Throws control::ConfigError naming the key.
control::RobotConfig load_config(const std::string& path,
                                 const std::vector<std::string>& overrides);

// The drivers' settings derived from the robot configuration (one place).
firmware_if::Cia402DriveConfig drive_config(const control::RobotConfig& config, bool left);
LoopParams loop_params(const control::RobotConfig& config);
proxemics::ComfortConfig comfort_config(const control::RobotConfig& config);
// dds.security of the configuration; a non-empty `identity` replaces dds.security.identity (a
// tool runs as its own role on the robot's PKI).
comms::SecuritySettings dds_security(const control::RobotConfig& config,
                                     const std::string& identity = {});

class CommsBridge;

// Chooses the model for the person the tracker names and hot-swaps it into `models`; polls the
// chosen file's mtime/size so a re-personalised model replaces the running one. Non-RT thread.
//   The choice: <people_dir>/<person_id>/model.pxbm when people_dir is set, the id is a valid
//   person id and the file exists and was not refused; otherwise the general model (`general`:
//   model.path). A person's model that fails to load or the plausibility gate is refused (not
//   retried until the file changes) and the general model answers for them instead.
class ModelWatcher {
 public:
  // Every model (the first and each hot swap) passes check_model_plausibility() with `comfort`
  // and `gate` before it is published; a refused one leaves the running model in place.
  ModelWatcher(std::filesystem::path general, std::filesystem::path people_dir,
               proxemics::ModelSwap<>& models, const proxemics::ComfortConfig& comfort,
               const ModelGateParams& gate);
  ~ModelWatcher();
  void start(double poll_period_s = 0.25);
  void stop();
  // Loads and publishes the current choice now; "" or the error (the running model stays).
  std::string reload();
  // The person PersonPose names now ("" = nobody known); any non-RT thread. Takes effect at the
  // watcher's next poll.
  void select_person_from_non_rt(std::string_view person_id);
  std::uint64_t swaps() const noexcept { return swaps_.load(); }

 private:
  struct Choice {
    std::filesystem::path path;
    std::string label;  // "general" or the person id
  };
  struct Stamp {
    std::filesystem::file_time_type mtime{};
    std::uintmax_t size = 0;
    bool operator==(const Stamp&) const = default;
  };
  Choice choose() const;
  static Stamp stamp_of(const std::filesystem::path& path, std::error_code& ec);
  std::string load(const Choice& choice);
  void poll_once();

  std::filesystem::path general_;
  std::filesystem::path people_dir_;
  proxemics::ModelSwap<>& models_;
  proxemics::ComfortConfig comfort_;
  ModelGateParams gate_;
  mutable std::mutex person_mutex_;
  std::string person_;                  // guarded by person_mutex_
  Choice current_;                      // watcher thread (and configure) only
  Stamp current_stamp_{};
  std::map<std::filesystem::path, Stamp> refused_;  // a person's refused file, until it changes
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> swaps_{0};
  std::thread thread_;
};

class Daemon {
 public:
  // `bus` (optional): use this transport instead of opening config.can_interface (tests).
  explicit Daemon(control::RobotConfig config, firmware_if::CanBus* bus = nullptr);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  [[nodiscard]] std::string configure();
  [[nodiscard]] std::string activate();
  void shutdown();  // idempotent

  // One line describing the active daemon (for "proxbase run: active (...)").
  std::string describe() const;
  // After shutdown(): what fresh drive feedback confirmed ("" if the drives were never active).
  const std::string& shutdown_report() const noexcept { return shutdown_report_; }
  // The daemon's DDS participant (after configure()), for a test tracker sharing its identity.
  const comms::Participant& participant() const { return *participant_; }
  const control::RobotConfig& config() const noexcept { return config_; }
  const control::LoopStats* loop_stats() const noexcept;
  // After activate(): what the RT thread was granted (SCHED_FIFO, mlockall), for benches and logs.
  const control::RtSetupReport* rt_setup() const noexcept { return loop_ ? &loop_->setup_report() : nullptr; }
  // "SCHED_FIFO 80 + memory locked", "default scheduler + memory not locked", ...: what the RT
  // thread runs with, as granted (part of describe()).
  std::string rt_scheduling_text() const;
  const proxemics::ModelSwap<>& models() const noexcept { return models_; }
  ModelWatcher* watcher() noexcept { return watcher_.get(); }
  Ports& ports() noexcept { return *ports_; }

 private:
  control::RobotConfig config_;
  firmware_if::CanBus* bus_ = nullptr;
  std::unique_ptr<firmware_if::CanBus> owned_bus_;
  std::unique_ptr<Ports> ports_;
  proxemics::ModelSwap<> models_;
  std::unique_ptr<ModelWatcher> watcher_;
  std::unique_ptr<firmware_if::Cia402Drive> left_, right_;
  std::unique_ptr<firmware_if::CanopenMaster> master_;
  std::unique_ptr<comms::Participant> participant_;
  std::unique_ptr<CommsBridge> comms_;
  std::unique_ptr<DaemonLoop> body_;
  std::unique_ptr<control::RtLoop> loop_;
  bool configured_ = false;
  bool active_ = false;
  std::string shutdown_report_;
};

}  // namespace proxbase::daemon

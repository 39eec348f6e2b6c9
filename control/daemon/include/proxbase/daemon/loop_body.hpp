// DaemonLoop: the daemon's RT loop body (docs/design.md §3). One cycle, in this order:
//   1. read every pending CAN frame (non-blocking) -> drives (DriveLink)
//   2. drive feedback + supervision (NMT state, TPDO age, consistency) + odometry
//   3. latest person pose (non-finite / jumping poses refused) / room / stop+reset / approach /
//      liveliness from the comms mailboxes
//   4. predictor: comfort distance along the CURRENT bearing, every cycle (wait-free ModelSwap)
//   5. safety stage, supervision (safety_stage.hpp: Reset, watchdogs, stop latch; every
//      category 1 trip latches it), then the measured lateness (wake-up, TPDO age) the
//      controller brakes with
//   6. approach controller (floor, floor speed cap)
//   6a. safety stage, gate: whenever the latch is latched (or a category 1 trip is active) the
//       quick stop goes to both drives this cycle whatever the controller decided; a pending
//       reset writes zero targets only
//   6b. shutdown mode (once requested): halt, then disable, the gate's quick stop kept
//   7. RPDOs to the drives (+ SDO / NMT safety frames to drives the RPDO may not reach), then
//      SYNC + master heartbeat
//   8. snapshot + stop events to the comms side (mailbox / SPSC queue)
// Between cycles, safety_cycle() (woken by the stop thread) puts a new Stop on the bus at once
// (the safety stage's fast path). The path of a DDS Stop end to end: docs/stop_path.md.
// cycle() is RT: noexcept, no allocation, no locks, no I/O but the CAN bus and the clock.
//
// Frames: the controller works in REP-103 world coordinates (odometry frame; the base starts at
// the origin facing +x); the predictor is asked through proxemics/world_frame.hpp, the one
// world <-> scene adapter.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/odometry.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/daemon/drive_link.hpp"
#include "proxbase/daemon/ports.hpp"
#include "proxbase/daemon/safety_stage.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/model_swap.hpp"
#include "proxbase/proxemics/world_frame.hpp"

namespace proxbase::daemon {

struct LoopParams {
  control::ApproachControllerParams controller{};
  control::WatchdogParams watchdog{};
  control::StopLatchParams latch{};
  control::OdometryParams odometry{};
  DriveSupervisionParams supervision{};
  double period_s = 0.005;        // s, nominal loop period
  double default_room_half_size_m = 5.0;  // square room around the person until a Room arrives
};

// Room used before any Room message: a square centred on the person, in the scene frame. // RT
proxemics::RoomPolygon default_room_around(const proxemics::WorldPose& person,
                                           double half_size_m) noexcept;
// Bearing of `robot` as seen from a person at `person` facing `person_yaw` (IDL convention:
// CCW from the facing, rad in (-pi, pi]). // RT
double bearing_from_person(const control::Pose2d& person, double robot_x, double robot_y) noexcept;

class DaemonLoop final : public control::RtLoopBody {
 public:
  // The predictor configuration is applied here (non-RT). Throws std::invalid_argument on a bad one.
  DaemonLoop(const LoopParams& params, firmware_if::CanBus& bus, firmware_if::Cia402Drive& left,
             firmware_if::Cia402Drive& right, firmware_if::CanopenMaster& master, Ports& ports,
             const proxemics::ModelSwap<>& models, const proxemics::ComfortConfig& comfort);

  void cycle(const control::CycleInfo& info) noexcept override;  // RT
  // The stop fast path (RtLoop::wake_from_non_rt after a Stop reached ports.stop): takes the
  // stop mailbox and, if the latch is (now) latched, puts the quick-stop RPDOs and a SYNC on
  // the bus at once instead of at the next period. Same latch, same writer of the bus. // RT
  void safety_cycle() noexcept override;

  // For tests: the last computed outputs.
  const control::ControllerOutputs& outputs() const noexcept { return out_; }
  const LoopSnapshot& snapshot() const noexcept { return snap_; }
  std::uint64_t gated_cycles() const noexcept { return safety_.gated_cycles(); }

  // Shutdown mode. From the next cycle the loop halts the drives (zero target, Halt bit), then
  // disables them; done once both left Operation Enabled. Called by the daemon's thread. // RT-safe
  void request_shutdown_from_non_rt() noexcept { shutdown_requested_.store(true, std::memory_order_release); }
  bool shutdown_done_from_non_rt() const noexcept { return shutdown_done_.load(std::memory_order_acquire); }
  static constexpr double kShutdownPhaseS = 1.0;  // s, longest halt and longest disable phase
  std::uint64_t safety_cycles() const noexcept { return safety_cycles_; }

 private:
  void read_bus(control::TimeNs now) noexcept;                       // RT
  void take_inputs(control::TimeNs now) noexcept;                    // RT
  void take_person(const PersonSample& sample, control::TimeNs now) noexcept;  // RT
  void predict() noexcept;                                           // RT
  void track_lateness(const control::CycleInfo& info, control::TimeNs now) noexcept;  // RT
  void shutdown_step(control::TimeNs now) noexcept;                  // RT, step 6b
  void publish(control::TimeNs now) noexcept;                        // RT
  double speed_at_trigger() const noexcept;                          // RT, m/s, >= 0

  LoopParams params_;
  firmware_if::CanBus& bus_;
  firmware_if::Cia402Drive* drives_[2];
  DriveLink link_;
  SafetyStage safety_;
  firmware_if::CanopenMaster& master_;
  Ports& ports_;
  const proxemics::ModelSwap<>& models_;
  proxemics::ComfortPredictor predictor_;
  control::Odometry odometry_;
  control::ApproachController controller_;

  std::array<firmware_if::CanFrame, 64> frames_{};
  PersonSample person_{};
  RoomSample room_{};
  StopSample stop_{};
  ApproachSample approach_{};
  LivelinessSample liveliness_{};
  control::TimeNs pose_implausible_until_ = 0;  // a non-finite or jumping pose was seen
  control::TimeNs approach_began_ = 0;          // the controller entered turning/approaching
  double lateness_hold_s_ = 0.0;       // s, decaying maximum of the loop's wake-up lateness
  std::uint64_t safety_cycles_ = 0;    // safety cycles that put a quick stop on the bus
  std::atomic<bool> shutdown_requested_{false};
  std::atomic<bool> shutdown_done_{false};
  int shutdown_phase_ = 0;            // 0 not begun, 1 halting, 2 disabling
  control::TimeNs shutdown_phase_since_ = 0;
  bool stop_publisher_seen_ = false;  // dead-man: liveliness reported alive at least once
  bool first_cycle_ = true;
  control::TimeNs last_now_ = 0;
  control::ControllerInputs in_{};
  control::WatchdogInputs wd_{};
  control::ControllerOutputs out_{};
  control::ControllerMode last_mode_ = control::ControllerMode::kIdle;
  double trigger_speed_ = 0.0;             // m/s, speed when the current stop was taken
  TriggerScene scene_{};                   // what predict() was given in this cycle
  TriggerScene trigger_scene_{};           // ... and in the cycle the current stop was taken in
  double previous_commanded_speed_ = 0.0;  // m/s, mean wheel target of the previous cycle
  std::uint32_t model_version_ = 0;
  bool pending_record_ = false;
  StopRecord record_{};
  LoopSnapshot snap_{};
};

}  // namespace proxbase::daemon

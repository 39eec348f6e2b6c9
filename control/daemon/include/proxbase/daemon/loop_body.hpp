// DaemonLoop: the daemon's RT loop body (docs/design.md §3). One cycle, in this order:
//   1. read every pending CAN frame (non-blocking) -> drives (DriveLink)
//   2. drive feedback + supervision (NMT state, TPDO age, consistency) + odometry
//   3. latest person pose (non-finite / jumping poses refused) / room / stop+reset / approach /
//      liveliness from the comms mailboxes
//   4. predictor: comfort distance along the CURRENT bearing, every cycle (wait-free ModelSwap)
//   5. watchdogs (+ stop latch: every category 1 trip latches it; a Reset re-arms both), then
//      the measured lateness (wake-up, TPDO age) the controller brakes with
//   6. approach controller (floor, floor speed cap)
//   6a. safety gate: whenever the latch is latched (or a category 1 trip is active) the quick
//       stop goes to both drives this cycle whatever the controller decided; a pending reset
//       writes zero targets only
//   7. RPDOs to the drives (+ SDO / NMT safety frames to drives the RPDO may not reach), then
//      SYNC + master heartbeat
//   8. snapshot + stop events to the comms side (mailbox / SPSC queue)
// Between cycles, safety_cycle() (woken by the stop thread) puts a new Stop on the bus at once.
// cycle() is RT: noexcept, no allocation, no locks, no I/O but the CAN bus and the clock.
//
// Frames: the controller works in REP-103 world coordinates (odometry frame; the base starts at
// the origin facing +x). The predictor's scene frame (features.hpp) is reached ONCE, here, with
// scene_point_from_rep103 / scene_orientation_from_rep103_yaw. A bearing beta in the IDL
// convention (CCW from the person's facing) is the predictor bearing -beta in the scene frame
// (the scene frame is mirrored: y down).
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/odometry.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/control/stop_latch.hpp"
#include "proxbase/control/watchdogs.hpp"
#include "proxbase/daemon/drive_link.hpp"
#include "proxbase/daemon/ports.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/model_swap.hpp"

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

// Room used before any Room message: a square centred on the person (scene frame). // RT
proxemics::RoomPolygon default_room_around(proxemics::Vec2 person_scene, double half_size_m) noexcept;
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
  std::uint64_t gated_cycles() const noexcept { return gated_cycles_; }
  std::uint64_t safety_cycles() const noexcept { return safety_cycles_; }

 private:
  void read_bus(control::TimeNs now) noexcept;                       // RT
  void take_inputs(control::TimeNs now) noexcept;                    // RT
  void take_person(const PersonSample& sample, control::TimeNs now) noexcept;  // RT
  void predict() noexcept;                                           // RT
  void handle_reset(control::TimeNs now) noexcept;                   // RT
  void run_safety(control::TimeNs now, std::uint32_t overruns) noexcept;  // RT
  void gate_outputs() noexcept;                                      // RT, step 6a
  control::StopSignals stop_signals() const noexcept;                // RT, from stop_
  void track_lateness(const control::CycleInfo& info, control::TimeNs now) noexcept;  // RT

  // A Reset waits this long for faulted drives to leave Fault before it is refused.
  static constexpr double kFaultResetTimeoutS = 1.0;
  void publish(control::TimeNs now) noexcept;                        // RT
  double speed_at_trigger() const noexcept;                          // RT, m/s, >= 0

  LoopParams params_;
  firmware_if::CanBus& bus_;
  firmware_if::Cia402Drive* drives_[2];
  DriveLink link_;
  firmware_if::CanopenMaster& master_;
  Ports& ports_;
  const proxemics::ModelSwap<>& models_;
  proxemics::ComfortPredictor predictor_;
  control::Odometry odometry_;
  control::Watchdogs watchdogs_;
  control::StopLatch latch_;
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
  control::ResetRefusal reset_refusal_ = control::ResetRefusal::kNone;
  std::uint64_t gated_cycles_ = 0;     // cycles in which the gate overrode the controller
  std::uint64_t safety_cycles_ = 0;    // safety cycles that put a quick stop on the bus
  std::uint32_t handled_resets_ = 0;  // Reset samples seen
  std::uint32_t latch_resets_ = 0;    // Reset samples passed on to the latch (fault reset done)
  std::uint32_t latch_seen_resets_ = 0;  // latch_resets_ as of the previous run_safety
  bool reset_pending_ = false;
  control::TimeNs reset_deadline_ = 0;
  bool stop_publisher_seen_ = false;  // dead-man: liveliness reported alive at least once
  bool first_cycle_ = true;
  control::TimeNs last_now_ = 0;
  control::ControllerInputs in_{};
  control::WatchdogInputs wd_{};
  control::ControllerOutputs out_{};
  control::ControllerMode last_mode_ = control::ControllerMode::kIdle;
  double trigger_speed_ = 0.0;             // m/s, speed when the current stop was taken
  double previous_commanded_speed_ = 0.0;  // m/s, mean wheel target of the previous cycle
  std::uint32_t model_version_ = 0;
  bool pending_record_ = false;
  StopRecord record_{};
  LoopSnapshot snap_{};
};

}  // namespace proxbase::daemon

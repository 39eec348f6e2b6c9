// SimulatedDrive: one CiA 402 wheel drive (CANopen slave) in profile velocity mode, as the
// master sees it on the bus. Pure and deterministic: the caller passes simulated time in and
// collects the frames the drive sends; nothing here touches a socket or a clock.
//
// What it models (docs/design.md §4), because stop distances depend on it:
//  - NMT: Initialisation -> boot-up message -> Pre-operational; start/stop/pre-op/reset node/
//    reset communication. SDO in Pre-operational and Operational, PDOs only in Operational.
//  - Heartbeat producer (0x1017, ms) and consumer (0x1016 sub 1 = (node << 16) | timeout ms):
//    the consumer arms on the first heartbeat of the watched node; when that node stays silent
//    for the timeout, the drive sends EMCY 0x8130 and performs a quick stop. A later heartbeat
//    re-arms it and clears the error (EMCY 0x0000).
//  - 0x6007 abort connection option code (CiA 402): on an "abort connection" event - the
//    heartbeat consumer timed out, or the node left NMT Operational for Stopped or a reset (reset
//    node / reset communication) while its drive function was enabled - the drive acts by
//    itself: 0 no action (it keeps its last target and drives on), 1 fault (EMCY 0x8130, Fault
//    Reaction Active, Fault), 2 disable voltage (Switch On Disabled, the motor coasts), 3 quick
//    stop (0x605A / 0x6085). NMT Pre-operational is not such an event (CiA 402): the drive keeps
//    its last target (its PDOs stop), unless DriveConfig::abort_on_pre_operational models a drive
//    that also reacts there.
//  - Identity: 0x1000 device type and 0x1018 vendor id / product code / revision / serial from
//    DriveConfig (defaults: the configuration's default expectation, od::kDefault*).
//  - SDO answer time: every SDO response leaves DriveConfig::sdo_response_delay_s after its
//    request (a slow drive; CiA 301 sets no limit), in request order.
//  - Expedited SDO server over exactly firmware_if::od::kObjects; abort 0x06020000 for missing
//    objects, 0x06090011 for missing sub-indices, 0x06010002 for read-only writes, 0x06070010
//    for a size mismatch, 0x05040001 for an unknown or unsupported command specifier,
//    0x06090030 for values out of range (mode of operation other than 0/3, ...).
//  - PDOs 1..4 each way per the mapping objects, packed and unpacked by the codec (encode_pdo /
//    decode_pdo); power-on mapping = DriveConfig::pdo_layout (default: PdoLayout::defaults(),
//    the master's default), the PDOs it does not use disabled (COB-ID bit 31, count 0); with
//    DriveConfig::fixed_pdo_mapping the mapping objects are read-only (abort 0x06010002), as on
//    a drive whose mapping cannot be changed. RPDOs applied on SYNC (transmission type <= 240)
//    or on arrival (254/255); TPDOs sent on every n-th SYNC.
//  - The exact CiA 402 power state machine, all transitions 0..16 driven by the controlword
//    (fault reset on the rising edge of bit 7), statusword per the docs/design.md §4 masks plus voltage
//    enabled (4), remote (9), target reached (10) and speed = 0 (12).
//  - Profile velocity: the commanded velocity ramps toward 0x60FF at 0x6083 (speeding up) or
//    0x6084 (slowing down); halt (bit 8) ramps to zero on 0x6084; quick stop per 0x605A
//    (1/5: 0x6084 ramp, 2/6 (and 3/4/7/8): 0x6085 ramp, 0: disable at once; 0..4 end in Switch
//    On Disabled, 5..8 stay in Quick Stop Active). The actual velocity follows the commanded one
//    through a first-order lag (motor + load time constant); the encoder position integrates it.
//  - Latched faults (injected): Fault Reaction Active ramps down on 0x6085, then Fault; EMCY
//    with the fault's code; only a fault-reset rising edge in Fault clears it (EMCY 0x0000).
//  - A disabled drive (not Operation Enabled / Quick Stop Active / Fault Reaction Active) has
//    no drive function: its commanded velocity is zero and the motor settles through the lag.
// Velocities are in encoder counts/s, accelerations in counts/s², positions in counts.
#pragma once

#include <cstdint>
#include <vector>

#include <proxbase/firmware_if/can_frame.hpp>
#include <proxbase/firmware_if/canopen_codec.hpp>
#include <proxbase/firmware_if/cia402.hpp>
#include <proxbase/firmware_if/object_dictionary.hpp>

#include "proxbase/hil_sim/drive_object_dictionary.hpp"

namespace proxbase::hil_sim {

struct DriveConfig {
  std::uint8_t node_id = 1;
  double motor_time_constant_s = 0.020;          // first-order lag of actual velocity
  // Power-on defaults of the ramp objects (the master normally overwrites them by SDO).
  std::uint32_t profile_acceleration = 20000;    // 0x6083, counts/s²
  std::uint32_t profile_deceleration = 20000;    // 0x6084, counts/s²
  std::uint32_t quick_stop_deceleration = 60000; // 0x6085, counts/s²
  std::int16_t quick_stop_option = 2;            // 0x605A
  std::int16_t abort_connection_option = 3;      // 0x6007 power-on value (the master writes it)
  double velocity_window = 20.0;    // counts/s: |actual - target| for "target reached"
  double speed_zero_threshold = 10.0;  // counts/s: |actual| below this reports speed = 0
  double max_substep_s = 0.001;     // physics integration step bound
  double sdo_response_delay_s = 0.0;  // s from an SDO request to its response (a slow drive)
  bool abort_on_pre_operational = false;  // non-standard: 0x6007 reaction on NMT pre-operational too
  // Identity (0x1000, 0x1018 sub 1..4).
  std::uint32_t device_type = firmware_if::od::kDefaultDeviceType;
  std::uint32_t vendor_id = firmware_if::od::kDefaultVendorId;
  std::uint32_t product_code = firmware_if::od::kDefaultProductCode;
  std::uint32_t revision = 0x00010000u;
  std::uint32_t serial = 0;  // 0: the node id
  // PDO mapping at power-on, and whether the master may change it.
  firmware_if::PdoLayout pdo_layout = firmware_if::PdoLayout::defaults();
  bool fixed_pdo_mapping = false;
};

// A named alternative layout for the simulator (proxbase_hil_sim --pdo-layout other_maker): a
// drive of another maker whose fixed mapping differs from the default - RPDO2 = controlword +
// target velocity, TPDO1 = statusword + modes of operation display 0x6061 + velocity actual,
// TPDO3 = position actual.
firmware_if::PdoLayout other_maker_pdo_layout();

class SimulatedDrive {
 public:
  explicit SimulatedDrive(const DriveConfig& config);

  // Power-on at sim time t: NMT initialisation, boot-up message, Pre-operational; CiA 402
  // Not Ready To Switch On -> Switch On Disabled (transitions 0, 1).
  void power_on(double t_s);

  // One frame seen on the bus at sim time t (the drive filters what concerns it).
  void handle_frame(const firmware_if::CanFrame& frame, double t_s);

  // Advances physics and timers (heartbeat producer/consumer, event PDOs) to t (non-decreasing).
  void advance_to(double t_s);

  // Latches a drive fault (e.g. 0x2310 over-current): Fault Reaction Active, EMCY, then Fault.
  void inject_fault(std::uint16_t emcy_code = firmware_if::kEmcyOverCurrent);

  // Moves the frames sent since the last call to the end of `out` (timestamps = sim time, ns).
  void take_outbox(std::vector<firmware_if::CanFrame>& out);

  // --- Observers (tests, the base model, the control socket) ---
  std::uint8_t node_id() const { return config_.node_id; }
  firmware_if::NmtState nmt_state() const { return nmt_; }
  firmware_if::Cia402State power_state() const { return state_; }
  std::uint16_t statusword() const;
  std::uint16_t controlword() const;
  double commanded_velocity() const { return v_cmd_; }  // ramp output, counts/s
  double actual_velocity() const { return v_act_; }     // after the motor lag, counts/s
  double position() const { return position_; }         // counts (not wrapped)
  bool fault_latched() const { return fault_latched_; }
  std::uint16_t last_emcy_code() const { return last_emcy_code_; }
  bool heartbeat_consumer_timed_out() const { return hb_consumer_timed_out_; }
  double time() const { return t_; }
  const DriveObjectDictionary& object_dictionary() const { return od_; }

 private:
  using State = firmware_if::Cia402State;

  void enter_nmt(firmware_if::NmtState s);
  void reset_application();
  void send(const firmware_if::CanFrame& f);
  void send_emcy(std::uint16_t code);
  void send_sdo(const firmware_if::CanFrame& f);  // after sdo_response_delay_s
  void release_sdo_responses();

  void on_nmt(const firmware_if::CanFrame& f);
  void on_sync();
  void on_sdo(const firmware_if::CanFrame& f);
  void on_rpdo(int pdo, const firmware_if::CanFrame& f);
  void on_heartbeat(const firmware_if::CanFrame& f);
  void abort_connection();  // the 0x6007 reaction

  std::uint32_t sdo_download(std::uint16_t index, std::uint8_t sub, firmware_if::SdoValue v);
  std::uint32_t check_mapping_write(std::uint16_t index, std::uint8_t sub, std::uint32_t raw) const;
  void apply_rpdo(int pdo, const firmware_if::CanFrame& f);  // pdo 0..3 = RPDO1..4
  void send_tpdo(int pdo);                                   // 0..3 = TPDO1..4
  firmware_if::PdoMap mapping(std::uint16_t map_index) const;

  // Power state machine.
  void write_controlword(std::uint16_t cw);
  void evaluate_controlword();
  void set_state(State s);
  bool quick_stop_ends_disabled() const;
  double stop_deceleration() const;

  void step_physics(double dt);
  void update_process_objects();

  DriveConfig config_;
  DriveObjectDictionary od_;
  double t_ = 0.0;
  bool powered_ = false;

  firmware_if::NmtState nmt_ = firmware_if::NmtState::kBootUp;
  State state_ = State::kNotReadyToSwitchOn;
  std::uint16_t previous_controlword_ = 0;  // for the fault-reset edge
  bool fault_latched_ = false;
  std::uint16_t last_emcy_code_ = 0;

  double v_cmd_ = 0.0;
  double v_act_ = 0.0;
  double position_ = 0.0;

  // Heartbeat producer / consumer.
  double next_heartbeat_t_ = 0.0;
  bool hb_consumer_armed_ = false;
  bool hb_consumer_timed_out_ = false;
  double hb_consumer_last_t_ = 0.0;

  // PDOs.
  bool rpdo_pending_[firmware_if::kMaxPdos] = {};
  firmware_if::CanFrame rpdo_pending_frame_[firmware_if::kMaxPdos];
  int sync_count_[firmware_if::kMaxPdos] = {};

  std::vector<firmware_if::CanFrame> outbox_;
  struct PendingSdo {
    double due_s;
    firmware_if::CanFrame frame;
  };
  std::vector<PendingSdo> pending_sdo_;  // in request order
};

}  // namespace proxbase::hil_sim

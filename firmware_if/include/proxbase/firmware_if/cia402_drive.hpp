// Cia402Drive: the CANopen master's driver for one CiA 402 wheel drive in profile velocity mode.
//
// Two halves:
//  * Start-up (not RT, blocking, bounded): configure() writes the drive's parameters and PDO
//    mapping over expedited SDO; enable() walks the power state machine to Operation Enabled.
//    Both return "" on success or a diagnostic naming the node, object, abort code or state.
//  * Cycle (RT: noexcept, no allocation, no blocking): the control loop, every period,
//      1. bus.receive(...) and hands every frame to handle_frame(frame, now_ns) of each drive
//         (a drive ignores frames of other nodes; now_ns is the loop's CLOCK_MONOTONIC time);
//      2. reads state()/velocity_mps()/position_m()/heartbeat_lost(now_ns)/has_fault();
//      3. sets set_target_velocity(), request_halt(), request_quick_stop() ... as decided;
//      4. make_rpdo(frame) and bus.send(frame) for each drive;
//      5. CanopenMaster::cycle() sends SYNC (the drives apply RPDO1 and answer TPDO1/TPDO2 on it)
//         and the master heartbeat.
//
// Safety behaviour (docs/design.md section 4):
//  * The target velocity sent is 0 unless the drive reports Operation Enabled and the master is
//    commanding enable operation; request_enable() and request_fault_reset() also reset the
//    commanded target to 0, so a leftover target can never make a motor jump on (re-)enable.
//  * request_quick_stop() is a latched category-1 stop: controlword quick stop (ramp on 0x6085;
//    with option code 2 the drive ends in Switch On Disabled). It stays latched until
//    request_enable().
//  * A fault, or the drive leaving Operation Enabled on its own (e.g. its heartbeat consumer
//    tripped), drops the enable request: the drive stays disabled until the controller calls
//    request_fault_reset() (when faulted) and request_enable() again.
//  * Fault reset is sent only on request: one cycle of controlword 0x0000 with target 0, then the
//    0x0080 rising edge, held until the drive leaves Fault (bounded by kFaultResetHoldCycles).
//  * Staleness is judged by the master's own receive time (now_ns passed in), never the
//    drive's; "no data yet" counts as lost.
#pragma once

#include <chrono>
#include <cstdint>
#include <span>
#include <string>

#include "proxbase/common/clock.hpp"
#include "proxbase/firmware_if/can_bus.hpp"
#include "proxbase/firmware_if/canopen_codec.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"
#include "proxbase/firmware_if/wheel_units.hpp"

namespace proxbase::firmware_if {

// What configure() expects the node to be (CiA 302-style identity check, read by SDO before
// anything is written): 0x1000 device type, 0x1018 sub 1 vendor id, sub 2 product code, and
// optionally sub 3 revision / sub 4 serial number. 0 = not checked (as CiA 302's 0x1F84..0x1F88).
struct DriveIdentity {
  std::uint32_t device_type = od::kDefaultDeviceType;    // 0x1000
  std::uint32_t vendor_id = od::kDefaultVendorId;         // 0x1018:01
  std::uint32_t product_code = od::kDefaultProductCode;   // 0x1018:02
  std::uint32_t revision = 0;                             // 0x1018:03 (0: any)
  std::uint32_t serial = 0;                               // 0x1018:04 (0: any)
};

// How configure() sets up Cia402DriveConfig::pdo_layout (pdo_layout.hpp; default = today's
// layout; packed and unpacked by the codec, shared with the simulator). Only the PDOs the layout
// uses are touched:
//  kWrite:  the CiA 301 mapping procedure (disable, clear, map, count, enable) - drives with
//           re-mappable PDOs;
//  kVerify: the drive's mapping is fixed (read-only mapping objects): read each used PDO's
//           mapping back and refuse start unless it is exactly the layout's ("node 1: PDO
//           mapping 0x1a00 (TPDO1 mapping): the drive maps 3 objects (...), the layout 2 (...)");
//           the communication parameters are still written (COB-ID, transmission type 1).
enum class PdoMappingMode : std::uint8_t { kWrite, kVerify };
const char* to_string(PdoMappingMode m) noexcept;

// Why the last start-up call failed, as data, so a caller can name its own keys without reading
// the diagnostic's words (the text stays the human's).
enum class StartupFailureKind : std::uint8_t {
  kNone,
  kBadConfiguration,     // validate_config() refused
  kIdentityMismatch,     // 0x1000 / 0x1018 not the expected drive
  kSdoSendFailed,        // the bus refused the request
  kSdoTimeout,           // no answer within sdo_timeout x (1 + sdo_retries)
  kSdoAborted,           // the drive aborted (abort_code, index)
  kSdoUnexpected,        // an answer of the wrong kind
  kPdoMappingMismatch,   // verify: the drive's fixed mapping differs (direction)
  kReadBackMismatch,     // 0x6007 or 0x6060 read back another value than written
};
const char* to_string(StartupFailureKind k) noexcept;
struct StartupFailure {
  StartupFailureKind kind = StartupFailureKind::kNone;
  std::uint16_t index = 0;        // the object of the failing SDO (0 if none)
  std::uint8_t sub = 0;
  std::uint32_t abort_code = 0;   // kSdoAborted: CiA 301 abort code
  PdoDirection direction = PdoDirection::kRpdo;  // kPdoMappingMismatch
  // The failing SDO addressed a PDO mapping object (0x1600..0x1603 / 0x1A00..0x1A03).
  bool on_pdo_mapping_object() const noexcept {
    return (index >= 0x1600 && index <= 0x1603) || (index >= 0x1A00 && index <= 0x1A03);
  }
};

struct Cia402DriveConfig {
  std::uint8_t node_id = 1;                      // CANopen node of the drive, 1..127
  WheelGeometry wheel;                           // counts <-> metres (wheel_units.hpp)
  double profile_acceleration_mps2 = 0.5;        // -> 0x6083, m/s^2 at the rim
  double profile_deceleration_mps2 = 0.5;        // -> 0x6084 (also the Halt ramp), m/s^2
  double quick_stop_deceleration_mps2 = 1.5;     // -> 0x6085, m/s^2
  std::int16_t quick_stop_option_code = 2;       // -> 0x605A; 2 = ramp on 0x6085 then Switch On Disabled
  std::int16_t abort_connection_option = 3;      // -> 0x6007; 3 = quick stop on heartbeat loss, NMT Stopped, reset, bus-off
  double max_velocity_mps = 1.0;                 // set_target_velocity() clamps to +-this, m/s
  std::chrono::milliseconds drive_heartbeat_period{50};    // -> 0x1017, drive's producer period
  std::chrono::milliseconds drive_heartbeat_timeout{200};  // master: drive heartbeat lost after this
  std::uint8_t master_node_id = 0x7F;            // whose heartbeat the drive consumes (0x1016)
  std::chrono::milliseconds master_heartbeat_timeout{250}; // -> 0x1016 sub 1 consumer timeout
  // Start-up SDO client: each expedited transfer waits sdo_timeout for its answer; on a
  // timeout it sends the CiA 301 abort (0x05040000) and tries again, sdo_retries more times.
  // CiA 301 sets no answer time; drives answering in 100..400 ms exist (issue 28). A late answer
  // to an earlier attempt of the same transfer is accepted (the drive did it; every start-up
  // write is idempotent and no two consecutive transfers address the same object).
  std::chrono::milliseconds sdo_timeout{1000};
  int sdo_retries = 2;
  DriveIdentity expected_identity{};             // checked first by configure()
  PdoMappingMode pdo_mapping = PdoMappingMode::kWrite;
  // Which PDO carries which object (validate_config() refuses an invalid one).
  PdoLayout pdo_layout = PdoLayout::defaults();
  std::chrono::milliseconds state_transition_timeout{500}; // max time in one state during enable()
  std::chrono::milliseconds startup_cycle{10};   // RPDO/SYNC period used by enable()
  // The start-up half's clock (CLOCK_MONOTONIC; a test may run the start-up against a simulated
  // bus in simulated time). The RT half takes its time as arguments.
  TimeNs (*clock)() noexcept = &monotonic_now;
};

class Cia402Drive {
 public:
  static constexpr int kFaultResetHoldCycles = 50;

  explicit Cia402Drive(const Cia402DriveConfig& config) noexcept;
  const Cia402DriveConfig& config() const noexcept { return config_; }
  // "" when config is usable, else what is wrong (node id range, geometry, timeouts).
  std::string validate_config() const;

  // ---- Start-up (not RT) ------------------------------------------------------------------------
  // First the identity check (CiA 302 style): reads 0x1000 and 0x1018 sub 1/2 (sub 3/4 when
  // expected) and refuses, before anything is written, a node that is not the expected drive:
  // "node 1: identity mismatch: found device type 0x..., vendor id 0x..., product code 0x...;
  // expected ...". Then sends NMT pre-operational to the node, and writes 0x6060 = 3,
  // 0x6083/0x6084/0x6085, 0x605A, 0x6007 (read back: a drive that keeps 0 would drive on
  // without its master), 0x1017, 0x1016 sub 1 and the PDO mapping of canopen_codec.hpp (RPDO1,
  // TPDO1, TPDO2, transmission type 1; with PdoMappingMode::kVerify the mapping is read and
  // compared instead), and reads 0x6060 back. Frames of other kinds seen meanwhile go
  // through handle_frame(). Returns "" or e.g. "node 1: SDO write 0x6083:00 (profile
  // acceleration) = 0x00000fa0: aborted 0x06020000 (object does not exist ...)".
  [[nodiscard]] std::string configure(CanBus& bus);
  // Expedited SDO transfers (blocking, bounded by config.sdo_timeout x (1 + sdo_retries)). ""
  // or a diagnostic. With `keepalive`, the master heartbeat goes on while waiting (drives whose
  // heartbeat consumer runs).
  [[nodiscard]] std::string sdo_write(CanBus& bus, std::uint16_t index, std::uint8_t sub, SdoValue value,
                                      CanopenMaster* keepalive = nullptr);
  [[nodiscard]] std::string sdo_read(CanBus& bus, std::uint16_t index, std::uint8_t sub, SdoValue& value,
                                     CanopenMaster* keepalive = nullptr);
  // The identity read by the last configure() (0 where not read).
  const DriveIdentity& found_identity() const noexcept { return found_identity_; }
  // Why the last configure() (or SDO transfer) failed; kNone after one that succeeded.
  const StartupFailure& last_startup_failure() const noexcept { return failure_; }
  // Orderly end (not RT, after the RT loop stopped; the drive disabled): disables the drive's
  // heartbeat consumer (0x1016 sub 1 = 0) while `master` keeps producing the heartbeat, then NMT
  // enter pre-operational (its PDOs stop). The master's heartbeat may then end without the drive
  // raising EMCY 0x8130 or its 0x6007 reaction. One SDO attempt (sdo_timeout), so a shutdown
  // stays short on a lossy link. "" or a diagnostic. A drive that is not told
  // (daemon killed) keeps its consumer armed and stops by itself, as intended.
  [[nodiscard]] std::string release(CanBus& bus, CanopenMaster& master);
  // Sends NMT start (if the drive is not operational) and cycles RPDO1 + SYNC every
  // config.startup_cycle until the drive reports Operation Enabled. Returns "" or e.g.
  // "node 1: stuck in Switch On Disabled (statusword 0x0040) for 500 ms". Refuses a faulted
  // drive (reset it explicitly first). Sends SYNC itself: call it before the RT loop runs.
  // With `master`, each start-up cycle uses master->cycle() (SYNC + master heartbeat), so drives
  // whose heartbeat consumer already runs do not trip while being enabled.
  [[nodiscard]] std::string enable(CanBus& bus, std::chrono::milliseconds timeout,
                                   CanopenMaster* master = nullptr);
  // Enables several drives on one bus together (one SYNC per cycle for all). "" or the first
  // drive's diagnostic.
  [[nodiscard]] static std::string enable_all(CanBus& bus, std::span<Cia402Drive* const> drives,
                                              std::chrono::milliseconds timeout,
                                              CanopenMaster* master = nullptr);

  // ---- Cycle (RT) -------------------------------------------------------------------------------
  // Consumes the layout's TPDOs, heartbeat, EMCY and SDO responses of this node; false if the
  // frame is not for this drive, is a PDO the layout does not use, or is malformed (counted in
  // malformed_frames(), e.g. a TPDO of the layout with another length). now_ns: master's
  // CLOCK_MONOTONIC receive time. // RT
  bool handle_frame(const CanFrame& frame, TimeNs now_ns) noexcept;
  // Commanded rim velocity, clamped to +-max_velocity_mps (NaN -> 0). // RT
  void set_target_velocity(double v_mps) noexcept;
  // Category-2 stop: Halt bit (ramp on 0x6084, drive stays enabled). // RT
  void request_halt(bool halt) noexcept { halt_ = halt; }
  // Category-1 stop, latched until request_enable(). // RT
  void request_quick_stop() noexcept;
  // Walk toward Operation Enabled; clears the quick-stop latch and the commanded target. // RT
  void request_enable() noexcept;
  // Walk toward Switch On Disabled (power off, no ramp beyond the drive's own). // RT
  void request_disable() noexcept;
  // Explicit fault reset (zero target written first); does not re-enable by itself. // RT
  void request_fault_reset() noexcept;
  // The command RPDO for this cycle (controlword + target velocity, on the layout's RPDO). // RT
  void make_rpdo(CanFrame& out) noexcept;

  // ---- State (RT getters) -------------------------------------------------------------------------
  Cia402State state() const noexcept { return state_; }
  std::uint16_t statusword() const noexcept { return statusword_; }
  std::uint16_t last_controlword() const noexcept { return last_controlword_; }
  bool has_feedback() const noexcept { return tpdo1_count_ > 0; }
  double velocity_mps() const noexcept { return velocity_mps_; }
  std::int32_t velocity_counts_per_s() const noexcept { return velocity_counts_; }
  double position_m() const noexcept;          // 0x6064 in m, unwrapped across int32 wrap-around
  std::int32_t position_counts() const noexcept { return position_counts_; }
  bool target_reached() const noexcept { return (statusword_ & statusword::kTargetReached) != 0; }
  bool speed_zero() const noexcept { return (statusword_ & statusword::kSpeedZero) != 0; }
  double commanded_velocity_mps() const noexcept { return target_mps_; }
  bool enable_requested() const noexcept { return enable_requested_; }
  bool quick_stop_latched() const noexcept { return quick_stop_latched_; }
  bool halt_requested() const noexcept { return halt_; }
  bool has_fault() const noexcept {
    return state_ == Cia402State::kFault || state_ == Cia402State::kFaultReactionActive;
  }
  // Set when the drive left Operation Enabled without being told to; cleared by request_enable().
  bool dropped_out_of_operation() const noexcept { return dropped_out_; }
  std::uint16_t last_emcy_code() const noexcept { return last_emcy_code_; }
  std::uint8_t last_emcy_error_register() const noexcept { return last_emcy_register_; }
  std::uint32_t emcy_count() const noexcept { return emcy_count_; }
  NmtState nmt_state() const noexcept { return nmt_state_; }
  bool heartbeat_seen() const noexcept { return heartbeat_rx_ns_ != 0; }
  TimeNs heartbeat_age_ns(TimeNs now_ns) const noexcept;   // INT64_MAX if never seen
  bool heartbeat_lost(TimeNs now_ns) const noexcept;
  // Since the last feedback TPDO: the one carrying statusword + velocity actual (TPDO1 by
  // default; the layout requires both on one TPDO, so this one age covers both).
  TimeNs feedback_age_ns(TimeNs now_ns) const noexcept;
  const PdoPlan& pdo_plan() const noexcept { return plan_; }
  std::uint32_t boot_up_count() const noexcept { return boot_up_count_; }  // drive (re)booted
  std::uint32_t malformed_frames() const noexcept { return malformed_frames_; }
  std::uint32_t tpdo1_count() const noexcept { return tpdo1_count_; }  // feedback TPDOs received

 private:
  void on_statusword(std::uint16_t sw) noexcept;  // RT
  std::uint16_t next_controlword() noexcept;     // RT
  std::string describe(const char* what) const;
  // Records why start-up failed and returns describe(what).
  std::string fail(StartupFailure failure, const std::string& what);
  std::string enable_failure(TimeNs now, std::int64_t start, std::int64_t state_since) const;
  std::string sdo_transfer(CanBus& bus, const CanFrame& request, std::uint16_t index,
                           std::uint8_t sub, SdoValue* upload_value, const std::string& what,
                           CanopenMaster* keepalive);
  std::string check_identity(CanBus& bus);
  std::string verify_pdo_mapping(CanBus& bus, PdoDirection d, int number, const PdoMap& want);

  Cia402DriveConfig config_;
  PdoPlan plan_{};                   // config_.pdo_layout resolved (default layout if invalid)
  // Commands
  double target_mps_ = 0.0;
  bool halt_ = false;
  bool enable_requested_ = false;
  bool disable_requested_ = false;
  bool quick_stop_latched_ = false;
  int fault_reset_phase_ = 0;        // 0 idle, 1 zero cycle, 2.. holding bit 7
  std::uint16_t last_controlword_ = 0;
  // Feedback
  Cia402State state_ = Cia402State::kUnknown;
  std::uint16_t statusword_ = 0;
  bool reached_operation_ = false;   // in OE since the last request_enable()
  bool dropped_out_ = false;
  std::int32_t velocity_counts_ = 0;
  double velocity_mps_ = 0.0;
  std::int32_t position_counts_ = 0;
  std::int64_t position_unwrapped_ = 0;  // counts, first TPDO2 value + wrapped deltas
  bool have_position_ = false;
  std::uint32_t tpdo1_count_ = 0;
  TimeNs tpdo1_rx_ns_ = 0;
  NmtState nmt_state_ = NmtState::kBootUp;
  TimeNs heartbeat_rx_ns_ = 0;
  std::uint32_t boot_up_count_ = 0;
  StartupFailure failure_{};
  std::uint16_t last_emcy_code_ = 0;
  std::uint8_t last_emcy_register_ = 0;
  std::uint32_t emcy_count_ = 0;
  std::uint32_t malformed_frames_ = 0;
  DriveIdentity found_identity_{0, 0, 0, 0, 0};
  // The latest SDO response, for the blocking SDO client of the start-up half.
  bool sdo_response_pending_ = false;
  SdoMessage sdo_response_{};
};

}  // namespace proxbase::firmware_if

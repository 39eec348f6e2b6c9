// CANopen (CiA 301) codec: pure, noexcept functions between CanFrame and typed messages, for both
// directions, so the master (Cia402Drive, CanopenMaster) and the simulated drives (hil_sim) share
// one definition of the wire. No allocation, no exceptions, no I/O: usable on the RT path.
//
// ============================== Wire messages (the one place they are defined) ==================
// All multi-byte fields little-endian. n = node id 1..127.
//   NMT        0x000      dlc 2  [command u8, node u8 (0 = all nodes)]
//   SYNC       0x080      dlc 0  (or dlc 1 [counter u8] - decoded, proxbase sends dlc 0)
//   EMCY       0x080+n    dlc 8  [error code u16, error register u8, manufacturer 5 bytes]
//   PDOs: the layout is per-drive data (PdoLayout, pdo_layout.hpp; robot.yaml
//   drives.<side>.rpdo_layout / tpdo_layout). The DEFAULT layout:
//   TPDO1      0x180+n    dlc 6  [statusword 0x6041 u16, velocity actual 0x606C i32 counts/s]
//   TPDO2      0x280+n    dlc 4  [position actual 0x6064 i32 counts]
//   RPDO1      0x200+n    dlc 6  [controlword 0x6040 u16, target velocity 0x60FF i32 counts/s]
//   Any layout: RPDOk at 0x200+0x100(k-1)+n, TPDOk at 0x180+0x100(k-1)+n (k = 1..4), data =
//   the mapped objects little-endian in entry order, dlc = their bytes (<= 8). Controlword and
//   target velocity on one RPDO (the command), statusword and velocity actual on one TPDO (the
//   feedback TPDO: its age is the supervised feedback age), position actual on any TPDO; other
//   TPDO objects are skipped by their length. e.g. another maker's fixed mapping:
//   RPDO2      0x300+n    dlc 6  [controlword u16, target velocity i32]
//   TPDO1      0x180+n    dlc 7  [statusword u16, modes of operation display 0x6061 i8, velocity actual i32]
//   TPDO3      0x380+n    dlc 4  [position actual i32]
//   SDO rx     0x600+n    dlc 8  client (master) -> server (drive)
//   SDO tx     0x580+n    dlc 8  server (drive) -> client (master)
//   Heartbeat  0x700+n    dlc 1  [NMT state u8: 0x00 boot-up, 0x04 stopped, 0x05 operational,
//                                  0x7F pre-operational]
// PDOs are synchronous (transmission type 1): the drive applies the command RPDO and sends its
// TPDOs on every SYNC, and only in NMT Operational. The mapping objects: 0x1600.. / 0x1A00..
// (+ k-1), communication 0x1400.. / 0x1800..; the default layout's entries are
// object_dictionary.hpp's kRpdo1MappingEntries, kTpdo1MappingEntries, kTpdo2MappingEntries.
// Expedited SDO byte 0 (command specifier), bytes 1-2 index, byte 3 sub-index, bytes 4-7 data:
//   download request   0x23/0x27/0x2B/0x2F (4/3/2/1 data bytes)   client -> server
//   download response  0x60                                      server -> client
//   upload request     0x40                                      client -> server
//   upload response    0x43/0x47/0x4B/0x4F (4/3/2/1 data bytes)  server -> client
//   abort              0x80, data = abort code u32               either way
// Segmented and block transfers are not supported (decoders reject them with a reason).
// ================================================================================================
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/firmware_if/can_frame.hpp"
#include "proxbase/firmware_if/cia402.hpp"
#include "proxbase/firmware_if/pdo_layout.hpp"

namespace proxbase::firmware_if {

// --- COB-IDs -------------------------------------------------------------------------------------
inline constexpr std::uint32_t kCobNmt = 0x000;
inline constexpr std::uint32_t kCobSync = 0x080;
inline constexpr std::uint32_t kCobEmcyBase = 0x080;
inline constexpr std::uint32_t kCobTpdo1Base = 0x180;
inline constexpr std::uint32_t kCobRpdo1Base = 0x200;
inline constexpr std::uint32_t kCobTpdo2Base = 0x280;
inline constexpr std::uint32_t kCobRpdo2Base = 0x300;
inline constexpr std::uint32_t kCobTpdo3Base = 0x380;
inline constexpr std::uint32_t kCobRpdo3Base = 0x400;
inline constexpr std::uint32_t kCobTpdo4Base = 0x480;
inline constexpr std::uint32_t kCobRpdo4Base = 0x500;
inline constexpr std::uint32_t kCobSdoTxBase = 0x580;  // server -> client (drive -> master)
inline constexpr std::uint32_t kCobSdoRxBase = 0x600;  // client -> server (master -> drive)
inline constexpr std::uint32_t kCobHeartbeatBase = 0x700;
inline constexpr std::uint8_t kMaxNodeId = 127;

constexpr bool is_valid_node_id(std::uint8_t node) noexcept { return node >= 1 && node <= kMaxNodeId; }

enum class CobKind : std::uint8_t {
  kNmt, kSync, kEmcy, kTpdo1, kRpdo1, kTpdo2, kRpdo2, kTpdo3, kRpdo3, kTpdo4, kRpdo4,
  kSdoTx, kSdoRx, kHeartbeat, kUnknown
};
struct CobId {
  CobKind kind = CobKind::kUnknown;
  std::uint8_t node_id = 0;  // 0 for NMT and SYNC
};
// Classifies an 11-bit identifier by the CiA 301 pre-defined connection set. // RT
CobId classify_cob_id(std::uint32_t id) noexcept;
const char* to_string(CobKind kind) noexcept;

// --- Decode results ------------------------------------------------------------------------------
enum class DecodeErrorCode : std::uint8_t {
  kNotADataFrame,         // RTR or error frame
  kWrongCobId,            // the identifier is not of this message class
  kWrongDlc,
  kBadCommandSpecifier,   // SDO byte 0 not a known/allowed specifier for this direction
  kUnsupportedTransfer,   // segmented/block SDO
  kBadValue,              // e.g. an unknown NMT command or heartbeat state
  kUnknownIndex,          // object not in the dictionary (od::kObjects)
  kUnknownSubindex,
  kLengthMismatch,        // SDO data size differs from the object's size
  kReadOnly,              // download to a read-only object
};

struct DecodeError {
  DecodeErrorCode code = DecodeErrorCode::kBadValue;
  const char* reason = "";  // static string, human readable
};

// Either a decoded message or the reason it was refused. T must be default-constructible.
template <class T>
class DecodeResult {
 public:
  DecodeResult(const T& value) noexcept : value_(value), ok_(true) {}  // NOLINT implicit
  DecodeResult(const DecodeError& error) noexcept : error_(error), ok_(false) {}  // NOLINT
  bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const T& value() const noexcept { return value_; }  // meaningful only when ok()
  const T& operator*() const noexcept { return value_; }
  const T* operator->() const noexcept { return &value_; }
  const DecodeError& error() const noexcept { return error_; }  // meaningful only when !ok()

 private:
  T value_{};
  DecodeError error_{};
  bool ok_;
};

// --- NMT -----------------------------------------------------------------------------------------
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
struct NmtMessage {
  NmtCommand command = NmtCommand::kStart;
  std::uint8_t node_id = 0;  // 0 = all nodes
};
CanFrame encode_nmt(const NmtMessage& m) noexcept;  // RT
DecodeResult<NmtMessage> decode_nmt(const CanFrame& f) noexcept;  // RT
const char* to_string(NmtCommand c) noexcept;

// --- SYNC ----------------------------------------------------------------------------------------
struct SyncMessage {
  bool has_counter = false;
  std::uint8_t counter = 0;  // 1..240 when has_counter
};
CanFrame encode_sync(const SyncMessage& m = {}) noexcept;  // RT
DecodeResult<SyncMessage> decode_sync(const CanFrame& f) noexcept;  // RT

// --- Heartbeat / boot-up -------------------------------------------------------------------------
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
struct HeartbeatMessage {
  std::uint8_t node_id = 0;
  NmtState state = NmtState::kBootUp;
};
CanFrame encode_heartbeat(const HeartbeatMessage& m) noexcept;  // RT
DecodeResult<HeartbeatMessage> decode_heartbeat(const CanFrame& f) noexcept;  // RT
const char* to_string(NmtState s) noexcept;

// --- EMCY ----------------------------------------------------------------------------------------
inline constexpr std::uint16_t kEmcyNoError = 0x0000;        // error reset / no error
inline constexpr std::uint16_t kEmcyGeneric = 0x1000;
inline constexpr std::uint16_t kEmcyOverCurrent = 0x2310;
inline constexpr std::uint16_t kEmcyOverVoltage = 0x3210;
inline constexpr std::uint16_t kEmcyOverTemperature = 0x4210;
inline constexpr std::uint16_t kEmcyHeartbeatError = 0x8130;  // heartbeat / life-guard error
inline constexpr std::uint16_t kEmcyFollowingError = 0x8611;

struct EmcyMessage {
  std::uint8_t node_id = 0;
  std::uint16_t error_code = kEmcyNoError;
  std::uint8_t error_register = 0;             // mirrors 0x1001
  std::array<std::uint8_t, 5> manufacturer{};  // vendor specific
};
CanFrame encode_emcy(const EmcyMessage& m) noexcept;  // RT
DecodeResult<EmcyMessage> decode_emcy(const CanFrame& f) noexcept;  // RT

// --- Expedited SDO -------------------------------------------------------------------------------
// CiA 301 SDO abort codes.
namespace sdo_abort {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kBadCommandSpecifier = 0x05040001;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kObjectDoesNotExist = 0x06020000;
inline constexpr std::uint32_t kCannotMapToPdo = 0x06040041;
inline constexpr std::uint32_t kPdoLengthExceeded = 0x06040042;
inline constexpr std::uint32_t kGeneralIncompatibility = 0x06040043;
inline constexpr std::uint32_t kHardwareError = 0x06060000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kSubindexDoesNotExist = 0x06090011;
inline constexpr std::uint32_t kValueRange = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kGeneralError = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kCannotStoreLocalControl = 0x08000021;
inline constexpr std::uint32_t kCannotStoreDeviceState = 0x08000022;
}  // namespace sdo_abort
// "object does not exist" etc.; "unknown abort code" otherwise.
const char* sdo_abort_description(std::uint32_t code) noexcept;

// An expedited SDO payload: 1..4 bytes, stored little-endian in raw(). Built only through the
// factories, so its size is always valid.
class SdoValue {
 public:
  SdoValue() noexcept = default;  // 4 zero bytes
  static constexpr SdoValue u8(std::uint8_t v) noexcept { return {v, 1}; }
  static constexpr SdoValue i8(std::int8_t v) noexcept { return {static_cast<std::uint8_t>(v), 1}; }
  static constexpr SdoValue u16(std::uint16_t v) noexcept { return {v, 2}; }
  static constexpr SdoValue i16(std::int16_t v) noexcept { return {static_cast<std::uint16_t>(v), 2}; }
  static constexpr SdoValue u32(std::uint32_t v) noexcept { return {v, 4}; }
  static constexpr SdoValue i32(std::int32_t v) noexcept { return {static_cast<std::uint32_t>(v), 4}; }
  // size clamps to 1..4 and raw is masked to it.
  static constexpr SdoValue raw_bytes(std::uint32_t raw, std::uint8_t size) noexcept {
    const std::uint8_t s = size < 1 ? 1 : (size > 4 ? 4 : size);
    const std::uint32_t mask = s == 4 ? 0xFFFFFFFFu : ((1u << (8 * s)) - 1u);
    return {raw & mask, s};
  }
  constexpr std::uint32_t raw() const noexcept { return raw_; }
  constexpr std::uint8_t size() const noexcept { return size_; }
  // Sign-extended by size(): i8/i16/i32 objects read back correctly.
  constexpr std::int32_t as_signed() const noexcept {
    if (size_ == 1) return static_cast<std::int8_t>(raw_ & 0xFFu);
    if (size_ == 2) return static_cast<std::int16_t>(raw_ & 0xFFFFu);
    if (size_ == 3) return (raw_ & 0x800000u) ? static_cast<std::int32_t>(raw_ | 0xFF000000u) : static_cast<std::int32_t>(raw_);
    return static_cast<std::int32_t>(raw_);
  }
  friend constexpr bool operator==(const SdoValue&, const SdoValue&) noexcept = default;

 private:
  constexpr SdoValue(std::uint32_t raw, std::uint8_t size) noexcept : raw_(raw), size_(size) {}
  std::uint32_t raw_ = 0;
  std::uint8_t size_ = 4;
};

enum class SdoCommand : std::uint8_t {
  kDownloadRequest,   // client -> server, carries value
  kDownloadResponse,  // server -> client
  kUploadRequest,     // client -> server
  kUploadResponse,    // server -> client, carries value
  kAbort,             // either way, carries abort_code
};
const char* to_string(SdoCommand c) noexcept;

struct SdoMessage {
  std::uint8_t node_id = 0;  // the server (drive) node, whichever the direction
  SdoCommand command = SdoCommand::kUploadRequest;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  SdoValue value;               // kDownloadRequest, kUploadResponse
  std::uint32_t abort_code = 0; // kAbort
};

// Client -> server (COB 0x600+n). // RT
CanFrame encode_sdo_download_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                     SdoValue value) noexcept;
CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;
// Server -> client (COB 0x580+n). // RT
CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;
CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                    SdoValue value) noexcept;
// Abort: from_server selects 0x580+n (server aborts) or 0x600+n (client aborts). // RT
CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                          std::uint32_t abort_code, bool from_server = true) noexcept;
// Generic encoder: picks the COB-ID from the command's direction. // RT
CanFrame encode_sdo(const SdoMessage& m) noexcept;

// Frames on 0x600+n: download request, upload request, abort. // RT
DecodeResult<SdoMessage> decode_sdo_request(const CanFrame& f) noexcept;
// Frames on 0x580+n: download response, upload response, abort. // RT
DecodeResult<SdoMessage> decode_sdo_response(const CanFrame& f) noexcept;

// Checks an SDO request against od::kObjects the way a CiA 301 server must (object exists,
// sub-index exists, download size matches, not read-only). On error, sdo_abort_code_for() gives
// the abort code to answer with. // RT
DecodeResult<SdoMessage> validate_sdo_request(const SdoMessage& request) noexcept;
// Abort code matching a decode/validation error (kBadCommandSpecifier -> 0x05040001, ...). // RT
std::uint32_t sdo_abort_code_for(DecodeErrorCode code) noexcept;

// --- PDOs: the default layout's typed messages (see top of file) -------------------------------
// The functions below are the DEFAULT layout (PdoLayout::defaults()). A drive whose layout
// differs goes through the layout-driven functions further down, which the master (Cia402Drive)
// and the simulated drive (hil_sim) both use.
struct Rpdo1 {
  std::uint8_t node_id = 0;
  std::uint16_t controlword = 0;      // 0x6040
  std::int32_t target_velocity = 0;   // 0x60FF, counts/s (motor encoder)
};
struct Tpdo1 {
  std::uint8_t node_id = 0;
  std::uint16_t statusword = 0;       // 0x6041
  std::int32_t velocity_actual = 0;   // 0x606C, counts/s (motor encoder)
};
struct Tpdo2 {
  std::uint8_t node_id = 0;
  std::int32_t position_actual = 0;   // 0x6064, counts (motor encoder)
};
inline constexpr std::uint8_t kRpdo1Dlc = 6;
inline constexpr std::uint8_t kTpdo1Dlc = 6;
inline constexpr std::uint8_t kTpdo2Dlc = 4;

CanFrame encode_rpdo1(const Rpdo1& m) noexcept;  // RT
CanFrame encode_tpdo1(const Tpdo1& m) noexcept;  // RT
CanFrame encode_tpdo2(const Tpdo2& m) noexcept;  // RT
DecodeResult<Rpdo1> decode_rpdo1(const CanFrame& f) noexcept;  // RT
DecodeResult<Tpdo1> decode_tpdo1(const CanFrame& f) noexcept;  // RT
DecodeResult<Tpdo2> decode_tpdo2(const CanFrame& f) noexcept;  // RT

// --- PDOs driven by a layout (pdo_layout.hpp) --------------------------------------------------
// Generic packing of one PDO: the data bytes are the mapped objects' values, little-endian, in
// entry order, each entry.bits / 8 bytes. raw[i] is entry i's value (low bytes used).
// The simulated drive packs and unpacks its mapping objects with these. // RT
CanFrame encode_pdo(std::uint32_t cob_id, const PdoMap& map, std::span<const std::uint32_t> raw) noexcept;
struct PdoValues {
  std::uint8_t count = 0;
  std::array<std::uint32_t, kMaxPdoEntries> raw{};  // zero-extended
};
// kWrongDlc when the frame is shorter than the mapping (CiA 301: not processed; EMCY 0x8210). // RT
DecodeResult<PdoValues> decode_pdo(const PdoMap& map, const CanFrame& f) noexcept;

// The master's command through a resolved layout: on RPDO plan.command_rpdo (COB-ID
// pdo_cob_id(kRpdo, n, node)), DLC plan.rpdo_dlc. // RT
CanFrame encode_command_rpdo(const PdoPlan& plan, const Rpdo1& m) noexcept;
// The drive's side of it (simulators, tests, the fuzzer). // RT
DecodeResult<Rpdo1> decode_command_rpdo(const PdoPlan& plan, const CanFrame& f) noexcept;
// What one TPDO of the layout carried: the statusword + velocity actual (the feedback TPDO) and/or
// the position actual; objects the master does not use are skipped by their length.
struct TpdoFeedback {
  std::uint8_t node_id = 0;
  std::uint8_t pdo = 0;             // 1..4
  bool has_status_velocity = false;
  std::uint16_t statusword = 0;
  std::int32_t velocity_actual = 0;
  bool has_position = false;
  std::int32_t position_actual = 0;
};
// kWrongCobId for a frame that is no TPDO of the layout (another PDO of the node: ignore it),
// kWrongDlc for a TPDO of the layout whose length differs from the layout's. // RT
DecodeResult<TpdoFeedback> decode_feedback_tpdo(const PdoPlan& plan, const CanFrame& f) noexcept;
// A drive's TPDO `number` through the layout (tests, the fuzzer; the simulator packs its own
// mapping objects with encode_pdo). Objects the plan does not name are sent as 0. // RT
CanFrame encode_feedback_tpdo(const PdoLayout& layout, int number, std::uint8_t node,
                              std::uint16_t statusword, std::int32_t velocity_actual,
                              std::int32_t position_actual) noexcept;

}  // namespace proxbase::firmware_if

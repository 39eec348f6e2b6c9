// The CANopen object dictionary entries proxbase uses (CiA 301 communication, CiA 402 profile
// velocity). The one list both the master (Cia402Drive) and the simulated drives (hil_sim) use:
// a simulated SDO server should hold exactly kObjects and abort everything else.
#pragma once

#include <cstdint>
#include <span>

namespace proxbase::firmware_if::od {

// --- CiA 301 communication profile -------------------------------------------------------------
inline constexpr std::uint16_t kDeviceType = 0x1000;           // u32, ro
inline constexpr std::uint16_t kErrorRegister = 0x1001;        // u8, ro
inline constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;  // u32 per sub: (node << 16) | ms
inline constexpr std::uint16_t kProducerHeartbeatTime = 0x1017;  // u16, ms (0 = off)
inline constexpr std::uint16_t kIdentity = 0x1018;             // record of u32, ro
inline constexpr std::uint8_t kIdentityVendorIdSub = 1;
inline constexpr std::uint8_t kIdentityProductCodeSub = 2;
inline constexpr std::uint8_t kIdentityRevisionSub = 3;
inline constexpr std::uint8_t kIdentitySerialSub = 4;
inline constexpr std::uint16_t kRpdoCommunicationBase = 0x1400;  // + n-1: RPDOn communication
inline constexpr std::uint16_t kRpdoMappingBase = 0x1600;        // + n-1: RPDOn mapping
inline constexpr std::uint16_t kTpdoCommunicationBase = 0x1800;  // + n-1: TPDOn communication
inline constexpr std::uint16_t kTpdoMappingBase = 0x1A00;        // + n-1: TPDOn mapping
inline constexpr std::uint16_t kRpdo1Communication = 0x1400;
inline constexpr std::uint16_t kRpdo1Mapping = 0x1600;
inline constexpr std::uint16_t kTpdo1Communication = 0x1800;
inline constexpr std::uint16_t kTpdo2Communication = 0x1801;
inline constexpr std::uint16_t kTpdo1Mapping = 0x1A00;
inline constexpr std::uint16_t kTpdo2Mapping = 0x1A01;

// PDO communication parameter sub-indices (0x1400.., 0x1800..).
inline constexpr std::uint8_t kPdoCobIdSub = 1;            // u32; bit 31 set = PDO disabled
inline constexpr std::uint8_t kPdoTransmissionTypeSub = 2; // u8; 1 = synchronous, every SYNC
inline constexpr std::uint32_t kPdoCobIdDisabled = 0x80000000u;
inline constexpr std::uint8_t kPdoTransmissionSyncEvery = 1;

// The identity the configuration expects by default (robot_config.cpp, drives.*.device_type /
// vendor_id / product_code) and hil_sim's simulated drive answers with. 0x1000 = 0x00020192:
// CiA 402 (low word 0x0192 = 402) servo drive (bits 16..23 = 0x02). Vendor 0x00505842 ("PXB")
// and product 0x00000402 are the simulator's own, not a CiA-assigned vendor: a real drive
// answers with its maker's values (its EDS: [1000] and [1018sub1]/[1018sub2] DefaultValue), and
// a mismatch refuses start (Cia402Drive::configure, CiA 302-style identity check).
inline constexpr std::uint32_t kDefaultDeviceType = 0x00020192u;
inline constexpr std::uint32_t kDefaultVendorId = 0x00505842u;
inline constexpr std::uint32_t kDefaultProductCode = 0x00000402u;

// --- CiA 402 drive profile ----------------------------------------------------------------------
// 0x6007 abort connection option code (CiA 402-2): what the drive does by itself on an "abort
// connection" event - bus-off, heartbeat or life-guarding loss, NMT Stopped entered, NMT reset
// application / reset communication - while its drive function is enabled: 0 no action,
// 1 fault, 2 disable voltage, 3 quick stop. NMT Pre-operational is NOT such an event: a standard
// drive sent to pre-operational keeps its last target (only its PDOs stop); the master's own
// supervision has to stop it (docs/design.md, "What the daemon does itself").
inline constexpr std::uint16_t kAbortConnectionOptionCode = 0x6007;  // i16
inline constexpr std::int16_t kAbortNoAction = 0;
inline constexpr std::int16_t kAbortFault = 1;
inline constexpr std::int16_t kAbortDisableVoltage = 2;
inline constexpr std::int16_t kAbortQuickStop = 3;
inline constexpr std::uint16_t kControlword = 0x6040;           // u16
inline constexpr std::uint16_t kStatusword = 0x6041;            // u16, ro
inline constexpr std::uint16_t kQuickStopOptionCode = 0x605A;   // i16 (2 = ramp 0x6085 then SOD)
inline constexpr std::uint16_t kModesOfOperation = 0x6060;      // i8 (3 = profile velocity)
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;  // i8, ro
inline constexpr std::uint16_t kPositionActualValue = 0x6064;   // i32, counts, ro
inline constexpr std::uint16_t kVelocityActualValue = 0x606C;   // i32, counts/s, ro
inline constexpr std::uint16_t kProfileAcceleration = 0x6083;   // u32, counts/s^2
inline constexpr std::uint16_t kProfileDeceleration = 0x6084;   // u32, counts/s^2
inline constexpr std::uint16_t kQuickStopDeceleration = 0x6085; // u32, counts/s^2
inline constexpr std::uint16_t kTargetVelocity = 0x60FF;        // i32, counts/s

inline constexpr std::int8_t kModeProfileVelocity = 3;
inline constexpr std::int16_t kQuickStopRampThenSwitchOnDisabled = 2;

// PDO mapping entry: (index << 16) | (sub << 8) | bit length.
constexpr std::uint32_t pdo_mapping_entry(std::uint16_t index, std::uint8_t sub,
                                          std::uint8_t bits) noexcept {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}

// The default PDO layout (PdoLayout::defaults(), pdo_layout.hpp; canopen_codec.hpp, "Wire
// messages"), as mapping-object entries. A drive's layout is data (drives.<side>.rpdo_layout /
// tpdo_layout); these are its default.
inline constexpr std::uint32_t kRpdo1MappingEntries[] = {pdo_mapping_entry(kControlword, 0, 16),
                                                         pdo_mapping_entry(kTargetVelocity, 0, 32)};
inline constexpr std::uint32_t kTpdo1MappingEntries[] = {
    pdo_mapping_entry(kStatusword, 0, 16), pdo_mapping_entry(kVelocityActualValue, 0, 32)};
inline constexpr std::uint32_t kTpdo2MappingEntries[] = {
    pdo_mapping_entry(kPositionActualValue, 0, 32)};

enum class Access : std::uint8_t { kReadOnly, kReadWrite };

struct ObjectInfo {
  std::uint16_t index;
  std::uint8_t max_subindex;   // highest valid sub-index (0 for simple variables)
  std::uint8_t size_bytes;     // size of each sub-index > 0 (or of sub 0 for variables)
  Access access;
  const char* name;
};

// Every object proxbase reads or writes. For arrays/records (max_subindex > 0) sub 0 is the u8
// "number of entries" (read-write for PDO mapping objects, read-only otherwise) and subs
// 1..max_subindex have size_bytes each. 0x1400/0x1800 records: sub 1 u32 COB-ID, sub 2 u8
// transmission type (the size check for sub 2 is done by sub_size()).
inline constexpr ObjectInfo kObjects[] = {
    {kDeviceType, 0, 4, Access::kReadOnly, "device type"},
    {kErrorRegister, 0, 1, Access::kReadOnly, "error register"},
    {kConsumerHeartbeatTime, 1, 4, Access::kReadWrite, "consumer heartbeat time"},
    {kProducerHeartbeatTime, 0, 2, Access::kReadWrite, "producer heartbeat time"},
    {kIdentity, 4, 4, Access::kReadOnly, "identity object"},
    // PDOs 1..4 each way (the layout, pdo_layout.hpp, may use any of them).
    {kRpdo1Communication, 2, 4, Access::kReadWrite, "RPDO1 communication parameter"},
    {0x1401, 2, 4, Access::kReadWrite, "RPDO2 communication parameter"},
    {0x1402, 2, 4, Access::kReadWrite, "RPDO3 communication parameter"},
    {0x1403, 2, 4, Access::kReadWrite, "RPDO4 communication parameter"},
    {kRpdo1Mapping, 8, 4, Access::kReadWrite, "RPDO1 mapping"},
    {0x1601, 8, 4, Access::kReadWrite, "RPDO2 mapping"},
    {0x1602, 8, 4, Access::kReadWrite, "RPDO3 mapping"},
    {0x1603, 8, 4, Access::kReadWrite, "RPDO4 mapping"},
    {kTpdo1Communication, 2, 4, Access::kReadWrite, "TPDO1 communication parameter"},
    {kTpdo2Communication, 2, 4, Access::kReadWrite, "TPDO2 communication parameter"},
    {0x1802, 2, 4, Access::kReadWrite, "TPDO3 communication parameter"},
    {0x1803, 2, 4, Access::kReadWrite, "TPDO4 communication parameter"},
    {kTpdo1Mapping, 8, 4, Access::kReadWrite, "TPDO1 mapping"},
    {kTpdo2Mapping, 8, 4, Access::kReadWrite, "TPDO2 mapping"},
    {0x1A02, 8, 4, Access::kReadWrite, "TPDO3 mapping"},
    {0x1A03, 8, 4, Access::kReadWrite, "TPDO4 mapping"},
    {kAbortConnectionOptionCode, 0, 2, Access::kReadWrite, "abort connection option code"},
    {kControlword, 0, 2, Access::kReadWrite, "controlword"},
    {kStatusword, 0, 2, Access::kReadOnly, "statusword"},
    {kQuickStopOptionCode, 0, 2, Access::kReadWrite, "quick stop option code"},
    {kModesOfOperation, 0, 1, Access::kReadWrite, "modes of operation"},
    {kModesOfOperationDisplay, 0, 1, Access::kReadOnly, "modes of operation display"},
    {kPositionActualValue, 0, 4, Access::kReadOnly, "position actual value"},
    {kVelocityActualValue, 0, 4, Access::kReadOnly, "velocity actual value"},
    {kProfileAcceleration, 0, 4, Access::kReadWrite, "profile acceleration"},
    {kProfileDeceleration, 0, 4, Access::kReadWrite, "profile deceleration"},
    {kQuickStopDeceleration, 0, 4, Access::kReadWrite, "quick stop deceleration"},
    {kTargetVelocity, 0, 4, Access::kReadWrite, "target velocity"},
};

// nullptr when proxbase does not know the index. // RT
constexpr const ObjectInfo* find_object(std::uint16_t index) noexcept {
  for (const ObjectInfo& o : kObjects) {
    if (o.index == index) return &o;
  }
  return nullptr;
}

// Size in bytes of (object, sub), 0 when the sub-index does not exist. // RT
constexpr std::uint8_t sub_size(const ObjectInfo& o, std::uint8_t sub) noexcept {
  if (sub > o.max_subindex) return 0;
  if (o.max_subindex == 0) return o.size_bytes;
  if (sub == 0) return 1;  // number of entries
  const bool pdo_comm = (o.index >= 0x1400 && o.index < 0x1600) || (o.index >= 0x1800 && o.index < 0x1A00);
  if (pdo_comm && sub == kPdoTransmissionTypeSub) return 1;
  return o.size_bytes;
}

// "0x6083 profile acceleration" style names for diagnostics; "unknown object" if not listed.
constexpr const char* object_name(std::uint16_t index) noexcept {
  const ObjectInfo* o = find_object(index);
  return o != nullptr ? o->name : "unknown object";
}

}  // namespace proxbase::firmware_if::od

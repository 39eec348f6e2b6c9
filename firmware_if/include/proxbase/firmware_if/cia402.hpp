// CiA 402 power state machine vocabulary: statusword decoding, controlword bits and commands,
// and the transition sequence a master walks. Pure and noexcept; shared by the master driver and
// the simulated drives.
#pragma once

#include <cstdint>

namespace proxbase::firmware_if {

enum class Cia402State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  // statusword matches none of the eight patterns
};
const char* to_string(Cia402State s) noexcept;

namespace statusword {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kQuickStop = 1u << 5;        // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;   // pv mode: at target (or halted)
inline constexpr std::uint16_t kInternalLimitActive = 1u << 11;
inline constexpr std::uint16_t kSpeedZero = 1u << 12;       // pv mode: |velocity| ~ 0
// State masks/values (CiA 402; ros2_canopen's canopen_402_driver decodes the same way).
inline constexpr std::uint16_t kMaskWide = 0x4F;   // states without the quick-stop bit
inline constexpr std::uint16_t kMaskNarrow = 0x6F; // states with it
}  // namespace statusword

// Which of the eight states a statusword reports. // RT
Cia402State decode_statusword(std::uint16_t sw) noexcept;
// The canonical state bits (within kMaskNarrow/kMaskWide) a drive reports in state s; a drive
// ORs in kVoltageEnabled, kRemote, kTargetReached, kSpeedZero as they apply. // RT
std::uint16_t statusword_bits(Cia402State s) noexcept;

namespace controlword {
inline constexpr std::uint16_t kSwitchOn = 1u << 0;
inline constexpr std::uint16_t kEnableVoltage = 1u << 1;
inline constexpr std::uint16_t kQuickStop = 1u << 2;      // 0 = quick stop
inline constexpr std::uint16_t kEnableOperation = 1u << 3;
inline constexpr std::uint16_t kFaultReset = 1u << 7;     // acts on the rising edge
inline constexpr std::uint16_t kHalt = 1u << 8;           // pv mode: ramp to 0 on 0x6084, stay enabled
// Commands (bits 0..3 and 7); OR kHalt in as wanted.
inline constexpr std::uint16_t kCmdDisableVoltage = 0x00;
inline constexpr std::uint16_t kCmdQuickStop = 0x02;
inline constexpr std::uint16_t kCmdShutdown = 0x06;
inline constexpr std::uint16_t kCmdSwitchOn = 0x07;       // also "disable operation" from OE
inline constexpr std::uint16_t kCmdEnableOperation = 0x0F;
inline constexpr std::uint16_t kCmdFaultReset = 0x80;
inline constexpr std::uint16_t kCommandMask = 0x8F;
}  // namespace controlword

// The command a controlword carries (CiA 402 table 'device control commands'); what the slave
// does with it depends on its state. kFaultReset is reported when bit 7 is set: it acts only on
// the rising edge, which the slave detects by comparing with the previous controlword.
enum class Cia402Command : std::uint8_t {
  kDisableVoltage,   // xxxx xx0x
  kQuickStop,        // xxxx x01x
  kShutdown,         // xxxx x110
  kSwitchOn,         // xxxx 0111 (= disable operation when operation is enabled)
  kEnableOperation,  // xxxx 1111
  kFaultReset,       // 1xxx xxxx
};
Cia402Command decode_controlword_command(std::uint16_t cw) noexcept;  // RT
const char* to_string(Cia402Command c) noexcept;

// The controlword command (no halt bit) that moves a drive in state `current` one step toward
// `target` (kSwitchOnDisabled, kReadyToSwitchOn, kSwitchedOn, kOperationEnabled or
// kQuickStopActive). Transient states (not ready, fault reaction active) get
// kCmdDisableVoltage while the drive moves on by itself; kFault gets kCmdDisableVoltage too:
// leaving Fault needs a fault-reset edge, which only an explicit request may send
// (see Cia402Drive::request_fault_reset). From Quick Stop Active the way back is via
// Switch On Disabled (disable voltage), so restarting walks the full sequence. // RT
std::uint16_t next_controlword_toward(Cia402State current, Cia402State target) noexcept;

}  // namespace proxbase::firmware_if

#include "proxbase/firmware_if/cia402.hpp"

namespace proxbase::firmware_if {

const char* to_string(Cia402State s) noexcept {
  switch (s) {
    case Cia402State::kNotReadyToSwitchOn: return "Not Ready To Switch On";
    case Cia402State::kSwitchOnDisabled: return "Switch On Disabled";
    case Cia402State::kReadyToSwitchOn: return "Ready To Switch On";
    case Cia402State::kSwitchedOn: return "Switched On";
    case Cia402State::kOperationEnabled: return "Operation Enabled";
    case Cia402State::kQuickStopActive: return "Quick Stop Active";
    case Cia402State::kFaultReactionActive: return "Fault Reaction Active";
    case Cia402State::kFault: return "Fault";
    case Cia402State::kUnknown: break;
  }
  return "Unknown";
}

Cia402State decode_statusword(std::uint16_t sw) noexcept {
  using namespace statusword;
  const auto wide = static_cast<std::uint16_t>(sw & kMaskWide);
  const auto narrow = static_cast<std::uint16_t>(sw & kMaskNarrow);
  if (wide == 0x00) return Cia402State::kNotReadyToSwitchOn;
  if (wide == 0x40) return Cia402State::kSwitchOnDisabled;
  if (wide == 0x0F) return Cia402State::kFaultReactionActive;
  if (wide == 0x08) return Cia402State::kFault;
  if (narrow == 0x21) return Cia402State::kReadyToSwitchOn;
  if (narrow == 0x23) return Cia402State::kSwitchedOn;
  if (narrow == 0x27) return Cia402State::kOperationEnabled;
  if (narrow == 0x07) return Cia402State::kQuickStopActive;
  return Cia402State::kUnknown;
}

std::uint16_t statusword_bits(Cia402State s) noexcept {
  switch (s) {
    case Cia402State::kNotReadyToSwitchOn: return 0x00;
    case Cia402State::kSwitchOnDisabled: return 0x40;
    case Cia402State::kReadyToSwitchOn: return 0x21;
    case Cia402State::kSwitchedOn: return 0x23;
    case Cia402State::kOperationEnabled: return 0x27;
    case Cia402State::kQuickStopActive: return 0x07;
    case Cia402State::kFaultReactionActive: return 0x0F;
    case Cia402State::kFault: return 0x08;
    case Cia402State::kUnknown: break;
  }
  return 0x08;  // report fault for nonsense rather than something enabled
}

Cia402Command decode_controlword_command(std::uint16_t cw) noexcept {
  if ((cw & controlword::kFaultReset) != 0) return Cia402Command::kFaultReset;
  if ((cw & 0x02) == 0) return Cia402Command::kDisableVoltage;
  if ((cw & 0x06) == 0x02) return Cia402Command::kQuickStop;
  if ((cw & 0x07) == 0x06) return Cia402Command::kShutdown;
  if ((cw & 0x0F) == 0x07) return Cia402Command::kSwitchOn;
  return Cia402Command::kEnableOperation;  // xxxx 1111
}

const char* to_string(Cia402Command c) noexcept {
  switch (c) {
    case Cia402Command::kDisableVoltage: return "disable voltage";
    case Cia402Command::kQuickStop: return "quick stop";
    case Cia402Command::kShutdown: return "shutdown";
    case Cia402Command::kSwitchOn: return "switch on";
    case Cia402Command::kEnableOperation: return "enable operation";
    case Cia402Command::kFaultReset: return "fault reset";
  }
  return "?";
}

std::uint16_t next_controlword_toward(Cia402State current, Cia402State target) noexcept {
  using namespace controlword;
  using S = Cia402State;
  switch (current) {
    case S::kNotReadyToSwitchOn:
    case S::kFaultReactionActive:
    case S::kFault:
    case S::kUnknown:
      return kCmdDisableVoltage;
    case S::kQuickStopActive:
      return target == S::kQuickStopActive ? kCmdQuickStop : kCmdDisableVoltage;
    case S::kSwitchOnDisabled:
      return target == S::kSwitchOnDisabled || target == S::kQuickStopActive ? kCmdDisableVoltage
                                                                               : kCmdShutdown;
    case S::kReadyToSwitchOn:
      if (target == S::kSwitchOnDisabled || target == S::kQuickStopActive) return kCmdDisableVoltage;
      if (target == S::kReadyToSwitchOn) return kCmdShutdown;
      return kCmdSwitchOn;
    case S::kSwitchedOn:
      if (target == S::kSwitchOnDisabled || target == S::kQuickStopActive) return kCmdDisableVoltage;
      if (target == S::kReadyToSwitchOn) return kCmdShutdown;
      if (target == S::kSwitchedOn) return kCmdSwitchOn;
      return kCmdEnableOperation;
    case S::kOperationEnabled:
      if (target == S::kSwitchOnDisabled) return kCmdDisableVoltage;
      if (target == S::kQuickStopActive) return kCmdQuickStop;
      if (target == S::kReadyToSwitchOn) return kCmdShutdown;
      if (target == S::kSwitchedOn) return kCmdSwitchOn;
      return kCmdEnableOperation;
  }
  return kCmdDisableVoltage;
}

}  // namespace proxbase::firmware_if

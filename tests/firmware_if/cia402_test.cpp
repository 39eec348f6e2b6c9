// CiA 402 statusword decoding table and the controlword sequences toward Operation Enabled.
#include <gtest/gtest.h>

#include <vector>

#include "proxbase/firmware_if/cia402.hpp"

namespace proxbase::firmware_if {
namespace {

struct Row {
  std::uint16_t statusword;
  Cia402State state;
};

TEST(Cia402, statusword_table_decodes_all_eight_states) {
  const Row rows[] = {
      {0x0000, Cia402State::kNotReadyToSwitchOn}, {0x0040, Cia402State::kSwitchOnDisabled},
      {0x0021, Cia402State::kReadyToSwitchOn},    {0x0023, Cia402State::kSwitchedOn},
      {0x0027, Cia402State::kOperationEnabled},   {0x0007, Cia402State::kQuickStopActive},
      {0x000F, Cia402State::kFaultReactionActive}, {0x0008, Cia402State::kFault},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(decode_statusword(r.statusword), r.state) << std::hex << r.statusword;
    EXPECT_EQ(decode_statusword(statusword_bits(r.state)), r.state);
  }
}

TEST(Cia402, statusword_ignores_bits_outside_the_state_masks) {
  // Voltage enabled, remote, target reached, speed zero, warning: same states.
  const std::uint16_t extra = statusword::kVoltageEnabled | statusword::kRemote | statusword::kTargetReached |
                              statusword::kSpeedZero | statusword::kWarning;
  EXPECT_EQ(decode_statusword(0x0027 | extra), Cia402State::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x0040 | 0x20 | extra), Cia402State::kSwitchOnDisabled);  // bit 5 free in SOD
  EXPECT_EQ(decode_statusword(0x0008 | 0x20 | extra), Cia402State::kFault);
  EXPECT_EQ(decode_statusword(0x0637), Cia402State::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x0061), Cia402State::kUnknown);  // SOD and ready at once: nonsense
}

TEST(Cia402, enable_sequence_from_switch_on_disabled_is_06_07_0F) {
  std::vector<std::uint16_t> seq;
  for (Cia402State s : {Cia402State::kSwitchOnDisabled, Cia402State::kReadyToSwitchOn, Cia402State::kSwitchedOn,
                        Cia402State::kOperationEnabled}) {
    seq.push_back(next_controlword_toward(s, Cia402State::kOperationEnabled));
  }
  EXPECT_EQ(seq, (std::vector<std::uint16_t>{0x06, 0x07, 0x0F, 0x0F}));
}

TEST(Cia402, fault_and_transient_states_never_get_a_fault_reset_or_enable) {
  for (Cia402State s : {Cia402State::kFault, Cia402State::kFaultReactionActive, Cia402State::kNotReadyToSwitchOn,
                        Cia402State::kUnknown}) {
    EXPECT_EQ(next_controlword_toward(s, Cia402State::kOperationEnabled), controlword::kCmdDisableVoltage);
  }
}

TEST(Cia402, quick_stop_active_returns_through_switch_on_disabled) {
  EXPECT_EQ(next_controlword_toward(Cia402State::kQuickStopActive, Cia402State::kOperationEnabled), 0x00);
  EXPECT_EQ(next_controlword_toward(Cia402State::kOperationEnabled, Cia402State::kQuickStopActive), 0x02);
  EXPECT_EQ(next_controlword_toward(Cia402State::kQuickStopActive, Cia402State::kQuickStopActive), 0x02);
}

TEST(Cia402, disable_sequences_go_down_the_state_machine) {
  EXPECT_EQ(next_controlword_toward(Cia402State::kOperationEnabled, Cia402State::kSwitchedOn), 0x07);
  EXPECT_EQ(next_controlword_toward(Cia402State::kOperationEnabled, Cia402State::kReadyToSwitchOn), 0x06);
  EXPECT_EQ(next_controlword_toward(Cia402State::kOperationEnabled, Cia402State::kSwitchOnDisabled), 0x00);
}

TEST(Cia402, controlword_commands_decode_per_the_device_control_table) {
  EXPECT_EQ(decode_controlword_command(0x06), Cia402Command::kShutdown);
  EXPECT_EQ(decode_controlword_command(0x07), Cia402Command::kSwitchOn);
  EXPECT_EQ(decode_controlword_command(0x0F), Cia402Command::kEnableOperation);
  EXPECT_EQ(decode_controlword_command(0x10F), Cia402Command::kEnableOperation);  // halt is orthogonal
  EXPECT_EQ(decode_controlword_command(0x00), Cia402Command::kDisableVoltage);
  EXPECT_EQ(decode_controlword_command(0x0D), Cia402Command::kDisableVoltage);   // bit 1 clear
  EXPECT_EQ(decode_controlword_command(0x02), Cia402Command::kQuickStop);
  EXPECT_EQ(decode_controlword_command(0x0B), Cia402Command::kQuickStop);
  EXPECT_EQ(decode_controlword_command(0x80), Cia402Command::kFaultReset);
}

}  // namespace
}  // namespace proxbase::firmware_if

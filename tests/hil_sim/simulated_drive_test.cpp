// SimulatedDrive behaves like a CiA 402 slave: the tests talk to it with the codec's frames,
// exactly as the master does on the bus, and step simulated time by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include <proxbase/firmware_if/canopen_codec.hpp>
#include <proxbase/firmware_if/object_dictionary.hpp>

#include "proxbase/hil_sim/simulated_drive.hpp"

namespace proxbase::hil_sim {
namespace {

namespace fw = firmware_if;
namespace od = firmware_if::od;
using State = fw::Cia402State;

constexpr std::uint8_t kNode = 1;
constexpr std::uint8_t kMasterNode = 0x7F;

class DriveTest : public ::testing::Test {
 protected:
  DriveTest() : drive_(config()) { drive_.power_on(0.0); }

  static DriveConfig config() {
    DriveConfig c;
    c.node_id = kNode;
    c.motor_time_constant_s = 0.02;
    return c;
  }

  // Frames sent since the last take(), including the non-SDO ones an SDO exchange set aside.
  std::vector<fw::CanFrame> take() {
    std::vector<fw::CanFrame> out;
    out.swap(side_);
    drive_.take_outbox(out);
    return out;
  }
  void feed(const fw::CanFrame& f) { drive_.handle_frame(f, t_); }
  void run_for(double seconds, double sync_period = 0.01) {
    const double end = t_ + seconds;
    while (t_ < end - 1e-12) {
      t_ = std::min(end, t_ + sync_period);
      drive_.advance_to(t_);
      feed(fw::encode_sync());
    }
  }
  // One SDO exchange; returns the reply.
  fw::SdoMessage sdo_write(std::uint16_t index, std::uint8_t sub, fw::SdoValue v) {
    take();
    feed(fw::encode_sdo_download_request(kNode, index, sub, v));
    return single_sdo_reply();
  }
  fw::SdoMessage sdo_read(std::uint16_t index, std::uint8_t sub) {
    take();
    feed(fw::encode_sdo_upload_request(kNode, index, sub));
    return single_sdo_reply();
  }
  fw::SdoMessage single_sdo_reply() {
    std::vector<fw::CanFrame> frames;
    drive_.take_outbox(frames);
    std::vector<fw::CanFrame> sdo;
    for (const auto& f : frames) (f.id == fw::kCobSdoTxBase + kNode ? sdo : side_).push_back(f);
    EXPECT_EQ(sdo.size(), 1u);
    if (sdo.empty()) return {};
    const auto r = fw::decode_sdo_response(sdo[0]);
    EXPECT_TRUE(r.ok()) << r.error().reason;
    return r.ok() ? *r : fw::SdoMessage{};
  }
  void controlword(std::uint16_t cw) {
    const auto r = sdo_write(od::kControlword, 0, fw::SdoValue::u16(cw));
    ASSERT_EQ(r.command, fw::SdoCommand::kDownloadResponse);
  }
  void configure_pv(std::uint32_t accel, std::uint32_t decel, std::uint32_t qs_decel) {
    ASSERT_EQ(sdo_write(od::kModesOfOperation, 0, fw::SdoValue::i8(3)).command, fw::SdoCommand::kDownloadResponse);
    ASSERT_EQ(sdo_write(od::kProfileAcceleration, 0, fw::SdoValue::u32(accel)).command, fw::SdoCommand::kDownloadResponse);
    ASSERT_EQ(sdo_write(od::kProfileDeceleration, 0, fw::SdoValue::u32(decel)).command, fw::SdoCommand::kDownloadResponse);
    ASSERT_EQ(sdo_write(od::kQuickStopDeceleration, 0, fw::SdoValue::u32(qs_decel)).command, fw::SdoCommand::kDownloadResponse);
  }
  void enable() {
    controlword(0x06);
    controlword(0x07);
    controlword(0x0F);
    ASSERT_EQ(drive_.power_state(), State::kOperationEnabled);
  }
  void start_nmt() { feed(fw::encode_nmt({fw::NmtCommand::kStart, kNode})); }
  void set_target(std::int32_t v) {
    ASSERT_EQ(sdo_write(od::kTargetVelocity, 0, fw::SdoValue::i32(v)).command, fw::SdoCommand::kDownloadResponse);
  }
  std::vector<fw::EmcyMessage> emcys(const std::vector<fw::CanFrame>& frames) {
    std::vector<fw::EmcyMessage> out;
    for (const auto& f : frames) {
      if (f.id == fw::kCobEmcyBase + kNode) {
        const auto e = fw::decode_emcy(f);
        EXPECT_TRUE(e.ok());
        if (e.ok()) out.push_back(*e);
      }
    }
    return out;
  }

  SimulatedDrive drive_;
  double t_ = 0.0;
  std::vector<fw::CanFrame> side_;
};

TEST_F(DriveTest, boots_with_bootup_message_into_preoperational_and_switch_on_disabled) {
  const auto frames = take();
  ASSERT_EQ(frames.size(), 1u);
  const auto hb = fw::decode_heartbeat(frames[0]);
  ASSERT_TRUE(hb.ok());
  EXPECT_EQ(hb->node_id, kNode);
  EXPECT_EQ(hb->state, fw::NmtState::kBootUp);
  EXPECT_EQ(drive_.nmt_state(), fw::NmtState::kPreOperational);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  EXPECT_EQ(drive_.statusword() & 0x4F, 0x40);
}

// Every transition of CiA 402 figure "state machine" that a controlword causes.
struct Transition {
  std::vector<std::uint16_t> path;  // controlwords to reach the start state from power-up
  std::uint16_t command;
  State expected;
};

TEST_F(DriveTest, power_state_machine_follows_every_controlword_transition) {
  const std::vector<Transition> table = {
      {{}, 0x06, State::kReadyToSwitchOn},                       // 2
      {{}, 0x07, State::kSwitchOnDisabled},                      // no switch-on from SOD
      {{}, 0x0F, State::kSwitchOnDisabled},
      {{0x06}, 0x07, State::kSwitchedOn},                        // 3
      {{0x06}, 0x00, State::kSwitchOnDisabled},                  // 7 disable voltage
      {{0x06}, 0x02, State::kSwitchOnDisabled},                  // 7 quick stop
      {{0x06}, 0x0F, State::kOperationEnabled},                  // 3+4
      {{0x06, 0x07}, 0x0F, State::kOperationEnabled},            // 4
      {{0x06, 0x07}, 0x06, State::kReadyToSwitchOn},             // 6
      {{0x06, 0x07}, 0x00, State::kSwitchOnDisabled},            // 10
      {{0x06, 0x07}, 0x02, State::kSwitchOnDisabled},            // 10
      {{0x06, 0x07, 0x0F}, 0x07, State::kSwitchedOn},            // 5
      {{0x06, 0x07, 0x0F}, 0x06, State::kReadyToSwitchOn},       // 8
      {{0x06, 0x07, 0x0F}, 0x00, State::kSwitchOnDisabled},      // 9
      {{0x06, 0x07, 0x0F}, 0x0B, State::kQuickStopActive},       // 11 (bit 2 clear)
      {{0x06, 0x07, 0x0F}, 0x8F, State::kOperationEnabled},      // fault reset bit: no fault, no effect
      {{0x06, 0x07, 0x0F, 0x0B}, 0x00, State::kSwitchOnDisabled},  // 12 disable voltage
      {{0x06, 0x07, 0x0F, 0x0B}, 0x0F, State::kQuickStopActive},   // no 16 with option 2
  };
  for (const Transition& tr : table) {
    SimulatedDrive d(config());
    d.power_on(0.0);
    auto cw = [&](std::uint16_t v) { d.handle_frame(fw::encode_sdo_download_request(kNode, od::kControlword, 0, fw::SdoValue::u16(v)), 0.0); };
    for (std::uint16_t c : tr.path) cw(c);
    cw(tr.command);
    EXPECT_EQ(d.power_state(), tr.expected)
        << "command 0x" << std::hex << tr.command << " after " << tr.path.size() << " steps";
  }
}

TEST_F(DriveTest, statusword_reports_each_state_with_design_masks) {
  EXPECT_EQ(drive_.statusword() & 0x4F, 0x40);
  controlword(0x06);
  EXPECT_EQ(drive_.statusword() & 0x6F, 0x21);
  controlword(0x07);
  EXPECT_EQ(drive_.statusword() & 0x6F, 0x23);
  controlword(0x0F);
  EXPECT_EQ(drive_.statusword() & 0x6F, 0x27);
  EXPECT_NE(drive_.statusword() & fw::statusword::kSpeedZero, 0);
  // The statusword read back over SDO is the same.
  const auto r = sdo_read(od::kStatusword, 0);
  ASSERT_EQ(r.command, fw::SdoCommand::kUploadResponse);
  EXPECT_EQ(r.value.raw(), drive_.statusword());
  EXPECT_EQ(fw::decode_statusword(static_cast<std::uint16_t>(r.value.raw())), State::kOperationEnabled);
}

TEST_F(DriveTest, quick_stop_option_6_stays_in_quick_stop_active_and_re_enables) {
  ASSERT_EQ(sdo_write(od::kQuickStopOptionCode, 0, fw::SdoValue::i16(6)).command, fw::SdoCommand::kDownloadResponse);
  enable();
  controlword(0x02);
  run_for(0.5);
  EXPECT_EQ(drive_.power_state(), State::kQuickStopActive);
  EXPECT_EQ(drive_.statusword() & 0x6F, 0x07);
  controlword(0x0F);  // transition 16
  EXPECT_EQ(drive_.power_state(), State::kOperationEnabled);
}

TEST_F(DriveTest, velocity_ramps_at_profile_acceleration_then_motor_lag_settles) {
  configure_pv(10000, 20000, 50000);
  enable();
  set_target(5000);  // reaches target after 0.5 s of ramp
  run_for(0.2, 0.001);
  EXPECT_NEAR(drive_.commanded_velocity(), 10000 * 0.2, 1e-6);
  // First-order lag at steady ramp: the actual trails by a·tau.
  EXPECT_NEAR(drive_.actual_velocity(), 10000 * (0.2 - 0.02), 10000 * 0.02 * 0.05);
  run_for(0.4, 0.001);
  EXPECT_DOUBLE_EQ(drive_.commanded_velocity(), 5000.0);
  EXPECT_NEAR(drive_.actual_velocity(), 5000.0, 5000.0 * std::exp(-0.1 / 0.02) * 1.5);
  EXPECT_NE(drive_.statusword() & fw::statusword::kTargetReached, 0);
  EXPECT_EQ(drive_.statusword() & fw::statusword::kSpeedZero, 0);
}

TEST_F(DriveTest, position_integrates_actual_velocity) {
  configure_pv(10000, 10000, 50000);
  enable();
  set_target(2000);
  run_for(1.0, 0.001);
  // Ramp of 0.2 s then constant; the lag delays the area by tau·v.
  const double expected = 0.5 * 2000 * 0.2 + 2000 * 0.8 - 2000 * 0.02;
  EXPECT_NEAR(drive_.position(), expected, 2000 * 0.002);
}

TEST_F(DriveTest, slowing_down_uses_profile_deceleration_and_reverse_passes_through_zero) {
  configure_pv(10000, 40000, 80000);
  enable();
  set_target(4000);
  run_for(0.5, 0.001);
  set_target(0);
  run_for(0.05, 0.001);
  EXPECT_NEAR(drive_.commanded_velocity(), 4000 - 40000 * 0.05, 1e-6);
  set_target(-1000);
  run_for(0.05, 0.001);  // 0.05 s more decel to 0, then accel
  EXPECT_NEAR(drive_.commanded_velocity(), 0.0, 1e-6);
  run_for(0.05, 0.001);
  EXPECT_NEAR(drive_.commanded_velocity(), -10000 * 0.05, 1e-6);
}

TEST_F(DriveTest, halt_bit_ramps_to_zero_on_profile_deceleration_and_stays_enabled) {
  configure_pv(10000, 20000, 80000);
  enable();
  set_target(4000);
  run_for(0.6, 0.001);
  controlword(0x010F);
  run_for(0.1, 0.001);
  EXPECT_NEAR(drive_.commanded_velocity(), 4000 - 20000 * 0.1, 1e-6);
  run_for(0.3, 0.001);
  EXPECT_EQ(drive_.commanded_velocity(), 0.0);
  EXPECT_EQ(drive_.power_state(), State::kOperationEnabled);
  EXPECT_NE(drive_.statusword() & fw::statusword::kTargetReached, 0);
  EXPECT_NE(drive_.statusword() & fw::statusword::kSpeedZero, 0);
}

TEST_F(DriveTest, quick_stop_ramps_on_6085_and_ends_in_switch_on_disabled) {
  configure_pv(10000, 10000, 50000);
  enable();
  set_target(5000);
  run_for(0.8, 0.001);
  controlword(0x02);
  EXPECT_EQ(drive_.power_state(), State::kQuickStopActive);
  run_for(0.05, 0.001);
  EXPECT_NEAR(drive_.commanded_velocity(), 5000 - 50000 * 0.05, 1e-6);
  run_for(0.3, 0.001);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  // Restarting needs the full sequence: enable operation alone does nothing.
  controlword(0x0F);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
}

TEST_F(DriveTest, sdo_refuses_missing_objects_read_only_writes_and_bad_specifiers) {
  auto r = sdo_read(0x2000, 0);
  EXPECT_EQ(r.command, fw::SdoCommand::kAbort);
  EXPECT_EQ(r.abort_code, 0x06020000u);
  r = sdo_write(0x1234, 0, fw::SdoValue::u8(1));
  EXPECT_EQ(r.abort_code, 0x06020000u);
  r = sdo_write(od::kStatusword, 0, fw::SdoValue::u16(0));
  EXPECT_EQ(r.command, fw::SdoCommand::kAbort);
  EXPECT_EQ(r.abort_code, 0x06010002u);
  r = sdo_read(od::kProfileAcceleration, 3);
  EXPECT_EQ(r.abort_code, 0x06090011u);
  r = sdo_write(od::kProfileAcceleration, 0, fw::SdoValue::u16(5));
  EXPECT_EQ(r.abort_code, 0x06070010u);
  r = sdo_write(od::kModesOfOperation, 0, fw::SdoValue::i8(1));
  EXPECT_EQ(r.abort_code, 0x06090030u);
  // Command specifier 0xE0 (ccs 7) does not exist.
  take();
  feed(fw::make_frame(fw::kCobSdoRxBase + kNode, {0xE0, 0x83, 0x60, 0x00, 0, 0, 0, 0}));
  r = single_sdo_reply();
  EXPECT_EQ(r.command, fw::SdoCommand::kAbort);
  EXPECT_EQ(r.abort_code, 0x05040001u);
  EXPECT_EQ(r.index, 0x6083);
  // A valid access still works and reads back.
  ASSERT_EQ(sdo_write(od::kProfileAcceleration, 0, fw::SdoValue::u32(1234)).command, fw::SdoCommand::kDownloadResponse);
  r = sdo_read(od::kProfileAcceleration, 0);
  EXPECT_EQ(r.value.raw(), 1234u);
}

TEST_F(DriveTest, sdo_to_another_node_is_ignored) {
  take();
  feed(fw::encode_sdo_upload_request(2, od::kStatusword, 0));
  EXPECT_TRUE(take().empty());
}

TEST_F(DriveTest, pdos_flow_only_in_operational_on_sync) {
  take();
  feed(fw::encode_sync());
  EXPECT_TRUE(take().empty()) << "no PDO in Pre-operational";
  start_nmt();
  feed(fw::encode_sync());
  const auto frames = take();
  ASSERT_EQ(frames.size(), 2u);
  const auto t1 = fw::decode_tpdo1(frames[0]);
  ASSERT_TRUE(t1.ok()) << t1.error().reason;
  EXPECT_EQ(t1->statusword, drive_.statusword());
  EXPECT_TRUE(fw::decode_tpdo2(frames[1]).ok());
  // RPDO1 takes effect at the next SYNC (synchronous transmission type 1).
  feed(fw::encode_rpdo1({kNode, 0x06, 0}));
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  feed(fw::encode_sync());
  EXPECT_EQ(drive_.power_state(), State::kReadyToSwitchOn);
  // Stopped: no PDO, no SDO.
  feed(fw::encode_nmt({fw::NmtCommand::kStop, 0}));
  take();
  feed(fw::encode_sync());
  feed(fw::encode_sdo_upload_request(kNode, od::kStatusword, 0));
  EXPECT_TRUE(take().empty());
}

TEST_F(DriveTest, heartbeat_producer_sends_state_at_configured_period) {
  ASSERT_EQ(sdo_write(od::kProducerHeartbeatTime, 0, fw::SdoValue::u16(100)).command, fw::SdoCommand::kDownloadResponse);
  start_nmt();
  take();
  t_ = 1.0;
  drive_.advance_to(t_);
  int count = 0;
  for (const auto& f : take()) {
    const auto hb = fw::decode_heartbeat(f);
    if (hb.ok()) {
      ++count;
      EXPECT_EQ(hb->state, fw::NmtState::kOperational);
    }
  }
  EXPECT_EQ(count, 10);
}

TEST_F(DriveTest, master_heartbeat_timeout_quick_stops_and_sends_emcy_8130) {
  configure_pv(10000, 10000, 50000);
  const std::uint32_t entry = (std::uint32_t{kMasterNode} << 16) | 200u;
  ASSERT_EQ(sdo_write(od::kConsumerHeartbeatTime, 1, fw::SdoValue::u32(entry)).command, fw::SdoCommand::kDownloadResponse);
  enable();
  set_target(3000);
  for (int i = 0; i < 10; ++i) {  // master alive for 0.5 s
    run_for(0.05, 0.001);
    feed(fw::encode_heartbeat({kMasterNode, fw::NmtState::kOperational}));
  }
  take();
  EXPECT_EQ(drive_.power_state(), State::kOperationEnabled);
  run_for(0.19, 0.001);
  EXPECT_TRUE(emcys(take()).empty()) << "no EMCY before the timeout";
  run_for(0.02, 0.001);
  const auto e = emcys(take());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error_code, 0x8130);
  EXPECT_NE(e[0].error_register & 0x10, 0);
  EXPECT_EQ(drive_.power_state(), State::kQuickStopActive);
  run_for(0.2, 0.001);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  EXPECT_EQ(drive_.commanded_velocity(), 0.0);
  // The master comes back: the communication error clears.
  feed(fw::encode_heartbeat({kMasterNode, fw::NmtState::kOperational}));
  const auto cleared = emcys(take());
  ASSERT_EQ(cleared.size(), 1u);
  EXPECT_EQ(cleared[0].error_code, 0x0000);
}

// 0x6007 (CiA 402) on NMT Stopped while enabled: 0 drives on, 1 faults, 2 disables, 3 quick-stops.
TEST_F(DriveTest, nmt_stopped_reacts_per_abort_connection_option_code) {
  struct Case {
    std::int16_t option;
    State expected;
  };
  for (const Case c : {Case{0, State::kOperationEnabled}, Case{1, State::kFaultReactionActive},
                       Case{2, State::kSwitchOnDisabled}, Case{3, State::kQuickStopActive}}) {
    SCOPED_TRACE(c.option);
    feed(fw::encode_nmt({fw::NmtCommand::kResetNode, 0}));  // power-on state for each case
    take();
    configure_pv(10000, 10000, 50000);
    ASSERT_EQ(sdo_write(od::kAbortConnectionOptionCode, 0, fw::SdoValue::i16(c.option)).command,
              fw::SdoCommand::kDownloadResponse);
    enable();
    set_target(3000);
    start_nmt();
    run_for(0.3, 0.001);
    ASSERT_EQ(drive_.nmt_state(), fw::NmtState::kOperational);
    ASSERT_EQ(drive_.power_state(), State::kOperationEnabled);
    feed(fw::encode_nmt({fw::NmtCommand::kStop, 0}));
    EXPECT_EQ(drive_.nmt_state(), fw::NmtState::kStopped);
    EXPECT_EQ(drive_.power_state(), c.expected);
    if (c.option == 0) {
      EXPECT_GT(drive_.commanded_velocity(), 0.0) << "no reaction: it drives on";
    }
  }
}

// CiA 402 lists bus-off, heartbeat/guarding loss, NMT Stopped and the resets as 0x6007's events,
// not pre-operational: a standard drive keeps its target there (only its PDOs stop), so the
// master's supervision must stop it (the daemon's SDO quick stop).
TEST_F(DriveTest, nmt_pre_operational_is_no_abort_connection_event_the_drive_keeps_its_target) {
  configure_pv(10000, 10000, 50000);
  ASSERT_EQ(sdo_write(od::kAbortConnectionOptionCode, 0, fw::SdoValue::i16(3)).command,
            fw::SdoCommand::kDownloadResponse);
  enable();
  set_target(3000);
  start_nmt();
  run_for(0.3, 0.001);
  ASSERT_EQ(drive_.power_state(), State::kOperationEnabled);
  feed(fw::encode_nmt({fw::NmtCommand::kEnterPreOperational, 0}));
  EXPECT_EQ(drive_.nmt_state(), fw::NmtState::kPreOperational);
  EXPECT_EQ(drive_.power_state(), State::kOperationEnabled);
  run_for(0.2, 0.001);
  EXPECT_GT(drive_.commanded_velocity(), 2900.0) << "keeps its last target";
  // The master's SDO quick stop (controlword 0x0002; SDO is served in pre-operational) stops it.
  ASSERT_EQ(sdo_write(od::kControlword, 0, fw::SdoValue::u16(0x0002)).command, fw::SdoCommand::kDownloadResponse);
  EXPECT_EQ(drive_.power_state(), State::kQuickStopActive);
}

TEST(SimulatedDriveModel, a_drive_modelled_as_non_standard_also_reacts_on_pre_operational) {
  DriveConfig c;
  c.abort_on_pre_operational = true;
  SimulatedDrive d(c);
  d.power_on(0.0);
  auto sdo = [&](std::uint16_t i, std::uint8_t sub, fw::SdoValue v) {
    d.handle_frame(fw::encode_sdo_download_request(1, i, sub, v), d.time());
  };
  sdo(od::kModesOfOperation, 0, fw::SdoValue::i8(3));
  sdo(od::kAbortConnectionOptionCode, 0, fw::SdoValue::i16(3));
  d.handle_frame(fw::encode_nmt({fw::NmtCommand::kStart, 1}), 0.0);
  for (int cw : {0x06, 0x07, 0x0F}) sdo(od::kControlword, 0, fw::SdoValue::u16(static_cast<std::uint16_t>(cw)));
  ASSERT_EQ(d.power_state(), State::kOperationEnabled);
  d.handle_frame(fw::encode_nmt({fw::NmtCommand::kEnterPreOperational, 1}), 0.01);
  EXPECT_EQ(d.power_state(), State::kQuickStopActive);
}

TEST(SimulatedDriveModel, answers_device_type_and_identity_with_the_default_expected_values) {
  SimulatedDrive d(DriveConfig{});
  d.power_on(0.0);
  std::vector<fw::CanFrame> out;
  d.take_outbox(out);
  auto read = [&](std::uint16_t i, std::uint8_t sub) {
    out.clear();
    d.handle_frame(fw::encode_sdo_upload_request(1, i, sub), d.time());
    d.take_outbox(out);
    EXPECT_EQ(out.size(), 1u);
    return out.empty() ? 0u : fw::decode_sdo_response(out[0])->value.raw();
  };
  EXPECT_EQ(read(od::kDeviceType, 0), od::kDefaultDeviceType);
  EXPECT_EQ(read(od::kIdentity, od::kIdentityVendorIdSub), od::kDefaultVendorId);
  EXPECT_EQ(read(od::kIdentity, od::kIdentityProductCodeSub), od::kDefaultProductCode);
  EXPECT_EQ(read(od::kIdentity, 0), 4u);
}

TEST(SimulatedDriveModel, a_slow_drive_answers_sdos_after_the_configured_delay_in_order) {
  DriveConfig c;
  c.sdo_response_delay_s = 0.4;
  SimulatedDrive d(c);
  d.power_on(0.0);
  std::vector<fw::CanFrame> out;
  d.take_outbox(out);
  out.clear();
  d.handle_frame(fw::encode_sdo_upload_request(1, od::kDeviceType, 0), 0.0);
  d.handle_frame(fw::encode_sdo_download_request(1, od::kProfileAcceleration, 0, fw::SdoValue::u32(5)), 0.1);
  d.advance_to(0.399);
  d.take_outbox(out);
  for (const auto& f : out) EXPECT_FALSE(fw::decode_sdo_response(f).ok()) << "answered early";
  out.clear();
  d.advance_to(0.4);
  d.take_outbox(out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(fw::decode_sdo_response(out[0])->index, od::kDeviceType);
  out.clear();
  d.advance_to(0.5);
  d.take_outbox(out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(fw::decode_sdo_response(out[0])->command, fw::SdoCommand::kDownloadResponse);
  EXPECT_EQ(d.object_dictionary().get_u32(od::kProfileAcceleration), 5u) << "written when received";
}

TEST_F(DriveTest, injected_fault_latches_until_fault_reset_rising_edge) {
  configure_pv(10000, 10000, 50000);
  enable();
  set_target(3000);
  run_for(0.5, 0.001);
  take();
  drive_.inject_fault(0x2310);
  auto e = emcys(take());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error_code, 0x2310);
  EXPECT_EQ(drive_.power_state(), State::kFaultReactionActive);
  EXPECT_EQ(drive_.statusword() & 0x4F, 0x0F);
  run_for(0.3, 0.001);
  EXPECT_EQ(drive_.power_state(), State::kFault);
  EXPECT_EQ(drive_.statusword() & 0x4F, 0x08);
  // Nothing but the reset edge leaves Fault.
  for (std::uint16_t cw : {std::uint16_t{0x06}, std::uint16_t{0x07}, std::uint16_t{0x0F}, std::uint16_t{0x00}}) {
    controlword(cw);
    EXPECT_EQ(drive_.power_state(), State::kFault);
  }
  controlword(0x80);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  e = emcys(take());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error_code, 0x0000) << "EMCY error reset on clearing";
  EXPECT_FALSE(drive_.fault_latched());
  // A level that stays high is not a second edge.
  drive_.inject_fault(0x2310);
  run_for(0.3, 0.001);
  controlword(0x80);
  EXPECT_EQ(drive_.power_state(), State::kFault);
  controlword(0x00);
  controlword(0x80);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
}

TEST_F(DriveTest, reset_node_restores_defaults_and_boots_again) {
  ASSERT_EQ(sdo_write(od::kProfileAcceleration, 0, fw::SdoValue::u32(777)).command, fw::SdoCommand::kDownloadResponse);
  enable();
  start_nmt();
  take();
  feed(fw::encode_nmt({fw::NmtCommand::kResetNode, 0}));
  const auto frames = take();
  ASSERT_FALSE(frames.empty());
  EXPECT_EQ(fw::decode_heartbeat(frames[0])->state, fw::NmtState::kBootUp);
  EXPECT_EQ(drive_.nmt_state(), fw::NmtState::kPreOperational);
  EXPECT_EQ(drive_.power_state(), State::kSwitchOnDisabled);
  EXPECT_EQ(sdo_read(od::kProfileAcceleration, 0).value.raw(), config().profile_acceleration);
}

TEST_F(DriveTest, pdo_mapping_refuses_unmappable_objects) {
  auto r = sdo_write(od::kTpdo2Mapping, 1, fw::SdoValue::u32(od::pdo_mapping_entry(od::kProducerHeartbeatTime, 0, 16)));
  EXPECT_EQ(r.abort_code, 0x06040041u);
  r = sdo_write(od::kTpdo2Mapping, 1, fw::SdoValue::u32(od::pdo_mapping_entry(od::kPositionActualValue, 0, 16)));
  EXPECT_EQ(r.abort_code, 0x06040041u) << "wrong bit length";
  // Rewriting the default mapping the CiA 301 way is accepted.
  EXPECT_EQ(sdo_write(od::kTpdo2Mapping, 0, fw::SdoValue::u8(0)).command, fw::SdoCommand::kDownloadResponse);
  EXPECT_EQ(sdo_write(od::kTpdo2Mapping, 1, fw::SdoValue::u32(od::kTpdo2MappingEntries[0])).command, fw::SdoCommand::kDownloadResponse);
  EXPECT_EQ(sdo_write(od::kTpdo2Mapping, 0, fw::SdoValue::u8(1)).command, fw::SdoCommand::kDownloadResponse);
}

}  // namespace
}  // namespace proxbase::hil_sim

// Cia402Drive master-side behaviour: the power-state walk, the zero-target rule, stop latching,
// explicit fault reset, staleness by the master's receive time, and the SDO start-up path against
// a scripted SDO responder on an InProcessHub (the full simulated drive is hil_sim's, tested there).
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "proxbase/firmware_if/cia402_drive.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::firmware_if {
namespace {

using namespace std::chrono_literals;
constexpr std::int64_t kSec = 1'000'000'000;

Cia402DriveConfig test_config() {
  Cia402DriveConfig c;
  c.node_id = 1;
  c.wheel = {10.0, 4000.0, 0.1, false};
  c.sdo_timeout = 50ms;
  c.sdo_retries = 0;
  c.expected_identity = {0, 0, 0, 0, 0};  // the scripted peer has no identity (not checked)
  c.state_transition_timeout = 150ms;
  c.startup_cycle = 5ms;
  return c;
}

void feed_statusword(Cia402Drive& d, std::uint16_t sw, std::int32_t vel = 0) {
  ASSERT_TRUE(d.handle_frame(encode_tpdo1({d.config().node_id, sw, vel}), 1));
}

Rpdo1 rpdo(Cia402Drive& d) {
  CanFrame f;
  d.make_rpdo(f);
  const auto r = decode_rpdo1(f);
  EXPECT_TRUE(r.ok());
  return *r;
}

TEST(Cia402Drive, enable_walks_06_07_0F_and_holds_zero_target_until_operation_enabled) {
  Cia402Drive d(test_config());
  d.set_target_velocity(0.3);
  d.request_enable();
  d.set_target_velocity(0.3);
  const std::pair<std::uint16_t, std::uint16_t> steps[] = {{0x0250, 0x06}, {0x0231, 0x07}, {0x0233, 0x0F}};
  for (auto [sw, cw] : steps) {
    feed_statusword(d, sw);
    const Rpdo1 r = rpdo(d);
    EXPECT_EQ(r.controlword, cw) << std::hex << sw;
    EXPECT_EQ(r.target_velocity, 0) << "target must stay 0 before Operation Enabled";
  }
  feed_statusword(d, 0x0237);
  EXPECT_EQ(d.state(), Cia402State::kOperationEnabled);
  const Rpdo1 r = rpdo(d);
  EXPECT_EQ(r.controlword, 0x0F);
  EXPECT_EQ(r.target_velocity, mps_to_counts_per_s(d.config().wheel, 0.3));
}

TEST(Cia402Drive, re_enable_clears_a_leftover_target) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.set_target_velocity(0.2);
  EXPECT_NE(rpdo(d).target_velocity, 0);
  d.request_enable();
  EXPECT_EQ(d.commanded_velocity_mps(), 0.0);
  EXPECT_EQ(rpdo(d).target_velocity, 0);
}

TEST(Cia402Drive, target_velocity_is_clamped_and_nan_means_stop) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.set_target_velocity(5.0);
  EXPECT_DOUBLE_EQ(d.commanded_velocity_mps(), d.config().max_velocity_mps);
  d.set_target_velocity(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(rpdo(d).target_velocity, 0);
}

TEST(Cia402Drive, halt_sets_bit_8_and_keeps_the_drive_enabled) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.request_halt(true);
  EXPECT_EQ(rpdo(d).controlword, 0x010F);
  d.request_halt(false);
  EXPECT_EQ(rpdo(d).controlword, 0x000F);
}

TEST(Cia402Drive, quick_stop_is_latched_until_explicit_enable) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.set_target_velocity(0.3);
  d.request_quick_stop();
  Rpdo1 r = rpdo(d);
  EXPECT_EQ(r.controlword, 0x02);
  EXPECT_EQ(r.target_velocity, 0);
  feed_statusword(d, 0x0217);  // Quick Stop Active, ramping
  EXPECT_EQ(rpdo(d).controlword, 0x02);
  feed_statusword(d, 0x0250);  // option code 2: ends in Switch On Disabled
  EXPECT_EQ(rpdo(d).controlword, 0x02) << "must not walk back up while latched";
  EXPECT_FALSE(d.dropped_out_of_operation());
  d.request_enable();
  EXPECT_EQ(rpdo(d).controlword, 0x06);
}

TEST(Cia402Drive, fault_is_reset_only_on_request_with_zero_then_rising_edge) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.set_target_velocity(0.3);
  feed_statusword(d, 0x0208);  // Fault
  EXPECT_TRUE(d.has_fault());
  EXPECT_FALSE(d.enable_requested());
  for (int i = 0; i < 100; ++i) {
    const Rpdo1 r = rpdo(d);
    ASSERT_EQ(r.controlword & controlword::kFaultReset, 0) << "no fault reset without a request";
    ASSERT_EQ(r.target_velocity, 0);
  }
  d.request_fault_reset();
  EXPECT_EQ(d.commanded_velocity_mps(), 0.0);
  Rpdo1 r = rpdo(d);
  EXPECT_EQ(r.controlword, 0x00);
  EXPECT_EQ(r.target_velocity, 0);
  r = rpdo(d);
  EXPECT_EQ(r.controlword, 0x80);
  EXPECT_EQ(rpdo(d).controlword, 0x80);  // held while the drive is still in Fault
  feed_statusword(d, 0x0250);            // reset accepted: Switch On Disabled
  EXPECT_EQ(rpdo(d).controlword, 0x00) << "reset does not re-enable by itself";
  d.request_enable();
  EXPECT_EQ(rpdo(d).controlword, 0x06);
}

TEST(Cia402Drive, leaving_operation_enabled_on_its_own_drops_the_enable_request) {
  Cia402Drive d(test_config());
  d.request_enable();
  feed_statusword(d, 0x0237);
  d.set_target_velocity(0.3);
  feed_statusword(d, 0x0250);  // e.g. the drive's heartbeat consumer quick-stopped it
  EXPECT_TRUE(d.dropped_out_of_operation());
  EXPECT_FALSE(d.enable_requested());
  const Rpdo1 r = rpdo(d);
  EXPECT_EQ(r.controlword, 0x00);
  EXPECT_EQ(r.target_velocity, 0);
}

TEST(Cia402Drive, heartbeat_staleness_is_judged_by_master_receive_time) {
  Cia402Drive d(test_config());  // drive heartbeat timeout 200 ms
  EXPECT_TRUE(d.heartbeat_lost(5 * kSec)) << "no heartbeat yet counts as lost";
  ASSERT_TRUE(d.handle_frame(encode_heartbeat({1, NmtState::kOperational}), 10 * kSec));
  EXPECT_EQ(d.nmt_state(), NmtState::kOperational);
  EXPECT_EQ(d.heartbeat_age_ns(10 * kSec + 100'000'000), 100'000'000);
  EXPECT_FALSE(d.heartbeat_lost(10 * kSec + 150'000'000));
  EXPECT_TRUE(d.heartbeat_lost(10 * kSec + 250'000'000));
  ASSERT_TRUE(d.handle_frame(encode_heartbeat({1, NmtState::kBootUp}), 11 * kSec));
  EXPECT_EQ(d.boot_up_count(), 1u);
}

TEST(Cia402Drive, emcy_code_is_recorded_and_other_nodes_are_ignored) {
  Cia402Drive d(test_config());
  EmcyMessage e;
  e.node_id = 1;
  e.error_code = kEmcyHeartbeatError;
  ASSERT_TRUE(d.handle_frame(encode_emcy(e), 1));
  EXPECT_EQ(d.last_emcy_code(), 0x8130);
  EXPECT_EQ(d.emcy_count(), 1u);
  EXPECT_FALSE(d.handle_frame(encode_tpdo1({2, 0x0208, 0}), 1));
  EXPECT_EQ(d.state(), Cia402State::kUnknown);
  EXPECT_FALSE(d.handle_frame(make_frame(0x181, {0x37}), 1));  // wrong DLC
  EXPECT_EQ(d.malformed_frames(), 1u);
}

TEST(Cia402Drive, feedback_converts_to_metres_and_position_unwraps) {
  Cia402Drive d(test_config());
  const std::int32_t c = mps_to_counts_per_s(d.config().wheel, 0.25);
  feed_statusword(d, 0x0237, c);
  EXPECT_NEAR(d.velocity_mps(), 0.25, 1e-4);
  constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
  ASSERT_TRUE(d.handle_frame(encode_tpdo2({1, kMax - 10}), 1));
  const double p0 = d.position_m();
  ASSERT_TRUE(d.handle_frame(encode_tpdo2({1, std::numeric_limits<std::int32_t>::min() + 10}), 2));
  EXPECT_NEAR(d.position_m() - p0, counts_to_metres(d.config().wheel, 21), 1e-9);
}

// A scripted SDO server + SYNC responder on the far endpoint: records downloads, answers uploads
// from what was written, aborts objects listed in `abort`, answers SYNC with a fixed statusword.
class ScriptedPeer {
 public:
  // follow: the statusword follows the RPDO1 controlword (06 -> ready, 07 -> switched on,
  // 0F -> operation enabled), for nodes 1 and 2; otherwise node 1 reports `statusword` forever.
  ScriptedPeer(CanBus& bus, std::uint16_t statusword, std::uint16_t abort_index = 0, bool follow = false)
      : bus_(bus), abort_index_(abort_index), follow_(follow), thread_([this] { run(); }) {
    statusword_[1] = statusword_[2] = statusword;
  }
  ~ScriptedPeer() {
    stop_ = true;
    thread_.join();
  }
  std::vector<SdoMessage> writes() {
    std::lock_guard lock(mutex_);
    return writes_;
  }

 private:
  void run() {
    CanFrame buf[32];
    while (!stop_) {
      if (!bus_.wait_readable(2ms)) continue;
      const int n = bus_.receive(buf);
      for (int i = 0; i < n; ++i) handle(buf[i]);
    }
  }
  void handle(const CanFrame& f) {
    if (f.id == kCobSync) {
      for (std::uint8_t node = 1; node <= (follow_ ? 2 : 1); ++node) {
        bus_.send(encode_tpdo1({node, statusword_[node], 0}));
        // A following peer plays real drives, whose heartbeat producer runs in Operational.
        if (follow_) bus_.send(encode_heartbeat({node, NmtState::kOperational}));
      }
      return;
    }
    if (const auto r = decode_rpdo1(f); r && follow_ && r->node_id <= 2) {
      const std::uint16_t cw = r->controlword & 0x0F;
      statusword_[r->node_id] = cw == 0x06 ? 0x0231 : cw == 0x07 ? 0x0233 : cw == 0x0F ? 0x0237 : 0x0250;
      return;
    }
    const auto req = decode_sdo_request(f);
    if (!req) return;
    if (req->index == abort_index_) {
      bus_.send(encode_sdo_abort(1, req->index, req->subindex, sdo_abort::kObjectDoesNotExist));
    } else if (req->command == SdoCommand::kDownloadRequest) {
      std::lock_guard lock(mutex_);
      writes_.push_back(*req);
      bus_.send(encode_sdo_download_response(1, req->index, req->subindex));
    } else if (req->command == SdoCommand::kUploadRequest) {
      SdoValue v = SdoValue::u32(0);
      std::lock_guard lock(mutex_);
      for (const SdoMessage& w : writes_) {
        if (w.index == req->index && w.subindex == req->subindex) v = w.value;
      }
      bus_.send(encode_sdo_upload_response(1, req->index, req->subindex, v));
    }
  }
  CanBus& bus_;
  std::uint16_t statusword_[3] = {};
  std::uint16_t abort_index_;
  bool follow_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<SdoMessage> writes_;
  std::thread thread_;
};

const SdoMessage* find_write(const std::vector<SdoMessage>& w, std::uint16_t index, std::uint8_t sub) {
  const SdoMessage* last = nullptr;
  for (const SdoMessage& m : w) {
    if (m.index == index && m.subindex == sub) last = &m;
  }
  return last;
}

TEST(Cia402Drive, configure_writes_mode_ramps_quick_stop_heartbeats_and_pdo_mapping) {
  InProcessHub hub(2);
  ScriptedPeer peer(hub.endpoint(1), 0x0250);
  Cia402Drive d(test_config());
  ASSERT_EQ(d.configure(hub.endpoint(0)), "");
  const auto w = peer.writes();
  const WheelGeometry& g = d.config().wheel;
  ASSERT_NE(find_write(w, od::kModesOfOperation, 0), nullptr);
  EXPECT_EQ(find_write(w, od::kModesOfOperation, 0)->value, SdoValue::i8(3));
  EXPECT_EQ(find_write(w, od::kProfileAcceleration, 0)->value, SdoValue::u32(mps2_to_counts_per_s2(g, 0.5)));
  EXPECT_EQ(find_write(w, od::kQuickStopDeceleration, 0)->value, SdoValue::u32(mps2_to_counts_per_s2(g, 1.5)));
  EXPECT_EQ(find_write(w, od::kQuickStopOptionCode, 0)->value, SdoValue::i16(2));
  ASSERT_NE(find_write(w, od::kAbortConnectionOptionCode, 0), nullptr) << "0x6007 configured";
  EXPECT_EQ(find_write(w, od::kAbortConnectionOptionCode, 0)->value, SdoValue::i16(od::kAbortQuickStop));
  EXPECT_EQ(find_write(w, od::kProducerHeartbeatTime, 0)->value, SdoValue::u16(50));
  EXPECT_EQ(find_write(w, od::kConsumerHeartbeatTime, 1)->value, SdoValue::u32(0x007F00FA));
  EXPECT_EQ(find_write(w, od::kRpdo1Mapping, 1)->value, SdoValue::u32(0x60400010));
  EXPECT_EQ(find_write(w, od::kRpdo1Mapping, 2)->value, SdoValue::u32(0x60FF0020));
  EXPECT_EQ(find_write(w, od::kRpdo1Mapping, 0)->value, SdoValue::u8(2));
  EXPECT_EQ(find_write(w, od::kTpdo2Mapping, 1)->value, SdoValue::u32(0x60640020));
  EXPECT_EQ(find_write(w, od::kTpdo1Communication, 1)->value, SdoValue::u32(0x181));
  EXPECT_EQ(find_write(w, od::kTpdo1Communication, 2)->value, SdoValue::u8(1));
  for (const SdoMessage& m : w) EXPECT_TRUE(validate_sdo_request(m).ok()) << std::hex << m.index;
}

TEST(Cia402Drive, configure_error_names_object_and_abort_code) {
  InProcessHub hub(2);
  ScriptedPeer peer(hub.endpoint(1), 0x0250, od::kProfileAcceleration);
  Cia402Drive d(test_config());
  const std::string e = d.configure(hub.endpoint(0));
  EXPECT_NE(e.find("node 1"), std::string::npos) << e;
  EXPECT_NE(e.find("0x6083"), std::string::npos) << e;
  EXPECT_NE(e.find("profile acceleration"), std::string::npos) << e;
  EXPECT_NE(e.find("0x06020000"), std::string::npos) << e;
  EXPECT_NE(e.find("object does not exist"), std::string::npos) << e;
}

TEST(Cia402Drive, configure_without_a_drive_times_out_with_a_message) {
  InProcessHub hub(2);
  Cia402Drive d(test_config());
  const std::string e = d.configure(hub.endpoint(0));
  EXPECT_NE(e.find("no response within 50 ms"), std::string::npos) << e;
  EXPECT_NE(e.find("0x6060"), std::string::npos) << e;
}

TEST(Cia402Drive, enable_reports_the_state_it_is_stuck_in) {
  InProcessHub hub(2);
  ScriptedPeer peer(hub.endpoint(1), 0x0250);  // never leaves Switch On Disabled
  Cia402Drive d(test_config());
  const std::string e = d.enable(hub.endpoint(0), 2s);
  EXPECT_NE(e.find("stuck in Switch On Disabled (statusword 0x0250)"), std::string::npos) << e;
}

TEST(Cia402Drive, enable_all_brings_two_drives_to_operation_enabled_with_zero_target) {
  InProcessHub hub(2);
  ScriptedPeer peer(hub.endpoint(1), 0x0250, 0, /*follow=*/true);
  Cia402DriveConfig c2 = test_config();
  c2.node_id = 2;
  Cia402Drive left(test_config()), right(c2);
  CanopenMaster master;
  Cia402Drive* drives[] = {&left, &right};
  ASSERT_EQ(Cia402Drive::enable_all(hub.endpoint(0), drives, 2s, &master), "");
  EXPECT_EQ(left.state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(right.state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(left.commanded_velocity_mps(), 0.0);
  EXPECT_GT(master.sync_count(), 2u);
}

TEST(Cia402Drive, enable_without_feedback_says_no_tpdo) {
  InProcessHub hub(2);
  Cia402Drive d(test_config());
  const std::string e = d.enable(hub.endpoint(0), 100ms);
  EXPECT_NE(e.find("no TPDO1"), std::string::npos) << e;
}

TEST(Cia402Drive, enable_refuses_a_faulted_drive) {
  InProcessHub hub(2);
  Cia402Drive d(test_config());
  feed_statusword(d, 0x0208);
  const std::string e = d.enable(hub.endpoint(0), 100ms);
  EXPECT_NE(e.find("fault reset must be requested explicitly"), std::string::npos) << e;
}

TEST(Cia402Drive, config_validation_names_the_bad_field) {
  Cia402DriveConfig c = test_config();
  c.node_id = 0;
  EXPECT_NE(Cia402Drive(c).validate_config().find("node id"), std::string::npos);
  c = test_config();
  c.wheel.wheel_radius_m = 0;
  EXPECT_NE(Cia402Drive(c).validate_config().find("wheel geometry"), std::string::npos);
  c = test_config();
  c.abort_connection_option = od::kAbortNoAction;  // a drive that loses its master drives on
  EXPECT_NE(Cia402Drive(c).validate_config().find("0x6007"), std::string::npos);
  EXPECT_EQ(Cia402Drive(test_config()).validate_config(), "");
}

}  // namespace
}  // namespace proxbase::firmware_if

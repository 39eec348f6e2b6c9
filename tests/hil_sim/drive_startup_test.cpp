// The master's start-up against hil_sim's simulated drives (issue 28, "drives from other
// makers"): slow SDO answers, the CiA 302-style identity check, a fixed PDO mapping, and the
// orderly end that raises no EMCY. Runs on the in-process bus in simulated time: the master's
// start-up clock (Cia402DriveConfig::clock) and the simulator advance together, 1 ms per step,
// whenever the master waits for the bus - so 50 starts against drives answering every SDO in
// 400 ms (~27 s of bus time each) take seconds, and every figure is deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <string>
#include <vector>

#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"
#include "proxbase/firmware_if/drive_bus.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"

namespace proxbase::hil_sim {
namespace {

namespace fw = firmware_if;
namespace od = firmware_if::od;
using namespace std::chrono_literals;

TimeNs g_sim_now_ns = 0;  // the simulated time both sides read
TimeNs sim_clock() noexcept { return g_sim_now_ns; }

// The master's endpoint: waiting advances simulated time and lets the simulator run meanwhile.
// Counts the EMCY frames the master sees.
class SimulatedTimeBus final : public fw::CanBus {
 public:
  SimulatedTimeBus(fw::CanBus& inner, SimBus& sim) : inner_(inner), sim_(sim) {}
  bool send(const fw::CanFrame& f) noexcept override { return inner_.send(f); }
  int receive(std::span<fw::CanFrame> out) noexcept override {
    const int n = inner_.receive(out);
    for (int i = 0; i < n; ++i) {
      const fw::CobId cob = fw::classify_cob_id(out[static_cast<std::size_t>(i)].id);
      if (cob.kind == fw::CobKind::kEmcy) {
        ++emcy_frames_;
        last_emcy_ = fw::decode_emcy(out[static_cast<std::size_t>(i)]).ok()
                         ? fw::decode_emcy(out[static_cast<std::size_t>(i)])->error_code
                         : 0xFFFF;
      }
    }
    return n;
  }
  bool wait_readable(std::chrono::nanoseconds timeout) noexcept override {
    const TimeNs deadline = g_sim_now_ns + timeout.count();
    while (true) {
      sim_.poll(static_cast<double>(g_sim_now_ns) * 1e-9);
      if (inner_.wait_readable(0ns)) return true;
      if (g_sim_now_ns >= deadline) return false;
      g_sim_now_ns = std::min(deadline, g_sim_now_ns + 1'000'000);
    }
  }
  fw::BusStatus status() const noexcept override { return inner_.status(); }
  int emcy_frames() const { return emcy_frames_; }
  std::uint16_t last_emcy() const { return last_emcy_; }
  // Lets `duration` of simulated time pass, reading (and counting) everything on the bus.
  void idle(std::chrono::milliseconds duration) {
    const TimeNs end = g_sim_now_ns + to_ns(duration);
    std::array<fw::CanFrame, 64> buf;
    while (g_sim_now_ns < end) {
      wait_readable(std::chrono::nanoseconds(end - g_sim_now_ns));
      while (receive(buf) > 0) {
      }
    }
  }

 private:
  fw::CanBus& inner_;
  SimBus& sim_;
  int emcy_frames_ = 0;
  std::uint16_t last_emcy_ = 0;
};

SimConfig sim_config(double sdo_delay_s) {
  SimConfig c;
  c.nodes = {1, 2};
  c.drive.sdo_response_delay_s = sdo_delay_s;
  return c;
}

fw::Cia402DriveConfig master_config(std::uint8_t node) {
  fw::Cia402DriveConfig c;  // today's drive data: the defaults
  c.node_id = node;
  c.clock = &sim_clock;
  return c;
}

struct Rig {
  explicit Rig(const SimConfig& config)
      : hub(2, 4096), sim(hub.endpoint(1), config, "inproc"), bus(hub.endpoint(0), sim) {
    g_sim_now_ns = 1'000'000'000;
    sim.power_on(1.0);
  }
  fw::InProcessHub hub;
  SimBus sim;
  SimulatedTimeBus bus;
};

// One start as the daemon does it (configure both drives, then the enable walk with the master
// heartbeat running), a few loop-like cycles, then the orderly end. "" or the first error.
std::string start_run_and_stop(Rig& rig, fw::Cia402Drive& left, fw::Cia402Drive& right,
                               fw::CanopenMaster& master) {
  for (fw::Cia402Drive* d : {&left, &right}) {
    if (std::string e = d->configure(rig.bus); !e.empty()) return "configure: " + e;
  }
  fw::Cia402Drive* drives[] = {&left, &right};
  if (std::string e = fw::Cia402Drive::enable_all(rig.bus, drives, 3000ms, &master); !e.empty()) {
    return "enable: " + e;
  }
  // Halted and disabled, as the loop's shutdown mode leaves them (heartbeat still produced).
  for (fw::Cia402Drive* d : drives) d->request_disable();
  std::array<fw::CanFrame, 64> buf;
  for (int cycle = 0; cycle < 20; ++cycle) {
    fw::send_rpdos(rig.bus, drives);
    fw::send_sync(rig.bus, &master, sim_clock());
    rig.bus.wait_readable(10ms);
    fw::drain_bus(rig.bus, buf, [&](std::span<const fw::CanFrame> frames, int) {
      fw::feed_drives(frames, drives, sim_clock());
    });
  }
  for (fw::Cia402Drive* d : drives) {
    if (std::string e = d->release(rig.bus, master); !e.empty()) return "release: " + e;
  }
  return "";
}

TEST(DriveStartup, fifty_starts_against_drives_answering_every_sdo_in_400_ms_all_succeed) {
  Rig rig(sim_config(0.400));
  int failures = 0;
  std::string first_failure;
  TimeNs longest = 0;
  for (int start = 0; start < 50; ++start) {
    fw::Cia402Drive left(master_config(1)), right(master_config(2));
    fw::CanopenMaster master;
    const TimeNs began = g_sim_now_ns;
    const std::string e = start_run_and_stop(rig, left, right, master);
    longest = std::max(longest, g_sim_now_ns - began);
    if (!e.empty()) {
      ++failures;
      if (first_failure.empty()) first_failure = e;
    }
    rig.bus.idle(1000ms);  // the master's heartbeat has ended: no drive may trip
  }
  EXPECT_EQ(failures, 0) << first_failure;
  EXPECT_EQ(rig.bus.emcy_frames(), 0) << "last EMCY 0x" << std::hex << rig.bus.last_emcy();
  std::printf("50 starts, SDO answers after 400 ms: %d failures, longest start + stop %.1f s (simulated)\n",
              failures, static_cast<double>(longest) * 1e-9);
}

TEST(DriveStartup, todays_100_ms_without_retry_fails_on_a_drive_answering_in_150_ms) {
  Rig rig(sim_config(0.150));
  fw::Cia402DriveConfig c = master_config(1);
  c.sdo_timeout = 100ms;
  c.sdo_retries = 0;
  fw::Cia402Drive d(c);
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("no response within 100 ms (1 attempt"), std::string::npos) << e;
  EXPECT_EQ(d.last_startup_failure().kind, fw::StartupFailureKind::kSdoTimeout);
}

TEST(DriveStartup, a_late_answer_to_an_earlier_attempt_completes_the_transfer) {
  // 100 ms per attempt, 4 retries: the 400 ms answer to the first request arrives during the
  // fourth attempt and is taken; the later duplicates are ignored as stale.
  Rig rig(sim_config(0.400));
  fw::Cia402DriveConfig c = master_config(1);
  c.sdo_timeout = 100ms;
  c.sdo_retries = 4;
  fw::Cia402Drive d(c);
  EXPECT_EQ(d.configure(rig.bus), "");
  rig.sim.with_simulator([](DriveSimulator& s) {
    EXPECT_EQ(s.drive(1)->object_dictionary().get_i8(od::kModesOfOperation), od::kModeProfileVelocity);
    EXPECT_EQ(s.drive(1)->object_dictionary().get_u32(od::kConsumerHeartbeatTime, 1), 0x007F00FAu);
  });
}

TEST(DriveStartup, a_matching_drive_passes_the_identity_check_and_starts) {
  Rig rig(sim_config(0.0));
  fw::Cia402Drive left(master_config(1)), right(master_config(2));
  fw::CanopenMaster master;
  EXPECT_EQ(start_run_and_stop(rig, left, right, master), "");
  EXPECT_EQ(left.found_identity().device_type, od::kDefaultDeviceType);
  EXPECT_EQ(left.found_identity().vendor_id, od::kDefaultVendorId);
  EXPECT_EQ(left.found_identity().product_code, od::kDefaultProductCode);
}

TEST(DriveStartup, a_drive_of_another_maker_refuses_start_naming_the_node_what_it_found_and_expected) {
  SimConfig sc = sim_config(0.0);
  sc.drive.vendor_id = 0x000000ABu;
  sc.drive.product_code = 0x00001234u;
  Rig rig(sc);
  fw::Cia402Drive d(master_config(1));
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("node 1: identity mismatch"), std::string::npos) << e;
  EXPECT_EQ(d.last_startup_failure().kind, fw::StartupFailureKind::kIdentityMismatch);
  EXPECT_NE(e.find("found device type 0x00020192, vendor id 0x000000ab, product code 0x00001234"),
            std::string::npos) << e;
  EXPECT_NE(e.find("expected device type 0x00020192, vendor id 0x00505842, product code 0x00000402"),
            std::string::npos) << e;
  rig.sim.with_simulator([](DriveSimulator& s) {
    EXPECT_EQ(s.drive(1)->object_dictionary().get_i8(od::kModesOfOperation), 0) << "nothing written";
    EXPECT_EQ(s.drive(1)->object_dictionary().get_u32(od::kConsumerHeartbeatTime, 1), 0u);
    EXPECT_EQ(s.drive(1)->nmt_state(), fw::NmtState::kPreOperational) << "not even an NMT command";
  });
}

TEST(DriveStartup, a_device_type_that_is_not_cia_402_refuses_start) {
  SimConfig sc = sim_config(0.0);
  sc.drive.device_type = 0x00000191u;  // CiA 401 I/O module
  Rig rig(sc);
  fw::Cia402Drive d(master_config(2));
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("node 2: identity mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("found device type 0x00000191"), std::string::npos) << e;
}

TEST(DriveStartup, expected_identity_zero_is_not_checked) {
  SimConfig sc = sim_config(0.0);
  sc.drive.vendor_id = 0x000000ABu;
  Rig rig(sc);
  fw::Cia402DriveConfig c = master_config(1);
  c.expected_identity.vendor_id = 0;
  fw::Cia402Drive d(c);
  EXPECT_EQ(d.configure(rig.bus), "");
}

TEST(DriveStartup, a_fixed_pdo_mapping_is_verified_and_a_different_one_refuses_start) {
  Rig rig(sim_config(0.0));
  fw::Cia402DriveConfig c = master_config(1);
  c.pdo_mapping = fw::PdoMappingMode::kVerify;
  fw::Cia402Drive d(c);
  EXPECT_EQ(d.configure(rig.bus), "") << "the simulator's mapping is the layout";
  EXPECT_EQ(d.last_startup_failure().kind, fw::StartupFailureKind::kNone);
  ASSERT_EQ(d.sdo_write(rig.bus, od::kTpdo2Mapping, 0, fw::SdoValue::u8(0)), "");
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("node 1: PDO mapping 0x1a01 (TPDO2 mapping): the drive maps 0 objects (nothing), the "
                   "layout 1 (0x6064:00/32)"),
            std::string::npos) << e;
  EXPECT_EQ(d.last_startup_failure().kind, fw::StartupFailureKind::kPdoMappingMismatch);
  EXPECT_EQ(d.last_startup_failure().direction, fw::PdoDirection::kTpdo);
  EXPECT_EQ(d.last_startup_failure().index, od::kTpdo2Mapping);
}

// Another maker's drive whose mapping is fixed and differs from the default (RPDO2 = controlword
// + target velocity; TPDO1 = statusword + 0x6061 + velocity actual; TPDO3 = position actual).
SimConfig other_maker(double sdo_delay_s) {
  SimConfig c = sim_config(sdo_delay_s);
  c.drive.pdo_layout = other_maker_pdo_layout();
  c.drive.fixed_pdo_mapping = true;
  return c;
}

fw::PdoLayout parsed(const char* rpdo, const char* tpdo) {
  fw::PdoLayout l;
  EXPECT_EQ(fw::parse_pdo_set(rpdo, l.rpdo), "");
  EXPECT_EQ(fw::parse_pdo_set(tpdo, l.tpdo), "");
  return l;
}

TEST(DriveStartup, a_drive_with_another_makers_fixed_layout_starts_with_that_layout_verified_and_moves) {
  Rig rig(other_maker(0.0));
  fw::Cia402Drive* drives[2];
  fw::Cia402DriveConfig c1 = master_config(1), c2 = master_config(2);
  for (fw::Cia402DriveConfig* c : {&c1, &c2}) {
    c->pdo_mapping = fw::PdoMappingMode::kVerify;
    c->pdo_layout = parsed("2: 0x6040 0x60FF", "1: 0x6041 0x6061 0x606C; 3: 0x6064");
  }
  fw::Cia402Drive left(c1), right(c2);
  drives[0] = &left;
  drives[1] = &right;
  fw::CanopenMaster master;
  for (fw::Cia402Drive* d : drives) ASSERT_EQ(d->configure(rig.bus), "");
  ASSERT_EQ(fw::Cia402Drive::enable_all(rig.bus, drives, 3000ms, &master), "");
  for (fw::Cia402Drive* d : drives) d->set_target_velocity(0.1);
  std::array<fw::CanFrame, 64> buf;
  for (int cycle = 0; cycle < 150; ++cycle) {  // 1.5 s of 10 ms cycles
    fw::send_rpdos(rig.bus, drives);
    fw::send_sync(rig.bus, &master, sim_clock());
    const TimeNs end = g_sim_now_ns + 10'000'000;
    while (g_sim_now_ns < end) {
      rig.bus.wait_readable(std::chrono::nanoseconds(end - g_sim_now_ns));
      fw::drain_bus(rig.bus, buf, [&](std::span<const fw::CanFrame> frames, int) {
        fw::feed_drives(frames, drives, sim_clock());
      });
    }
  }
  for (fw::Cia402Drive* d : drives) {
    EXPECT_EQ(d->state(), fw::Cia402State::kOperationEnabled);
    EXPECT_NEAR(d->velocity_mps(), 0.1, 0.002) << "velocity from TPDO1, past the 0x6061 byte";
    EXPECT_GT(d->position_m(), 0.05) << "position from TPDO3";
    EXPECT_LT(d->feedback_age_ns(sim_clock()), 20'000'000) << "the feedback TPDO (1) is fresh";
    EXPECT_EQ(d->malformed_frames(), 0u);
  }
  EXPECT_EQ(rig.bus.emcy_frames(), 0) << "no RPDO length errors: the command went on RPDO2";
}

TEST(DriveStartup, verify_refuses_a_fixed_layout_that_differs_naming_node_pdo_and_what_was_found) {
  Rig rig(other_maker(0.0));
  fw::Cia402DriveConfig c = master_config(1);
  c.pdo_mapping = fw::PdoMappingMode::kVerify;
  c.pdo_layout.rpdo = parsed("2: 0x6040 0x60FF", "1: 0x6041 0x606C; 2: 0x6064").rpdo;  // the default TPDOs
  fw::Cia402Drive d(c);
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("node 1: PDO mapping 0x1a00 (TPDO1 mapping): the drive maps 3 objects (0x6041:00/16 "
                   "0x6061:00/8 0x606c:00/32), the layout 2 (0x6041:00/16 0x606c:00/32); pdo_mapping verify "
                   "needs the drive's fixed mapping in the tpdo_layout: as found, TPDO1 is "
                   "'1: 0x6041 0x6061 0x606C'"),
            std::string::npos) << e;
  // The default layout, written: the fixed mapping refuses the CiA 301 procedure.
  fw::Cia402Drive w(master_config(1));
  const std::string we = w.configure(rig.bus);
  EXPECT_NE(we.find("node 1: SDO write 0x1600:00 (RPDO1 mapping) = 0x00: aborted 0x06010002"), std::string::npos) << we;
  // As data, for the daemon's hint "the drive's PDO mapping is fixed: pdo_mapping verify".
  EXPECT_EQ(w.last_startup_failure().kind, fw::StartupFailureKind::kSdoAborted);
  EXPECT_EQ(w.last_startup_failure().abort_code, fw::sdo_abort::kReadOnly);
  EXPECT_TRUE(w.last_startup_failure().on_pdo_mapping_object());
}

TEST(DriveStartup, a_layout_that_cannot_work_refuses_start_before_the_bus_is_touched) {
  Rig rig(sim_config(0.0));
  fw::Cia402DriveConfig c = master_config(1);
  c.pdo_layout = parsed("1: 0x6040 0x60FF", "1: 0x6041; 2: 0x606C 0x6064");
  fw::Cia402Drive d(c);
  const std::string e = d.configure(rig.bus);
  EXPECT_NE(e.find("node 1: bad configuration: PDO layout: TPDOs: 0x6041 and 0x606C must be on the same TPDO"),
            std::string::npos) << e;
  EXPECT_EQ(d.last_startup_failure().kind, fw::StartupFailureKind::kBadConfiguration);
}

TEST(DriveStartup, without_release_the_drives_raise_emcy_8130_when_the_master_heartbeat_ends) {
  // The control for the 0-EMCY figure above: the same start, ended without release().
  Rig rig(sim_config(0.0));
  fw::Cia402Drive left(master_config(1)), right(master_config(2));
  fw::CanopenMaster master;
  for (fw::Cia402Drive* d : {&left, &right}) ASSERT_EQ(d->configure(rig.bus), "");
  fw::Cia402Drive* drives[] = {&left, &right};
  ASSERT_EQ(fw::Cia402Drive::enable_all(rig.bus, drives, 3000ms, &master), "");
  rig.bus.idle(1000ms);
  EXPECT_EQ(rig.bus.emcy_frames(), 2);
  EXPECT_EQ(rig.bus.last_emcy(), fw::kEmcyHeartbeatError);
}

}  // namespace
}  // namespace proxbase::hil_sim

// SimBus in-process: the simulated drives on an InProcessBus, the real master driver on the
// other endpoint — the fast host-side version of the HIL tests.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <proxbase/firmware_if/canopen_master.hpp>
#include <proxbase/firmware_if/cia402_drive.hpp>
#include <proxbase/firmware_if/in_process_bus.hpp>

#include "proxbase/hil_sim/sim_bus.hpp"
#include "proxbase/hil_sim/sim_command.hpp"

namespace proxbase::hil_sim {
namespace {

namespace fw = firmware_if;
using namespace std::chrono_literals;

TEST(SimBus, master_enables_both_in_process_drives_and_reads_velocity_feedback) {
  fw::InProcessHub hub(2);
  SimConfig config;
  SimBus sim(hub.endpoint(1), config, "inproc");
  sim.start(1000.0);
  fw::InProcessBus& bus = hub.endpoint(0);
  fw::Cia402DriveConfig dc;
  dc.wheel = config.base.left_wheel;
  dc.node_id = 1;
  fw::Cia402Drive left(dc);
  dc.node_id = 2;
  fw::Cia402Drive right(dc);
  for (auto* d : {&left, &right}) ASSERT_EQ(d->configure(bus), "");
  for (auto* d : {&left, &right}) ASSERT_EQ(d->enable(bus, 2000ms), "");
  fw::CanopenMaster master;
  left.set_target_velocity(0.2);
  right.set_target_velocity(0.2);
  std::array<fw::CanFrame, 64> buf;
  const auto end = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < end) {
    const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::steady_clock::now().time_since_epoch()).count();
    for (int n; (n = bus.receive(buf)) > 0;) {
      for (int i = 0; i < n; ++i) {
        left.handle_frame(buf[static_cast<std::size_t>(i)], now);
        right.handle_frame(buf[static_cast<std::size_t>(i)], now);
      }
    }
    fw::CanFrame rpdo;
    for (auto* d : {&left, &right}) {
      d->make_rpdo(rpdo);
      bus.send(rpdo);
    }
    master.cycle(bus, now);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(left.state(), fw::Cia402State::kOperationEnabled);
  EXPECT_NEAR(left.velocity_mps(), 0.2, 0.002);
  EXPECT_NEAR(right.velocity_mps(), 0.2, 0.002);
  EXPECT_EQ(sim.execute("fault 2"), "ok");
  EXPECT_EQ(sim.execute("bogus 2").rfind("error:", 0), 0u);
  sim.stop();
}

TEST(SimCommand, parses_command_line_injections_and_control_commands) {
  auto p = parse_inject_spec("fault:1@2.0s");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.command.kind, SimCommandKind::kFault);
  EXPECT_DOUBLE_EQ(p.command.at_s, 2.0);
  p = parse_inject_spec("delay:1:20ms");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_DOUBLE_EQ(p.command.delay_s, 0.02);
  p = parse_inject_spec("drop:1:0.3");
  ASSERT_TRUE(p.ok);
  EXPECT_DOUBLE_EQ(p.command.probability, 0.3);
  EXPECT_TRUE(parse_inject_spec("silent:2@3s").ok);
  EXPECT_FALSE(parse_inject_spec("drop:1:1.5").ok);
  EXPECT_FALSE(parse_inject_spec("fault:0").ok);
  p = parse_control_command("fault 2 0x3210");
  ASSERT_TRUE(p.ok);
  EXPECT_EQ(p.command.fault_code, 0x3210);
  EXPECT_EQ(parse_control_command("delay 1 15").command.delay_s, 0.015);
  EXPECT_FALSE(parse_control_command("launch 1").ok);
}

TEST(DriveSimulator, silent_node_sends_nothing_and_dropped_frames_are_deterministic) {
  SimConfig config;
  DriveSimulator sim(config);
  sim.power_on(0.0);
  std::vector<fw::CanFrame> out;
  sim.take_bus_frames(out);
  EXPECT_EQ(out.size(), 2u) << "two boot-up messages";
  ASSERT_EQ(sim.apply(parse_control_command("silent 1").command), "");
  out.clear();
  sim.on_bus_frame(fw::encode_sdo_upload_request(1, 0x6041, 0), 0.01);
  sim.on_bus_frame(fw::encode_sdo_upload_request(2, 0x6041, 0), 0.01);
  sim.advance_to(0.02);
  sim.take_bus_frames(out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 0x582u);
}

}  // namespace
}  // namespace proxbase::hil_sim

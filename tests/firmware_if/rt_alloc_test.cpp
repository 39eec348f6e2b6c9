// The RT path of firmware_if makes no heap allocation and no minor page fault in steady state:
// InProcessBus send/receive, Cia402Drive handle_frame/make_rpdo, CanopenMaster::cycle, the codec
// and candump formatting, over thousands of cycles.
#include <gtest/gtest.h>

#include <array>

#include "limit_malloc.hpp"
#include "proxbase/firmware_if/can_log.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"

namespace proxbase::firmware_if {
namespace {

// One master cycle and one slave-side echo, as a loop would do it.
// With `layout`, the slave side packs its TPDOs and reads the command by that layout (the
// codec's layout-driven functions), and the drives are configured with it.
void run_cycles(InProcessHub& hub, Cia402Drive& left, Cia402Drive& right, CanopenMaster& master, int cycles,
                std::int64_t& now_ns, std::int64_t& checksum, const PdoLayout* layout = nullptr) {
  std::array<CanFrame, 32> buf;
  char line[kCandumpLineMax];
  for (int i = 0; i < cycles; ++i) {
    now_ns += 5'000'000;
    // Slave side: answer the previous SYNC with TPDOs + heartbeats (codec both directions).
    const int ns = hub.endpoint(1).receive(buf);
    for (int k = 0; k < ns; ++k) {
      const auto r = layout != nullptr ? decode_command_rpdo(left.pdo_plan(), buf[static_cast<std::size_t>(k)])
                                       : decode_rpdo1(buf[static_cast<std::size_t>(k)]);
      if (r) checksum += r->target_velocity + r->controlword;
    }
    for (std::uint8_t node : {std::uint8_t{1}, std::uint8_t{2}}) {
      if (layout != nullptr) {
        for (int pdo = 1; pdo <= kMaxPdos; ++pdo) {
          if (layout->tpdo.pdo[static_cast<std::size_t>(pdo - 1)].count == 0) continue;
          hub.endpoint(1).send(encode_feedback_tpdo(*layout, pdo, node, 0x0637, i, i * 10));
        }
      } else {
        hub.endpoint(1).send(encode_tpdo1({node, 0x0637, i}));
        hub.endpoint(1).send(encode_tpdo2({node, i * 10}));
      }
      hub.endpoint(1).send(encode_heartbeat({node, NmtState::kOperational}));
    }
    // Master side.
    const int n = hub.endpoint(0).receive(buf);
    for (int k = 0; k < n; ++k) {
      left.handle_frame(buf[static_cast<std::size_t>(k)], now_ns);
      right.handle_frame(buf[static_cast<std::size_t>(k)], now_ns);
      checksum += format_candump_line(buf[static_cast<std::size_t>(k)], "vcan0", line);
    }
    left.set_target_velocity(0.1 + 1e-5 * i);
    right.set_target_velocity(-0.1);
    left.request_halt((i % 100) == 0);
    CanFrame f;
    left.make_rpdo(f);
    hub.endpoint(0).send(f);
    right.make_rpdo(f);
    hub.endpoint(0).send(f);
    master.cycle(hub.endpoint(0), now_ns);
    checksum += static_cast<std::int64_t>(left.position_m() * 1000) + left.heartbeat_lost(now_ns);
  }
}

TEST(FirmwareIfRt, steady_state_cycles_make_no_allocation_and_no_page_fault) {
  InProcessHub hub(2, 256);
  Cia402DriveConfig lc;
  lc.node_id = 1;
  Cia402DriveConfig rc;
  rc.node_id = 2;
  rc.wheel.inverted = true;
  Cia402Drive left(lc), right(rc);
  CanopenMaster master;
  left.request_enable();
  right.request_enable();
  std::int64_t now = 1'000'000'000, checksum = 0;
  run_cycles(hub, left, right, master, 2000, now, checksum);  // warm up: touch every ring slot
  ASSERT_EQ(left.state(), Cia402State::kOperationEnabled);
  testing::AllocationGuard guard;
  run_cycles(hub, left, right, master, 20000, now, checksum);
  const testing::AllocationCounts c = guard.counts();
  EXPECT_EQ(c.allocations, 0);
  EXPECT_EQ(c.minor_page_faults, 0);
  EXPECT_NE(checksum, 0);
  EXPECT_EQ(left.state(), Cia402State::kOperationEnabled);
  EXPECT_GT(master.sync_count(), 20000u);
}

TEST(FirmwareIfRt, another_makers_pdo_layout_makes_no_allocation_and_no_page_fault_either) {
  PdoLayout layout;
  ASSERT_EQ(parse_pdo_set("2: 0x60FF 0x6040", layout.rpdo), "");
  ASSERT_EQ(parse_pdo_set("1: 0x6041 0x6061 0x606C; 3: 0x2010/16 0x6064", layout.tpdo), "");
  InProcessHub hub(2, 256);
  Cia402DriveConfig lc;
  lc.node_id = 1;
  lc.pdo_layout = layout;
  Cia402DriveConfig rc = lc;
  rc.node_id = 2;
  Cia402Drive left(lc), right(rc);
  ASSERT_EQ(left.validate_config(), "");
  CanopenMaster master;
  left.request_enable();
  right.request_enable();
  std::int64_t now = 1'000'000'000, checksum = 0;
  run_cycles(hub, left, right, master, 2000, now, checksum, &layout);
  ASSERT_EQ(left.state(), Cia402State::kOperationEnabled);
  testing::AllocationGuard guard;
  run_cycles(hub, left, right, master, 20000, now, checksum, &layout);
  const testing::AllocationCounts c = guard.counts();
  EXPECT_EQ(c.allocations, 0);
  EXPECT_EQ(c.minor_page_faults, 0);
  EXPECT_EQ(left.malformed_frames(), 0u);
  EXPECT_EQ(left.position_counts(), 19999 * 10) << "position read from TPDO3, past the skipped object";
  EXPECT_EQ(left.velocity_counts_per_s(), 19999);
}

TEST(FirmwareIfRt, spsc_ring_keeps_order_and_reports_full) {
  SpscFrameRing ring(4);
  for (std::uint8_t i = 0; i < 4; ++i) ASSERT_TRUE(ring.push(make_frame(0x100 + i, {i})));
  EXPECT_FALSE(ring.push(make_frame(0x200, {})));
  CanFrame f;
  for (std::uint8_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.pop(f));
    EXPECT_EQ(f.id, 0x100u + i);
  }
  EXPECT_FALSE(ring.pop(f));
}

TEST(FirmwareIfRt, hub_delivers_to_every_other_endpoint_and_counts_drops) {
  InProcessHub hub(3, 2);
  ASSERT_TRUE(hub.endpoint(0).send(make_frame(0x123, {1})));
  std::array<CanFrame, 4> buf;
  EXPECT_EQ(hub.endpoint(0).receive(buf), 0) << "no echo to the sender";
  ASSERT_EQ(hub.endpoint(1).receive(buf), 1);
  EXPECT_EQ(buf[0].id, 0x123u);
  EXPECT_GT(buf[0].timestamp_ns, 0);
  ASSERT_EQ(hub.endpoint(2).receive(buf), 1);
  hub.endpoint(0).send(make_frame(1, {}));
  hub.endpoint(0).send(make_frame(2, {}));
  EXPECT_FALSE(hub.endpoint(0).send(make_frame(3, {})));  // rings of 2 are full
  EXPECT_EQ(hub.endpoint(1).status().rx_dropped, 1u);
  hub.endpoint(2).set_down(true);
  EXPECT_FALSE(hub.endpoint(2).send(make_frame(4, {})));
  EXPECT_EQ(hub.endpoint(2).status().state, BusState::kDown);
}

}  // namespace
}  // namespace proxbase::firmware_if

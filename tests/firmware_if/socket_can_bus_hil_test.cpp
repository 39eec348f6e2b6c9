// SocketCanBus on a real SocketCAN vcan bus (run through scripts/with_vcan.sh): frames both ways
// between two sockets, kernel timestamps, receive filters, interface-down errors, and can-utils'
// cansend / candump / canplayer as an independent peer (and as the reader of our bus log).
#include <gtest/gtest.h>
#include <time.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/firmware_if/can_log.hpp"
#include "proxbase/firmware_if/canopen_codec.hpp"
#include "proxbase/firmware_if/socket_can_bus.hpp"

namespace proxbase::firmware_if {
namespace {

using namespace std::chrono_literals;

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

SocketCanOptions on(const char* iface, std::vector<CanIdFilter> filters = {}) {
  SocketCanOptions o;
  o.interface = iface;
  o.filters = std::move(filters);
  return o;
}

// Receives until `count` frames arrived or `timeout` passed.
std::vector<CanFrame> receive_n(SocketCanBus& bus, std::size_t count, std::chrono::milliseconds timeout) {
  std::vector<CanFrame> got;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::array<CanFrame, 16> buf;
  while (got.size() < count && std::chrono::steady_clock::now() < deadline) {
    if (!bus.wait_readable(50ms)) continue;
    const int n = bus.receive(buf);
    for (int i = 0; i < n; ++i) got.push_back(buf[static_cast<std::size_t>(i)]);
  }
  return got;
}

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

class SocketCanHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::string e = a_.open(on("vcan0")); !e.empty()) GTEST_FAIL() << e;
    if (std::string e = b_.open(on("vcan0")); !e.empty()) GTEST_FAIL() << e;
  }
  SocketCanBus a_, b_;
};

TEST_F(SocketCanHil, frames_travel_between_two_sockets_with_kernel_timestamps) {
  const std::int64_t before = realtime_ns();
  std::vector<CanFrame> sent;
  for (std::uint8_t i = 0; i < 20; ++i) {
    sent.push_back(encode_tpdo1({1, 0x0637, i * 1000}));
    ASSERT_TRUE(a_.send(sent.back())) << "errno " << a_.status().last_errno;
  }
  CanFrame rtr = make_frame(0x701, {});
  rtr.is_rtr = true;
  ASSERT_TRUE(a_.send(rtr));
  const std::vector<CanFrame> got = receive_n(b_, 21, 5000ms);
  const std::int64_t after = realtime_ns();
  ASSERT_EQ(got.size(), 21u);
  std::int64_t last = 0;
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_TRUE(same_wire_content(got[i], sent[i])) << i;
    EXPECT_GE(got[i].timestamp_ns, before);  // the kernel's CLOCK_REALTIME receive time
    EXPECT_LE(got[i].timestamp_ns, after);
    EXPECT_GE(got[i].timestamp_ns, last);
    last = got[i].timestamp_ns;
  }
  EXPECT_TRUE(got[20].is_rtr);
  EXPECT_EQ(got[20].id, 0x701u);
  std::array<CanFrame, 4> buf;
  EXPECT_EQ(a_.receive(buf), 0) << "own frames are not looped back by default";
  EXPECT_EQ(b_.status().state, BusState::kOk);
}

TEST_F(SocketCanHil, receive_filters_pass_only_matching_ids) {
  SocketCanBus only_node1;
  ASSERT_EQ(only_node1.open(on("vcan0", {{0x001, 0x07F}})), "");  // any function code of node 1
  ASSERT_TRUE(a_.send(encode_tpdo1({2, 0x0237, 0})));
  ASSERT_TRUE(a_.send(encode_tpdo1({1, 0x0237, 0})));
  ASSERT_TRUE(a_.send(encode_heartbeat({2, NmtState::kOperational})));
  ASSERT_TRUE(a_.send(encode_heartbeat({1, NmtState::kOperational})));
  ASSERT_TRUE(a_.send(make_frame(0x7FF, {0xAA})));  // sentinel, not matched
  const std::vector<CanFrame> all = receive_n(b_, 5, 5000ms);
  ASSERT_EQ(all.size(), 5u);
  const std::vector<CanFrame> got = receive_n(only_node1, 3, 500ms);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, 0x181u);
  EXPECT_EQ(got[1].id, 0x701u);
}

TEST_F(SocketCanHil, cansend_is_received_as_a_typed_frame) {
  ASSERT_EQ(sh("cansend vcan0 581#4B41600037060000"), 0);
  const std::vector<CanFrame> got = receive_n(b_, 1, 5000ms);
  ASSERT_EQ(got.size(), 1u);
  const auto m = decode_sdo_response(got[0]);
  ASSERT_TRUE(m.ok()) << m.error().reason;
  EXPECT_EQ(m->index, 0x6041);
  EXPECT_EQ(m->value, SdoValue::u16(0x0637));
  EXPECT_GT(got[0].timestamp_ns, 0);
}

TEST_F(SocketCanHil, candump_reads_what_we_send_and_our_log_format_matches_it) {
  const std::string path = ::testing::TempDir() + "/fwif_candump.log";
  std::remove(path.c_str());
  // candump -L prints the log format on stdout; -n exits after that many frames.
  ASSERT_EQ(sh("(timeout 20 candump -L -n 3 vcan0 > " + path + " 2>&1 &)"), 0);
  std::this_thread::sleep_for(1500ms);  // let candump bind before we send (UML is slow)
  const CanFrame frames[] = {encode_nmt({NmtCommand::kStart, 0}), encode_sync(),
                             encode_sdo_download_request(2, 0x6083, 0, SdoValue::u32(0xDEADBEEF))};
  for (const CanFrame& f : frames) ASSERT_TRUE(a_.send(f));
  std::vector<std::string> lines;
  for (int tries = 0; tries < 100 && lines.size() < 3; ++tries) {
    std::this_thread::sleep_for(100ms);
    lines.clear();
    std::ifstream in(path);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const CandumpParse p = parse_candump_line(lines[i]);
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.interface, "vcan0");
    EXPECT_TRUE(same_wire_content(p.frame, frames[i])) << lines[i];
    CanFrame f = frames[i];
    f.timestamp_ns = p.frame.timestamp_ns;
    // Our writer produces candump's own line for the same frame and time.
    EXPECT_EQ(to_candump_line(f, "vcan0"), lines[i]);
  }
}

TEST_F(SocketCanHil, our_bus_log_replays_with_canplayer) {
  const std::string path = ::testing::TempDir() + "/fwif_replay.log";
  std::remove(path.c_str());
  const CanFrame frames[] = {encode_rpdo1({1, 0x000F, 1234}), encode_rpdo1({2, 0x010F, -1234}),
                             encode_heartbeat({0x7F, NmtState::kOperational})};
  {
    CandumpWriter w;
    ASSERT_EQ(w.open(path), "");
    std::int64_t t = realtime_ns();
    for (CanFrame f : frames) {
      f.timestamp_ns = t += 1'000'000;
      ASSERT_TRUE(w.write(f, "vcan0"));
    }
  }
  ASSERT_EQ(sh("canplayer -I " + path), 0);
  const std::vector<CanFrame> got = receive_n(b_, 3, 5000ms);
  ASSERT_EQ(got.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(same_wire_content(got[i], frames[i])) << i;
}

TEST(SocketCanHilErrors, missing_and_down_interfaces_are_reported_clearly) {
  SocketCanBus bus;
  std::string e = bus.open(on("vcan9"));
  EXPECT_NE(e.find("no such interface"), std::string::npos) << e;
  ASSERT_EQ(sh("ip link set down vcan1"), 0);
  e = bus.open(on("vcan1"));
  EXPECT_NE(e.find("interface is down"), std::string::npos) << e;
  EXPECT_NE(e.find("ip link set up vcan1"), std::string::npos) << e;
  ASSERT_EQ(sh("ip link set up vcan1"), 0);
  ASSERT_EQ(bus.open(on("vcan1")), "");
  // Going down while open: send fails and the status says so.
  ASSERT_EQ(sh("ip link set down vcan1"), 0);
  EXPECT_FALSE(bus.send(make_frame(0x123, {1})));
  EXPECT_EQ(bus.status().state, BusState::kDown);
  EXPECT_NE(bus.status().last_errno, 0);
  EXPECT_GE(bus.status().tx_dropped, 1u);
  ASSERT_EQ(sh("ip link set up vcan1"), 0);
}

}  // namespace
}  // namespace proxbase::firmware_if

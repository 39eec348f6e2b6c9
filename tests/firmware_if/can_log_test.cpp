// candump log format: golden lines and round trips.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "proxbase/firmware_if/can_log.hpp"

namespace proxbase::firmware_if {
namespace {

TEST(CanLog, data_frame_formats_like_candump_l) {
  CanFrame f = make_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF});
  f.timestamp_ns = 1'700'000'000'123'456'000;
  EXPECT_EQ(to_candump_line(f, "vcan0"), "(1700000000.123456) vcan0 123#DEADBEEF");
}

TEST(CanLog, rtr_extended_error_and_empty_frames) {
  CanFrame rtr = make_frame(0x123, {});
  rtr.is_rtr = true;
  EXPECT_EQ(to_candump_line(rtr, "vcan0"), "(0.000000) vcan0 123#R");
  CanFrame ext = make_frame(0, {0x01});
  ext.id = 0x12345678;
  ext.is_extended = true;
  EXPECT_EQ(to_candump_line(ext, "can1"), "(0.000000) can1 12345678#01");
  CanFrame err = make_frame(0, {0, 0x04, 0, 0, 0, 0, 0, 0});
  err.id = 0x004;  // CAN_ERR_CRTL
  err.is_error_frame = true;
  EXPECT_EQ(to_candump_line(err, "vcan0"), "(0.000000) vcan0 20000004#0004000000000000");
  EXPECT_EQ(to_candump_line(make_frame(0x080, {}), "vcan0"), "(0.000000) vcan0 080#");
}

TEST(CanLog, every_kind_round_trips_through_text) {
  CanFrame frames[5];
  frames[0] = make_frame(0x601, {0x23, 0x83, 0x60, 0x00, 0x78, 0x56, 0x34, 0x12});
  frames[1] = make_frame(0x080, {});
  frames[2] = make_frame(0x7FF, {0x7F});
  frames[2].is_rtr = false;
  frames[3] = make_frame(0x700, {});
  frames[3].is_rtr = true;
  frames[3].dlc = 1;
  frames[4] = make_frame(0, {0, 0, 0, 0, 0, 0, 0, 0});
  frames[4].id = 0x40;  // bus-off
  frames[4].is_error_frame = true;
  std::int64_t t = 1'700'000'000'000'001'000;
  for (CanFrame& f : frames) {
    f.timestamp_ns = t;
    t += 1'234'000;
    const std::string line = to_candump_line(f, "vcan0");
    const CandumpParse p = parse_candump_line(line + "\n");
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.interface, "vcan0");
    EXPECT_EQ(p.frame, f) << line;
  }
}

TEST(CanLog, parser_refuses_malformed_lines_with_a_reason) {
  for (const char* bad : {"(1.0) vcan0 123DEAD", "(1.0) vcan0 1234#00", "(1.0) vcan0 123#0",
                          "(1.0) vcan0 123#000102030405060708", "(1.0) vcan0 800#00", "(x) vcan0 123#00",
                          "(1.0) vcan0 123##100", "vcan0"}) {
    const CandumpParse p = parse_candump_line(bad);
    EXPECT_FALSE(p.ok) << bad;
    EXPECT_FALSE(p.error.empty());
  }
  const CandumpParse no_time = parse_candump_line("vcan0 123#11.22");
  ASSERT_TRUE(no_time.ok) << no_time.error;
  EXPECT_EQ(no_time.frame.dlc, 2);
}

TEST(CanLog, parser_refuses_a_timestamp_beyond_int64_nanoseconds_with_a_reason) {
  // A 20-digit timestamp overflowed the seconds accumulation (signed overflow, UBSan).
  for (const char* bad : {"(99999999999999999999.000000) vcan0 123#00",
                          "(10000000000.000000) vcan0 123#00",    // 11 digits
                          "(9223372036.000000) vcan0 123#00"}) {  // 1 s past kMaxCandumpSeconds
    const CandumpParse p = parse_candump_line(bad);
    EXPECT_FALSE(p.ok) << bad;
    EXPECT_NE(p.error.find("timestamp seconds out of range"), std::string::npos) << p.error;
  }
  const CandumpParse last = parse_candump_line("(9223372035.999999999) vcan0 123#00");
  ASSERT_TRUE(last.ok) << last.error;
  EXPECT_EQ(last.frame.timestamp_ns, kMaxCandumpSeconds * 1'000'000'000 + 999'999'999);
}

TEST(CanLog, parser_refuses_an_interface_name_with_control_characters) {
  // Found by fuzz/candump_fuzz: a NUL inside the name was accepted, and the formatter's %.*s
  // stopped at it, so the line did not read back as the same interface.
  using namespace std::string_literals;
  for (const std::string& bad :
       {"(1.0) vca\0n0 123#00"s, "(1.0) vcan\x01 123#00"s, "\x7f 123#00"s}) {
    const CandumpParse p = parse_candump_line(bad);
    EXPECT_FALSE(p.ok) << bad;
    EXPECT_NE(p.error.find("bad interface name"), std::string::npos) << p.error;
  }
}

TEST(CanLog, formatter_rounds_the_largest_timestamp_without_overflow) {
  CanFrame f = make_frame(0x123, {});
  f.timestamp_ns = std::numeric_limits<std::int64_t>::max();  // ...775807 ns: rounds up
  EXPECT_EQ(to_candump_line(f, "vcan0"), "(9223372036.854776) vcan0 123#");
}

TEST(CanLog, writer_appends_lines_the_parser_reads_back) {
  const std::string path = ::testing::TempDir() + "/fwif_can_log_test.log";
  std::remove(path.c_str());
  {
    CandumpWriter w;
    ASSERT_EQ(w.open(path), "");
    for (int i = 0; i < 3; ++i) {
      CanFrame f = make_frame(0x181, {static_cast<std::uint8_t>(i), 0x06, 0, 0, 0, 0});
      f.timestamp_ns = 1'000'000'000LL * (i + 1);
      ASSERT_TRUE(w.write(f, "vcan0"));
    }
    EXPECT_EQ(w.lines_written(), 3u);
  }
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const CandumpParse p = parse_candump_line(line);
    ASSERT_TRUE(p.ok) << p.error;
    EXPECT_EQ(p.frame.data[0], n);
    EXPECT_EQ(p.frame.timestamp_ns, 1'000'000'000LL * (n + 1));
    ++n;
  }
  EXPECT_EQ(n, 3);
  CandumpWriter bad;
  EXPECT_NE(bad.open("/nonexistent-dir/x.log").find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace proxbase::firmware_if

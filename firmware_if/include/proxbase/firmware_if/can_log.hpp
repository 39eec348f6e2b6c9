// Bus log in can-utils' candump log format (`candump -l`, read by `canplayer`, `log2asc`):
//   (1700000000.123456) vcan0 123#DEADBEEF      data frame, 11-bit id: 3 hex digits
//   (1700000000.123456) vcan0 12345678#00       29-bit id: 8 hex digits
//   (1700000000.123456) vcan0 123#R             remote frame (123#R4: with requested length)
//   (1700000000.123456) vcan0 20000004#0004000000000000   error frame: CAN_ERR_FLAG | class, 8 digits
// Timestamps are CanFrame::timestamp_ns (CLOCK_REALTIME) at microsecond resolution, as candump.
#pragma once

#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "proxbase/firmware_if/can_frame.hpp"

namespace proxbase::firmware_if {

inline constexpr std::uint32_t kCanErrFlag = 0x20000000u;  // linux/can.h CAN_ERR_FLAG
inline constexpr std::size_t kCandumpLineMax = 64 + 16;    // longest line + interface name
// The largest timestamp seconds parse_candump_line() accepts: seconds * 1e9 + 999999999 ns still
// fits CanFrame::timestamp_ns (int64).
inline constexpr std::int64_t kMaxCandumpSeconds =
    (std::numeric_limits<std::int64_t>::max() - 999'999'999) / 1'000'000'000;

// Formats one line (no newline) into out; returns its length, or -1 if out is too small. No
// allocation: usable from the RT thread into a pre-allocated buffer. // RT
int format_candump_line(const CanFrame& frame, std::string_view interface, std::span<char> out) noexcept;
std::string to_candump_line(const CanFrame& frame, std::string_view interface);

struct CandumpParse {
  bool ok = false;
  CanFrame frame;
  std::string interface;
  std::string error;  // why the line was refused (when !ok)
};
// Parses one line (trailing newline / whitespace allowed). Timestamps are optional in the
// input ("vcan0 123#00" parses with timestamp_ns 0); `123##0...` (CAN FD) and timestamps beyond
// kMaxCandumpSeconds are refused.
CandumpParse parse_candump_line(std::string_view line);

// Appends frames to a candump log file (not RT: buffered stdio).
class CandumpWriter {
 public:
  CandumpWriter() = default;
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;
  [[nodiscard]] std::string open(const std::string& path);  // "" or the error
  bool write(const CanFrame& frame, std::string_view interface);
  void flush();
  void close();
  std::size_t lines_written() const { return lines_; }

 private:
  std::FILE* file_ = nullptr;
  std::size_t lines_ = 0;
};

}  // namespace proxbase::firmware_if

// libFuzzer harness: parse_candump_line() (can_log.hpp) on arbitrary text, one line per input.
// Oracles: a refusal has a reason; an accepted frame is well formed (dlc <= 8, id within its
// width, timestamp >= 0) and survives format -> parse with the same wire content and interface
// (the timestamp to the microsecond candump keeps).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "proxbase/firmware_if/can_log.hpp"

namespace fw = proxbase::firmware_if;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  const fw::CandumpParse p = fw::parse_candump_line(line);
  if (!p.ok) {
    FUZZ_CHECK(!p.error.empty(), "refused without a reason");
    return 0;
  }
  const fw::CanFrame& f = p.frame;
  FUZZ_CHECK(f.dlc <= fw::kCanMaxDlc, "dlc above 8");
  FUZZ_CHECK(f.timestamp_ns >= 0, "negative timestamp");
  FUZZ_CHECK(
      f.id <= (f.is_extended || f.is_error_frame ? fw::kCanExtendedIdMask : fw::kCanStandardIdMask),
      "identifier wider than its format");
  const std::string text = fw::to_candump_line(f, p.interface);
  if (text.empty()) return 0;  // interface name too long for the fixed buffer: refused, fine
  const fw::CandumpParse again = fw::parse_candump_line(text);
  // The formatter rounds to the microsecond, so the last representable second can round up past
  // kMaxCandumpSeconds (then the parser refuses it, correctly).
  if (!again.ok && f.timestamp_ns / 1'000'000'000 == fw::kMaxCandumpSeconds) return 0;
  FUZZ_CHECK(again.ok, again.error.c_str());
  FUZZ_CHECK(fw::same_wire_content(again.frame, f), text.c_str());
  FUZZ_CHECK(again.interface == p.interface, text.c_str());
  const std::int64_t dt = again.frame.timestamp_ns - f.timestamp_ns;
  FUZZ_CHECK(dt >= -500 && dt <= 500, text.c_str());
  return 0;
}

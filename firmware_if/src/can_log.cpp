#include "proxbase/firmware_if/can_log.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstring>

namespace proxbase::firmware_if {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse_hex_u32(std::string_view s, std::uint32_t& v) noexcept {
  if (s.empty() || s.size() > 8) return false;
  v = 0;
  for (char c : s) {
    const int d = hex_digit(c);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  return true;
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\n' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

}  // namespace

int format_candump_line(const CanFrame& f, std::string_view interface, std::span<char> out) noexcept {
  char buf[kCandumpLineMax + 64];
  std::int64_t ts = f.timestamp_ns < 0 ? 0 : f.timestamp_ns;
  // Rounded to the microsecond without ts + 500, which overflows for timestamps near INT64_MAX.
  const std::int64_t usec_total = ts / 1000 + (ts % 1000 >= 500 ? 1 : 0);
  int n = std::snprintf(buf, sizeof buf, "(%" PRId64 ".%06" PRId64 ") %.*s ", usec_total / 1'000'000,
                        usec_total % 1'000'000, static_cast<int>(interface.size()), interface.data());
  if (n < 0 || static_cast<std::size_t>(n) >= sizeof buf - 32) return -1;
  auto put = [&](char c) { buf[n++] = c; };
  if (f.is_error_frame || f.is_extended) {
    const std::uint32_t id = f.is_error_frame ? (kCanErrFlag | (f.id & 0x1FFFFFFFu)) : (f.id & kCanExtendedIdMask);
    for (int s = 28; s >= 0; s -= 4) put(kHex[(id >> s) & 0xF]);
  } else {
    const std::uint32_t id = f.id & kCanStandardIdMask;
    for (int s = 8; s >= 0; s -= 4) put(kHex[(id >> s) & 0xF]);
  }
  put('#');
  const std::uint8_t dlc = f.dlc > 8 ? 8 : f.dlc;
  if (f.is_rtr) {
    put('R');
    if (dlc > 0) put(static_cast<char>('0' + dlc));
  } else {
    for (std::uint8_t i = 0; i < dlc; ++i) {
      put(kHex[f.data[i] >> 4]);
      put(kHex[f.data[i] & 0xF]);
    }
  }
  if (static_cast<std::size_t>(n) > out.size()) return -1;
  std::memcpy(out.data(), buf, static_cast<std::size_t>(n));
  return n;
}

std::string to_candump_line(const CanFrame& frame, std::string_view interface) {
  char buf[kCandumpLineMax + 64];
  const int n = format_candump_line(frame, interface, buf);
  return n < 0 ? std::string() : std::string(buf, static_cast<std::size_t>(n));
}

CandumpParse parse_candump_line(std::string_view line) {
  CandumpParse r;
  auto fail = [&](const char* why) {
    r.ok = false;
    r.error = std::string(why) + ": '" + std::string(line) + "'";
    return r;
  };
  std::string_view s = trim(line);
  if (!s.empty() && s.front() == '(') {
    const std::size_t close = s.find(')');
    if (close == std::string_view::npos) return fail("unterminated timestamp");
    const std::string_view t = s.substr(1, close - 1);
    const std::size_t dot = t.find('.');
    std::int64_t sec = 0, frac_ns = 0;
    const std::string_view sec_s = t.substr(0, dot);
    if (sec_s.empty()) return fail("empty timestamp");
    // timestamp_ns is int64 ns: at most kMaxCandumpSeconds (year 2262), so at most 10 digits;
    // bounding the digit count first keeps the accumulation below from overflowing.
    if (sec_s.size() > 10) return fail("timestamp seconds out of range (more than 10 digits)");
    for (char c : sec_s) {
      if (c < '0' || c > '9') return fail("bad timestamp seconds");
      sec = sec * 10 + (c - '0');
    }
    if (sec > kMaxCandumpSeconds) return fail("timestamp seconds out of range (after year 2262)");
    if (dot != std::string_view::npos) {
      std::string_view fr = t.substr(dot + 1);
      if (fr.empty() || fr.size() > 9) return fail("bad timestamp fraction");
      std::int64_t scale = 100'000'000;
      for (char c : fr) {
        if (c < '0' || c > '9') return fail("bad timestamp fraction");
        frac_ns += (c - '0') * scale;
        scale /= 10;
      }
    }
    r.frame.timestamp_ns = sec * 1'000'000'000 + frac_ns;
    s = trim(s.substr(close + 1));
  }
  const std::size_t space = s.find_first_of(" \t");
  if (space == std::string_view::npos) return fail("missing interface or frame");
  const std::string_view interface = s.substr(0, space);
  // Kernel interface names are printable; a NUL or control byte would also be cut or mangled by
  // format_candump_line(), so the frame would not read back as it was read (found by fuzzing).
  for (const char c : interface) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) {
      return fail("bad interface name (control character)");
    }
  }
  r.interface = std::string(interface);
  s = trim(s.substr(space + 1));
  const std::size_t space2 = s.find_first_of(" \t");  // candump may append a direction flag (R/T)
  if (space2 != std::string_view::npos) s = s.substr(0, space2);
  const std::size_t hash = s.find('#');
  if (hash == std::string_view::npos) return fail("missing '#'");
  const std::string_view id_s = s.substr(0, hash);
  std::string_view payload = s.substr(hash + 1);
  if (!payload.empty() && payload.front() == '#') return fail("CAN FD frames are not supported");
  std::uint32_t id = 0;
  if (!parse_hex_u32(id_s, id)) return fail("bad identifier");
  if (id_s.size() == 3) {
    if (id > kCanStandardIdMask) return fail("11-bit identifier above 0x7FF");
    r.frame.id = id;
  } else if (id_s.size() == 8) {
    if ((id & kCanErrFlag) != 0) {
      r.frame.is_error_frame = true;
      r.frame.id = id & ~kCanErrFlag & 0x1FFFFFFFu;
    } else {
      r.frame.is_extended = true;
      r.frame.id = id & kCanExtendedIdMask;
    }
  } else {
    return fail("identifier must have 3 (standard) or 8 (extended/error) hex digits");
  }
  if (!payload.empty() && (payload.front() == 'R' || payload.front() == 'r')) {
    r.frame.is_rtr = true;
    if (payload.size() == 2 && payload[1] >= '0' && payload[1] <= '8') {
      r.frame.dlc = static_cast<std::uint8_t>(payload[1] - '0');
    } else if (payload.size() != 1) {
      return fail("bad remote frame length");
    }
    r.ok = true;
    return r;
  }
  std::uint8_t n = 0;
  while (!payload.empty()) {
    if (payload.front() == '.') {  // candump allows '.' separators
      payload.remove_prefix(1);
      continue;
    }
    if (payload.size() < 2) return fail("odd number of payload hex digits");
    const int hi = hex_digit(payload[0]);
    const int lo = hex_digit(payload[1]);
    if (hi < 0 || lo < 0) return fail("bad payload hex digit");
    if (n >= 8) return fail("more than 8 payload bytes");
    r.frame.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    payload.remove_prefix(2);
  }
  r.frame.dlc = n;
  r.ok = true;
  return r;
}

CandumpWriter::~CandumpWriter() { close(); }

std::string CandumpWriter::open(const std::string& path) {
  close();
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) return "cannot open CAN log '" + path + "': " + std::strerror(errno);
  return {};
}

bool CandumpWriter::write(const CanFrame& frame, std::string_view interface) {
  if (file_ == nullptr) return false;
  char buf[kCandumpLineMax + 64];
  const int n = format_candump_line(frame, interface, buf);
  if (n < 0) return false;
  buf[n] = '\n';
  const bool ok = std::fwrite(buf, 1, static_cast<std::size_t>(n) + 1, file_) == static_cast<std::size_t>(n) + 1;
  if (ok) ++lines_;
  return ok;
}

void CandumpWriter::flush() {
  if (file_ != nullptr) std::fflush(file_);
}

void CandumpWriter::close() {
  if (file_ != nullptr) std::fclose(file_);
  file_ = nullptr;
}

}  // namespace proxbase::firmware_if

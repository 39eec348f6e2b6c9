// CanFrame: one classic CAN 2.0 frame as the rest of proxbase sees it, independent of SocketCAN.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>

namespace proxbase::firmware_if {

inline constexpr std::uint32_t kCanStandardIdMask = 0x7FFu;       // 11-bit identifier
inline constexpr std::uint32_t kCanExtendedIdMask = 0x1FFFFFFFu;  // 29-bit identifier
inline constexpr std::uint8_t kCanMaxDlc = 8;

struct CanFrame {
  // Identifier without SocketCAN flag bits. For an error frame (is_error_frame) it holds the
  // error class bits of <linux/can/error.h> (CAN_ERR_BUSOFF, CAN_ERR_CRTL, ...).
  std::uint32_t id = 0;
  std::uint8_t dlc = 0;                   // payload length, bytes, 0..8
  std::array<std::uint8_t, 8> data{};     // payload; bytes at and beyond dlc are zero
  bool is_error_frame = false;
  bool is_rtr = false;                    // remote transmission request (no payload sent)
  std::int64_t timestamp_ns = 0;          // kernel receive time, CLOCK_REALTIME ns; 0 if none
  bool is_extended = false;               // 29-bit identifier (CANopen uses 11-bit only)

  // RT
  std::span<const std::uint8_t> payload() const noexcept {
    return {data.data(), std::min<std::size_t>(dlc, kCanMaxDlc)};
  }
};

// Frames compare by what travels on the wire; the receive timestamp is not part of it. // RT
inline bool same_wire_content(const CanFrame& a, const CanFrame& b) noexcept {
  if (a.id != b.id || a.dlc != b.dlc || a.is_error_frame != b.is_error_frame ||
      a.is_rtr != b.is_rtr || a.is_extended != b.is_extended) {
    return false;
  }
  if (a.is_rtr) return true;  // an RTR's DLC is requested length only
  const std::size_t n = std::min<std::size_t>(a.dlc, kCanMaxDlc);
  return std::equal(a.data.begin(), a.data.begin() + static_cast<std::ptrdiff_t>(n),
                    b.data.begin());
}

inline bool operator==(const CanFrame& a, const CanFrame& b) noexcept {
  return same_wire_content(a, b) && a.timestamp_ns == b.timestamp_ns;
}

// A data frame with an 11-bit id; bytes beyond 8 are dropped (dlc clamps to 8). // RT
inline CanFrame make_frame(std::uint32_t id, std::span<const std::uint8_t> bytes) noexcept {
  CanFrame f;
  f.id = id & kCanStandardIdMask;
  f.dlc = static_cast<std::uint8_t>(std::min<std::size_t>(bytes.size(), kCanMaxDlc));
  std::copy_n(bytes.begin(), f.dlc, f.data.begin());
  return f;
}

inline CanFrame make_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) noexcept {
  return make_frame(id, std::span<const std::uint8_t>(bytes.begin(), bytes.size()));
}

// Little-endian field access (CANopen is little-endian on the wire). // RT
inline void put_u16_le(std::span<std::uint8_t> out, std::uint16_t v) noexcept {
  out[0] = static_cast<std::uint8_t>(v & 0xFFu);
  out[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32_le(std::span<std::uint8_t> out, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t get_u16_le(std::span<const std::uint8_t> in) noexcept {
  return static_cast<std::uint16_t>(in[0] | (in[1] << 8));
}
inline std::uint32_t get_u32_le(std::span<const std::uint8_t> in) noexcept {
  return static_cast<std::uint32_t>(in[0]) | (static_cast<std::uint32_t>(in[1]) << 8) |
         (static_cast<std::uint32_t>(in[2]) << 16) | (static_cast<std::uint32_t>(in[3]) << 24);
}

}  // namespace proxbase::firmware_if

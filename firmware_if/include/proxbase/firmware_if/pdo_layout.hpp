// PdoLayout: which PDO (1..4) of a drive carries which object, as data (per drive, from
// robot.yaml's drives.<side>.rpdo_layout / tpdo_layout). Fixed capacity, no heap: up to 4 RPDOs
// and 4 TPDOs of up to 8 entries {index, sub, bits} each (CiA 301). The default is today's
// layout (canopen_codec.hpp, "Wire messages"): RPDO1 = 0x6040 + 0x60FF, TPDO1 = 0x6041 + 0x606C,
// TPDO2 = 0x6064.
//
// A valid layout (validate_pdo_layout / resolve_pdo_plan):
//  - RPDOs: 0x6040 controlword and 0x60FF target velocity, each mapped exactly once, on the SAME
//    RPDO (one frame per cycle carries the whole command, applied at one SYNC), and nothing
//    else on any RPDO (the master would not know what to send);
//  - TPDOs: 0x6041 statusword, 0x606C velocity actual and 0x6064 position actual, each exactly
//    once; statusword and velocity on the SAME TPDO: its age is the feedback age the daemon
//    supervises (watchdog.feedback_max_age_periods), so one age covers both. Position may share
//    it or sit on another TPDO. Other objects on a TPDO (e.g. 0x6061 modes of operation display,
//    or a maker's own 0x2xxx object) are allowed: the master skips them by their bit length;
//  - every entry a whole number of bytes (bits 8, 16, 24 or 32), the size of a known object
//    equal to the object dictionary's (od::kObjects), at most 64 bits per PDO, sub-index of a
//    known simple object 0.
// Text form (the config keys, `proxbase drives import`): "1: 0x6041 0x606C; 2: 0x6064" -
// "PDO number: entries" separated by ';', an entry "0xIIII[:SUB][/BITS]" (sub default 0, bits
// default the object's size; an object proxbase does not know needs /BITS).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::firmware_if {

inline constexpr int kMaxPdos = 4;
inline constexpr int kMaxPdoEntries = 8;

struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
  // The CiA 301 mapping-object value (index << 16) | (sub << 8) | bits.
  constexpr std::uint32_t mapping_value() const noexcept { return od::pdo_mapping_entry(index, sub, bits); }
  static constexpr PdoEntry from_mapping_value(std::uint32_t v) noexcept {
    return {static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>((v >> 8) & 0xFFu),
            static_cast<std::uint8_t>(v & 0xFFu)};
  }
  friend constexpr bool operator==(const PdoEntry&, const PdoEntry&) noexcept = default;
};

// One PDO's mapping: entries[0..count).
struct PdoMap {
  std::uint8_t count = 0;  // 0 = this PDO is not used
  std::array<PdoEntry, kMaxPdoEntries> entries{};
  constexpr std::span<const PdoEntry> used() const noexcept { return {entries.data(), count}; }
  constexpr unsigned bits() const noexcept {
    unsigned b = 0;
    for (std::uint8_t i = 0; i < count && i < kMaxPdoEntries; ++i) b += entries[i].bits;
    return b;
  }
  constexpr std::uint8_t bytes() const noexcept { return static_cast<std::uint8_t>((bits() + 7) / 8); }
  friend constexpr bool operator==(const PdoMap& a, const PdoMap& b) noexcept {
    if (a.count != b.count) return false;
    for (std::uint8_t i = 0; i < a.count && i < kMaxPdoEntries; ++i) {
      if (!(a.entries[i] == b.entries[i])) return false;
    }
    return true;
  }
};

enum class PdoDirection : std::uint8_t { kRpdo, kTpdo };
const char* to_string(PdoDirection d) noexcept;  // "RPDO" / "TPDO"

// pdo[k] is PDO k + 1.
struct PdoSet {
  std::array<PdoMap, kMaxPdos> pdo{};
  friend constexpr bool operator==(const PdoSet&, const PdoSet&) noexcept = default;
};

struct PdoLayout {
  PdoSet rpdo;
  PdoSet tpdo;
  friend constexpr bool operator==(const PdoLayout&, const PdoLayout&) noexcept = default;
  // Today's layout (the default of every drive).
  static constexpr PdoLayout defaults() noexcept {
    PdoLayout l;
    l.rpdo.pdo[0].count = 2;
    l.rpdo.pdo[0].entries[0] = {od::kControlword, 0, 16};
    l.rpdo.pdo[0].entries[1] = {od::kTargetVelocity, 0, 32};
    l.tpdo.pdo[0].count = 2;
    l.tpdo.pdo[0].entries[0] = {od::kStatusword, 0, 16};
    l.tpdo.pdo[0].entries[1] = {od::kVelocityActualValue, 0, 32};
    l.tpdo.pdo[1].count = 1;
    l.tpdo.pdo[1].entries[0] = {od::kPositionActualValue, 0, 32};
    return l;
  }
};

// Where one object sits in a resolved layout.
struct PdoField {
  std::uint8_t pdo = 0;     // 1..4 (0: not mapped)
  std::uint8_t offset = 0;  // byte offset in the PDO's data
  std::uint8_t bytes = 0;
};

// A valid layout resolved for the RT path (the codec's encode/decode take it).
struct PdoPlan {
  PdoField controlword, target_velocity;                     // on RPDO command_rpdo
  PdoField statusword, velocity_actual, position_actual;     // statusword + velocity on feedback_tpdo
  std::uint8_t command_rpdo = 0;                             // 1..4
  std::uint8_t feedback_tpdo = 0;                            // 1..4: its age is the feedback age
  std::uint8_t position_tpdo = 0;                            // 1..4
  std::array<std::uint8_t, kMaxPdos> rpdo_dlc{};             // 0 = PDO not in the layout
  std::array<std::uint8_t, kMaxPdos> tpdo_dlc{};
};

// The CiA 301 pre-defined COB-ID of PDO `number` (1..4) of `node`: RPDOn 0x200 + 0x100 (n-1) +
// node, TPDOn 0x180 + 0x100 (n-1) + node.
constexpr std::uint32_t pdo_cob_id(PdoDirection d, int number, std::uint8_t node) noexcept {
  const std::uint32_t base = d == PdoDirection::kRpdo ? 0x200u : 0x180u;
  return base + 0x100u * static_cast<std::uint32_t>(number - 1) + node;
}
// 0x1400 / 0x1800 (+ n-1) communication and 0x1600 / 0x1A00 (+ n-1) mapping objects.
constexpr std::uint16_t pdo_communication_index(PdoDirection d, int number) noexcept {
  return static_cast<std::uint16_t>((d == PdoDirection::kRpdo ? od::kRpdoCommunicationBase : od::kTpdoCommunicationBase) + number - 1);
}
constexpr std::uint16_t pdo_mapping_index(PdoDirection d, int number) noexcept {
  return static_cast<std::uint16_t>((d == PdoDirection::kRpdo ? od::kRpdoMappingBase : od::kTpdoMappingBase) + number - 1);
}

// Resolves a valid layout; false (plan untouched) when it is not valid. // RT
bool resolve_pdo_plan(const PdoLayout& layout, PdoPlan& plan) noexcept;

// Not RT (strings). "" when valid, else what is wrong, e.g. "RPDOs: 0x60FF (target velocity)
// is not mapped" (the caller names the key).
std::string validate_pdo_set(const PdoSet& set, PdoDirection d);
std::string validate_pdo_layout(const PdoLayout& layout);
// Parses the text form (above) into `out`; "" or what is wrong ("PDO 5: the number must be 1..4").
// Checks the syntax and the per-entry rules; validate_pdo_set checks the whole set.
std::string parse_pdo_set(std::string_view text, PdoSet& out);
// "1: 0x6041 0x606C; 2: 0x6064" (sub and bits written only where they differ from the default).
std::string format_pdo_set(const PdoSet& set);
// "0x6041:00/16 0x606c:00/32" - every field, for diagnostics.
std::string describe_pdo_map(const PdoMap& map);

}  // namespace proxbase::firmware_if

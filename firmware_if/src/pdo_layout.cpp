#include "proxbase/firmware_if/pdo_layout.hpp"

#include <cinttypes>
#include <cstdio>

namespace proxbase::firmware_if {
namespace {

bool is_rpdo_object(std::uint16_t i) noexcept { return i == od::kControlword || i == od::kTargetVelocity; }

// The size a known object's entry must have (bits), 0 for an object proxbase does not know.
unsigned known_bits(std::uint16_t index, std::uint8_t sub) noexcept {
  const od::ObjectInfo* o = od::find_object(index);
  if (o == nullptr) return 0;
  return 8u * od::sub_size(*o, sub);
}

// Finds the one place of `index` in `set`; counts its occurrences.
int find_in(const PdoSet& set, std::uint16_t index, PdoField& field) noexcept {
  int found = 0;
  for (int k = 0; k < kMaxPdos; ++k) {
    unsigned offset = 0;
    const PdoMap& m = set.pdo[static_cast<std::size_t>(k)];
    for (std::uint8_t i = 0; i < m.count && i < kMaxPdoEntries; ++i) {
      const PdoEntry& e = m.entries[i];
      if (e.index == index) {
        ++found;
        field = {static_cast<std::uint8_t>(k + 1), static_cast<std::uint8_t>(offset / 8),
                 static_cast<std::uint8_t>(e.bits / 8)};
      }
      offset += e.bits;
    }
  }
  return found;
}

// Per-entry and per-PDO rules shared by the RT resolve and the text check.
const char* entry_problem(const PdoEntry& e, PdoDirection d) noexcept {
  if (e.bits == 0 || e.bits % 8 != 0 || e.bits > 32) return "bit length must be 8, 16, 24 or 32";
  const od::ObjectInfo* o = od::find_object(e.index);
  if (d == PdoDirection::kRpdo && !is_rpdo_object(e.index)) {
    return "an RPDO may carry only 0x6040 (controlword) and 0x60FF (target velocity)";
  }
  if (o != nullptr) {
    if (od::sub_size(*o, e.sub) == 0) return "sub-index does not exist in the object dictionary";
    if (e.bits != known_bits(e.index, e.sub)) return "bit length differs from the object dictionary's size";
  }
  return nullptr;
}

const char* set_problem(const PdoSet& set, PdoDirection d) noexcept {
  for (const PdoMap& m : set.pdo) {
    if (m.count > kMaxPdoEntries) return "more than 8 entries in one PDO";
    if (m.bits() > 64) return "more than 64 bits in one PDO";
    for (const PdoEntry& e : m.used()) {
      if (const char* p = entry_problem(e, d); p != nullptr) return p;
    }
  }
  PdoField f;
  if (d == PdoDirection::kRpdo) {
    PdoField cw, tv;
    if (find_in(set, od::kControlword, cw) != 1) return "0x6040 (controlword) must be mapped exactly once";
    if (find_in(set, od::kTargetVelocity, tv) != 1) return "0x60FF (target velocity) must be mapped exactly once";
    if (cw.pdo != tv.pdo) return "0x6040 and 0x60FF must be on the same RPDO (the command goes in one frame)";
  } else {
    PdoField sw, va;
    if (find_in(set, od::kStatusword, sw) != 1) return "0x6041 (statusword) must be mapped exactly once";
    if (find_in(set, od::kVelocityActualValue, va) != 1) return "0x606C (velocity actual) must be mapped exactly once";
    if (find_in(set, od::kPositionActualValue, f) != 1) return "0x6064 (position actual) must be mapped exactly once";
    if (sw.pdo != va.pdo) {
      return "0x6041 and 0x606C must be on the same TPDO (its age is the supervised feedback age)";
    }
  }
  return nullptr;
}

std::string hex4(unsigned v) {
  char b[12];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Unsigned number, decimal or 0x-hex; false if not all of s.
bool parse_number(std::string_view s, unsigned long& out) {
  if (s.empty()) return false;
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  unsigned long v = 0;
  for (char c : s) {
    int d = -1;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (base == 16 && c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else if (base == 16 && c >= 'A' && c <= 'F') d = c - 'A' + 10;
    if (d < 0) return false;
    v = v * static_cast<unsigned long>(base) + static_cast<unsigned long>(d);
    if (v > 0xFFFFFFFFul) return false;
  }
  out = v;
  return true;
}

}  // namespace

const char* to_string(PdoDirection d) noexcept { return d == PdoDirection::kRpdo ? "RPDO" : "TPDO"; }

bool resolve_pdo_plan(const PdoLayout& layout, PdoPlan& plan) noexcept {
  if (set_problem(layout.rpdo, PdoDirection::kRpdo) != nullptr ||
      set_problem(layout.tpdo, PdoDirection::kTpdo) != nullptr) {
    return false;
  }
  PdoPlan p;
  find_in(layout.rpdo, od::kControlword, p.controlword);
  find_in(layout.rpdo, od::kTargetVelocity, p.target_velocity);
  find_in(layout.tpdo, od::kStatusword, p.statusword);
  find_in(layout.tpdo, od::kVelocityActualValue, p.velocity_actual);
  find_in(layout.tpdo, od::kPositionActualValue, p.position_actual);
  p.command_rpdo = p.controlword.pdo;
  p.feedback_tpdo = p.statusword.pdo;
  p.position_tpdo = p.position_actual.pdo;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kMaxPdos); ++k) {
    p.rpdo_dlc[k] = layout.rpdo.pdo[k].bytes();
    p.tpdo_dlc[k] = layout.tpdo.pdo[k].bytes();
  }
  plan = p;
  return true;
}

std::string validate_pdo_set(const PdoSet& set, PdoDirection d) {
  for (int k = 0; k < kMaxPdos; ++k) {
    const PdoMap& m = set.pdo[static_cast<std::size_t>(k)];
    const std::string where = std::string(to_string(d)) + std::to_string(k + 1);
    if (m.count > kMaxPdoEntries) return where + ": more than 8 entries";
    if (m.bits() > 64) return where + ": " + std::to_string(m.bits()) + " bits, a PDO holds at most 64";
    for (const PdoEntry& e : m.used()) {
      if (const char* p = entry_problem(e, d); p != nullptr) {
        return where + ": " + hex4(e.index) + " (" + od::object_name(e.index) + "): " + p;
      }
    }
  }
  if (const char* p = set_problem(set, d); p != nullptr) return std::string(to_string(d)) + "s: " + p;
  return {};
}

std::string validate_pdo_layout(const PdoLayout& layout) {
  if (std::string e = validate_pdo_set(layout.rpdo, PdoDirection::kRpdo); !e.empty()) return e;
  return validate_pdo_set(layout.tpdo, PdoDirection::kTpdo);
}

std::string parse_pdo_set(std::string_view text, PdoSet& out) {
  PdoSet set;
  bool any = false;
  while (true) {
    const std::size_t semi = text.find(';');
    const std::string_view part = trim(text.substr(0, semi));
    if (!part.empty()) {
      const std::size_t colon = part.find(':');
      if (colon == std::string_view::npos) {
        return "'" + std::string(part) + "': expected 'N: 0xIIII ...' (PDO number, colon, entries)";
      }
      unsigned long n = 0;
      if (!parse_number(trim(part.substr(0, colon)), n) || n < 1 || n > kMaxPdos) {
        return "'" + std::string(part) + "': the PDO number must be 1..4";
      }
      PdoMap& m = set.pdo[n - 1];
      if (m.count != 0) return "PDO " + std::to_string(n) + " is given twice";
      std::string_view rest = trim(part.substr(colon + 1));
      if (rest.empty()) return "PDO " + std::to_string(n) + ": no entries";
      while (!rest.empty()) {
        const std::size_t sp = rest.find_first_of(" \t,");
        const std::string_view tok = rest.substr(0, sp);
        rest = sp == std::string_view::npos ? std::string_view{} : trim(rest.substr(sp + 1));
        if (tok.empty()) continue;
        const std::string bad = "PDO " + std::to_string(n) + ": entry '" + std::string(tok) + "': ";
        std::string_view idx = tok, sub_text, bits_text;
        if (const std::size_t slash = idx.find('/'); slash != std::string_view::npos) {
          bits_text = idx.substr(slash + 1);
          idx = idx.substr(0, slash);
        }
        if (const std::size_t c = idx.find(':'); c != std::string_view::npos) {
          sub_text = idx.substr(c + 1);
          idx = idx.substr(0, c);
        }
        unsigned long index = 0, sub = 0, bits = 0;
        if (!parse_number(idx, index) || index > 0xFFFF) return bad + "expected an object index such as 0x6041";
        if (!sub_text.empty() && (!parse_number(sub_text, sub) || sub > 0xFF)) return bad + "the sub-index must be 0..255";
        if (!bits_text.empty()) {
          if (!parse_number(bits_text, bits) || bits > 64) return bad + "the bit length must be 8, 16, 24 or 32";
        } else {
          bits = known_bits(static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub));
          if (bits == 0) {
            return bad + "proxbase does not know this object: give its bit length (e.g. " + std::string(tok) + "/16)";
          }
        }
        if (m.count >= kMaxPdoEntries) return "PDO " + std::to_string(n) + ": more than 8 entries";
        m.entries[m.count++] = {static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub),
                                static_cast<std::uint8_t>(bits)};
        any = true;
      }
    }
    if (semi == std::string_view::npos) break;
    text.remove_prefix(semi + 1);
  }
  if (!any) return "empty layout (expected e.g. '1: 0x6041 0x606C; 2: 0x6064')";
  out = set;
  return {};
}

std::string format_pdo_set(const PdoSet& set) {
  std::string s;
  for (int k = 0; k < kMaxPdos; ++k) {
    const PdoMap& m = set.pdo[static_cast<std::size_t>(k)];
    if (m.count == 0) continue;
    if (!s.empty()) s += "; ";
    s += std::to_string(k + 1) + ":";
    for (const PdoEntry& e : m.used()) {
      s += " " + hex4(e.index);
      if (e.sub != 0) s += ":" + std::to_string(e.sub);
      if (e.bits != known_bits(e.index, e.sub)) s += "/" + std::to_string(e.bits);
    }
  }
  return s;
}

std::string describe_pdo_map(const PdoMap& map) {
  std::string s;
  for (std::uint8_t i = 0; i < map.count && i < kMaxPdoEntries; ++i) {
    const PdoEntry& e = map.entries[i];
    char b[24];
    std::snprintf(b, sizeof b, "%s0x%04x:%02x/%u", i == 0 ? "" : " ", e.index, e.sub, static_cast<unsigned>(e.bits));
    s += b;
  }
  return s.empty() ? "nothing" : s;
}

}  // namespace proxbase::firmware_if

#include "proxbase/companion/messages.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace proxbase::companion {
namespace {

using json = nlohmann::json;
using K = FieldKind;

// Lengths: a pairing token is 32 random bytes in hex; a code six digits (a few more are let
// through to be refused by the pairing store as wrong, not as malformed); a device name is what
// the app takes of the user agent; a person's name fits the store's display name.
constexpr FieldSpec kHello[] = {{"token", K::kHex, false, 0, 64}};
constexpr FieldSpec kPair[] = {{"code", K::kDigits, true, 1, 12}, {"device", K::kText, false, 0, 64}};
constexpr FieldSpec kAddPerson[] = {{"name", K::kText, true, 1, 31}};
constexpr FieldSpec kStartSession[] = {
    {"person", K::kId, true, 1, 32},
    {"condition", K::kEnum, false, 0, 0, "physical|virtual"},
    {"sampler", K::kEnum, false, 0, 0, "rs|atl"},
    {"trials", K::kInt, false, 1, 60, {}, 0, 6},
    {"token", K::kHex, false, 0, 64},
};
constexpr FieldSpec kAnswer[] = {
    {"prompt_id", K::kInt, true, 0, 0xffffffffLL},
    {"trial_id", K::kInt, true, 0, 0xffffffffLL},
    {"choice", K::kInt, true, 0, 1},
};
constexpr FieldSpec kSus[] = {{"person", K::kId, true, 1, 32}, {"answers", K::kIntArray, true, 1, 5, {}, 10}};
constexpr FieldSpec kPerson[] = {{"person", K::kId, true, 1, 32}};
// Reaction times in seconds as the tablet measured them: a tap before the target was on is
// negative (at most the task's 4 s wait), a person who looked away may take long; the server
// drops both (personalize::summarise_reaction_taps). The bounds only keep out the absurd.
constexpr FieldSpec kReactionTest[] = {
    {"person", K::kId, true, 1, 32},
    {"taps_s", K::kNumberArray, true, -60, 3600, {}, kMaxReactionTaps, 0, 1},
};

constexpr MessageSpec kSpecs[] = {
    {"stop", MessageType::kStop, false, {}},
    {"ping", MessageType::kPing, false, {}},
    {"hello", MessageType::kHello, false, kHello},
    {"pair", MessageType::kPair, false, kPair},
    {"reset", MessageType::kReset, true, {}},
    {"add_person", MessageType::kAddPerson, true, kAddPerson},
    {"start_session", MessageType::kStartSession, true, kStartSession},
    {"cancel_session", MessageType::kCancelSession, true, {}},
    {"answer", MessageType::kAnswer, true, kAnswer},
    {"sus", MessageType::kSus, true, kSus},
    {"comfort", MessageType::kComfort, true, kPerson},
    {"personalize", MessageType::kPersonalize, true, kPerson},
    {"ack_notice", MessageType::kAckNotice, true, {}},
    {"reaction_test", MessageType::kReactionTest, true, kReactionTest},
};

bool all_of_chars(std::string_view s, bool (*ok)(char)) {
  return std::all_of(s.begin(), s.end(), ok);
}
bool id_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}
bool hex_char(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }
bool digit_char(char c) { return c >= '0' && c <= '9'; }

// No C0/C1 control characters or DEL: a name is shown on the tablet and written to logs.
bool printable(std::string_view s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) return false;
    if (c == 0xc2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) < 0xa0) return false;  // U+0080..9F
  }
  return true;
}

std::string check_field(const FieldSpec& f, const json& v) {
  const std::string name(f.name);
  switch (f.kind) {
    case K::kText:
    case K::kId:
    case K::kHex:
    case K::kDigits: {
      if (!v.is_string()) return name + ": a string is expected";
      const auto& s = v.get_ref<const std::string&>();
      const std::size_t n = f.kind == K::kText ? utf8_code_points(s) : s.size();
      if (n < static_cast<std::size_t>(f.min) || n > static_cast<std::size_t>(f.max)) {
        return name + ": " + std::to_string(f.min) + " to " + std::to_string(f.max) + " characters";
      }
      if (f.kind == K::kText && !printable(s)) return name + ": no control characters";
      if (f.kind == K::kId && !all_of_chars(s, id_char)) return name + ": letters, digits, '_' or '-' only";
      if (f.kind == K::kHex && !all_of_chars(s, hex_char)) return name + ": not a token";
      if (f.kind == K::kDigits && !all_of_chars(s, digit_char)) return name + ": digits only";
      return {};
    }
    case K::kInt: {
      if (!v.is_number_integer()) return name + ": an integer is expected";
      // Unsigned values beyond int64 are out of every range here.
      if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(f.max)) {
        return name + ": " + std::to_string(f.min) + " to " + std::to_string(f.max);
      }
      const auto x = v.get<std::int64_t>();
      if (x < f.min || x > f.max) return name + ": " + std::to_string(f.min) + " to " + std::to_string(f.max);
      return {};
    }
    case K::kEnum: {
      if (!v.is_string()) return name + ": one of " + std::string(f.values);
      const auto& s = v.get_ref<const std::string&>();
      std::string_view rest = f.values;
      while (!rest.empty()) {
        const auto bar = rest.find('|');
        if (rest.substr(0, bar) == s) return {};
        rest = bar == std::string_view::npos ? std::string_view{} : rest.substr(bar + 1);
      }
      return name + ": one of " + std::string(f.values);
    }
    case K::kIntArray: {
      if (!v.is_array() || v.size() != f.count) return name + ": " + std::to_string(f.count) + " integers";
      for (const auto& e : v) {
        if (!e.is_number_integer() || (e.is_number_unsigned() && e.get<std::uint64_t>() > 1000) ||
            e.get<std::int64_t>() < f.min || e.get<std::int64_t>() > f.max) {
          return name + ": " + std::to_string(f.count) + " integers from " + std::to_string(f.min) + " to " +
                 std::to_string(f.max);
        }
      }
      return {};
    }
    case K::kNumberArray: {
      const std::string what = name + ": " + std::to_string(f.min_count) + " to " + std::to_string(f.count) +
                               " numbers from " + std::to_string(f.min) + " to " + std::to_string(f.max);
      if (!v.is_array() || v.size() < f.min_count || v.size() > f.count) return what;
      for (const auto& e : v) {
        // A number too large for a double (1e400) parses as infinity: out of range too.
        if (!e.is_number()) return what;
        const double x = e.get<double>();
        if (!std::isfinite(x) || x < static_cast<double>(f.min) || x > static_cast<double>(f.max)) return what;
      }
      return {};
    }
  }
  return name + ": unknown field kind";
}

json default_of(const FieldSpec& f) {
  switch (f.kind) {
    case K::kInt: return f.default_int;
    case K::kEnum: return std::string(f.values.substr(0, f.values.find('|')));
    default: return std::string();
  }
}

}  // namespace

std::span<const MessageSpec> message_specs() noexcept { return kSpecs; }

std::size_t utf8_code_points(std::string_view s) noexcept {
  return static_cast<std::size_t>(
      std::count_if(s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xc0) != 0x80; }));
}

std::string_view utf8_prefix(std::string_view s, std::size_t max_bytes) noexcept {
  std::size_t cut = std::min(s.size(), max_bytes);
  while (cut > 0 && cut < s.size() && (static_cast<unsigned char>(s[cut]) & 0xc0) == 0x80) --cut;
  return s.substr(0, cut);
}

ParseResult parse_message(std::string_view text) noexcept {
  try {
    // Well-formed UTF-8 is checked by the parser; anything else is not JSON.
    json m = json::parse(text.begin(), text.end(), nullptr, false);
    if (m.is_discarded() || !m.is_object()) return {std::nullopt, "not a JSON object"};
    const auto t = m.find("type");
    if (t == m.end() || !t->is_string()) return {std::nullopt, "type: a string is expected"};
    const auto& type = t->get_ref<const std::string&>();
    const auto spec = std::find_if(std::begin(kSpecs), std::end(kSpecs),
                                   [&](const MessageSpec& s) { return s.type == type; });
    if (spec == std::end(kSpecs)) {
      return {std::nullopt, "unknown message type '" + std::string(utf8_prefix(type, 32)) + "'"};
    }
    const auto refused = [&](std::string why) { return ParseResult{std::nullopt, std::move(why), spec}; };
    Message out{spec->id, spec, json::object()};
    if (spec->id == MessageType::kStop) return {std::move(out), {}, spec};
    for (const auto& item : m.items()) {
      const std::string& key = item.key();  // no structured binding: clang < 16 cannot capture it
      if (key == "type") continue;
      const auto f = std::find_if(spec->fields.begin(), spec->fields.end(),
                                  [&](const FieldSpec& fs) { return fs.name == key; });
      if (f == spec->fields.end()) {
        const std::string shown = utf8_code_points(key) <= 32 ? key : "(a long name)";
        return refused(type + ": unknown field '" + shown + "'");
      }
    }
    for (const auto& f : spec->fields) {
      const std::string name(f.name);
      const auto v = m.find(name);
      if (v == m.end() || v->is_null()) {
        if (f.required) return refused(type + ": " + name + " is missing");
        out.body[name] = default_of(f);
        continue;
      }
      if (auto e = check_field(f, *v); !e.empty()) return refused(type + ": " + e);
      out.body[name] = *v;
    }
    return {std::move(out), {}, spec};
  } catch (const std::exception&) {
    return {std::nullopt, "not a valid message"};
  }
}

}  // namespace proxbase::companion

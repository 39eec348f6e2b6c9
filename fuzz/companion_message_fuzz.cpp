// libFuzzer harness: companion::parse_message() (companion/messages.hpp), the one check every
// WebSocket text message from the app goes through, on arbitrary text.
// Oracles: a returned message's spec is one of message_specs() and names the message's type and
// the input's "type"; its body holds exactly the spec's fields (none for stop), each of its
// declared kind and within its length or range (a number array's elements finite); the body
// dumps (valid UTF-8). A refusal has a reason, and the reason dumps too (the companion sends it
// back in an `error` message).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "proxbase/companion/messages.hpp"

namespace pc = proxbase::companion;
using json = nlohmann::json;

namespace {

bool dumps(const json& j) {
  try {
    (void)j.dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

bool in_range(const json& v, std::int64_t min, std::int64_t max) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned())
    return max >= 0 && v.get<std::uint64_t>() <= static_cast<std::uint64_t>(max) &&
           (min <= 0 || v.get<std::uint64_t>() >= static_cast<std::uint64_t>(min));
  const auto x = v.get<std::int64_t>();
  return x >= min && x <= max;
}

bool one_of(std::string_view values, const std::string& s) {
  while (true) {
    const auto bar = values.find('|');
    if (values.substr(0, bar) == s) return true;
    if (bar == std::string_view::npos) return false;
    values = values.substr(bar + 1);
  }
}

// No C0 control, DEL or C1 control (U+0080..9F is C2 80..9F in UTF-8).
bool printable(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) return false;
    if (c == 0xc2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) < 0xa0) return false;
  }
  return true;
}

void check_field(const pc::FieldSpec& f, const json& v) {
  const std::string name(f.name);
  switch (f.kind) {
    case pc::FieldKind::kText:
    case pc::FieldKind::kId:
    case pc::FieldKind::kHex:
    case pc::FieldKind::kDigits: {
      FUZZ_CHECK(v.is_string(), name.c_str());
      const auto& s = v.get_ref<const std::string&>();
      const std::size_t n = f.kind == pc::FieldKind::kText ? pc::utf8_code_points(s) : s.size();
      FUZZ_CHECK(n >= static_cast<std::size_t>(f.min) && n <= static_cast<std::size_t>(f.max),
                 ("length outside min..max: " + name).c_str());
      const auto all = [&](bool (*ok)(char)) { return std::all_of(s.begin(), s.end(), ok); };
      if (f.kind == pc::FieldKind::kText)
        FUZZ_CHECK(printable(s), ("control character in " + name).c_str());
      if (f.kind == pc::FieldKind::kId) {
        FUZZ_CHECK(all([](char c) {
                     return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                            (c >= '0' && c <= '9') || c == '_' || c == '-';
                   }),
                   ("not an id: " + name).c_str());
      }
      if (f.kind == pc::FieldKind::kHex) {
        FUZZ_CHECK(all([](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }),
                   ("not hex: " + name).c_str());
      }
      if (f.kind == pc::FieldKind::kDigits) {
        FUZZ_CHECK(all([](char c) { return c >= '0' && c <= '9'; }),
                   ("not digits: " + name).c_str());
      }
      return;
    }
    case pc::FieldKind::kInt:
      FUZZ_CHECK(in_range(v, f.min, f.max), ("not an integer in min..max: " + name).c_str());
      return;
    case pc::FieldKind::kEnum:
      FUZZ_CHECK(v.is_string() && one_of(f.values, v.get_ref<const std::string&>()),
                 ("not one of the values: " + name).c_str());
      return;
    case pc::FieldKind::kIntArray:
      FUZZ_CHECK(v.is_array() && v.size() == f.count, ("not `count` elements: " + name).c_str());
      for (const json& e : v)
        FUZZ_CHECK(in_range(e, f.min, f.max), ("an element outside min..max: " + name).c_str());
      return;
    case pc::FieldKind::kNumberArray:
      FUZZ_CHECK(v.is_array() && v.size() >= f.min_count && v.size() <= f.count,
                 ("not min_count..count elements: " + name).c_str());
      for (const json& e : v) {
        FUZZ_CHECK(e.is_number(), ("an element not a number: " + name).c_str());
        const double x = e.get<double>();
        FUZZ_CHECK(std::isfinite(x) && x >= static_cast<double>(f.min) && x <= static_cast<double>(f.max),
                   ("an element not finite in min..max: " + name).c_str());
      }
      return;
  }
  FUZZ_CHECK(false, "a field kind the harness does not know");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const pc::ParseResult r = pc::parse_message(text);
  if (!r.message) {
    FUZZ_CHECK(!r.error.empty(), "a refusal without a reason");
    FUZZ_CHECK(dumps(json(r.error)),
               "the refusal's reason is not valid UTF-8 (the error reply would throw)");
    return 0;
  }
  const pc::Message& m = *r.message;
  const auto specs = pc::message_specs();
  FUZZ_CHECK(m.spec != nullptr && m.spec >= specs.data() && m.spec < specs.data() + specs.size(),
             "the spec is not one of message_specs()");
  FUZZ_CHECK(m.type == m.spec->id, "the message's type is not its spec's");
  // Accepted, so the text is a JSON object whose "type" names the spec.
  const json in = json::parse(text, nullptr, false);
  FUZZ_CHECK(in.is_object() && in.contains("type") && in["type"].is_string() &&
                 in["type"].get_ref<const std::string&>() == m.spec->type,
             "accepted a message whose \"type\" is not its spec's");
  FUZZ_CHECK(m.body.is_object(), "the body is not an object");
  if (m.type == pc::MessageType::kStop) {
    FUZZ_CHECK(m.body.empty(), "a stop with a body");
  } else {
    FUZZ_CHECK(m.body.size() == m.spec->fields.size(),
               "the body does not hold exactly the declared fields");
    for (const pc::FieldSpec& f : m.spec->fields) {
      const auto v = m.body.find(std::string(f.name));
      FUZZ_CHECK(v != m.body.end(),
                 ("a declared field missing from the body: " + std::string(f.name)).c_str());
      check_field(f, *v);
    }
  }
  FUZZ_CHECK(dumps(m.body), "the body does not dump (invalid UTF-8)");
  return 0;
}

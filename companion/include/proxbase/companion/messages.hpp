// The app's messages to the companion: the schema, declared once, and the one function that
// checks a WebSocket text against it. Nothing of a message is used before it passed here: every
// field has a declared type, a length in UTF-8 code points or a range, enums name their values,
// ids are [A-Za-z0-9_-], unknown fields are refused. A bad message is an error naming the field;
// it changes nothing. `stop` alone takes anything beside its type: a Stop is never refused.
//
// The messages to the app are built by the companion (companion.cpp) and listed with these in
// companion/README.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace proxbase::companion {

enum class MessageType : std::uint8_t {
  kStop,
  kPing,
  kHello,
  kPair,
  kReset,
  kAddPerson,
  kStartSession,
  kCancelSession,
  kAnswer,
  kSus,
  kComfort,
  kPersonalize,
  kAckNotice,
  kReactionTest,
};

enum class FieldKind : std::uint8_t {
  kText,      // printable text (no control characters), min..max code points
  kId,        // [A-Za-z0-9_-], min..max characters (a person's id, as install::kPersonIdRule)
  kHex,       // [0-9a-f], min..max characters (a pairing token)
  kDigits,    // [0-9], min..max characters (a pairing code)
  kInt,       // an integer in min..max
  kEnum,      // one of `values` ('|'-separated)
  kIntArray,  // exactly `count` integers, each in min..max
  kNumberArray,  // min_count..count numbers (integer or not), each in min..max (so finite)
};

struct FieldSpec {
  std::string_view name;
  FieldKind kind;
  bool required;
  std::int64_t min = 0, max = 0;
  std::string_view values = {};  // kEnum: "a|b"; the first is the default when not required
  std::size_t count = 0;         // kIntArray: exactly; kNumberArray: at most
  std::int64_t default_int = 0;  // kInt when not required
  std::size_t min_count = 0;     // kNumberArray: at least
};

// The reaction-time task (reaction_test): at most this many taps in one message: the task's
// personalize::kReactionTaps and the too-early ones it asked again.
inline constexpr std::size_t kMaxReactionTaps = 10;

struct MessageSpec {
  std::string_view type;
  MessageType id;
  bool needs_pairing;  // refused from an unpaired browser (after validation)
  std::span<const FieldSpec> fields;
};

// Every message the app may send, in one table.
std::span<const MessageSpec> message_specs() noexcept;

// A validated message: `body` holds exactly the declared fields, with defaults filled in, so
// `body.at(name).get<T>()` of a declared field cannot throw.
struct Message {
  MessageType type;
  const MessageSpec* spec;
  nlohmann::json body;
};

struct ParseResult {
  std::optional<Message> message;
  std::string error;                // set when !message: what is wrong, naming the field
  const MessageSpec* spec = nullptr;  // the type's, when the type was known (even if refused)
};

// Never throws (allocation failure aside): text is whatever arrived.
ParseResult parse_message(std::string_view text) noexcept;

// UTF-8 code points in a string nlohmann::json accepted (so well-formed UTF-8).
std::size_t utf8_code_points(std::string_view s) noexcept;
// The longest prefix of well-formed UTF-8 `s` of at most max_bytes that ends before a code
// point (never half a character: it is written back as JSON).
std::string_view utf8_prefix(std::string_view s, std::size_t max_bytes) noexcept;

}  // namespace proxbase::companion

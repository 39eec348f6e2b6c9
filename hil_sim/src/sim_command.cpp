#include "proxbase/hil_sim/sim_command.hpp"

#include <charconv>
#include <cstdlib>
#include <sstream>
#include <vector>

namespace proxbase::hil_sim {

namespace {

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

bool parse_node(const std::string& s, std::uint8_t& node) {
  unsigned v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 1 || v > 127) return false;
  node = static_cast<std::uint8_t>(v);
  return true;
}

bool parse_code(const std::string& s, std::uint16_t& code) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(s.c_str(), &end, 0);  // 0x2310 or decimal
  if (s.empty() || end != s.c_str() + s.size() || v > 0xFFFF) return false;
  code = static_cast<std::uint16_t>(v);
  return true;
}

// "2.0s", "2", "1500ms" -> seconds.
bool parse_time(std::string s, double& out, bool default_ms) {
  double scale = default_ms ? 1e-3 : 1.0;
  if (s.size() > 2 && s.ends_with("ms")) {
    scale = 1e-3;
    s.resize(s.size() - 2);
  } else if (s.size() > 1 && s.ends_with("s")) {
    scale = 1.0;
    s.resize(s.size() - 1);
  }
  if (!parse_double(s, out) || out < 0) return false;
  out *= scale;
  return true;
}

SimCommandParse fail(std::string why) { return {false, {}, std::move(why)}; }

// Shared by both syntaxes: words[0] is the verb, words[1..] its arguments.
SimCommandParse from_words(const std::vector<std::string>& w, bool delay_default_ms) {
  SimCommandParse p;
  if (w.empty() || w[0].empty()) return fail("empty command");
  const std::string& verb = w[0];
  SimCommand& c = p.command;
  if (verb == "pose" || verb == "quit") {
    if (w.size() != 1) return fail(verb + " takes no arguments");
    c.kind = verb == "pose" ? SimCommandKind::kPose : SimCommandKind::kQuit;
    p.ok = true;
    return p;
  }
  if (w.size() < 2 || !parse_node(w[1], c.node)) return fail(verb + ": expected a node id 1..127");
  if (verb == "fault") {
    c.kind = SimCommandKind::kFault;
    if (w.size() > 3) return fail("fault: too many arguments (fault NODE [CODE])");
    if (w.size() == 3 && !parse_code(w[2], c.fault_code)) return fail("fault: bad EMCY code '" + w[2] + "'");
  } else if (verb == "silent" || verb == "resume") {
    c.kind = verb == "silent" ? SimCommandKind::kSilent : SimCommandKind::kResume;
    if (w.size() != 2) return fail(verb + ": takes only a node id");
  } else if (verb == "drop") {
    c.kind = SimCommandKind::kDrop;
    if (w.size() != 3 || !parse_double(w[2], c.probability) || c.probability < 0 || c.probability > 1) {
      return fail("drop: expected a probability 0..1 (drop NODE PROB)");
    }
  } else if (verb == "delay") {
    c.kind = SimCommandKind::kDelay;
    if (w.size() != 3 || !parse_time(w[2], c.delay_s, delay_default_ms) || c.delay_s > 10.0) {
      return fail("delay: expected a delay in ms, 0..10000 (delay NODE MS)");
    }
  } else {
    return fail("unknown command '" + verb + "' (fault, silent, resume, drop, delay, pose, quit)");
  }
  p.ok = true;
  return p;
}

}  // namespace

SimCommandParse parse_inject_spec(std::string_view spec) {
  std::string body(spec);
  double at = 0.0;
  if (const auto pos = body.find('@'); pos != std::string::npos) {
    if (!parse_time(body.substr(pos + 1), at, false)) {
      return fail("inject '" + std::string(spec) + "': bad time after '@' (e.g. @2.0s)");
    }
    body.resize(pos);
  }
  auto words = split(body, ':');
  if (words.size() >= 1 && words[0] == "delay" && words.size() == 3 && !words[2].ends_with("s")) {
    words[2] += "ms";
  }
  SimCommandParse p = from_words(words, true);
  if (!p.ok) {
    p.error = "inject '" + std::string(spec) + "': " + p.error;
    return p;
  }
  if (p.command.kind == SimCommandKind::kPose || p.command.kind == SimCommandKind::kQuit) {
    return fail("inject '" + std::string(spec) + "': not a fault injection");
  }
  p.command.at_s = at;
  return p;
}

SimCommandParse parse_control_command(std::string_view line) {
  std::istringstream in{std::string(line)};
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return from_words(words, true);
}

}  // namespace proxbase::hil_sim

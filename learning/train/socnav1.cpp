// SocNav1 loader. The training split is reconstructed by content: every dev/test line is parsed
// and removed, once, from the multiset of parsed raw lines (key order and number formatting
// differ between the raw files and the split files, so text comparison would not work).
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/common/angles.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

namespace proxbase::learn {
namespace {

using nlohmann::json;

std::string where(const std::string& file, int line) { return file + ":" + std::to_string(line); }

double number(const json& j, const char* key, const std::string& at) {
  if (!j.contains(key) || !j[key].is_number()) {
    throw SocNavError(at + ": field '" + key + "' missing or not a number");
  }
  return j[key].get<double>();
}

// Entity and link ids are whole numbers. A JSON number outside int's range (1e300) or with a
// fraction is refused: converting it to int would be undefined behaviour (found by fuzzing).
int id_value(const json& v, const std::string& what, const std::string& at) {
  const double d = v.get<double>();
  if (!(d >= std::numeric_limits<int>::min() && d <= std::numeric_limits<int>::max()) ||
      d != std::floor(d)) {
    throw SocNavError(at + ": " + what + " is not an integer id");
  }
  return static_cast<int>(d);
}

std::vector<SocNavEntity> entities(const json& j, const char* key, const std::string& at) {
  if (!j.contains(key) || !j[key].is_array()) {
    throw SocNavError(at + ": field '" + std::string(key) + "' missing or not an array");
  }
  std::vector<SocNavEntity> out;
  for (const json& e : j[key]) {
    if (!e.is_object()) throw SocNavError(at + ": an entry of '" + key + "' is not an object");
    SocNavEntity s;
    number(e, "id", at);  // present and a number
    s.id = id_value(e["id"], "an id in '" + std::string(key) + "'", at);
    s.x_cm = number(e, "xPos", at);
    s.y_cm = number(e, "yPos", at);
    s.orientation_deg = number(e, "orientation", at);
    out.push_back(s);
  }
  return out;
}

// Parsed-content key of one line (nlohmann's default object is an ordered map, so dump() is
// canonical in key order; numbers are re-printed from their parsed values).
std::string content_key(const std::string& line, const std::string& file, int n) {
  try {
    return json::parse(line).dump();
  } catch (const json::exception& e) {
    throw SocNavError(where(file, n) + ": malformed JSON: " + e.what());
  }
}

std::vector<std::string> read_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw SocNavError("cannot open SocNav1 file " + path.string());
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

bool blank(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); });
}

double wrap_deg(double d) {
  double w = std::remainder(d, 360.0);  // [-180, 180]
  if (w == -180.0) w = 180.0;
  return w;
}

}  // namespace

std::filesystem::path resolve_socnav1_dir(const std::string& explicit_dir) {
  if (!explicit_dir.empty()) return explicit_dir;
  if (const char* env = std::getenv("SOCNAV1_DIR"); env != nullptr && *env != '\0') return env;
  return PROXBASE_DEFAULT_SOCNAV1_DIR;
}

SocNavItem parse_socnav_line(const std::string& line, const std::string& file, int line_number) {
  const std::string at = where(file, line_number);
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception& e) {
    throw SocNavError(at + ": malformed JSON: " + e.what());
  }
  if (!j.is_object()) throw SocNavError(at + ": line is not a JSON object");
  SocNavItem item;
  item.source_file = file;
  item.source_line = line_number;
  if (!j.contains("identifier") || !j["identifier"].is_string()) {
    throw SocNavError(at + ": field 'identifier' missing or not a string");
  }
  item.identifier = j["identifier"].get<std::string>();
  const double score = number(j, "score", at);
  if (!(score >= 0.0 && score <= 100.0)) throw SocNavError(at + ": score outside 0..100");
  item.score = static_cast<int>(std::lround(score));
  item.humans = entities(j, "humans", at);
  item.objects = entities(j, "objects", at);
  if (!j.contains("links") || !j["links"].is_array()) {
    throw SocNavError(at + ": field 'links' missing or not an array");
  }
  for (const json& l : j["links"]) {
    if (!l.is_array() || l.size() != 3 || !l[0].is_number() || !l[1].is_number() || !l[2].is_string()) {
      throw SocNavError(at + ": a link is not [id, id, kind]");
    }
    item.links.push_back({id_value(l[0], "a link id", at), id_value(l[1], "a link id", at),
                          l[2].get<std::string>()});
  }
  if (!j.contains("room") || !j["room"].is_array()) {
    throw SocNavError(at + ": field 'room' missing or not an array");
  }
  for (const json& p : j["room"]) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      throw SocNavError(at + ": a room point is not [x, y]");
    }
    item.room_cm.push_back({p[0].get<double>(), p[1].get<double>()});
  }
  return item;
}

std::vector<SocNavItem> read_socnav_file(const std::filesystem::path& path) {
  std::vector<SocNavItem> items;
  const auto lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (blank(lines[i])) continue;
    items.push_back(parse_socnav_line(lines[i], path.string(), static_cast<int>(i + 1)));
  }
  return items;
}

bool is_single_person(const SocNavItem& item) noexcept {
  return item.humans.size() == 1 && item.links.empty();
}

SocNavItem mirror(const SocNavItem& item) {
  SocNavItem m = item;
  for (auto* list : {&m.humans, &m.objects}) {
    for (SocNavEntity& e : *list) {
      e.x_cm = -e.x_cm;
      e.orientation_deg = wrap_deg(-e.orientation_deg);
    }
  }
  for (auto& p : m.room_cm) p[0] = -p[0];
  m.mirrored = !item.mirrored;
  return m;
}

proxemics::Scene to_scene(const SocNavItem& item) {
  const std::string at = where(item.source_file, item.source_line);
  if (item.humans.empty()) throw SocNavError(at + ": scenario has no human");
  if (item.room_cm.size() > static_cast<std::size_t>(proxemics::kMaxRoomVertices)) {
    throw SocNavError(at + ": room has " + std::to_string(item.room_cm.size()) +
                      " points, more than the " + std::to_string(proxemics::kMaxRoomVertices) + " supported");
  }
  proxemics::Scene s;
  const SocNavEntity& h = item.humans.front();
  s.person = {h.x_cm / 100.0, h.y_cm / 100.0};
  s.person_orientation = deg_to_rad(h.orientation_deg);
  for (const auto& p : item.room_cm) s.room.vertices[s.room.count++] = {p[0] / 100.0, p[1] / 100.0};
  return s;
}

proxemics::FeatureVector item_features(const SocNavItem& item) {
  proxemics::FeatureVector f{};
  const proxemics::FeatureStatus st = proxemics::compute_features(to_scene(item), f);
  if (st != proxemics::FeatureStatus::kOk) {
    throw SocNavError(where(item.source_file, item.source_line) + ": features: " + to_string(st));
  }
  return f;
}

SocNavDataset load_socnav1(const std::filesystem::path& root) {
  const auto raw_dir = root / "raw_data";
  const auto splits = root / "splits";
  if (!std::filesystem::is_directory(raw_dir)) {
    throw SocNavError("SocNav1 raw_data directory not found: " + raw_dir.string() +
                      " (set --data or SOCNAV1_DIR)");
  }
  SocNavDataset ds;
  ds.root = root;
  std::vector<std::filesystem::path> raw_files;
  for (const auto& e : std::filesystem::directory_iterator(raw_dir)) {
    if (e.path().extension() == ".json") raw_files.push_back(e.path());
  }
  std::sort(raw_files.begin(), raw_files.end());  // deterministic order

  // Parsed-content key -> raw items with that content (duplicates are kept as separate lines).
  std::map<std::string, std::vector<SocNavItem>> raw;
  for (const auto& f : raw_files) {
    const auto lines = read_lines(f);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (blank(lines[i])) continue;
      const int n = static_cast<int>(i + 1);
      SocNavItem item = parse_socnav_line(lines[i], f.string(), n);
      raw[content_key(lines[i], f.string(), n)].push_back(std::move(item));
      ++ds.counts.raw_lines;
    }
  }
  auto take_split = [&](const char* name, int& lines_count, int& single_count,
                        std::vector<SocNavItem>& out) {
    const auto path = splits / name;
    const auto lines = read_lines(path);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (blank(lines[i])) continue;
      const int n = static_cast<int>(i + 1);
      SocNavItem item = parse_socnav_line(lines[i], path.string(), n);
      ++lines_count;
      auto it = raw.find(content_key(lines[i], path.string(), n));
      if (it == raw.end() || it->second.empty()) {
        ++ds.counts.split_lines_not_in_raw;
      } else {
        it->second.pop_back();
      }
      if (is_single_person(item)) {
        ++single_count;
        out.push_back(std::move(item));
      }
    }
  };
  take_split("socnav_dev.json", ds.counts.dev_lines, ds.counts.dev_single, ds.dev);
  take_split("socnav_test.json", ds.counts.test_lines, ds.counts.test_single, ds.test);

  std::vector<SocNavItem> singles;
  for (auto& [key, items] : raw) {
    for (auto& item : items) {
      ++ds.counts.train_lines;
      if (is_single_person(item)) singles.push_back(std::move(item));
    }
  }
  // Back to file/line order so the training set does not depend on the key ordering.
  std::sort(singles.begin(), singles.end(), [](const SocNavItem& a, const SocNavItem& b) {
    return a.source_file != b.source_file ? a.source_file < b.source_file : a.source_line < b.source_line;
  });
  ds.counts.train_single = static_cast<int>(singles.size());
  ds.train = singles;
  for (const auto& s : singles) ds.train.push_back(mirror(s));
  ds.counts.train_instances = static_cast<int>(ds.train.size());
  return ds;
}

std::vector<proxemics::FeatureVector> atl_training_domain(const SocNavDataset& ds) {
  std::vector<proxemics::FeatureVector> out;
  out.reserve(ds.dev.size());
  for (const auto& item : ds.dev) out.push_back(item_features(item));
  return out;
}

std::string describe(const SocNavCounts& c) {
  std::ostringstream o;
  o << "SocNav1: " << c.raw_lines << " raw lines, dev " << c.dev_lines << ", test " << c.test_lines
    << ", training " << c.train_lines << " (raw minus dev minus test";
  if (c.split_lines_not_in_raw > 0) o << "; " << c.split_lines_not_in_raw << " split lines NOT found in raw";
  o << "); one human and no links: training " << c.train_single << " -> " << c.train_instances
    << " with mirrors, dev " << c.dev_single << ", test " << c.test_single;
  return o.str();
}

}  // namespace proxbase::learn

// EDS / DCF -> the drive data of robot.yaml (drive_eds.hpp).
#include "proxbase/control/drive_eds.hpp"

#include <boost/property_tree/ini_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "proxbase/firmware_if/pdo_layout.hpp"

namespace proxbase::control {
namespace {

namespace pt = boost::property_tree;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

const pt::ptree* section(const pt::ptree& ini, const std::string& name) {
  for (const auto& [key, child] : ini) {
    if (lower(key) == lower(name)) return &child;
  }
  return nullptr;
}

std::optional<std::string> entry(const pt::ptree* sec, const std::string& name) {
  if (sec == nullptr) return std::nullopt;
  for (const auto& [key, child] : *sec) {
    if (lower(key) == lower(name)) {
      std::string v = trim(child.data());
      if (!v.empty()) return v;
    }
  }
  return std::nullopt;
}

std::string hex8(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08" PRIX32, v);
  return b;
}

std::uint32_t number(const std::string& path, const std::string& where, const std::string& text) {
  std::size_t used = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(text, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || v > 0xFFFFFFFFull) {
    throw std::runtime_error(path + ": " + where + " = '" + text + "' is not a 32-bit number");
  }
  return static_cast<std::uint32_t>(v);
}

namespace fw = firmware_if;

// The mapping of PDO `base + k` as the file gives it (DCF ParameterValue first).
fw::PdoMap read_mapping(const pt::ptree& ini, const std::string& path, unsigned index, EdsDriveData& d) {
  char name[16];
  const auto value = [&](unsigned sub) -> std::optional<std::uint32_t> {
    std::snprintf(name, sizeof name, "%04Xsub%u", index, sub);
    const pt::ptree* s = section(ini, name);
    for (const char* key : {"ParameterValue", "DefaultValue"}) {
      if (auto v = entry(s, key)) {
        const std::uint32_t n = number(path, std::string("[") + name + "] " + key, *v);
        d.read.push_back(std::string("[") + name + "] " + key + " = " + hex8(n));
        return n;
      }
    }
    return std::nullopt;
  };
  fw::PdoMap m;
  const auto count = value(0);
  const unsigned n = count ? std::min<std::uint32_t>(*count, fw::kMaxPdoEntries) : fw::kMaxPdoEntries;
  for (unsigned sub = 1; sub <= n; ++sub) {
    const auto v = value(sub);
    if (!v || *v == 0) {
      if (!count) break;  // no count given: the leading non-zero entries
      continue;
    }
    m.entries[m.count++] = fw::PdoEntry::from_mapping_value(*v);
  }
  return m;
}

bool maps(const fw::PdoMap& m, std::uint16_t index) {
  for (const auto& e : m.used()) {
    if (e.index == index) return true;
  }
  return false;
}

// A fixed mapping: the layout keys from the file's mapping objects.
void read_fixed_layout(const pt::ptree& ini, const std::string& path, EdsDriveData& d) {
  fw::PdoSet from_rpdo, from_tpdo, rpdo, tpdo;
  for (int k = 0; k < fw::kMaxPdos; ++k) {
    from_rpdo.pdo[static_cast<std::size_t>(k)] = read_mapping(ini, path, 0x1600u + static_cast<unsigned>(k), d);
    from_tpdo.pdo[static_cast<std::size_t>(k)] = read_mapping(ini, path, 0x1A00u + static_cast<unsigned>(k), d);
  }
  for (const fw::PdoMap& m : from_rpdo.pdo) {
    if (m.count == 2 && maps(m, fw::od::kControlword) && maps(m, fw::od::kTargetVelocity)) {
      rpdo.pdo[static_cast<std::size_t>(&m - from_rpdo.pdo.data())] = m;
      break;
    }
  }
  int feedback = -1;
  for (int k = 0; k < fw::kMaxPdos && feedback < 0; ++k) {
    const fw::PdoMap& m = from_tpdo.pdo[static_cast<std::size_t>(k)];
    if (maps(m, fw::od::kStatusword) && maps(m, fw::od::kVelocityActualValue)) feedback = k;
  }
  if (feedback >= 0) {
    tpdo.pdo[static_cast<std::size_t>(feedback)] = from_tpdo.pdo[static_cast<std::size_t>(feedback)];
    if (!maps(tpdo.pdo[static_cast<std::size_t>(feedback)], fw::od::kPositionActualValue)) {
      for (int k = 0; k < fw::kMaxPdos; ++k) {
        if (maps(from_tpdo.pdo[static_cast<std::size_t>(k)], fw::od::kPositionActualValue)) {
          tpdo.pdo[static_cast<std::size_t>(k)] = from_tpdo.pdo[static_cast<std::size_t>(k)];
          break;
        }
      }
    }
  }
  const std::string r = fw::validate_pdo_set(rpdo, fw::PdoDirection::kRpdo);
  const std::string t = fw::validate_pdo_set(tpdo, fw::PdoDirection::kTpdo);
  if (r.empty()) {
    d.rpdo_layout = fw::format_pdo_set(rpdo);
  } else {
    d.missing.push_back("a fixed RPDO mapping (0x1600..0x1603) usable as rpdo_layout: " + r +
                        " (rpdo_layout left at the default: set it by hand)");
  }
  if (t.empty()) {
    d.tpdo_layout = fw::format_pdo_set(tpdo);
  } else {
    d.missing.push_back("a fixed TPDO mapping (0x1A00..0x1A03) usable as tpdo_layout: " + t +
                        " (tpdo_layout left at the default: set it by hand)");
  }
}

}  // namespace

EdsDriveData read_drive_eds(const std::string& path) {
  pt::ptree ini;
  try {
    pt::read_ini(path, ini);
  } catch (const pt::ini_parser_error& e) {
    throw std::runtime_error(path + ": not a readable EDS/DCF (INI): " + e.message() +
                             (e.line() > 0 ? " (line " + std::to_string(e.line()) + ")" : ""));
  }
  EdsDriveData d;
  const pt::ptree* info = section(ini, "DeviceInfo");
  d.vendor_name = entry(info, "VendorName").value_or("");
  d.product_name = entry(info, "ProductName").value_or("");

  // A DCF's configured value first, then the EDS default; then [DeviceInfo] where given.
  const auto value = [&](const std::string& sec, const char* fallback_key, std::uint32_t& out) {
    const pt::ptree* s = section(ini, sec);
    for (const char* key : {"ParameterValue", "DefaultValue"}) {
      if (auto v = entry(s, key)) {
        out = number(path, "[" + sec + "] " + key, *v);
        d.read.push_back("[" + sec + "] " + key + " = " + hex8(out));
        return;
      }
    }
    if (fallback_key != nullptr) {
      if (auto v = entry(info, fallback_key)) {
        out = number(path, std::string("[DeviceInfo] ") + fallback_key, *v);
        d.read.push_back(std::string("[DeviceInfo] ") + fallback_key + " = " + hex8(out));
        return;
      }
    }
    d.missing.push_back("[" + sec + "] DefaultValue" +
                        (fallback_key != nullptr ? std::string(" (nor [DeviceInfo] ") + fallback_key + ")" : ""));
  };
  value("1000", nullptr, d.device_type);
  value("1018sub1", "VendorNumber", d.vendor_id);
  value("1018sub2", "ProductNumber", d.product_code);

  for (const char* sec : {"1600sub1", "1A00sub1", "1A01sub1", "1601sub1", "1602sub1", "1603sub1",
                          "1A02sub1", "1A03sub1"}) {
    const bool reported = std::string_view(sec) == "1600sub1" || std::string_view(sec) == "1A00sub1" ||
                          std::string_view(sec) == "1A01sub1";
    const auto access = entry(section(ini, sec), "AccessType");
    if (!access) {
      if (reported) d.missing.push_back(std::string("[") + sec + "] AccessType");
      continue;
    }
    d.read.push_back(std::string("[") + sec + "] AccessType = " + *access);
    const std::string a = lower(*access);
    if (a == "ro" || a == "const") d.pdo_mapping = "verify";
  }
  if (d.pdo_mapping == "verify") read_fixed_layout(ini, path, d);
  return d;
}

std::string drive_data_yaml(const EdsDriveData& d, const std::vector<std::string>& sides,
                            const std::string& source) {
  std::string y = "# drive data from " + source;
  if (!d.vendor_name.empty() || !d.product_name.empty()) y += " (" + d.vendor_name + " " + d.product_name + ")";
  y += "\n# (proxbase drives import; 0 = not in the file, not checked)\ndrives:\n";
  for (const std::string& side : sides) {
    y += "  " + side + ":\n";
    y += "    device_type: " + hex8(d.device_type) + "\n";
    y += "    vendor_id: " + hex8(d.vendor_id) + "\n";
    y += "    product_code: " + hex8(d.product_code) + "\n";
    y += "    pdo_mapping: " + d.pdo_mapping + "\n";
    y += "    rpdo_layout: '" + d.rpdo_layout + "'\n";
    y += "    tpdo_layout: '" + d.tpdo_layout + "'\n";
  }
  return y;
}

}  // namespace proxbase::control

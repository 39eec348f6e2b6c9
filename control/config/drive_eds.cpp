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

  for (const char* sec : {"1600sub1", "1A00sub1", "1A01sub1"}) {
    const auto access = entry(section(ini, sec), "AccessType");
    if (!access) {
      d.missing.push_back(std::string("[") + sec + "] AccessType");
      continue;
    }
    d.read.push_back(std::string("[") + sec + "] AccessType = " + *access);
    const std::string a = lower(*access);
    if (a == "ro" || a == "const") d.pdo_mapping = "verify";
  }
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
  }
  return y;
}

}  // namespace proxbase::control

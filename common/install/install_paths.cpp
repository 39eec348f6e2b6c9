#include "proxbase/common/install_paths.hpp"

#include <system_error>

namespace proxbase::install {
namespace fs = std::filesystem;

namespace {

Paths source_tree() {
  Paths p;
  p.installed = false;
  p.config_dir = fs::path(PROXBASE_SOURCE_TREE) / "config";
  p.data_dir = PROXBASE_SOURCE_TREE;
  p.state_dir = ".";
  return p;
}

}  // namespace

fs::path Paths::dds_config() const {
  // Installed: the robot's network configuration (conffile); source tree: loopback (tests).
  return installed ? config_dir / "cyclonedds.xml" : config_dir / "dds" / "cyclonedds_loopback.xml";
}

fs::path Paths::web_root() const {
  return installed ? data_dir / "web" : data_dir / "companion" / "web";
}

Paths paths_for_executable(const fs::path& exe) {
  std::error_code ec;
  const fs::path bin = exe.parent_path();
  const fs::path prefix = bin.parent_path();
  if (bin.filename() != "bin" ||
      !fs::is_regular_file(prefix / "share" / "proxbase" / "models" / "default.pxbm", ec)) {
    return source_tree();
  }
  const fs::path root = prefix.filename() == "usr" ? prefix.parent_path() : prefix;
  Paths p;
  p.installed = true;
  p.config_dir = root / "etc" / "proxbase";
  p.data_dir = prefix / "share" / "proxbase";
  p.state_dir = root / "var" / "lib" / "proxbase";
  return p;
}

bool is_valid_person_id(std::string_view id) noexcept {
  if (id.empty() || id.size() > 32) return false;
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::optional<fs::path> person_model(const fs::path& people_dir, std::string_view person_id) {
  if (people_dir.empty() || !is_valid_person_id(person_id)) return std::nullopt;
  return people_dir / std::string(person_id) / "model.pxbm";
}

const Paths& paths() {
  static const Paths resolved = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? source_tree() : paths_for_executable(exe);
  }();
  return resolved;
}

}  // namespace proxbase::install

// Where proxbase's files are: the installed layout (the Debian package) or the source tree (a
// build directory). Non-RT (reads /proc/self/exe once); the defaults of every executable's
// path options come from here, so no default points into the source tree on a robot.
//
// Installed: the executable is <prefix>/bin/<name> and <prefix>/share/proxbase/models/default.pxbm
// exists. The file-system root is <prefix>/.. when <prefix> ends in "usr" ("/usr" -> "/", an
// extracted package "<tmp>/usr" -> "<tmp>"), else <prefix>; configuration is <root>/etc/proxbase,
// state <root>/var/lib/proxbase, read-only data <prefix>/share/proxbase. So `dpkg-deb -x` into a
// temporary root gives a self-consistent tree whose defaults point into that root.
// Otherwise (a build tree, a test binary): the source tree's config/, models/, data/ and
// companion/web, and the working directory for state.
#pragma once

#include <filesystem>
#include <optional>
#include <string_view>

namespace proxbase::install {

struct Paths {
  bool installed = false;
  std::filesystem::path config_dir;  // robot.yaml, cyclonedds.xml, pki/
  std::filesystem::path data_dir;    // models/default.pxbm, data/*.json|csv, web/
  std::filesystem::path state_dir;   // preferences.db, people/<id>/model.pxbm, companion/
  std::filesystem::path robot_config() const { return config_dir / "robot.yaml"; }
  std::filesystem::path dds_config() const;  // the DDS configuration the tools join with
  std::filesystem::path general_model() const { return data_dir / "models" / "default.pxbm"; }
  std::filesystem::path questions() const { return data_dir / "data" / "questions.json"; }
  std::filesystem::path atl_training_domain() const {
    return data_dir / "data" / "atl_training_domain.csv";
  }
  std::filesystem::path web_root() const;
  std::filesystem::path store() const { return state_dir / "preferences.db"; }
  std::filesystem::path people_dir() const { return state_dir / "people"; }
};

// A person's own model: <people_dir>/<person_id>/model.pxbm (what `proxbase personalize` writes
// and the daemon loads when PersonPose names that person). Empty when the id cannot name a
// folder safely: ids are 1..32 of [A-Za-z0-9_-], so no id reaches outside people_dir.
inline constexpr const char* kPersonIdRule = "1 to 32 letters, digits, '_' or '-'";
bool is_valid_person_id(std::string_view id) noexcept;
std::optional<std::filesystem::path> person_model(const std::filesystem::path& people_dir,
                                                  std::string_view person_id);

// Resolved once per process (thread-safe static).
const Paths& paths();
// The rule above for a given executable path (tests).
Paths paths_for_executable(const std::filesystem::path& exe);

}  // namespace proxbase::install

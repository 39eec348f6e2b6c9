#include "proxbase/common/install_paths.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace fs = std::filesystem;
namespace pi = proxbase::install;

namespace {

fs::path fake_root(const std::string& name) {
  const fs::path root = fs::temp_directory_path() / ("proxbase_paths_" + std::to_string(::getpid())) / name;
  fs::remove_all(root);
  fs::create_directories(root / "usr" / "bin");
  fs::create_directories(root / "usr" / "share" / "proxbase" / "models");
  std::ofstream(root / "usr" / "share" / "proxbase" / "models" / "default.pxbm") << "model";
  return root;
}

}  // namespace

TEST(InstallPaths, an_extracted_package_points_every_default_into_its_own_root) {
  const fs::path root = fake_root("extracted");
  const pi::Paths p = pi::paths_for_executable(root / "usr" / "bin" / "proxbased");
  EXPECT_TRUE(p.installed);
  EXPECT_EQ(p.robot_config(), root / "etc" / "proxbase" / "robot.yaml");
  EXPECT_EQ(p.dds_config(), root / "etc" / "proxbase" / "cyclonedds.xml");
  EXPECT_EQ(p.general_model(), root / "usr" / "share" / "proxbase" / "models" / "default.pxbm");
  EXPECT_EQ(p.atl_training_domain(), root / "usr" / "share" / "proxbase" / "data" / "atl_training_domain.csv");
  EXPECT_EQ(p.web_root(), root / "usr" / "share" / "proxbase" / "web");
  EXPECT_EQ(p.store(), root / "var" / "lib" / "proxbase" / "preferences.db");
  EXPECT_EQ(p.people_dir(), root / "var" / "lib" / "proxbase" / "people");
}

TEST(InstallPaths, usr_maps_to_the_file_system_root) {
  // The rule for /usr/bin, checked on the path alone: /usr's parent is "/".
  const fs::path root = fake_root("slash");
  const pi::Paths p = pi::paths_for_executable(root / "usr" / "bin" / "proxbase");
  EXPECT_EQ(p.config_dir.parent_path().parent_path(), root);
}

TEST(InstallPaths, a_build_tree_executable_uses_the_source_tree) {
  const pi::Paths p = pi::paths_for_executable("/tmp/somewhere/build/app/proxbased");
  EXPECT_FALSE(p.installed);
  EXPECT_TRUE(fs::exists(p.robot_config())) << p.robot_config();
  EXPECT_TRUE(fs::exists(p.general_model())) << p.general_model();
  EXPECT_TRUE(fs::exists(p.questions())) << p.questions();
  EXPECT_TRUE(fs::exists(p.atl_training_domain())) << p.atl_training_domain();
  EXPECT_TRUE(fs::exists(p.web_root() / "index.html")) << p.web_root();
  EXPECT_TRUE(fs::exists(p.dds_config())) << p.dds_config();
  // A bin folder without proxbase's data beside it is not an installation either.
  EXPECT_FALSE(pi::paths_for_executable("/tmp/nothing-here/bin/proxbased").installed);
}

TEST(InstallPaths, a_person_id_never_names_a_folder_outside_the_people_dir) {
  for (const char* bad : {"", "..", "../etc", "a/b", "a b", ".hidden", "x\n",
                          "abcdefghijklmnopqrstuvwxyz0123456"}) {
    EXPECT_FALSE(pi::is_valid_person_id(bad)) << bad;
    EXPECT_FALSE(pi::person_model("/var/lib/proxbase/people", bad)) << bad;
  }
  EXPECT_EQ(*pi::person_model("/var/lib/proxbase/people", "alice_2-b"),
            fs::path("/var/lib/proxbase/people/alice_2-b/model.pxbm"));
  EXPECT_FALSE(pi::person_model("", "alice")) << "no people dir: no own models";
}

// SocNav1 loader: the counts docs/design.md §5 states as facts, mirroring, and error messages.
#include "proxbase/learn/socnav1.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace pl = proxbase::learn;
namespace pp = proxbase::proxemics;

namespace {

const pl::SocNavDataset* dataset() {
  static const pl::SocNavDataset* ds = [] () -> const pl::SocNavDataset* {
    const auto dir = pl::resolve_socnav1_dir();
    if (!std::filesystem::is_directory(dir / "raw_data")) return nullptr;
    return new pl::SocNavDataset(pl::load_socnav1(dir));
  }();
  return ds;
}

#define REQUIRE_SOCNAV1()                                                                    \
  if (dataset() == nullptr) {                                                                \
    GTEST_SKIP() << "SocNav1 not found at " << pl::resolve_socnav1_dir()                     \
                 << " (set SOCNAV1_DIR to run the data-set tests)";                          \
  }

}  // namespace

TEST(SocNav1Loader, reconstructs_the_official_split_counts) {
  REQUIRE_SOCNAV1();
  const auto& c = dataset()->counts;
  EXPECT_EQ(c.raw_lines, 9280);
  EXPECT_EQ(c.dev_lines, 556);
  EXPECT_EQ(c.test_lines, 556);
  EXPECT_EQ(c.split_lines_not_in_raw, 0);
  EXPECT_EQ(c.train_lines, 8168);
  EXPECT_EQ(c.train_single, 650);
  EXPECT_EQ(c.train_instances, 1300);
  EXPECT_EQ(c.dev_single, 44);
  EXPECT_EQ(c.test_single, 49);
  EXPECT_EQ(dataset()->train.size(), 1300u);
  EXPECT_EQ(dataset()->dev.size(), 44u);
  EXPECT_EQ(dataset()->test.size(), 49u);
}

TEST(SocNav1Loader, every_filtered_item_yields_valid_features) {
  REQUIRE_SOCNAV1();
  for (const auto* split : {&dataset()->train, &dataset()->dev, &dataset()->test}) {
    for (const auto& item : *split) {
      const pp::FeatureVector f = pl::item_features(item);
      for (float v : f) EXPECT_TRUE(std::isfinite(v)) << item.source_file << ":" << item.source_line;
    }
  }
}

TEST(SocNav1Loader, mirrored_half_is_the_left_right_mirror_of_the_first) {
  REQUIRE_SOCNAV1();
  const auto& train = dataset()->train;
  const std::size_t n = train.size() / 2;
  for (std::size_t i = 0; i < n; i += 37) {
    const auto& a = train[i];
    const auto& m = train[i + n];
    EXPECT_FALSE(a.mirrored);
    EXPECT_TRUE(m.mirrored);
    EXPECT_EQ(a.identifier, m.identifier);
    EXPECT_EQ(a.score, m.score);
    EXPECT_DOUBLE_EQ(m.humans[0].x_cm, -a.humans[0].x_cm);
    EXPECT_DOUBLE_EQ(m.humans[0].y_cm, a.humans[0].y_cm);
    const double o = a.humans[0].orientation_deg;
    EXPECT_DOUBLE_EQ(m.humans[0].orientation_deg, o == 180.0 || o == -180.0 ? 180.0 : -o);
    ASSERT_EQ(a.room_cm.size(), m.room_cm.size());
    EXPECT_DOUBLE_EQ(m.room_cm[1][0], -a.room_cm[1][0]);
    // Features: sines flip sign, west and east swap, the rest is unchanged.
    const auto fa = pl::item_features(a);
    const auto fm = pl::item_features(m);
    using F = pp::Feature;
    auto at = [](const pp::FeatureVector& v, F k) { return v[static_cast<int>(k)]; };
    EXPECT_NEAR(at(fm, F::kHrSin), -at(fa, F::kHrSin), 1e-5);
    EXPECT_NEAR(at(fm, F::kOSin), -at(fa, F::kOSin), 1e-5);
    EXPECT_NEAR(at(fm, F::kHrCos), at(fa, F::kHrCos), 1e-5);
    EXPECT_NEAR(at(fm, F::kHW), at(fa, F::kHE), 1e-5);
    EXPECT_NEAR(at(fm, F::kRE), at(fa, F::kRW), 1e-5);
    EXPECT_NEAR(at(fm, F::kArea), at(fa, F::kArea), 1e-4);
  }
}

TEST(SocNav1Loader, mirror_of_a_hand_made_item) {
  pl::SocNavItem it;
  it.humans = {{1, 30.0, -50.0, 90.0}};
  it.objects = {{2, -10.0, 5.0, -180.0}};
  it.room_cm = {{-100, -100}, {200, -100}, {200, 100}, {-100, 100}, {-100, -100}};
  const auto m = pl::mirror(it);
  EXPECT_DOUBLE_EQ(m.humans[0].x_cm, -30.0);
  EXPECT_DOUBLE_EQ(m.humans[0].y_cm, -50.0);
  EXPECT_DOUBLE_EQ(m.humans[0].orientation_deg, -90.0);
  EXPECT_DOUBLE_EQ(m.objects[0].orientation_deg, 180.0);  // stays in (-180, 180]
  EXPECT_DOUBLE_EQ(m.room_cm[1][0], -200.0);
  EXPECT_TRUE(m.mirrored);
}

TEST(SocNav1Loader, malformed_line_error_names_file_and_line) {
  const auto path = std::filesystem::temp_directory_path() / "proxbase_socnav_bad.json";
  {
    std::ofstream o(path);
    o << R"({"score": 5, "identifier": "x", "room": [], "links": [], "objects": [], "humans": []})" << "\n";
    o << R"({"score": 5, "identifier": "x", "room": [[1,2]], "links": [], "objects": []})" << "\n";
  }
  try {
    pl::read_socnav_file(path);
    FAIL() << "expected an error";
  } catch (const pl::SocNavError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ":2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("humans"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(SocNav1Loader, refuses_ids_that_are_not_integers_in_range) {
  // Found by fuzzing (UBSan float-cast-overflow): an id of 1e300 was cast to int.
  const std::string head = R"({"score": 5, "identifier": "x", "room": [], "objects": [], )";
  for (const std::string& line :
       {head + R"("links": [], "humans": [{"id": 1e300, "xPos": 0, "yPos": 1, "orientation": 0}]})",
        head + R"("links": [], "humans": [{"id": 1.5, "xPos": 0, "yPos": 1, "orientation": 0}]})",
        head + R"("links": [[-1e300, 2, "interact"]], "humans": []})",
        head + R"("links": [[1, 3000000000, "interact"]], "humans": []})"}) {
    try {
      pl::parse_socnav_line(line, "f.json", 3);
      ADD_FAILURE() << "accepted " << line;
    } catch (const pl::SocNavError& e) {
      EXPECT_NE(std::string(e.what()).find("f.json:3: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("is not an integer id"), std::string::npos) << e.what();
    }
  }
  const auto ok = pl::parse_socnav_line(
      head + R"("links": [[1, 2, "interact"]], "humans": [{"id": 2.0, "xPos": 0, "yPos": 1, )"
             R"("orientation": 0}]})",
      "f.json", 4);
  EXPECT_EQ(ok.humans.at(0).id, 2);
  EXPECT_EQ(ok.links.at(0).b, 2);
}

TEST(SocNav1Loader, data_dir_resolution_prefers_flag_then_environment) {
  EXPECT_EQ(pl::resolve_socnav1_dir("/some/flag/dir"), std::filesystem::path("/some/flag/dir"));
  ::setenv("SOCNAV1_DIR", "/from/env", 1);
  EXPECT_EQ(pl::resolve_socnav1_dir(), std::filesystem::path("/from/env"));
  ::unsetenv("SOCNAV1_DIR");
  EXPECT_EQ(pl::resolve_socnav1_dir(), std::filesystem::path(PROXBASE_DEFAULT_SOCNAV1_DIR));
}

#include "proxbase/personalize/samplers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "proxbase/learn/socnav1.hpp"

#include "proxbase/personalize/scenario.hpp"
#include "proxbase/personalize/stats.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;

namespace {

// Stand-in for SocNav1 dev scenarios where the loader is not needed: robots mostly far and in
// front in small rooms (the test only needs a domain distinct from the generated pool).
std::vector<pr::FeatureVector> synthetic_training_domain(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<pr::FeatureVector> out;
  for (int i = 0; i < 60; ++i) {
    const auto base = pp::rectangular_room_scene(-2, -2, 2, 2, {0, 0}, 0);
    pr::FeatureVector f{};
    const double bearing = (u(rng) - 0.5) * 1.0;  // within +-29 deg
    if (pr::compute_features(pp::scene_on_ray(base, bearing, 1.2 + 0.6 * u(rng)), f) ==
        pr::FeatureStatus::kOk)
      out.push_back(f);
  }
  return out;
}

pp::AtlSampler make_atl(std::uint64_t seed) {
  pp::AtlSampler::Options o;
  o.seed = seed;
  const auto room = pp::rectangular_room_scene(-3, -3, 4, 3, {0.5, 0.0}, 0.2);
  return pp::AtlSampler(room, synthetic_training_domain(3), o);
}

}  // namespace

TEST(RandomSampler, bearings_are_uniform_over_the_range) {
  pp::RandomSampler rs({}, 42);
  const auto b = rs.next_batch(4000);
  const double lo = -M_PI / 2, hi = M_PI / 2;
  for (double v : b) {
    EXPECT_GE(v, lo);
    EXPECT_LE(v, hi);
  }
  // KS critical value at alpha = 0.01: 1.628 / sqrt(n).
  EXPECT_LT(pp::ks_statistic_uniform(b, lo, hi), 1.628 / std::sqrt(4000.0));
}

TEST(RandomSampler, same_seed_same_bearings) {
  pp::RandomSampler a({}, 7), b({}, 7), c({}, 8);
  const auto x = a.next_batch(10);
  EXPECT_EQ(x, b.next_batch(10));
  EXPECT_NE(x, c.next_batch(10));
}

TEST(AtlSampler, picks_bearings_of_the_generated_pool_in_distinct_groups) {
  auto atl = make_atl(1);
  const auto batch = atl.next_batch(6);
  ASSERT_EQ(batch.size(), 6u);
  std::vector<int> groups;
  for (double b : batch) {
    const auto it = std::find_if(atl.pool().begin(), atl.pool().end(),
                                 [&](const auto& c) { return c.bearing_rad == b; });
    ASSERT_NE(it, atl.pool().end()) << "bearing " << b << " is not a generated candidate";
    groups.push_back(it->group);
    EXPECT_GE(b, -M_PI / 2);
    EXPECT_LE(b, M_PI / 2);
  }
  std::sort(groups.begin(), groups.end());
  EXPECT_EQ(std::unique(groups.begin(), groups.end()), groups.end());
}

TEST(AtlSampler, prefers_scenarios_unlike_the_training_domain) {
  auto atl = make_atl(2);
  // The training domain is front-facing (|bearing| < 29 deg): ATL goes to the sides.
  for (double b : atl.next_batch(5)) EXPECT_GT(std::abs(b), 0.5) << b;
}

TEST(AtlSampler, deterministic_with_seed_and_retrains_on_observe) {
  auto a = make_atl(5), b = make_atl(5);
  const auto first = a.next_batch(4);
  EXPECT_EQ(first, b.next_batch(4));
  std::vector<pp::LabelledTrial> labelled;
  for (const auto& c : a.pool())
    if (std::abs(c.bearing_rad - first[0]) < 0.2) labelled.push_back({c.bearing_rad, 1.0, c.features});
  const double p_before = [&] {
    for (const auto& c : a.pool()) {
      if (c.bearing_rad == first[0]) return c.p_application;
    }
    return -1.0;
  }();
  a.observe(labelled);
  b.observe(labelled);
  EXPECT_EQ(a.next_batch(4), b.next_batch(4));
  for (const auto& c : a.pool()) {
    if (c.bearing_rad == first[0]) {
      EXPECT_LT(c.p_application, p_before);
    }
  }
}

TEST(Stats, paired_t_test_and_spearman_match_known_values) {
  // Differences -2..-6: mean -4, sd 1.5811, t = -4 / (1.5811 / sqrt 5) = -5.6569, df 4,
  // lower-tailed p = 0.00241 (scipy.stats.ttest_rel(..., alternative='less'))
  const std::vector<double> a = {1, 2, 3, 4, 5}, b = {3, 5, 7, 9, 11};
  const auto t = pp::paired_t_test_lower(a, b);
  EXPECT_NEAR(t.t, -5.6569, 1e-3);
  EXPECT_EQ(t.df, 4);
  EXPECT_NEAR(t.p_lower, 0.00241, 2e-5);
  const auto s = pp::spearman({1, 2, 3, 4, 5}, {5, 6, 7, 8, 7});
  EXPECT_NEAR(s.r, 0.8207826816681233, 1e-9);  // scipy.stats.spearmanr
  EXPECT_DOUBLE_EQ(pp::ks_statistic_two_sample({1, 2, 3}, {1, 2, 3}), 0.0);
  EXPECT_DOUBLE_EQ(pp::ks_statistic_two_sample({0, 1}, {2, 3}), 1.0);
}

namespace {

std::filesystem::path domain_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("proxbase_domain_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path;
}

std::string header() {
  std::string h;
  for (int i = 0; i < proxbase::proxemics::kFeatureCount; ++i) {
    h += (i > 0 ? "," : "") + std::string(proxbase::proxemics::kFeatureNames[static_cast<std::size_t>(i)]);
  }
  return h;
}

}  // namespace

TEST(AtlTrainingDomainFile, round_trips_every_float_exactly_with_its_attribution) {
  std::vector<proxbase::proxemics::FeatureVector> rows(3);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t k = 0; k < rows[r].size(); ++k) rows[r][k] = 0.1f * static_cast<float>(k) - 1.0f / (3.0f + static_cast<float>(r));
  }
  const auto path = domain_file("round_trip.csv", "");
  proxbase::personalize::save_training_domain(rows, path, "Derived from SocNav1 (CC BY 4.0)\nsecond line");
  const auto back = proxbase::personalize::load_training_domain(path);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) EXPECT_EQ(back[r], rows[r]);
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "# Derived from SocNav1 (CC BY 4.0)");
}

TEST(AtlTrainingDomainFile, a_bad_file_is_refused_naming_the_line) {
  namespace pp = proxbase::personalize;
  const std::string row13 = "1,2,3,4,5,6,7,8,9,10,11,12,13";
  const struct {
    const char* name;
    std::string text;
    std::string expected;
  } cases[] = {
      {"no_header.csv", row13 + ",14\n", ":1: header is not the 14 feature names"},
      {"short_row.csv", header() + "\n" + row13 + "\n", ":2: 13 columns, expected 14"},
      {"nan.csv", header() + "\n" + row13 + ",nan\n", ":2: column 14 ('nan') is not a finite number"},
      {"text.csv", "# c\n" + header() + "\n" + row13 + ",x\n", ":3: column 14 ('x')"},
      {"empty.csv", "# only a comment\n", "no rows"},
  };
  for (const auto& c : cases) {
    const auto path = domain_file(c.name, c.text);
    try {
      pp::load_training_domain(path);
      ADD_FAILURE() << c.name << " was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << c.name << ": " << e.what();
    }
  }
  EXPECT_THROW(pp::load_training_domain("/nonexistent/atl.csv"), std::runtime_error);
}

TEST(AtlTrainingDomainFile, the_installed_file_is_the_dev_split_of_socnav1) {
  const auto rows = proxbase::personalize::load_training_domain(PROXBASE_SOURCE_DIR "/data/atl_training_domain.csv");
  EXPECT_EQ(rows.size(), 44u);  // the single-person dev scenarios, as the sampler reads them
  const auto root = proxbase::learn::resolve_socnav1_dir("");
  if (!std::filesystem::exists(root / "splits")) {
    GTEST_SKIP() << "SocNav1 not found at " << root << " (set SOCNAV1_DIR): only the file's shape was checked";
  }
  const auto fresh = proxbase::learn::atl_training_domain(proxbase::learn::load_socnav1(root));
  ASSERT_EQ(fresh.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(fresh[i], rows[i]) << "row " << i;
}

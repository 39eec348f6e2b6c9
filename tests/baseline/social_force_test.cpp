// The social-force baseline (learning/baseline/): the model's behaviour, the GA fit on a problem
// with known parameters, determinism, the parameter file, and a short fit on SocNav1 (skipped
// when the data set is absent).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "proxbase/baseline/fit.hpp"
#include "proxbase/baseline/social_force.hpp"
#include "proxbase/learn/evaluate.hpp"
#include "proxbase/learn/socnav1.hpp"

namespace {

namespace pb = proxbase::baseline;
namespace pl = proxbase::learn;
namespace pp = proxbase::proxemics;
using pb::SfmParam;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// A square room of side `side` m centred on (cx, cy).
pp::RoomPolygon square(double cx, double cy, double side) {
  pp::RoomPolygon r;
  const double h = side / 2;
  r.vertices[0] = {cx - h, cy - h};
  r.vertices[1] = {cx + h, cy - h};
  r.vertices[2] = {cx + h, cy + h};
  r.vertices[3] = {cx - h, cy + h};
  r.count = 4;
  return r;
}

// Robot at the origin facing -y (SocNav1's), a person `d` m in front of it facing the robot.
pp::Scene facing_scene(double d, const pp::RoomPolygon& room) {
  pp::Scene s;
  s.person = {0.0, -d};
  s.person_orientation = M_PI;  // faces +y, towards the robot
  s.robot = {0.0, 0.0};
  s.room = room;
  return s;
}

pb::SocialForceParams params(double c0, double ap, double bp, double lambda, double aw, double bw) {
  pb::SocialForceParams p;
  p.values = {c0, ap, bp, lambda, aw, bw};
  return p;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("proxbase_baseline_test_" + std::to_string(::getpid()) + "_" + name);
}

// Items whose scores the model with `truth` gives exactly: distances, bearings and wall
// distances spread over SocNav1's ranges.
pl::Examples synthetic_items(const pb::SocialForceParams& truth, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(0.3, 4.0), bearing(-M_PI, M_PI), wall(0.05, 3.0);
  pl::Examples e;
  e.x = Eigen::MatrixXd::Zero(pp::kFeatureCount, n);
  e.y.resize(n);
  for (int i = 0; i < n; ++i) {
    const double b = bearing(rng);
    e.x(static_cast<int>(pp::Feature::kHrDist), i) = dist(rng);
    e.x(static_cast<int>(pp::Feature::kHrSin), i) = std::sin(b);
    e.x(static_cast<int>(pp::Feature::kHrCos), i) = std::cos(b);
    e.x(static_cast<int>(pp::Feature::kOCos), i) = 1.0;
    for (int k = static_cast<int>(pp::Feature::kHN); k <= static_cast<int>(pp::Feature::kRE); ++k) e.x(k, i) = wall(rng);
    e.x(static_cast<int>(pp::Feature::kArea), i) = 36.0;
    e.identifiers.push_back("synthetic " + std::to_string(i));
  }
  e.y = pb::social_force_scores(truth, e.x);
  return e;
}

// ---- the model ----------------------------------------------------------------------------

TEST(SocialForceModel, ScoreIsTheClosedFormOfTheHeaderFormula) {
  const auto p = params(90, 120, 0.7, 0.4, 30, 0.25);
  const pb::SfmGeometry g{1.1, 0.2, 0.6};
  const double w = 0.4 + 0.6 * 0.5 * (1.0 + 0.2);
  const double person = 120 * w * std::exp(-1.1 / 0.7);
  const double wall = 30 * std::exp(-0.6 / 0.25);
  const pb::SfmTerms t = pb::social_force_terms(p, g);
  EXPECT_NEAR(t.person, person, 1e-12);
  EXPECT_NEAR(t.wall, wall, 1e-12);
  EXPECT_NEAR(t.score, 90 - person - wall, 1e-12);
}

TEST(SocialForceModel, GeometryIsReadFromTheFeaturesWithTheNearestWallOfEither) {
  pp::FeatureVector f{};
  f[static_cast<int>(pp::Feature::kHrDist)] = 1.5F;
  f[static_cast<int>(pp::Feature::kHrCos)] = -0.5F;
  for (int k = static_cast<int>(pp::Feature::kHN); k <= static_cast<int>(pp::Feature::kRE); ++k) f[k] = 2.0F;
  f[static_cast<int>(pp::Feature::kRW)] = 0.25F;  // the robot's west wall is the nearest
  const pb::SfmGeometry g = pb::sfm_geometry(f);
  EXPECT_DOUBLE_EQ(g.distance, 1.5);
  EXPECT_DOUBLE_EQ(g.cos_bearing, -0.5);
  EXPECT_DOUBLE_EQ(g.wall_distance, 0.25);
  f[static_cast<int>(pp::Feature::kHS)] = 0.125F;  // now the person's south wall
  EXPECT_DOUBLE_EQ(pb::sfm_geometry(f).wall_distance, 0.125);
}

TEST(SocialForceModel, DiscomfortGrowsAsThePersonGetsCloser) {
  const auto p = pb::SocialForceParams::starting();
  const auto room = square(0.0, -2.0, 12.0);
  double previous = -1.0;
  for (double d = 4.0; d >= 0.3; d -= 0.1) {
    const double score = pb::social_force_score(p, facing_scene(d, room));
    if (previous >= 0.0) {
      EXPECT_LE(score, previous) << "at " << d << " m";
    }
    previous = score;
  }
  // Strictly lower up close than far away, and not already saturated far away.
  EXPECT_LT(pb::social_force_score(p, facing_scene(0.5, room)), pb::social_force_score(p, facing_scene(1.5, room)) - 10);
  EXPECT_GT(pb::social_force_score(p, facing_scene(4.0, room)), 50.0);
}

TEST(SocialForceModel, ARobotInFrontOfThePersonWeighsMoreThanOneBehind) {
  const auto p = params(100, 100, 1.0, 0.3, 0, 0.3);
  const double front = pb::social_force_terms(p, {1.0, 1.0, 5.0}).person;
  const double side = pb::social_force_terms(p, {1.0, 0.0, 5.0}).person;
  const double behind = pb::social_force_terms(p, {1.0, -1.0, 5.0}).person;
  EXPECT_GT(front, side);
  EXPECT_GT(side, behind);
  EXPECT_NEAR(behind / front, 0.3, 1e-12);  // λ of the frontal force behind the person
}

TEST(SocialForceModel, AWallTermAddsDiscomfortNearWalls) {
  const auto p = pb::SocialForceParams::starting();
  // The same person-robot geometry (1 m apart, facing each other) in the middle of a large room
  // and with the robot 0.2 m from the room's north wall (+y, behind the robot).
  const pp::Scene middle = facing_scene(1.0, square(0.0, -0.5, 10.0));
  const pp::Scene near_wall = facing_scene(1.0, square(0.0, 0.2 - 5.0, 10.0));
  pp::FeatureVector fm{}, fw{};
  ASSERT_EQ(pp::compute_features(middle, fm), pp::FeatureStatus::kOk);
  ASSERT_EQ(pp::compute_features(near_wall, fw), pp::FeatureStatus::kOk);
  ASSERT_NEAR(fw[static_cast<int>(pp::Feature::kRN)], 0.2, 1e-6);
  ASSERT_FLOAT_EQ(fm[static_cast<int>(pp::Feature::kHrDist)], fw[static_cast<int>(pp::Feature::kHrDist)]);
  const pb::SfmTerms tm = pb::social_force_terms(p, pb::sfm_geometry(fm));
  const pb::SfmTerms tw = pb::social_force_terms(p, pb::sfm_geometry(fw));
  EXPECT_DOUBLE_EQ(tm.person, tw.person);
  EXPECT_GT(tw.wall, tm.wall + 5.0);
  EXPECT_LT(pb::social_force_score(p, near_wall), pb::social_force_score(p, middle) - 5.0);
  // Without a wall amplitude, walls do not matter.
  auto no_wall = p;
  no_wall[SfmParam::kWallAmplitude] = 0.0;
  EXPECT_DOUBLE_EQ(pb::social_force_score(no_wall, near_wall), pb::social_force_score(no_wall, middle));
}

TEST(SocialForceModel, ScoreIsClampedTo0To100) {
  // Far from everything with no force: c_0 itself, at the top of its bounds.
  EXPECT_DOUBLE_EQ(pb::social_force_score(params(100, 0, 1, 1, 0, 1), pb::SfmGeometry{10.0, 1.0, 10.0}), 100.0);
  // Forces far beyond c_0: 0, not negative.
  EXPECT_DOUBLE_EQ(pb::social_force_score(params(50, 500, 5, 1, 200, 2), pb::SfmGeometry{0.0, 1.0, 0.0}), 0.0);
  // Out-of-range hand-made input (negative distances, |cos| > 1) and every parameter at its
  // bounds' corners stay within 0..100.
  for (int corner = 0; corner < (1 << pb::kSfmParamCount); ++corner) {
    pb::SocialForceParams q;
    for (int i = 0; i < pb::kSfmParamCount; ++i) {
      const auto& s = pb::kSfmParams[static_cast<std::size_t>(i)];
      q.values[static_cast<std::size_t>(i)] = (corner >> i) & 1 ? s.upper : s.lower;
    }
    for (const pb::SfmGeometry g : {pb::SfmGeometry{-1.0, 3.0, -2.0}, pb::SfmGeometry{0.0, -7.0, 0.0},
                                    pb::SfmGeometry{1e308, 1.0, 1e308}}) {
      const double s = pb::social_force_score(q, g);
      EXPECT_GE(s, 0.0);
      EXPECT_LE(s, 100.0);
    }
  }
}

TEST(SocialForceModel, NonFiniteInputScoresZero) {
  const auto p = pb::SocialForceParams::starting();
  const double inf = std::numeric_limits<double>::infinity();
  for (const pb::SfmGeometry g : {pb::SfmGeometry{kNan, 1.0, 1.0}, pb::SfmGeometry{1.0, kNan, 1.0},
                                  pb::SfmGeometry{1.0, 1.0, kNan}, pb::SfmGeometry{inf, 1.0, 1.0},
                                  pb::SfmGeometry{1.0, -inf, 1.0}}) {
    const pb::SfmTerms t = pb::social_force_terms(p, g);
    EXPECT_EQ(t.score, 0.0);
    EXPECT_EQ(t.person, 0.0);
    EXPECT_EQ(t.wall, 0.0);
  }
  // A NaN in any wall feature reaches the score, wherever it sits among the eight.
  for (int k = static_cast<int>(pp::Feature::kHN); k <= static_cast<int>(pp::Feature::kRE); ++k) {
    pp::FeatureVector f{};
    f.fill(1.0F);
    f[k] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(pb::social_force_score(p, f), 0.0) << pp::kFeatureNames[k];
  }
  auto bad = p;
  bad[SfmParam::kPersonRange] = kNan;
  EXPECT_EQ(pb::social_force_score(bad, pb::SfmGeometry{1.0, 1.0, 1.0}), 0.0);
  // A scene with a NaN pose has no features: also 0.
  pp::Scene s = facing_scene(1.0, square(0.0, -0.5, 6.0));
  s.person.x = kNan;
  EXPECT_EQ(pb::social_force_score(p, s), 0.0);
  // A feature matrix with a NaN column: that item scores 0, the others are unaffected.
  Eigen::MatrixXd x = Eigen::MatrixXd::Ones(pp::kFeatureCount, 2);
  x(0, 1) = kNan;
  const Eigen::VectorXd scores = pb::social_force_scores(p, x);
  EXPECT_GT(scores(0), 0.0);
  EXPECT_EQ(scores(1), 0.0);
}

// ---- the fit ------------------------------------------------------------------------------

TEST(SocialForceFit, FitnessIsTheMeanAbsoluteErrorOverTheItems) {
  const pl::Examples items = synthetic_items(params(80, 150, 0.6, 0.3, 50, 0.2), 200, 3);
  const pb::SfmMaeProblem problem(items);
  const auto p = pb::SocialForceParams::starting();
  const double expected = pl::mean_absolute_error(pb::social_force_scores(p, items.x), items.y);
  const auto f = problem.fitness({p.values.begin(), p.values.end()});
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NEAR(f[0], expected, 1e-9);
  const auto [lo, hi] = problem.get_bounds();
  ASSERT_EQ(lo.size(), static_cast<std::size_t>(pb::kSfmParamCount));
  for (std::size_t i = 0; i < lo.size(); ++i) {
    EXPECT_EQ(lo[i], pb::kSfmParams[i].lower);
    EXPECT_EQ(hi[i], pb::kSfmParams[i].upper);
  }
}

TEST(SocialForceFit, RecoversKnownParametersOnASyntheticProblem) {
  const auto truth = params(80, 150, 0.6, 0.3, 50, 0.2);
  const pl::Examples items = synthetic_items(truth, 400, 11);
  pb::GaConfig c;
  c.seed = 5;
  c.generations = 400;
  c.population = 64;
  const pb::FitResult r = pb::fit_social_force(items, c);
  EXPECT_LT(r.train_mae, 0.5) << "starting MAE " << r.starting_mae;
  for (std::size_t i = 0; i < truth.values.size(); ++i) {
    EXPECT_NEAR(r.params.values[i], truth.values[i], 0.10 * truth.values[i]) << pb::kSfmParams[i].name;
  }
  EXPECT_TRUE(r.params.in_bounds());
}

TEST(SocialForcePrior, ScoresTheItemsItIsGivenWithTheModelFittedOnThem) {
  const pl::Examples items = synthetic_items(params(70, 90, 1.2, 0.6, 30, 0.4), 150, 23);
  pb::GaConfig c;
  c.generations = 30;
  c.population = 24;
  const auto prior = pb::social_force_prior(c);
  const Eigen::VectorXd s = prior(items);
  const pb::FitResult fit = pb::fit_social_force(items, c);
  ASSERT_EQ(s.size(), items.size());
  EXPECT_EQ(s, pb::social_force_scores(fit.params, items.x));  // the same fit, bit for bit
}

TEST(SocialForcePrior, TheDefaultRecipeTrainsTheHeadTowardsTheFittedModelAfterTheLabelEpochs) {
  const pl::TrainConfig c = pb::default_recipe();
  ASSERT_TRUE(static_cast<bool>(c.prior));
  EXPECT_EQ(c.prior_weight, pb::kDefaultPriorWeight);
  EXPECT_EQ(c.prior_from_epoch, pb::kDefaultPriorFromEpoch);
  EXPECT_TRUE(c.prior_head_only);
  EXPECT_EQ(c.max_epochs, pb::kDefaultPriorFromEpoch + pb::kDefaultPriorEpochs);
  // Before the prior starts it is the plain recipe: the label epochs are learn::TrainConfig{}'s.
  const pl::TrainConfig plain;
  EXPECT_EQ(c.learning_rate, plain.learning_rate);
  EXPECT_EQ(c.weight_decay, plain.weight_decay);
  EXPECT_EQ(c.sord_scale, plain.sord_scale);
  EXPECT_EQ(c.hidden, plain.hidden);
  EXPECT_EQ(plain.prior_weight, 0.0);
  EXPECT_EQ(plain.max_epochs, pb::kDefaultPriorFromEpoch);
}

TEST(SocialForceFit, SameSeedGivesBitIdenticalParameters) {
  const pl::Examples items = synthetic_items(params(70, 90, 1.2, 0.6, 30, 0.4), 150, 21);
  pb::GaConfig c;
  c.seed = 42;
  c.generations = 40;
  c.population = 24;
  std::vector<double> progress_a, progress_b;
  const pb::FitResult a = pb::fit_social_force(items, c, [&](unsigned, double best) { progress_a.push_back(best); });
  const pb::FitResult b = pb::fit_social_force(items, c, [&](unsigned, double best) { progress_b.push_back(best); });
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.train_mae, b.train_mae);
  EXPECT_EQ(progress_a, progress_b);
  // One call per generation plus the initial population, never getting worse (elitism).
  ASSERT_EQ(progress_a.size(), c.generations + 1u);
  for (std::size_t i = 1; i < progress_a.size(); ++i) EXPECT_LE(progress_a[i], progress_a[i - 1]);
  c.seed = 43;
  EXPECT_NE(pb::fit_social_force(items, c).params, a.params);
}

TEST(SocialForceFit, NeverEndsWorseThanTheStartingParameters) {
  // With the starting parameters in the first population, even one generation cannot lose them.
  const pl::Examples items = synthetic_items(pb::SocialForceParams::starting(), 100, 5);
  pb::GaConfig c;
  c.generations = 1;
  c.population = 8;
  const pb::FitResult r = pb::fit_social_force(items, c);
  EXPECT_EQ(r.starting_mae, 0.0);
  EXPECT_EQ(r.train_mae, 0.0);
}

TEST(SocialForceFit, RefusesAPopulationSbxCannotPairAndEmptyInput) {
  const pl::Examples items = synthetic_items(pb::SocialForceParams::starting(), 20, 1);
  pb::GaConfig c;
  c.generations = 1;
  c.population = 7;
  EXPECT_THROW(pb::fit_social_force(items, c), std::invalid_argument);
  c.population = 2;
  EXPECT_THROW(pb::fit_social_force(items, c), std::invalid_argument);
  c.population = 8;
  c.generations = 0;
  EXPECT_THROW(pb::fit_social_force(items, c), std::invalid_argument);
  c.generations = 1;
  EXPECT_THROW(pb::fit_social_force(pl::Examples{}, c), std::invalid_argument);
}

// ---- the parameter file -------------------------------------------------------------------

pb::SfmRecord example_record() {
  pb::SfmRecord r;
  r.params = params(73.123456789012345, 211.0 / 3.0, 0.1 + 0.2, 1.0 / 7.0, 12.5, 0.333333333333333);
  r.seed = 9;
  r.generations = 300;
  r.population = 64;
  r.train_mae = 25.5;
  r.test_mae = 24.25;
  r.cv_mae = 26.0;
  return r;
}

TEST(SocialForceFile, SaveThenLoadPredictsIdentically) {
  const pb::SfmRecord r = example_record();
  const auto path = temp_file("roundtrip.json");
  pb::save_sfm_file(r, path);
  const pb::SfmRecord back = pb::load_sfm_file(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.params, r.params);  // bit-identical doubles
  EXPECT_EQ(back.seed, r.seed);
  EXPECT_EQ(back.generations, r.generations);
  EXPECT_EQ(back.population, r.population);
  EXPECT_EQ(back.train_mae, r.train_mae);
  EXPECT_EQ(back.test_mae, r.test_mae);
  ASSERT_TRUE(back.cv_mae.has_value());
  EXPECT_EQ(*back.cv_mae, *r.cv_mae);
  const pl::Examples items = synthetic_items(params(80, 150, 0.6, 0.3, 50, 0.2), 300, 8);
  const Eigen::VectorXd a = pb::social_force_scores(r.params, items.x);
  const Eigen::VectorXd b = pb::social_force_scores(back.params, items.x);
  for (Eigen::Index i = 0; i < a.size(); ++i) ASSERT_EQ(a(i), b(i)) << i;
  // The file names each parameter and its unit, for a reader without this header.
  const auto j = nlohmann::json::parse(pb::to_sfm_json(r));
  EXPECT_EQ(j.at("units").at("person_range"), "m");
  EXPECT_EQ(j.at("parameters").size(), static_cast<std::size_t>(pb::kSfmParamCount));
}

TEST(SocialForceFile, NoCrossValidationIsStoredAsNullAndLoadsAsAbsent) {
  pb::SfmRecord r = example_record();
  r.cv_mae.reset();
  const pb::SfmRecord back = pb::parse_sfm_json(pb::to_sfm_json(r));
  EXPECT_FALSE(back.cv_mae.has_value());
}

// Loads `j` and returns the error message (empty if it loaded).
std::string load_error(const nlohmann::json& j) {
  try {
    pb::parse_sfm_json(j.dump());
  } catch (const pb::SfmFileError& e) {
    return e.what();
  }
  return "";
}

TEST(SocialForceFile, LoadErrorsNameTheKey) {
  const auto good = nlohmann::json::parse(pb::to_sfm_json(example_record()));
  ASSERT_EQ(load_error(good), "");
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> edit;
    const char* key;  // must appear in the message
  };
  const std::vector<Case> cases = {
      {"missing parameter", [](nlohmann::json& j) { j["parameters"].erase("person_range"); }, "parameters.person_range"},
      {"extra parameter", [](nlohmann::json& j) { j["parameters"]["person_radius"] = 0.4; }, "parameters.person_radius"},
      {"non-finite (NaN is written as null)", [](nlohmann::json& j) { j["parameters"]["anisotropy"] = nullptr; },
       "parameters.anisotropy"},
      {"not a number", [](nlohmann::json& j) { j["parameters"]["wall_range"] = "0.3"; }, "parameters.wall_range"},
      {"out of bounds", [](nlohmann::json& j) { j["parameters"]["anisotropy"] = 1.5; }, "parameters.anisotropy"},
      {"parameters not an object", [](nlohmann::json& j) { j["parameters"] = nlohmann::json::array({1, 2}); },
       "parameters"},
      {"missing seed", [](nlohmann::json& j) { j["fit"].erase("seed"); }, "fit.seed"},
      {"negative generations", [](nlohmann::json& j) { j["fit"]["generations"] = -3; }, "fit.generations"},
      {"missing train MAE", [](nlohmann::json& j) { j["mae"].erase("train"); }, "mae.train"},
      {"missing CV entry", [](nlohmann::json& j) { j["mae"].erase("cv"); }, "mae.cv"},
      {"missing fit", [](nlohmann::json& j) { j.erase("fit"); }, "'fit'"},
      {"another format", [](nlohmann::json& j) { j["format"] = "proxbase proxemics model"; }, "format"},
      {"another version", [](nlohmann::json& j) { j["version"] = 2; }, "version"},
  };
  for (const auto& c : cases) {
    auto j = good;
    c.edit(j);
    const std::string msg = load_error(j);
    EXPECT_NE(msg, "") << c.what << ": loaded";
    EXPECT_NE(msg.find(c.key), std::string::npos) << c.what << ": " << msg;
  }
  try {
    pb::parse_sfm_json("{\"format\": ");
    ADD_FAILURE() << "truncated JSON loaded";
  } catch (const pb::SfmFileError& e) {
    EXPECT_NE(std::string(e.what()).find("not JSON"), std::string::npos) << e.what();
  }
  // The file's path leads a file error.
  const auto path = temp_file("bad.json");
  {
    auto j = good;
    j["parameters"].erase("comfort_far");
    std::ofstream(path) << j.dump();
  }
  try {
    pb::load_sfm_file(path);
    ADD_FAILURE() << "loaded a file without comfort_far";
  } catch (const pb::SfmFileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parameters.comfort_far"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(pb::load_sfm_file(temp_file("does_not_exist.json")), pb::SfmFileError);
}

// ---- on SocNav1 ---------------------------------------------------------------------------

// Loaded once for the tests below; null when the data set is absent.
const pl::SocNavDataset* socnav1() {
  static const std::unique_ptr<pl::SocNavDataset> ds = []() -> std::unique_ptr<pl::SocNavDataset> {
    const auto dir = pl::resolve_socnav1_dir();
    if (!std::filesystem::is_directory(dir / "raw_data")) return nullptr;
    return std::make_unique<pl::SocNavDataset>(pl::load_socnav1(dir));
  }();
  return ds.get();
}

#define REQUIRE_SOCNAV1()                                                                    \
  if (socnav1() == nullptr) {                                                                \
    GTEST_SKIP() << "SocNav1 not found at " << pl::resolve_socnav1_dir()                     \
                 << " (set SOCNAV1_DIR to run the fits on real data)";                       \
  }

TEST(SocialForceBaseline, FitLowersTheErrorOfTheStartingParameters) {
  REQUIRE_SOCNAV1();
  const pl::TuningData data = pl::tuning_data(*socnav1());
  ASSERT_EQ(data.train.size(), 1300);
  pb::GaConfig c;
  c.generations = 30;
  c.population = 32;
  const pb::FitResult r = pb::fit_social_force(data.train, c);
  EXPECT_LT(r.train_mae, r.starting_mae - 1.0);
  // Better than predicting the training mean, or the model has learnt nothing from geometry.
  const double mean_mae = (data.train.y.array() - data.train.y.mean()).abs().mean();
  EXPECT_LT(r.train_mae, mean_mae);
  const pl::Examples test = pl::make_examples(socnav1()->test);
  const double test_mae = pl::mean_absolute_error(pb::social_force_scores(r.params, test.x), test.y);
  EXPECT_TRUE(std::isfinite(test_mae));
  EXPECT_LT(test_mae, 50.0);
}

TEST(SocialForceBaseline, CrossValidationScoresEverySinglePersonItemWithinZeroTo100) {
  REQUIRE_SOCNAV1();
  pb::GaConfig c;
  c.generations = 5;
  c.population = 16;
  const pb::SfmCvResult cv = pb::cross_validate_social_force(*socnav1(), c, 3);
  ASSERT_EQ(cv.examples.size(), 743);
  ASSERT_EQ(cv.fold_mae.size(), 3u);
  EXPECT_NEAR(cv.mae, pl::mean_absolute_error(cv.predictions, cv.examples.y), 1e-12);
  EXPECT_GE(cv.predictions.minCoeff(), 0.0);
  EXPECT_LE(cv.predictions.maxCoeff(), 100.0);
  for (double f : cv.fold_mae) EXPECT_TRUE(std::isfinite(f));
}

}  // namespace

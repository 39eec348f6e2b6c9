// The personal model's bearing correction (bearing_correction.hpp): floor halts as one-sided
// residuals, distracted presses left out of the fit.
#include "proxbase/personalize/bearing_correction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "proxbase/personalize/scenario.hpp"
#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace pt = proxbase::personalize::testing;

namespace {

// A deployed-shape network that halts near 1.2 m, and its comfort distance at a bearing.
const pr::ModelData& network() {
  static const pr::ModelData m =
      pp::fine_tune_model(pt::default_shape_model(5), pt::person_examples(&pt::planted_person, 12, 7, 0), {})
          .model;
  return m;
}
double comfort_at(double deg) {
  static const pp::OfflineModel offline(network());
  return pp::comfort_distance(offline, pt::test_room(), pp::deg_to_rad(deg), {});
}
// Stops where the network halts (residuals of +-1 cm) at bearings away from straight ahead.
std::vector<pp::BearingObservation> stops_the_network_already_fits() {
  std::vector<pp::BearingObservation> out;
  int i = 0;
  for (double deg : {-80.0, -60.0, -40.0, -25.0, 25.0, 40.0, 60.0, 80.0})
    out.push_back({pt::test_room(), pp::deg_to_rad(deg), comfort_at(deg) + ((i++ % 2) ? 0.01 : -0.01)});
  return out;
}
// Floor halts straight ahead with their bound `offset_m` from where the network halts.
void add_floor_halts(std::vector<pp::BearingObservation>& obs, double offset_m) {
  for (double deg : {-5.0, 0.0, 5.0})
    obs.push_back({pt::test_room(), pp::deg_to_rad(deg), comfort_at(deg) + offset_m,
                   pp::Censoring::kCloserThan});
}
double correction_straight_ahead(const std::vector<pp::BearingObservation>& obs,
                                 const pp::BearingCorrectionOptions& options,
                                 pp::BearingCorrectionReport* report = nullptr) {
  const auto m = pp::with_bearing_correction(network(), obs, {}, options, {}, report);
  return m.bearing_correction_m.empty() ? 0.0 : m.bearing_correction_m[0];  // knot 0 = 0 degrees
}

}  // namespace

TEST(BearingCorrection, a_floor_halt_pulls_a_network_that_halts_beyond_its_bound_back_and_says_nothing_where_it_halts_nearer) {
  ASSERT_GT(comfort_at(0.0), 0.7);
  const pp::BearingCorrectionOptions options;
  const double stops_only = correction_straight_ahead(stops_the_network_already_fits(), options);
  EXPECT_NEAR(stops_only, 0.0, 0.02);

  // The person wanted less than the bound, and the network halts 30 cm beyond it: pulled in.
  auto beyond = stops_the_network_already_fits();
  add_floor_halts(beyond, -0.30);
  pp::BearingCorrectionReport report;
  EXPECT_LT(correction_straight_ahead(beyond, options, &report), -0.10);
  EXPECT_EQ(report.floor_halts, 3);
  EXPECT_EQ(report.points, 11);

  // The network already halts 30 cm nearer than the bound: the halts say nothing new.
  auto nearer = stops_the_network_already_fits();
  add_floor_halts(nearer, +0.30);
  EXPECT_NEAR(correction_straight_ahead(nearer, options), stops_only, 0.02);

  // floor_halts = false: the halts are left out (the correction of the stops alone).
  pp::BearingCorrectionOptions without = options;
  without.floor_halts = false;
  EXPECT_NEAR(correction_straight_ahead(beyond, without, &report), stops_only, 1e-6);
  EXPECT_EQ(report.floor_halts, 0);
  EXPECT_EQ(report.points, 8);

  // A farther-than trial (an early press) never enters the correction.
  auto early = stops_the_network_already_fits();
  early.push_back({pt::test_room(), 0.0, comfort_at(0.0) + 0.5, pp::Censoring::kFartherThan});
  EXPECT_NEAR(correction_straight_ahead(early, options, &report), stops_only, 1e-6);
  EXPECT_EQ(report.points, 8);
}

TEST(BearingCorrection, a_distracted_press_the_forest_kept_is_left_out_of_the_fit_and_a_floor_halt_never_is) {
  using C = pp::Censoring;
  const pp::BearingCorrectionOptions options;  // 3 robust sds, at least 5 cm
  const std::vector<double> residuals = {0.01, -0.02, 0.0, 0.03, -0.01, 0.02, 0.60, -0.70};
  const std::vector<C> exact(residuals.size(), C::kNone);
  EXPECT_EQ(pp::untrimmed_residuals(residuals, exact, options),
            (std::vector<std::size_t>{0, 1, 2, 3, 4, 5}));
  // 14 cm off with a 5 cm floor on the sd: kept (only more than 3 x 5 cm goes).
  EXPECT_EQ(pp::untrimmed_residuals({0.01, -0.02, 0.0, 0.03, -0.01, 0.02, 0.14}, std::vector<C>(7, C::kNone),
                                    options).size(),
            7u);
  // A floor halt's residual is a bound, not a press: never trimmed.
  std::vector<C> with_halt = exact;
  with_halt[7] = C::kCloserThan;
  EXPECT_EQ(pp::untrimmed_residuals(residuals, with_halt, options),
            (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 7}));
  // Fewer than 6 stops, or trim_sds = 0: every point kept.
  EXPECT_EQ(pp::untrimmed_residuals({0.0, 0.01, -0.01, 0.02, 0.9}, std::vector<C>(5, C::kNone), options).size(), 5u);
  pp::BearingCorrectionOptions keep_all = options;
  keep_all.trim_sds = 0;
  EXPECT_EQ(pp::untrimmed_residuals(residuals, exact, keep_all).size(), residuals.size());
}

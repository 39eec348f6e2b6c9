#include "proxbase/mapping/vp_mapping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>
#include <unistd.h>

#include "proxbase/personalize/preference_store.hpp"

namespace pm = proxbase::mapping;
namespace pp = proxbase::personalize;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A person's physical preference by bearing and their virtual-condition distortion, in the
// form the simulated population uses (virtual = scale * physical + offset, then trial noise).
struct SyntheticPerson {
  double front = 1.0, side = 0.7, scale = 1.0, offset = 0.0, noise = 0.03;
  double physical(double b) const { return side + (front - side) * std::abs(std::cos(b)); }
};

pm::PersonStops draw_stops(const std::string& id, const SyntheticPerson& s, int per_condition,
                           std::mt19937_64& rng) {
  std::uniform_real_distribution<double> bearing(-90 * kDeg, 90 * kDeg);
  std::normal_distribution<double> noise(0.0, s.noise);
  pm::PersonStops p;
  p.person = id;
  for (int i = 0; i < per_condition; ++i) {
    const double b = bearing(rng);
    p.physical.bearings_rad.push_back(b);
    p.physical.stops_m.push_back(s.physical(b) + noise(rng));
    const double bv = bearing(rng);
    p.virtual_.bearings_rad.push_back(bv);
    p.virtual_.stops_m.push_back(s.scale * s.physical(bv) + s.offset + noise(rng));
  }
  return p;
}

// People whose virtual stops are, with a little individual variation, 0.8 x physical - 12 cm.
std::vector<pm::PersonStops> synthetic_population(int people, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> front(0.7, 1.4), ratio(0.6, 0.9);
  std::normal_distribution<double> scale(0.8, 0.03), offset(-0.12, 0.015);
  std::vector<pm::PersonStops> out;
  for (int i = 0; i < people; ++i) {
    SyntheticPerson s;
    s.front = front(rng);
    s.side = s.front * ratio(rng);
    s.scale = scale(rng);
    s.offset = offset(rng);
    out.push_back(draw_stops("p" + std::to_string(i), s, 48, rng));
  }
  return out;
}

struct TempStore {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("proxbase_mapping_test_" + std::to_string(::getpid()) + "_" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db");
  TempStore() { clean(); }
  ~TempStore() { clean(); }
  void clean() {
    for (const char* suffix : {"", "-wal", "-shm"})
      std::filesystem::remove(path.string() + suffix);
  }
};

void record(pp::PreferenceStore& store, const pm::PersonStops& p) {
  const auto person = store.ensure_person(p.person);
  for (const auto condition : {pp::Condition::kPhysical, pp::Condition::kVirtual}) {
    const auto& c = condition == pp::Condition::kVirtual ? p.virtual_ : p.physical;
    const auto session = store.begin_session(person.id, "rs", static_cast<int>(c.stops_m.size()));
    for (std::size_t i = 0; i < c.stops_m.size(); ++i) {
      pp::TrialRecord t;
      t.session_id = session;
      t.trial_index = static_cast<int>(i);
      t.bearing_rad = c.bearings_rad[i];
      t.start_distance_m = 2.0;
      t.speed_mps = 0.3;
      t.stop_distance_m = c.stops_m[i];
      t.scenario_json = "{}";
      t.condition = condition;
      store.record_trial(t);
    }
    store.end_session(session, "completed");
  }
}

}  // namespace

TEST(BearingBin, thirty_degree_bins_split_the_front_half_into_six) {
  const double w = 30 * kDeg;
  EXPECT_EQ(pm::bearing_bin(-89 * kDeg, w), -3);
  EXPECT_EQ(pm::bearing_bin(-1 * kDeg, w), -1);
  EXPECT_EQ(pm::bearing_bin(0.0, w), 0);
  EXPECT_EQ(pm::bearing_bin(89 * kDeg, w), 2);
}

TEST(StopEstimates, are_the_kde_modes_per_bin_where_both_conditions_have_enough_stops) {
  pm::PersonStops p;
  p.person = "a";
  // bin 0 (0..30 deg): both conditions; bin -1: physical only; bin 1: virtual has 2 (< 3).
  for (double d : {0.80, 0.81, 0.82, 0.83, 0.84}) {
    p.physical.bearings_rad.push_back(10 * kDeg);
    p.physical.stops_m.push_back(d);
  }
  for (double d : {0.60, 0.62, 0.64}) {
    p.virtual_.bearings_rad.push_back(20 * kDeg);
    p.virtual_.stops_m.push_back(d);
  }
  for (double d : {0.7, 0.7, 0.7}) {
    p.physical.bearings_rad.push_back(-10 * kDeg);
    p.physical.stops_m.push_back(d);
    p.physical.bearings_rad.push_back(40 * kDeg);
    p.physical.stops_m.push_back(d);
  }
  for (double d : {0.5, 0.5}) {
    p.virtual_.bearings_rad.push_back(40 * kDeg);
    p.virtual_.stops_m.push_back(d);
  }
  const auto e = pm::estimate_stops({p}, 0.02);
  ASSERT_EQ(e.size(), 1u);
  ASSERT_EQ(e[0].bins.size(), 1u);
  EXPECT_EQ(e[0].bins[0].bin, 0);
  EXPECT_NEAR(e[0].bins[0].bearing_centre_rad, 15 * kDeg, 1e-12);
  EXPECT_NEAR(e[0].bins[0].physical_m, 0.82, 1e-6);  // symmetric sample: mode at its centre
  EXPECT_NEAR(e[0].bins[0].virtual_m, 0.62, 1e-6);
  EXPECT_EQ(e[0].bins[0].physical_stops, 5);
  EXPECT_EQ(e[0].bins[0].virtual_stops, 3);
}

TEST(StoreStops, reads_person_stops_by_condition_and_skips_halts_and_timeouts) {
  TempStore tmp;
  const auto people = synthetic_population(2, 5);
  {
    pp::PreferenceStore store(tmp.path);
    for (const auto& p : people) record(store, p);
    // Not preferences: a comfort halt and a timeout without a distance.
    const auto person = store.ensure_person("p0");
    const auto session = store.begin_session(person.id, "rs", 2);
    pp::TrialRecord halt;
    halt.session_id = session;
    halt.start_distance_m = 2.0;
    halt.speed_mps = 0.3;
    halt.stop_distance_m = 0.3;
    halt.stop_source = pp::StopSource::kComfortHalt;
    halt.scenario_json = "{}";
    halt.condition = pp::Condition::kVirtual;
    store.record_trial(halt);
    pp::TrialRecord timeout = halt;
    timeout.trial_index = 1;
    timeout.stop_distance_m.reset();
    timeout.stop_source = pp::StopSource::kTimeout;
    store.record_trial(timeout);
    store.ensure_person("nobody");  // no trials at all
  }
  const pp::PreferenceStore store(tmp.path);
  pm::MappingOptions o;
  o.remove_outliers = false;
  const auto read = pm::read_person_stops(store, o);
  ASSERT_EQ(read.size(), 3u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(read[i].person, people[i].person);
    EXPECT_EQ(read[i].physical.stops_m, people[i].physical.stops_m);
    EXPECT_EQ(read[i].virtual_.stops_m, people[i].virtual_.stops_m);
    EXPECT_EQ(read[i].virtual_.bearings_rad, people[i].virtual_.bearings_rad);
  }
  EXPECT_TRUE(read[2].physical.stops_m.empty());
  EXPECT_TRUE(read[2].virtual_.stops_m.empty());
  // Through the estimates: 48 stops per condition at random bearings fill most of the six bins,
  // and the virtual estimate is the closer one (scale 0.8, offset -12 cm).
  const auto bw = pm::choose_bandwidth(read, o);
  const auto est = pm::estimate_stops(read, bw.bandwidth_m, o);
  EXPECT_GE(est[0].bins.size(), 4u);
  for (const auto& b : est[0].bins) EXPECT_LT(b.virtual_m, b.physical_m - 0.1) << b.bin;
  EXPECT_TRUE(est[2].bins.empty());
  // With outlier removal (the default) the clean synthetic stops are nearly all kept.
  const auto cleaned = pm::read_person_stops(store);
  EXPECT_LE(cleaned[0].physical.outliers_removed + cleaned[0].virtual_.outliers_removed, 6);
  EXPECT_EQ(cleaned[0].physical.stops_m.size() + cleaned[0].physical.outliers_removed, 48u);
}

TEST(VpMapping, leave_one_person_out_lowers_the_error_for_every_synthetic_person) {
  const auto people = synthetic_population(10, 21);
  const auto ev = pm::evaluate_leave_one_person_out(people);
  ASSERT_EQ(ev.people.size(), 10u);
  EXPECT_EQ(ev.people_skipped, 0);
  for (const auto& p : ev.people) {
    std::printf("[figures] %s: bins %d, MAE without %.1f cm, with %.1f cm, reduction %.0f %% "
                "(h %.3f m, l %.2f, alpha %.1f, noise sd %.3f m)\n",
                p.person.c_str(), p.bins, p.mae_without_cm, p.mae_with_cm, 100 * p.reduction,
                p.bandwidth_m, p.hyper.kernel.length_scale, p.hyper.kernel.alpha,
                std::sqrt(p.hyper.noise_variance));
    EXPECT_GE(p.bins, 4);  // random bearings: a bin may hold fewer than 3 stops of a condition
  }
  // The shared part of the distortion (0.8 x - 12 cm: 26-40 cm at these distances) is what a
  // mapping across people can learn; the individual spread (scale sd 0.03, offset sd 1.5 cm) and
  // the KDE modes' noise are what is left.
  EXPECT_GT(ev.min_reduction, 0.5);
  EXPECT_GT(ev.median_reduction, 0.7);
  EXPECT_LT(ev.mean_with_cm, 0.35 * ev.mean_without_cm);
}

TEST(VpMapping, fit_saves_and_loads_the_same_predictions) {
  const auto people = synthetic_population(6, 3);
  const auto m = pm::fit_mapping(people);
  EXPECT_EQ(m.people.size(), 6u);
  EXPECT_EQ(m.train_virtual_m.size(), 36u);
  const auto loaded = pm::mapping_from_json(pm::mapping_to_json(m));
  for (double v = 0.3; v < 1.3; v += 0.05)
    EXPECT_NEAR(loaded.predict_physical_m(v), m.predict_physical_m(v), 1e-9);
  EXPECT_DOUBLE_EQ(loaded.bandwidth_m, m.bandwidth_m);
  // A virtual 0.8 m stop of these people is a physical ~(0.8 + 0.12) / 0.8 = 1.15 m.
  EXPECT_NEAR(m.predict_physical_m(0.8), 1.15, 0.06);
}

TEST(VpMapping, degenerate_inputs_are_refused_with_a_reason) {
  auto people = synthetic_population(3, 8);
  // One person only.
  EXPECT_THROW(pm::evaluate_leave_one_person_out({people[0]}), pm::MappingError);
  EXPECT_THROW(pm::fit_mapping({people[0]}), pm::MappingError);
  // Two people: a fold would fit on one.
  EXPECT_THROW(pm::evaluate_leave_one_person_out({people[0], people[1]}), pm::MappingError);
  EXPECT_NO_THROW(pm::evaluate_leave_one_person_out(people));
  // A person without virtual stops is skipped, not an error, when three others can be tested.
  auto with_physical_only = synthetic_population(4, 8);
  with_physical_only[3].virtual_ = {};
  EXPECT_EQ(pm::evaluate_leave_one_person_out(with_physical_only).people_skipped, 1);
  // No virtual stops anywhere.
  auto no_virtual = people;
  for (auto& p : no_virtual) p.virtual_ = {};
  try {
    pm::fit_mapping(no_virtual);
    ADD_FAILURE() << "fit_mapping accepted a store without virtual stops";
  } catch (const pm::MappingError& e) {
    EXPECT_NE(std::string(e.what()).find("virtual"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pm::evaluate_leave_one_person_out(no_virtual), pm::MappingError);
  // A NaN stop.
  auto nan = people;
  nan[1].physical.stops_m[3] = std::nan("");
  EXPECT_THROW(pm::fit_mapping(nan), pm::MappingError);
  EXPECT_THROW(pm::estimate_stops(nan, 0.05), pm::MappingError);
  // Empty.
  EXPECT_THROW(pm::fit_mapping({}), pm::MappingError);
  // Not a mapping file.
  EXPECT_THROW(pm::mapping_from_json("{\"format\": \"x\"}"), pm::MappingError);
  EXPECT_THROW(pm::mapping_from_json("not json"), pm::MappingError);
  pm::VpMapping unfitted;
  EXPECT_THROW(unfitted.predict_physical_m(0.5), pm::MappingError);
}

#include "proxbase/hil_sim/study.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <sstream>

#include "proxbase/personalize/scenario.hpp"
#include "proxbase/hil_sim/study_chart.hpp"

namespace proxbase::hil_sim {

using namespace personalize;

namespace pr = proxbase::proxemics;
namespace hs = proxbase::hil_sim;

pr::Scene default_study_room() {
  return rectangular_room_scene(-3.5, -2.5, 3.5, 2.5, {0.0, 0.0}, 0.0);
}

hs::ApproachOptions study_approach() {
  hs::ApproachOptions a;
  a.min_m = 0.35;  // the robot's floor (config safety.*: 0.35 m centre to centre)
  return a;
}

std::vector<hs::PersonProfile> study_population(const StudyOptions& o) {
  if (o.population_kind == "extended") return hs::draw_extended_population(o.people, o.seed);
  if (o.population_kind != "family") {
    throw std::invalid_argument("study: population '" + o.population_kind + "' (family | extended)");
  }
  return hs::draw_population(o.people, o.seed, o.population);
}

std::uint64_t person_seed(std::uint64_t study_seed, int person_id) noexcept {
  return study_seed * 1000003u + static_cast<std::uint64_t>(person_id) * 101u;
}

double expected_stop_distance_m(const hs::PersonProfile& person, double bearing_rad,
                                const hs::ApproachOptions& a) {
  return person.preferred_distance_m(bearing_rad) - a.speed_mps * person.reaction_delay_mean_s -
         a.speed_mps * a.speed_mps / (2.0 * a.decel_mps2);
}

const char* to_string(StudySet set) noexcept {
  switch (set) {
    case StudySet::kValidation: return "validation";
    case StudySet::kTest: return "test";
    case StudySet::kRsTraining: return "rs_training";
    case StudySet::kAtlTraining: return "atl_training";
  }
  return "unknown";
}

StopOutlierOptions person_outlier_options(const StudyOptions& o, int person_id) {
  StopOutlierOptions opts = o.outliers;
  opts.forest.seed ^= static_cast<std::uint64_t>(person_id) * 7919u;
  return opts;
}

namespace {

}  // namespace

std::optional<TrialObservation> sim_observation(const SimTrial& t, double reaction_time_s,
                                                bool corrected) {
  if (!corrected) {  // the old label: where the robot came to rest, censored trials unknown
    if (t.censoring != Censoring::kNone || !t.press_distance_m) return std::nullopt;
    return TrialObservation{t.stop_distance_m, Censoring::kNone};
  }
  // The store's label model, on the trial as the store would hold it.
  TrialRecord r;
  r.stop_distance_m = t.stop_distance_m;
  r.stop_source = t.press_distance_m ? StopSource::kPerson : StopSource::kComfortHalt;
  r.speed_mps = t.speed_mps;
  r.press_distance_m = t.press_distance_m;
  if (t.press_distance_m) r.press_speed_mps = t.press_speed_mps;
  r.censoring = t.censoring;
  LabelModel m;
  m.reaction_time_s = reaction_time_s;
  return trial_observation(r, m);
}

namespace {

// validation: only exact observations (a censored one has no crossing to validate against).
std::vector<LabelledExample> labels_of(const std::vector<SimTrial>& trials, const pr::Scene& room,
                                       const LabelOptions& options, bool skip_outliers,
                                       double reaction_s, bool corrected, bool exact_only = false) {
  std::vector<LabelledExample> out;
  std::int64_t id = 0;
  for (const auto& t : trials) {
    ++id;
    if (skip_outliers && t.outlier) continue;
    const auto obs = sim_observation(t, reaction_s, corrected);
    if (!obs || (exact_only && obs->censoring != Censoring::kNone)) continue;
    auto e = labels_from_observation(t.scene.value_or(room), t.bearing_rad, obs->distance_m,
                                     obs->censoring, options, t.trial_row != 0 ? t.trial_row : id);
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

// The person's exact (uncensored, not outlier) preferences of a set, for the baselines; with
// censored, their censored trials too (the bearing correction takes the floor halts as bounds).
std::vector<BearingObservation> exact_observations(const std::vector<SimTrial>& trials,
                                                   const pr::Scene& room, double reaction_s,
                                                   bool corrected, bool skip_outliers,
                                                   bool censored = false) {
  std::vector<BearingObservation> out;
  for (const auto& t : trials) {
    if (skip_outliers && t.outlier) continue;
    const auto obs = sim_observation(t, reaction_s, corrected);
    if (!obs || (!censored && obs->censoring != Censoring::kNone)) continue;
    out.push_back({t.scene.value_or(room), t.bearing_rad, obs->distance_m, obs->censoring});
  }
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return median(v);
}

// The comfort-distance errors of any predictor at the test bearings: vs where the person's test
// stops came to rest (their own presses), and vs their preference (every test bearing).
template <typename Predict>
void comfort_errors(const Predict& predict, const std::vector<SimTrial>& test, const pr::Scene& room,
                    ConditionResult& r) {
  double at_rest = 0, pref = 0;
  int n_rest = 0, n_pref = 0;
  for (const auto& t : test) {
    const double c = predict(t.scene.value_or(room), t.bearing_rad);
    if (t.press_distance_m && t.censoring == Censoring::kNone) {
      at_rest += 100.0 * std::abs(c - t.stop_distance_m);
      ++n_rest;
    }
    pref += 100.0 * std::abs(c - t.preference_m);
    ++n_pref;
  }
  r.comfort_cm = at_rest / std::max(n_rest, 1);
  r.comfort_pref_cm = pref / std::max(n_pref, 1);
}

ConditionResult evaluate(const pr::ModelData& model, const std::vector<SimTrial>& test,
                         double reaction_s, const StudyOptions& o) {
  const OfflineModel m(model);
  const auto examples = labels_of(test, o.room, o.labels, /*skip_outliers=*/false, reaction_s,
                                  o.corrected_labels, /*exact_only=*/true);
  std::vector<pr::FeatureVector> f;
  for (const auto& e : examples) f.push_back(e.features);
  ConditionResult r;
  r.mae = examples.empty() ? 0.0 : mean_absolute_error(m.scores(f), examples);
  comfort_errors([&](const pr::Scene& scene, double b) { return comfort_distance(m, scene, b, o.comfort); },
                 test, o.room, r);
  return r;
}

// The baselines: a Gaussian kernel smoother over bearing, and the median, of the person's own
// exact training preferences (the floor and the 2.5 m search limit as the robot's answers).
// A person with no exact stop (every trial censored) gets the general model from both.
ConditionResult evaluate_baselines(const pr::ModelData& general,
                                   const std::vector<BearingObservation>& train,
                                   const std::vector<SimTrial>& test, const StudyOptions& o,
                                   ConditionResult& own_median) {
  if (train.empty()) {
    own_median = evaluate(general, test, 0.0, o);
    return own_median;
  }
  std::vector<double> d;
  for (const auto& t : train) d.push_back(t.preference_m);
  const double med = median(d);
  const double sigma = deg_to_rad(o.smoother_width_deg);
  const auto limit = [&](double v) { return std::clamp(v, o.approach.min_m, o.comfort.far_m); };
  ConditionResult smoother;
  comfort_errors([&](const pr::Scene&, double b) {
                   double w = 0, s = 0;
                   for (const auto& t : train) {
                     const double z = std::remainder(b - t.bearing_rad, 2.0 * std::numbers::pi) / sigma;
                     const double k = std::exp(-0.5 * z * z);
                     w += k;
                     s += k * t.preference_m;
                   }
                   return limit(w > 1e-9 ? s / w : med);
                 },
                 test, o.room, smoother);
  comfort_errors([&](const pr::Scene&, double) { return limit(med); }, test, o.room, own_median);
  return smoother;
}

std::vector<double> bearings_deg(const std::vector<SimTrial>& trials) {
  std::vector<double> out;
  for (const auto& t : trials) out.push_back(rad_to_deg(t.bearing_rad));
  return out;
}

// The Isolation Forest over the person's exact preferences (all four sets); censored trials are
// not judged (they carry a bound, not a distance).
void flag_exact_outliers(PersonResult& r, const StudyOptions& o) {
  std::vector<SimTrial*> all;
  std::vector<double> b, d;
  for (auto* set : {&r.atl_train, &r.rs_train, &r.validation, &r.test})
    for (auto& t : *set) {
      const auto obs = sim_observation(t, r.reaction_time_s, o.corrected_labels);
      if (!obs || obs->censoring != Censoring::kNone) continue;
      all.push_back(&t);
      b.push_back(t.bearing_rad);
      d.push_back(obs->distance_m);
    }
  const auto flags = flag_outlier_stops(b, d, person_outlier_options(o, r.profile.id));
  for (std::size_t i = 0; i < all.size(); ++i) {
    all[i]->outlier = flags[i];
    r.outliers_removed += flags[i] ? 1 : 0;
  }
}

// hil_sim's simulated approach, in-process: no daemon, no DDS, no vcan.
class InProcessSource final : public StudyTrialSource {
 public:
  InProcessSource(const StudyOptions& o, const pr::ModelData& general) : o_(o), general_(general) {}
  std::string mode() const override { return "in-process"; }
  void begin_person(const hs::PersonProfile& profile, std::uint64_t seed) override {
    user_.emplace(profile, seed);
  }
  std::vector<SimTrial> run_trials(const std::vector<double>& bearings, StudySet) override {
    std::vector<SimTrial> out;
    for (double b : bearings) {
      hs::ApproachOptions a = o_.approach;
      if (o_.start_from_room) a.start_m = start_distance_in_room(o_.room, b);
      if (o_.slow_zone_m > 0) {
        a.slow_from_m = comfort_distance(general_, o_.room, b, o_.comfort) + o_.slow_zone_m;
        a.slow_speed_mps = o_.slow_speed_mps;
      }
      const auto outcome = hs::simulate_approach(*user_, b, a);
      SimTrial t;
      t.bearing_rad = b;
      t.start_m = a.start_m;
      t.speed_mps = a.speed_mps;
      t.stop_distance_m = outcome.stop_distance_m;
      t.planted_outlier = user_->outlier_trial();
      t.preference_m = user_->profile().preferred_distance_m(b);
      if (outcome.stopped_by_person) {
        t.press_distance_m = outcome.stop_command_m;
        t.press_speed_mps = outcome.press_speed_mps;
        t.censoring = press_censoring(a.start_m, outcome.stop_command_m, a.speed_mps);
      } else {
        t.censoring = Censoring::kCloserThan;  // the floor came first: data, not a fault
      }
      out.push_back(t);
    }
    return out;
  }
  void flag_outliers(PersonResult& r) override { flag_exact_outliers(r, o_); }
  FineTuneResult fine_tune(const pr::ModelData& general, StudySet training,
                           const PersonResult& r) override {
    const bool skip = o_.remove_outliers;
    const auto& set = training == StudySet::kAtlTraining ? r.atl_train : r.rs_train;
    return fine_tune_selecting_learning_rate(
        general, labels_of(set, o_.room, o_.labels, skip, r.reaction_time_s, o_.corrected_labels),
        labels_of(r.validation, o_.room, o_.labels, skip, r.reaction_time_s, o_.corrected_labels, true),
        o_.fine_tune, o_.learning_rates);
  }

 private:
  const StudyOptions& o_;
  OfflineModel general_;
  std::optional<hs::VirtualUser> user_;
};

std::optional<FineTuneResult> fine_tune_condition(const pr::ModelData& general, StudySet set,
                                                  PersonResult& r, const StudyOptions& o,
                                                  StudyTrialSource& source) {
  auto& condition = set == StudySet::kAtlTraining ? r.atl : r.rs;
  const auto& train = set == StudySet::kAtlTraining ? r.atl_train : r.rs_train;
  bool usable = false;
  for (const auto& t : train)
    usable = usable || (!(o.remove_outliers && t.outlier) &&
                        sim_observation(t, r.reaction_time_s, o.corrected_labels).has_value());
  if (!usable) {
    condition = evaluate(general, r.test, r.reaction_time_s, o);
    if (set == StudySet::kRsTraining) r.rs_network = condition;
    return std::nullopt;
  }
  auto ft = o.fine_tune_network ? source.fine_tune(general, set, r) : FineTuneResult{general, {}};
  if (set == StudySet::kRsTraining) {
    r.rs_network = evaluate(ft.model, r.test, r.reaction_time_s, o);
    r.rs_network.report = ft.report;
  }
  // The personal model: the fine-tuned network plus the bearing correction of the person's own
  // training preferences (their stops, and their floor halts as bounds), through the robot's gate.
  BearingCorrectionReport correction;
  auto exact = exact_observations(train, o.room, r.reaction_time_s, o.corrected_labels,
                                  o.remove_outliers, /*censored=*/true);
  if (o.correction_uses_validation) {
    const auto more = exact_observations(r.validation, o.room, r.reaction_time_s, o.corrected_labels,
                                         o.remove_outliers, /*censored=*/true);
    exact.insert(exact.end(), more.begin(), more.end());
  }
  ft.model = with_bearing_correction(ft.model, exact, o.comfort, o.correction, o.fine_tune.gate,
                                     &correction, &general);
  if (set == StudySet::kRsTraining) r.rs_correction = correction;
  condition = evaluate(ft.model, r.test, r.reaction_time_s, o);
  condition.report = ft.report;
  condition.bearing_sd_deg = sample_sd(bearings_deg(train));
  condition.learning_rate = ft.report.learning_rate;
  return ft;
}

// The person's virtual-robot trials at the bearings of their physical stops, with a user of
// its own seed so that no physical draw changes.
void run_virtual_condition(PersonResult& r, std::uint64_t seed, const StudyOptions& o) {
  hs::VirtualUser user(r.profile, seed + 5);
  for (const auto* set : {&r.validation, &r.test, &r.rs_train, &r.atl_train})
    for (const auto& physical : *set) {
      if (!physical.press_distance_m) continue;  // halted at the floor: no stop to repeat
      const auto outcome = hs::simulate_virtual_approach(user, physical.bearing_rad, o.approach);
      if (!outcome.stopped_by_person) continue;
      SimTrial t;
      t.bearing_rad = physical.bearing_rad;
      t.stop_distance_m = outcome.stop_distance_m;
      t.start_m = o.approach.start_m;
      t.speed_mps = o.approach.speed_mps;
      t.press_distance_m = outcome.stop_command_m;
      t.press_speed_mps = outcome.press_speed_mps;
      t.preference_m = r.profile.virtual_preferred_distance_m(t.bearing_rad);
      t.planted_outlier = user.outlier_trial();
      r.virtual_trials.push_back(t);
    }
  if (!o.remove_outliers) return;
  std::vector<double> b, d;
  for (const auto& t : r.virtual_trials) {
    b.push_back(t.bearing_rad);
    d.push_back(t.stop_distance_m);
  }
  auto opts = person_outlier_options(o, r.profile.id);
  opts.forest.seed ^= 0x7669727475616cULL;  // a forest of its own for this condition
  const auto flags = flag_outlier_stops(b, d, opts);
  for (std::size_t i = 0; i < flags.size(); ++i) {
    r.virtual_trials[i].outlier = flags[i];
    r.virtual_outliers_removed += flags[i] ? 1 : 0;
  }
}

PersonResult run_person(const pr::ModelData& general,
                        const std::vector<pr::FeatureVector>& training_domain,
                        const hs::PersonProfile& profile, const StudyOptions& o,
                        StudyTrialSource& source) {
  const std::uint64_t s = person_seed(o.seed, profile.id);
  source.begin_person(profile, s);
  PersonResult r;
  r.profile = profile;
  r.reaction_time_s = kReactionTimePriorS;
  if (o.reaction_task) {  // the companion's task, before the sessions
    hs::VirtualUser task(profile, s + 9);
    const auto summary = summarise_reaction_taps(task.reaction_task(kReactionTaps));
    r.reaction_measured = summary.reaction_time_s.has_value();
    r.reaction_time_s = reaction_time_or_prior(summary.reaction_time_s);
  }
  RandomSampler validation_sampler(o.range, s + 1), test_sampler(o.range, s + 2),
      rs_sampler(o.range, s + 3);
  r.validation = source.run_trials(validation_sampler.next_batch(o.validation_trials),
                                   StudySet::kValidation);
  r.test = source.run_trials(test_sampler.next_batch(o.test_trials), StudySet::kTest);
  r.rs_train = source.run_trials(rs_sampler.next_batch(o.training_trials), StudySet::kRsTraining);

  AtlSampler::Options atl_options = o.atl;
  atl_options.range = o.range;
  atl_options.seed = s + 4;
  AtlSampler atl(o.room, training_domain, atl_options);
  while (static_cast<int>(r.atl_train.size()) < o.training_trials) {
    const int n = std::min(o.atl_batch, o.training_trials - static_cast<int>(r.atl_train.size()));
    const auto batch = source.run_trials(atl.next_batch(n), StudySet::kAtlTraining);
    std::vector<LabelledTrial> labelled;
    for (const auto& t : batch) {
      r.atl_train.push_back(t);
      const auto obs = sim_observation(t, r.reaction_time_s, o.corrected_labels);
      if (!obs) continue;
      LabelledTrial lt{t.bearing_rad, obs->distance_m, {}};
      pr::compute_features(scene_on_ray(t.scene.value_or(o.room), t.bearing_rad, obs->distance_m),
                           lt.features);
      labelled.push_back(lt);
    }
    if (batch.empty()) break;  // the person never stops: nothing to learn from
    atl.observe(labelled);     // the study's retrain after each labelled batch
  }

  for (const auto* set : {&r.atl_train, &r.rs_train, &r.validation, &r.test})
    for (const auto& t : *set) {
      r.planted_outliers += t.planted_outlier ? 1 : 0;
      r.censored_trials += t.censoring != Censoring::kNone ? 1 : 0;
    }
  if (o.remove_outliers) source.flag_outliers(r);
  if (o.virtual_condition) run_virtual_condition(r, s, o);
  r.general = evaluate(general, r.test, r.reaction_time_s, o);
  // The baselines see what the RS personal model sees: the RS training and validation stops.
  auto seen = exact_observations(r.rs_train, o.room, r.reaction_time_s, o.corrected_labels, o.remove_outliers);
  if (o.correction_uses_validation) {
    const auto more = exact_observations(r.validation, o.room, r.reaction_time_s, o.corrected_labels,
                                         o.remove_outliers);
    seen.insert(seen.end(), more.begin(), more.end());
  }
  r.smoother = evaluate_baselines(general, seen, r.test, o, r.own_median);
  const auto atl_ft = fine_tune_condition(general, StudySet::kAtlTraining, r, o, source);
  const auto rs_ft = fine_tune_condition(general, StudySet::kRsTraining, r, o, source);
  r.ks_atl_vs_rs = ks_statistic_two_sample(bearings_deg(r.atl_train), bearings_deg(r.rs_train));
  source.end_person(r, atl_ft ? &*atl_ft : nullptr, rs_ft ? &*rs_ft : nullptr);
  return r;
}

// The errors vs the preference of one kind of person ("" = everyone): medians and paired tests.
StudySummary::Kind preference_figures(const std::vector<PersonResult>& people, const std::string& kind) {
  StudySummary::Kind k;
  k.kind = kind;
  std::vector<double> kg, ka, kr, kn, ksm, km;
  for (const auto& p : people) {
    if (!kind.empty() && p.profile.kind != kind) continue;
    ++k.people;
    kg.push_back(p.general.comfort_pref_cm);
    ka.push_back(p.atl.comfort_pref_cm);
    kr.push_back(p.rs.comfort_pref_cm);
    kn.push_back(p.rs_network.comfort_pref_cm);
    ksm.push_back(p.smoother.comfort_pref_cm);
    km.push_back(p.own_median.comfort_pref_cm);
  }
  k.general = median_of(kg);
  k.atl = median_of(ka);
  k.rs = median_of(kr);
  k.rs_network = median_of(kn);
  k.smoother = median_of(ksm);
  k.own_median = median_of(km);
  if (kr.size() >= 2) {
    k.rs_vs_smoother = paired_t_test_lower(kr, ksm);
    k.rs_vs_general = paired_t_test_lower(kr, kg);
  }
  return k;
}

StudySummary summarise(const std::vector<PersonResult>& people) {
  std::vector<double> g, a, rs, cg, ca, cr, spread, spread_mae, ks;
  StudySummary s;
  for (const auto& p : people) {
    g.push_back(p.general.mae);
    a.push_back(p.atl.mae);
    rs.push_back(p.rs.mae);
    cg.push_back(p.general.comfort_cm);
    ca.push_back(p.atl.comfort_cm);
    cr.push_back(p.rs.comfort_cm);
    s.censored_trials += p.censored_trials;
    spread.push_back(p.atl.bearing_sd_deg);
    spread_mae.push_back(p.atl.mae);
    spread.push_back(p.rs.bearing_sd_deg);
    spread_mae.push_back(p.rs.mae);
    ks.push_back(p.ks_atl_vs_rs);
    s.max_fine_tune_seconds = std::max({s.max_fine_tune_seconds, p.atl.report.seconds,
                                        p.rs.report.seconds});
    s.gate_constrained_models +=
        (p.atl.report.gate_refusals > 0 ? 1 : 0) + (p.rs.report.gate_refusals > 0 ? 1 : 0);
  }
  s.mean_mae_general = mean(g);
  s.sd_mae_general = sample_sd(g);
  s.mean_mae_atl = mean(a);
  s.sd_mae_atl = sample_sd(a);
  s.mean_mae_rs = mean(rs);
  s.sd_mae_rs = sample_sd(rs);
  s.improvement_atl = s.mean_mae_general > 0 ? 1.0 - s.mean_mae_atl / s.mean_mae_general : 0.0;
  s.improvement_rs = s.mean_mae_general > 0 ? 1.0 - s.mean_mae_rs / s.mean_mae_general : 0.0;
  s.median_cm_general = median(cg);
  s.median_cm_atl = median(ca);
  s.median_cm_rs = median(cr);
  const auto all = preference_figures(people, "");
  s.median_pref_cm_general = all.general;
  s.median_pref_cm_atl = all.atl;
  s.median_pref_cm_rs = all.rs;
  s.median_pref_cm_rs_network = all.rs_network;
  s.median_pref_cm_smoother = all.smoother;
  s.median_pref_cm_own_median = all.own_median;
  s.rs_vs_smoother_pref = all.rs_vs_smoother;
  s.rs_vs_general_pref = all.rs_vs_general;
  for (const auto& p : people) {
    const bool seen = std::any_of(s.kinds.begin(), s.kinds.end(),
                                  [&](const StudySummary::Kind& k) { return k.kind == p.profile.kind; });
    if (!seen) s.kinds.push_back(preference_figures(people, p.profile.kind));
  }
  if (people.size() >= 2) {
    s.rs_vs_atl = paired_t_test_lower(rs, a);
    s.rs_vs_general = paired_t_test_lower(rs, g);
    s.atl_vs_general = paired_t_test_lower(a, g);
    s.atl_vs_rs = paired_t_test_lower(a, rs);
  }
  if (people.size() >= 3) {
    s.spread_vs_mae = spearman(spread, spread_mae);
    s.ks_vs_atl_mae = spearman(ks, a);
  }
  std::vector<double> overhead, travel, person_s;
  for (const auto& p : people) {
    if (!p.hil) continue;
    overhead.insert(overhead.end(), p.hil->trial_overhead_s.begin(), p.hil->trial_overhead_s.end());
    travel.insert(travel.end(), p.hil->travel_s.begin(), p.hil->travel_s.end());
    person_s.push_back(p.hil->seconds);
    s.model_swaps_confirmed += p.hil->installed_model_version != 0 &&
                               p.hil->daemon_model_version == p.hil->installed_model_version;
  }
  if (!overhead.empty()) {
    s.median_trial_overhead_s = median(overhead);
    std::sort(overhead.begin(), overhead.end());
    s.p90_trial_overhead_s = overhead[static_cast<std::size_t>(0.9 * static_cast<double>(overhead.size() - 1))];
  }
  if (!travel.empty()) s.median_travel_s = median(travel);
  std::vector<double> diff_before, diff_after;
  for (const auto& p : people) {
    const auto c = compare_conditions(p);
    if (!std::isfinite(c.abs_mean_diff_before_m) || !std::isfinite(c.abs_mean_diff_after_m)) continue;
    diff_before.push_back(c.abs_mean_diff_before_m);
    diff_after.push_back(c.abs_mean_diff_after_m);
  }
  s.people_with_both_conditions = static_cast<int>(diff_before.size());
  if (!diff_before.empty()) {
    s.mean_abs_diff_before_m = mean(diff_before);
    s.mean_abs_diff_after_m = mean(diff_after);
  }
  if (!person_s.empty()) s.median_person_seconds = median(person_s);
  return s;
}

}  // namespace

ConditionComparison compare_conditions(const PersonResult& p) {
  std::vector<double> phys_all, phys_kept, virt_all, virt_kept;
  ConditionComparison c;
  for (const auto* set : {&p.validation, &p.test, &p.rs_train, &p.atl_train})
    for (const auto& t : *set) {
      if (!t.press_distance_m) continue;  // halted at the floor, not stopped
      phys_all.push_back(t.stop_distance_m);
      if (!t.outlier) phys_kept.push_back(t.stop_distance_m);
      c.physical_outliers += t.outlier ? 1 : 0;
    }
  for (const auto& t : p.virtual_trials) {
    virt_all.push_back(t.stop_distance_m);
    if (!t.outlier) virt_kept.push_back(t.stop_distance_m);
    c.virtual_outliers += t.outlier ? 1 : 0;
  }
  c.physical_stops = static_cast<int>(phys_all.size());
  c.virtual_stops = static_cast<int>(virt_all.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto sd = [&](const std::vector<double>& v) { return v.size() >= 2 ? sample_sd(v) : nan; };
  const auto diff = [&](const std::vector<double>& a, const std::vector<double>& b) {
    return a.empty() || b.empty() ? nan : std::abs(mean(a) - mean(b));
  };
  c.physical_sd_before_m = sd(phys_all);
  c.physical_sd_after_m = sd(phys_kept);
  c.virtual_sd_before_m = sd(virt_all);
  c.virtual_sd_after_m = sd(virt_kept);
  c.abs_mean_diff_before_m = diff(virt_all, phys_all);
  c.abs_mean_diff_after_m = diff(virt_kept, phys_kept);
  return c;
}

int record_study_trials(const StudyResult& r, PreferenceStore& store) {
  if (r.mode != "in-process")
    throw std::invalid_argument("record_study_trials: the " + r.mode +
                                " study recorded its trials in its own store");
  const auto& o = r.options;
  int recorded = 0;
  const auto record_set = [&](std::int64_t person, const std::vector<SimTrial>& trials,
                              const char* sampler, Condition condition) {
    if (trials.empty()) return;
    const auto session =
        store.begin_session(person, sampler, static_cast<int>(trials.size()), scene_to_json(o.room));
    for (std::size_t i = 0; i < trials.size(); ++i) {
      const auto& t = trials[i];
      TrialRecord rec;
      rec.session_id = session;
      rec.trial_index = static_cast<int>(i);
      rec.bearing_rad = t.bearing_rad;
      rec.start_distance_m = t.start_m > 0 ? t.start_m : o.approach.start_m;
      rec.speed_mps = t.speed_mps > 0 ? t.speed_mps : o.approach.speed_mps;
      rec.stop_distance_m = t.stop_distance_m;
      rec.stop_source = t.press_distance_m ? StopSource::kPerson : StopSource::kComfortHalt;
      rec.press_distance_m = rec.trigger_distance_m = t.press_distance_m;
      if (t.press_distance_m) rec.press_speed_mps = t.press_speed_mps;
      rec.censoring = t.censoring;
      rec.stop_sender = t.press_distance_m ? "virtual_user" : "";
      const auto scene = scene_on_ray(t.scene.value_or(o.room), t.bearing_rad, t.stop_distance_m);
      rec.scenario_json = scene_to_json(scene);
      // A stop outside the room has no features; the trial is still the person's stop.
      if (pr::compute_features(scene, rec.features) != pr::FeatureStatus::kOk) rec.features = {};
      rec.condition = condition;
      store.record_trial(rec);
      ++recorded;
    }
    store.end_session(session, "completed");
  };
  for (const auto& p : r.people) {
    const auto person = store.ensure_person("sim-" + std::to_string(p.profile.id),
                                            "simulated person " + std::to_string(p.profile.id));
    record_set(person.id, p.validation, "rs", Condition::kPhysical);
    record_set(person.id, p.test, "rs", Condition::kPhysical);
    record_set(person.id, p.rs_train, "rs", Condition::kPhysical);
    record_set(person.id, p.atl_train, "atl", Condition::kPhysical);
    record_set(person.id, p.virtual_trials, "rs", Condition::kVirtual);
  }
  return recorded;
}

StudyResult run_study(const pr::ModelData& general,
                      const std::vector<pr::FeatureVector>& training_domain,
                      const StudyOptions& options, StudyTrialSource& source) {
  StudyResult result;
  result.options = options;
  result.mode = source.mode();
  const auto population = study_population(options);
  for (const auto& profile : population)
    result.people.push_back(run_person(general, training_domain, profile, options, source));
  result.summary = summarise(result.people);
  return result;
}

StudyResult pool_studies(const std::vector<StudyResult>& studies) {
  if (studies.empty()) throw std::invalid_argument("pool_studies: no study");
  StudyResult pooled;
  pooled.options = studies.front().options;
  pooled.mode = studies.front().mode;
  for (const auto& s : studies) {
    pooled.seeds.push_back(s.options.seed);
    for (const auto& p : s.people) {
      pooled.people.push_back(p);
      pooled.people.back().profile.id = static_cast<int>(pooled.people.size()) - 1;
    }
  }
  pooled.options.people = static_cast<int>(pooled.people.size());
  pooled.summary = summarise(pooled.people);
  return pooled;
}

StudyResult run_study(const pr::ModelData& general,
                      const std::vector<pr::FeatureVector>& training_domain,
                      const StudyOptions& options) {
  InProcessSource source(options, general);
  return run_study(general, training_domain, options, source);
}

namespace {
nlohmann::json ttest_json(const PairedTTest& t) {
  return {{"mean_a", t.mean_a}, {"sd_a", t.sd_a}, {"mean_b", t.mean_b}, {"sd_b", t.sd_b},
          {"t", t.t},           {"df", t.df},     {"p_lower", t.p_lower}};
}
std::string fmt(double v, int digits = 2) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}
std::string ttest_row(const char* a, const char* b, const PairedTTest& t) {
  return std::string("| ") + a + " | " + b + " | " + fmt(t.mean_a) + " (" + fmt(t.sd_a) + ") | " +
         fmt(t.mean_b) + " (" + fmt(t.sd_b) + ") | " + fmt(t.p_lower, 4) + " | " +
         std::to_string(t.df) + " | " + fmt(t.t) + " |\n";
}
}  // namespace

std::string summary_json(const StudyResult& r) {
  const auto& s = r.summary;
  nlohmann::json j;
  j["people"] = r.people.size();
  j["seed"] = r.options.seed;
  if (!r.seeds.empty()) j["seeds_pooled"] = r.seeds;
  j["training_trials"] = r.options.training_trials;
  j["mae"] = {{"general", {{"mean", s.mean_mae_general}, {"sd", s.sd_mae_general}}},
              {"atl", {{"mean", s.mean_mae_atl}, {"sd", s.sd_mae_atl}}},
              {"rs", {{"mean", s.mean_mae_rs}, {"sd", s.sd_mae_rs}}}};
  j["relative_improvement"] = {{"atl", s.improvement_atl}, {"rs", s.improvement_rs}};
  j["median_comfort_error_cm"] = {
      {"general", s.median_cm_general}, {"atl", s.median_cm_atl}, {"rs", s.median_cm_rs}};
  j["population"] = r.options.population_kind;
  j["label"] = r.options.corrected_labels ? "press + speed x reaction time" : "at rest";
  // The headline: how far the robot halts from where the person wants it.
  j["median_comfort_error_vs_preference_cm"] = {{"general", s.median_pref_cm_general},
                                                {"atl", s.median_pref_cm_atl},
                                                {"rs", s.median_pref_cm_rs},
                                                {"rs_network_only", s.median_pref_cm_rs_network},
                                                {"kernel_smoother", s.median_pref_cm_smoother},
                                                {"own_median", s.median_pref_cm_own_median}};
  j["median_comfort_error_vs_rest_cm"] = j["median_comfort_error_cm"];
  j["t_tests_vs_preference"] = {{"rs_lt_kernel_smoother", ttest_json(s.rs_vs_smoother_pref)},
                                {"rs_lt_general", ttest_json(s.rs_vs_general_pref)}};
  nlohmann::json kinds = nlohmann::json::array();
  for (const auto& k : s.kinds) {
    kinds.push_back({{"kind", k.kind}, {"people", k.people}, {"general", k.general}, {"atl", k.atl},
                     {"rs", k.rs}, {"rs_network_only", k.rs_network},
                     {"kernel_smoother", k.smoother}, {"own_median", k.own_median},
                     {"rs_lt_kernel_smoother", ttest_json(k.rs_vs_smoother)},
                     {"rs_lt_general", ttest_json(k.rs_vs_general)}});
  }
  j["by_kind_median_vs_preference_cm"] = kinds;
  j["censored_trials"] = s.censored_trials;
  j["t_tests"] = {{"rs_lt_atl", ttest_json(s.rs_vs_atl)},
                  {"rs_lt_general", ttest_json(s.rs_vs_general)},
                  {"atl_lt_general", ttest_json(s.atl_vs_general)},
                  {"atl_lt_rs", ttest_json(s.atl_vs_rs)}};
  j["spearman_bearing_sd_vs_mae"] = {{"r", s.spread_vs_mae.r}, {"p", s.spread_vs_mae.p_two_sided},
                                     {"df", s.spread_vs_mae.df}};
  j["spearman_ks_vs_atl_mae"] = {{"r", s.ks_vs_atl_mae.r}, {"p", s.ks_vs_atl_mae.p_two_sided},
                                 {"df", s.ks_vs_atl_mae.df}};
  j["max_fine_tune_seconds"] = s.max_fine_tune_seconds;
  j["gate_constrained_models"] = s.gate_constrained_models;
  if (s.people_with_both_conditions > 0)
    j["virtual_vs_physical"] = {{"people", s.people_with_both_conditions},
                                {"mean_abs_mean_diff_before_m", s.mean_abs_diff_before_m},
                                {"mean_abs_mean_diff_after_m", s.mean_abs_diff_after_m}};
  j["mode"] = r.mode;
  if (r.mode == "hil") {
    nlohmann::json people = nlohmann::json::array();
    for (const auto& p : r.people) {
      if (!p.hil) continue;
      people.push_back({{"person", p.profile.id},
                        {"approaches", p.hil->approaches},
                        {"person_stops", p.hil->person_stops},
                        {"base_faults", p.hil->base_faults},
                        {"seconds", p.hil->seconds},
                        {"atl_model_row", p.hil->atl_model_row},
                        {"rs_model_row", p.hil->rs_model_row},
                        {"installed_model_version", p.hil->installed_model_version},
                        {"daemon_model_version", p.hil->daemon_model_version},
                        {"swap_seconds", p.hil->swap_seconds},
                        {"mae_general", p.general.mae},
                        {"mae_atl", p.atl.mae},
                        {"mae_rs", p.rs.mae}});
    }
    j["hil"] = {{"median_trial_overhead_s", s.median_trial_overhead_s},
                {"p90_trial_overhead_s", s.p90_trial_overhead_s},
                {"median_travel_s", s.median_travel_s},
                {"median_person_seconds", s.median_person_seconds},
                {"model_swaps_confirmed", s.model_swaps_confirmed},
                {"people", people}};
  }
  return j.dump(2);
}

void write_study_report(const StudyResult& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "people.csv");
    csv << "person,kind,front_m,side_m,asymmetry_m,mae_general,mae_ft_atl,mae_ft_rs,comfort_cm_general,"
           "comfort_cm_ft_atl,comfort_cm_ft_rs,pref_cm_general,pref_cm_ft_atl,pref_cm_ft_rs,"
           "pref_cm_rs_network,pref_cm_smoother,pref_cm_own_median,reaction_time_s,censored,"
           "lr_ft_atl,lr_ft_rs,bearing_sd_atl_deg,bearing_sd_rs_deg,ks_atl_rs,"
           "outliers_removed,planted_outliers,ft_seconds_atl,ft_seconds_rs,"
           "gate_refusals_atl,gate_refusals_rs,min_expected_stop_m\n";
    for (const auto& p : r.people) {
      // The person's closest expected stop over the study's bearings (-90..90 deg): below the
      // daemon's safety.model_min_comfort_m no model it accepts can match it there.
      double closest = std::numeric_limits<double>::infinity();
      for (int deg = -90; deg <= 90; ++deg) {
        closest = std::min(closest, expected_stop_distance_m(p.profile, deg_to_rad(deg),
                                                             r.options.approach));
      }
      csv << p.profile.id << ',' << p.profile.kind << ',' << p.profile.front_m << ','
          << p.profile.side_m << ','
          << p.profile.asymmetry_m << ',' << p.general.mae << ',' << p.atl.mae << ',' << p.rs.mae
          << ',' << p.general.comfort_cm << ',' << p.atl.comfort_cm << ',' << p.rs.comfort_cm
          << ',' << p.general.comfort_pref_cm << ',' << p.atl.comfort_pref_cm << ','
          << p.rs.comfort_pref_cm << ',' << p.rs_network.comfort_pref_cm << ','
          << p.smoother.comfort_pref_cm << ',' << p.own_median.comfort_pref_cm << ','
          << p.reaction_time_s << ',' << p.censored_trials << ','
          << p.atl.learning_rate << ',' << p.rs.learning_rate
          << ',' << p.atl.bearing_sd_deg << ',' << p.rs.bearing_sd_deg << ',' << p.ks_atl_vs_rs
          << ',' << p.outliers_removed << ',' << p.planted_outliers << ','
          << p.atl.report.seconds << ',' << p.rs.report.seconds << ','
          << p.atl.report.gate_refusals << ',' << p.rs.report.gate_refusals << ',' << closest
          << '\n';
    }
  }
  std::ofstream(dir / "summary.json") << summary_json(r) << '\n';
  const auto& s = r.summary;
  std::ofstream md(dir / "report.md");
  md << "# Personalisation study (simulated people, " << (r.mode == "hil" ? "HIL: daemon + drive simulator on vcan, DDS sessions" : "in-process") << ")\n\n"
     << r.people.size() << " people, seed" << (r.seeds.empty() ? " " + std::to_string(r.options.seed) : [&] {
          std::string list = "s";
          for (const auto seed : r.seeds) list += " " + std::to_string(seed);
          return list + " pooled";
        }()) << ", " << r.options.training_trials
     << " training trials per condition (ATL batches of " << r.options.atl_batch << "), "
     << r.options.validation_trials << " RS validation and " << r.options.test_trials
     << " RS test trials per person; population " << r.options.population_kind << "; label "
     << (r.options.corrected_labels ? "press + speed x reaction time" : "distance at rest") << "; "
     << s.censored_trials << " censored trials.\n\n"
     << "Median comfort-distance error **vs the person's preference** (where they want the robot; "
        "the headline) and vs where their test stops came to rest:\n\n"
     << "| model | test MAE mean (sd) | vs general | vs preference | vs test stops at rest |\n"
        "| --- | --- | --- | --- | --- |\n"
     << "| general | " << fmt(s.mean_mae_general) << " (" << fmt(s.sd_mae_general) << ") | - | "
     << fmt(s.median_pref_cm_general, 1) << " cm | " << fmt(s.median_cm_general, 1) << " cm |\n"
     << "| personal, ATL | " << fmt(s.mean_mae_atl) << " (" << fmt(s.sd_mae_atl) << ") | "
     << fmt(-100 * s.improvement_atl, 1) << " % | " << fmt(s.median_pref_cm_atl, 1) << " cm | "
     << fmt(s.median_cm_atl, 1) << " cm |\n"
     << "| personal, RS (the default) | " << fmt(s.mean_mae_rs) << " (" << fmt(s.sd_mae_rs) << ") | "
     << fmt(-100 * s.improvement_rs, 1) << " % | " << fmt(s.median_pref_cm_rs, 1) << " cm | "
     << fmt(s.median_cm_rs, 1) << " cm |\n"
     << "| FT-RS network alone | | | " << fmt(s.median_pref_cm_rs_network, 1) << " cm | |\n"
     << "| baseline: " << fmt(r.options.smoother_width_deg, 0) << " deg kernel smoother | | | "
     << fmt(s.median_pref_cm_smoother, 1) << " cm | |\n"
     << "| baseline: own median | | | " << fmt(s.median_pref_cm_own_median, 1) << " cm | |\n\n"
     << "Lower-tailed paired t-tests of the error vs the preference (cm):\n\n"
     << "| A | B | mean (sd) A | mean (sd) B | p | df | t |\n| --- | --- | --- | --- | --- | --- | --- |\n"
     << ttest_row("personal RS", "smoother", s.rs_vs_smoother_pref)
     << ttest_row("personal RS", "general", s.rs_vs_general_pref)
     << "\nBy kind of person (median cm vs preference):\n\n"
        "| kind | people | general | smoother | own median | FT-RS network | personal RS | "
        "p (RS < smoother) | p (RS < general) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& k : s.kinds) {
    md << "| " << k.kind << " | " << k.people << " | " << fmt(k.general, 1) << " | "
       << fmt(k.smoother, 1) << " | " << fmt(k.own_median, 1) << " | " << fmt(k.rs_network, 1)
       << " | " << fmt(k.rs, 1) << " | " << fmt(k.rs_vs_smoother.p_lower, 4) << " | "
       << fmt(k.rs_vs_general.p_lower, 4) << " |\n";
  }
  md << "\n"
     << "Lower-tailed paired t-tests (the study's Table I):\n\n"
     << "| A | B | mean (sd) A | mean (sd) B | p | df | t |\n| --- | --- | --- | --- | --- | --- | --- |\n"
     << ttest_row("RS", "ATL", s.rs_vs_atl) << ttest_row("RS", "not FT", s.rs_vs_general)
     << ttest_row("ATL", "not FT", s.atl_vs_general) << ttest_row("ATL", "RS", s.atl_vs_rs)
     << "\nSpearman, training-bearing sd vs MAE (ATL and RS models pooled): r(" << s.spread_vs_mae.df
     << ") = " << fmt(s.spread_vs_mae.r) << ", p = " << fmt(s.spread_vs_mae.p_two_sided, 4)
     << ".\nSpearman, KS(ATL, RS bearings) vs FT-ATL MAE: r(" << s.ks_vs_atl_mae.df
     << ") = " << fmt(s.ks_vs_atl_mae.r) << ", p = " << fmt(s.ks_vs_atl_mae.p_two_sided, 4)
     << ".\n\nSlowest fine-tuning (all learning rates tried): " << fmt(s.max_fine_tune_seconds, 3)
     << " s. The robot's plausibility gate held back " << s.gate_constrained_models << " of "
     << 2 * r.people.size()
     << " fine-tuned models (an epoch better on validation refused; an earlier one, or the farthest "
        "point towards the refused one that the gate accepts, kept).\n";
  if (r.mode == "hil") {
    md << "\nHIL: per-trial overhead beyond the robot's travel time, median " << fmt(s.median_trial_overhead_s, 3)
       << " s (p90 " << fmt(s.p90_trial_overhead_s, 3) << " s); travel time median "
       << fmt(s.median_travel_s, 2) << " s; one person " << fmt(s.median_person_seconds, 1)
       << " s (median); the daemon reported the person's FT-ATL model version for "
       << s.model_swaps_confirmed << " of " << r.people.size() << " people.\n";
  }
  md << "\nPer person: people.csv; chart: " << kStudyChartFile << ".\n";
  write_study_chart(r, dir);
  write_bearing_spread_chart(r, dir);
  md << "\n## Bearing spread and fine-tuned error (RS vs ATL)\n\n"
     << "Per person and condition, the sd of the training bearings against the FT model's test "
        "MAE: " << kBearingSpreadChartFile << " (Spearman over both conditions r(" << s.spread_vs_mae.df
     << ") = " << fmt(s.spread_vs_mae.r) << ", p = " << fmt(s.spread_vs_mae.p_two_sided, 4)
     << ").\n\n| | training-bearing sd, mean (deg) | FT test MAE, mean |\n| --- | --- | --- |\n";
  {
    std::vector<double> atl_sd, rs_sd;
    for (const auto& p : r.people) {
      atl_sd.push_back(p.atl.bearing_sd_deg);
      rs_sd.push_back(p.rs.bearing_sd_deg);
    }
    md << "| ATL | " << fmt(r.people.empty() ? 0.0 : mean(atl_sd), 1) << " | " << fmt(s.mean_mae_atl)
       << " |\n| RS | " << fmt(r.people.empty() ? 0.0 : mean(rs_sd), 1) << " | " << fmt(s.mean_mae_rs)
       << " |\n";
  }
  if (s.people_with_both_conditions == 0) return;
  std::ofstream csv(dir / "conditions.csv");
  csv << "person,virtual_scale,virtual_offset_m,physical_stops,virtual_stops,physical_outliers,"
         "virtual_outliers,physical_sd_before_m,physical_sd_after_m,virtual_sd_before_m,"
         "virtual_sd_after_m,abs_mean_diff_before_m,abs_mean_diff_after_m\n";
  md << "\n## Virtual vs physical condition\n\n"
     << "Each person also stopped a virtual robot once at the bearing of each of their physical "
        "stops (virtual preference = scale x physical + offset, drawn per person). Outliers: the "
        "Isolation Forest per person and condition. Per person: conditions.csv.\n\n"
     << "Stop-distance variation (sd, cm) before and after outlier removal (the study's appendix "
        "table; its figures are the virtual condition's):\n\n"
     << "| person | virtual before | virtual after | physical before | physical after | "
        "outliers virtual / physical |\n| --- | --- | --- | --- | --- | --- |\n";
  std::ostringstream diff;
  diff << "\n|mean virtual stop - mean physical stop| per person (cm), before and after outlier "
          "removal:\n\n| person | scale | offset (cm) | before | after | change |\n"
          "| --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : r.people) {
    const auto c = compare_conditions(p);
    csv << p.profile.id << ',' << p.profile.virtual_scale << ',' << p.profile.virtual_offset_m
        << ',' << c.physical_stops << ',' << c.virtual_stops << ',' << c.physical_outliers << ','
        << c.virtual_outliers << ',' << c.physical_sd_before_m << ',' << c.physical_sd_after_m
        << ',' << c.virtual_sd_before_m << ',' << c.virtual_sd_after_m << ','
        << c.abs_mean_diff_before_m << ',' << c.abs_mean_diff_after_m << '\n';
    md << "| " << p.profile.id << " | " << fmt(100 * c.virtual_sd_before_m, 1) << " | "
       << fmt(100 * c.virtual_sd_after_m, 1) << " | " << fmt(100 * c.physical_sd_before_m, 1)
       << " | " << fmt(100 * c.physical_sd_after_m, 1) << " | " << c.virtual_outliers << " / "
       << c.physical_outliers << " |\n";
    const double change = c.abs_mean_diff_before_m > 0
                              ? 100 * (c.abs_mean_diff_after_m / c.abs_mean_diff_before_m - 1)
                              : 0.0;
    diff << "| " << p.profile.id << " | " << fmt(p.profile.virtual_scale) << " | "
         << fmt(100 * p.profile.virtual_offset_m, 1) << " | "
         << fmt(100 * c.abs_mean_diff_before_m, 1) << " | " << fmt(100 * c.abs_mean_diff_after_m, 1)
         << " | " << fmt(change, 0) << " % |\n";
  }
  md << diff.str() << "\nMean over " << s.people_with_both_conditions << " people: "
     << fmt(100 * s.mean_abs_diff_before_m, 1) << " cm before, " << fmt(100 * s.mean_abs_diff_after_m, 1)
     << " cm after outlier removal (the study: 23 % lower after).\n";
}

}  // namespace proxbase::hil_sim

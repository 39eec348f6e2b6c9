#include "proxbase/personalize/personalize.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "proxbase/personalize/scenario.hpp"

namespace proxbase::personalize {

namespace {

std::set<std::int64_t> validation_ids(const PreferenceStore& store, std::int64_t person_id,
                                      const std::vector<TrialRecord>& usable,
                                      const PersonalizeOptions& o) {
  std::set<std::int64_t> rs_sessions;
  for (const auto& s : store.sessions_for_person(person_id))
    if (s.sampler == "rs") rs_sessions.insert(s.id);
  std::vector<std::int64_t> rs;
  for (const auto& t : usable)
    if (rs_sessions.count(t.session_id)) rs.push_back(t.id);
  std::set<std::int64_t> out;
  if (rs.size() >= 2) {
    auto k = static_cast<std::size_t>(std::ceil(o.validation_fraction * static_cast<double>(rs.size())));
    k = std::clamp<std::size_t>(std::max<std::size_t>(k, static_cast<std::size_t>(o.min_validation_trials)),
                                1, rs.size() - 1);
    out.insert(rs.end() - static_cast<std::ptrdiff_t>(k), rs.end());
  } else if (usable.size() >= 4) {
    for (std::size_t i = 3; i < usable.size(); i += 4) out.insert(usable[i].id);
  }
  return out;
}

}  // namespace

std::optional<TrialObservation> trial_observation(const TrialRecord& t, const LabelModel& m) {
  // Physical trials only: a stop in front of the tablet's virtual robot is a different
  // measurement (people stop it nearer, docs/personalization.md) and would teach the base a
  // distance it should not keep; the virtual->physical mapping (learning/mapping) uses them.
  if (t.condition != Condition::kPhysical || !t.stop_distance_m) return std::nullopt;
  if (t.censoring == Censoring::kCloserThan &&
      (t.stop_source == StopSource::kComfortHalt || t.stop_source == StopSource::kPerson)) {
    // The press had not arrived when the base reached the floor: the person's crossing came
    // less than a reaction time before, so they want less than floor + speed x reaction time.
    return TrialObservation{corrected_preference_m(*t.stop_distance_m, t.speed_mps, m.reaction_time_s),
                            Censoring::kCloserThan};
  }
  if (t.stop_source != StopSource::kPerson) return std::nullopt;
  if (t.press_distance_m) {
    const double v = t.press_speed_mps.value_or(t.speed_mps);
    return TrialObservation{corrected_preference_m(*t.press_distance_m, v, m.reaction_time_s),
                            t.censoring};
  }
  const double v = t.speed_mps;  // a v5 row: only the distance at rest and the commanded speed
  const double press = *t.stop_distance_m + v * v / (2.0 * m.legacy_brake_decel_mps2);
  return TrialObservation{corrected_preference_m(press, v, m.reaction_time_s), Censoring::kNone};
}

std::optional<double> trial_preference_m(const TrialRecord& t, double reaction_time_s) {
  LabelModel m;
  m.reaction_time_s = reaction_time_s;
  const auto o = trial_observation(t, m);
  if (!o || o->censoring != Censoring::kNone) return std::nullopt;
  return o->distance_m;
}

double person_reaction_time_s(const PreferenceStore& store, std::int64_t person_row) {
  const auto test = store.latest_reaction_test(person_row);
  return reaction_time_or_prior(test ? std::optional<double>(test->reaction_time_s) : std::nullopt);
}

std::vector<TrialRecord> person_stops(const PreferenceStore& store, std::int64_t person_row) {
  std::vector<TrialRecord> usable;
  for (auto& t : store.trials_for_person(person_row))
    if (trial_observation(t, LabelModel{})) usable.push_back(std::move(t));
  return usable;
}

std::vector<std::int64_t> outlier_stop_ids(const std::vector<TrialRecord>& stops,
                                           const PersonalizeOptions& o, double reaction_time_s) {
  std::vector<std::int64_t> out;
  if (!o.remove_outliers || stops.empty()) return out;
  std::vector<double> b, d;
  std::vector<std::int64_t> ids;
  for (const auto& t : stops) {
    if (const auto wanted = trial_preference_m(t, reaction_time_s)) {
      b.push_back(t.bearing_rad);
      d.push_back(*wanted);
      ids.push_back(t.id);
    }
  }
  const auto flags = flag_outlier_stops(b, d, o.outliers);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (flags[i]) out.push_back(ids[i]);
  return out;
}

void require_sound_store(const PreferenceStore& store) {
  const std::vector<std::string> problems = store.integrity_problems();
  if (problems.empty()) return;
  std::string message = "preference store " + store.path().string() +
                        " failed its integrity check (PRAGMA integrity_check), refusing to use it "
                        "(restore a backup, or `sqlite3 FILE .recover` into a new file):";
  // One finding can span lines ("*** in database main ***\nPage 13 is never used"): indent each.
  for (const std::string& p : problems) {
    message += "\n  ";
    for (const char c : p) message += c == '\n' ? std::string("\n  ") : std::string(1, c);
  }
  throw StoreError(message);
}

PersonalizeResult personalize_person(PreferenceStore& store, const std::string& person,
                                     const proxemics::ModelData& base,
                                     std::optional<std::int64_t> parent_row,
                                     const std::filesystem::path& model_file,
                                     const PersonalizeOptions& o) {
  require_sound_store(store);
  const auto record = store.find_person(person);
  if (!record) throw std::runtime_error("personalize: unknown person '" + person + "'");
  const std::vector<TrialRecord> usable = person_stops(store, record->id);
  if (usable.empty())
    throw std::runtime_error("personalize: '" + person + "' has no stops made by the person");

  LabelModel label_model = o.label_model;
  if (o.reaction_time_from_store) label_model.reaction_time_s = person_reaction_time_s(store, record->id);
  const auto outlier_ids = outlier_stop_ids(usable, o, label_model.reaction_time_s);
  const std::set<std::int64_t> outliers(outlier_ids.begin(), outlier_ids.end());
  const std::set<std::int64_t> training_sessions(o.training_sessions.begin(),
                                                 o.training_sessions.end());
  const std::set<std::int64_t> validation_sessions(o.validation_sessions.begin(),
                                                   o.validation_sessions.end());
  std::set<std::int64_t> held_out;
  if (validation_sessions.empty()) {
    held_out = validation_ids(store, record->id, usable, o);
  } else {
    for (const auto& t : usable)
      if (validation_sessions.count(t.session_id)) held_out.insert(t.id);
  }
  auto in_training = [&](const TrialRecord& t) {
    if (held_out.count(t.id)) return false;
    if (!training_sessions.empty()) return training_sessions.count(t.session_id) > 0;
    return validation_sessions.empty() || validation_sessions.count(t.session_id) == 0;
  };

  PersonalizeResult result;
  result.reaction_time_s = label_model.reaction_time_s;
  std::vector<LabelledExample> train, validation;
  std::vector<BearingObservation> exact;
  for (const auto& t : usable) {
    const bool is_validation = held_out.count(t.id) > 0;
    if (!is_validation && !in_training(t)) continue;
    if (outliers.count(t.id)) {
      result.outlier_trial_ids.push_back(t.id);
      continue;
    }
    const auto obs = trial_observation(t, label_model);
    if (!obs) continue;
    // A censored trial says only on which side the preference lies: a one-sided constraint in
    // training; validation measures crossings, which it has none of (a floor halt among the
    // validation trials still bounds the bearing correction).
    if (is_validation && obs->censoring != Censoring::kNone) {
      if (obs->censoring == Censoring::kCloserThan)
        exact.push_back({scene_from_json(t.scenario_json), t.bearing_rad, obs->distance_m,
                         obs->censoring});
      continue;
    }
    if (obs->censoring != Censoring::kNone) ++result.censored_training_trials;
    const auto scene = scene_from_json(t.scenario_json);
    auto e = labels_from_observation(scene, t.bearing_rad, obs->distance_m, obs->censoring,
                                     o.labels, t.id);
    // The correction fits every exact stop, validation ones too: fine-tuning only chose its
    // epoch and rate on them (measured: 5.8 -> 5.6 and 6.2 -> 5.0 cm on the dev populations).
    // A floor halt enters the correction as a one-sided residual (bearing_correction.hpp).
    if (obs->censoring != Censoring::kFartherThan)
      exact.push_back({scene, t.bearing_rad, obs->distance_m, obs->censoring});
    auto& dest = is_validation ? validation : train;
    (is_validation ? result.validation_trial_ids : result.training_trial_ids).push_back(t.id);
    dest.insert(dest.end(), e.begin(), e.end());
  }
  if (train.empty()) throw std::runtime_error("personalize: no training stops left after outlier removal");

  auto ft = fine_tune_selecting_learning_rate(base, train, validation, o.fine_tune, o.learning_rates);
  ft.model = with_bearing_correction(ft.model, exact, o.comfort, o.correction, o.fine_tune.gate,
                                     &result.correction, &base);
  proxemics::save_model_file(ft.model, model_file);
  result.model = std::move(ft.model);
  result.report = ft.report;

  ModelVersionRecord version;
  version.person_id = record->id;
  version.parent_id = parent_row;
  version.model_version_id = result.model.model_version_id;
  version.file_path = std::filesystem::absolute(model_file).string();
  version.file_sha256 = sha256_file_hex(model_file);
  auto metrics = nlohmann::json::parse(to_json(result.report));
  metrics["reaction_time_s"] = result.reaction_time_s;
  metrics["censored_training_trials"] = result.censored_training_trials;
  metrics["bearing_correction"] = {{"applied", result.correction.applied},
                                   {"points", result.correction.points},
                                   {"floor_halts", result.correction.floor_halts},
                                   {"trimmed", result.correction.trimmed},
                                   {"length_scale_rad", result.correction.length_scale_rad},
                                   {"mean_residual_m", result.correction.mean_residual_m},
                                   {"max_abs_m", result.correction.max_abs_m},
                                   {"gate_shrinks", result.correction.gate_shrinks},
                                   {"on_the_base_model", result.correction.on_fallback}};
  version.metrics_json = metrics.dump();
  version.training_trial_ids = result.training_trial_ids;
  version.validation_trial_ids = result.validation_trial_ids;
  version.outlier_trial_ids = result.outlier_trial_ids;
  result.model_version_row = store.add_model_version(version);
  return result;
}

}  // namespace proxbase::personalize

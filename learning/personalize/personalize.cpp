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

std::vector<TrialRecord> person_stops(const PreferenceStore& store, std::int64_t person_row) {
  std::vector<TrialRecord> usable;
  // Physical stops only: a stop in front of the tablet's virtual robot is a different
  // measurement (people stop it nearer, docs/personalization.md) and would teach the base a
  // distance it should not keep; the virtual->physical mapping (learning/mapping) is what uses them.
  for (auto& t : store.trials_for_person(person_row))
    if (t.stop_source == StopSource::kPerson && t.stop_distance_m && t.condition == Condition::kPhysical)
      usable.push_back(std::move(t));
  return usable;
}

std::vector<std::int64_t> outlier_stop_ids(const std::vector<TrialRecord>& stops,
                                           const PersonalizeOptions& o) {
  std::vector<std::int64_t> out;
  if (!o.remove_outliers || stops.empty()) return out;
  std::vector<double> b, d;
  for (const auto& t : stops) {
    b.push_back(t.bearing_rad);
    d.push_back(*t.stop_distance_m);
  }
  const auto flags = flag_outlier_stops(b, d, o.outliers);
  for (std::size_t i = 0; i < stops.size(); ++i)
    if (flags[i]) out.push_back(stops[i].id);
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

  const auto outlier_ids = outlier_stop_ids(usable, o);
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
  std::vector<LabelledExample> train, validation;
  for (const auto& t : usable) {
    const bool is_validation = held_out.count(t.id) > 0;
    if (!is_validation && !in_training(t)) continue;
    if (outliers.count(t.id)) {
      result.outlier_trial_ids.push_back(t.id);
      continue;
    }
    const auto scene = scene_from_json(t.scenario_json);
    auto e = labels_from_stop(scene, t.bearing_rad, *t.stop_distance_m, o.labels, t.id);
    auto& dest = is_validation ? validation : train;
    (is_validation ? result.validation_trial_ids : result.training_trial_ids).push_back(t.id);
    dest.insert(dest.end(), e.begin(), e.end());
  }
  if (train.empty()) throw std::runtime_error("personalize: no training stops left after outlier removal");

  auto ft = fine_tune_selecting_learning_rate(base, train, validation, o.fine_tune, o.learning_rates);
  proxemics::save_model_file(ft.model, model_file);
  result.model = std::move(ft.model);
  result.report = ft.report;

  ModelVersionRecord version;
  version.person_id = record->id;
  version.parent_id = parent_row;
  version.model_version_id = result.model.model_version_id;
  version.file_path = std::filesystem::absolute(model_file).string();
  version.file_sha256 = sha256_file_hex(model_file);
  version.metrics_json = to_json(result.report);
  version.training_trial_ids = result.training_trial_ids;
  version.validation_trial_ids = result.validation_trial_ids;
  version.outlier_trial_ids = result.outlier_trial_ids;
  result.model_version_row = store.add_model_version(version);
  return result;
}

}  // namespace proxbase::personalize

#include "proxbase/personalize/personalize.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "proxbase/personalize/scenario.hpp"
#include "proxbase/personalize/study.hpp"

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

PersonalizeResult personalize_person(PreferenceStore& store, const std::string& person,
                                     const proxemics::ModelData& base,
                                     std::optional<std::int64_t> parent_row,
                                     const std::filesystem::path& model_file,
                                     const PersonalizeOptions& o) {
  const auto record = store.find_person(person);
  if (!record) throw std::runtime_error("personalize: unknown person '" + person + "'");
  std::vector<TrialRecord> usable;
  for (auto& t : store.trials_for_person(record->id))
    if (t.stop_source == StopSource::kPerson && t.stop_distance_m) usable.push_back(std::move(t));
  if (usable.empty())
    throw std::runtime_error("personalize: '" + person + "' has no stops made by the person");

  std::vector<bool> outlier(usable.size(), false);
  if (o.remove_outliers) {
    std::vector<double> b, d;
    for (const auto& t : usable) {
      b.push_back(t.bearing_rad);
      d.push_back(*t.stop_distance_m);
    }
    outlier = flag_outlier_stops(b, d, o.outliers);
  }
  const auto held_out = validation_ids(store, record->id, usable, o);

  PersonalizeResult result;
  std::vector<LabelledExample> train, validation;
  for (std::size_t i = 0; i < usable.size(); ++i) {
    const auto& t = usable[i];
    if (outlier[i]) {
      result.outlier_trial_ids.push_back(t.id);
      continue;
    }
    const auto scene = scene_from_json(t.scenario_json);
    auto e = labels_from_stop(scene, t.bearing_rad, *t.stop_distance_m, o.labels, t.id);
    auto& dest = held_out.count(t.id) ? validation : train;
    (held_out.count(t.id) ? result.validation_trial_ids : result.training_trial_ids).push_back(t.id);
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

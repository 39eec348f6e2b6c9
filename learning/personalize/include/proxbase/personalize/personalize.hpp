// From the preference store to a new personal model (the core of `proxbase personalize`):
// the person's trials stopped by the person (halts/timeouts are not preferences), outlier
// removal, a validation split of held-out RS trials, output-layer fine-tuning, the model file
// written atomically, and a model version (parent, trial ids by role, metrics, SHA-256) stored.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "proxbase/personalize/fine_tune.hpp"
#include "proxbase/personalize/isolation_forest.hpp"
#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace proxbase::personalize {

struct PersonalizeOptions {
  // The last validation_fraction of the person's RS-session trials (at least
  // min_validation_trials when there are enough) are held out; without RS trials, every 4th trial.
  double validation_fraction = 0.25;
  int min_validation_trials = 2;
  bool remove_outliers = true;
  StopOutlierOptions outliers;
  LabelOptions labels;
  FineTuneOptions fine_tune;
  std::vector<double> learning_rates = default_learning_rates();
  // Restrict the split to sessions (the study's protocol: a training set and a validation set
  // of their own, test sessions never seen). Empty training_sessions = every session not in
  // validation_sessions; empty validation_sessions = the RS rule above. Outlier removal still
  // looks at ALL the person's stops (a stop is judged against everything the person did).
  std::vector<std::int64_t> training_sessions;
  std::vector<std::int64_t> validation_sessions;
};

struct PersonalizeResult {
  proxemics::ModelData model;
  FineTuneReport report;
  std::int64_t model_version_row = 0;  // id in model_versions
  std::vector<std::int64_t> training_trial_ids, validation_trial_ids, outlier_trial_ids;
};

// The person's stops (stop source "person", with a distance, the physical condition: what the
// base itself should keep) in store order, and the ids of
// those the Isolation Forest flags as outliers (empty when options.remove_outliers is false).
// personalize_person() removes exactly these.
std::vector<TrialRecord> person_stops(const PreferenceStore& store, std::int64_t person_row);
std::vector<std::int64_t> outlier_stop_ids(const std::vector<TrialRecord>& stops,
                                           const PersonalizeOptions& options);

// Throws StoreError naming the store and SQLite's findings when store.integrity_problems() is
// not empty: a damaged store can still return rows, and a model must not be fine-tuned on them.
void require_sound_store(const PreferenceStore& store);

// parent_row: the model_versions row of `base` when it is stored (empty for the general model).
// Checks the store first (require_sound_store). Throws std::runtime_error when the person is
// unknown or has no usable stops.
PersonalizeResult personalize_person(PreferenceStore& store, const std::string& person,
                                     const proxemics::ModelData& base,
                                     std::optional<std::int64_t> parent_row,
                                     const std::filesystem::path& model_file,
                                     const PersonalizeOptions& options = {});

}  // namespace proxbase::personalize

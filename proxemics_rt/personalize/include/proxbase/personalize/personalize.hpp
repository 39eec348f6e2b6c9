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
  std::vector<double> learning_rates = {5e-5, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2};
};

struct PersonalizeResult {
  proxemics::ModelData model;
  FineTuneReport report;
  std::int64_t model_version_row = 0;  // id in model_versions
  std::vector<std::int64_t> training_trial_ids, validation_trial_ids, outlier_trial_ids;
};

// parent_row: the model_versions row of `base` when it is stored (empty for the general model).
// Throws std::runtime_error when the person is unknown or has no usable stops.
PersonalizeResult personalize_person(PreferenceStore& store, const std::string& person,
                                     const proxemics::ModelData& base,
                                     std::optional<std::int64_t> parent_row,
                                     const std::filesystem::path& model_file,
                                     const PersonalizeOptions& options = {});

}  // namespace proxbase::personalize

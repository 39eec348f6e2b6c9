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

#include "proxbase/personalize/bearing_correction.hpp"
#include "proxbase/personalize/fine_tune.hpp"
#include "proxbase/personalize/isolation_forest.hpp"
#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/personalize/reaction_time.hpp"

namespace proxbase::personalize {

// What one stored trial says about the person's preference (docs/personalization.md, "The
// label"): a distance and on which side of it the preference lies (kNone: at it). Empty for a
// trial that says nothing (a timeout, someone else's Stop, a fault, the virtual condition, a
// comfort-distance halt the person let happen).
struct TrialObservation {
  double distance_m = 0;
  Censoring censoring = Censoring::kNone;
};
struct LabelModel {
  double reaction_time_s = 0.5;  // the person's (reaction_time_or_prior)
  // Rows recorded before v6 have no press distance: the press is reconstructed from the at-rest
  // distance as at rest + commanded speed^2 / (2 x this) (a user Stop is the drives' quick stop,
  // robot config limits.quick_stop_decel).
  double legacy_brake_decel_mps2 = 1.5;
};
std::optional<TrialObservation> trial_observation(const TrialRecord& trial, const LabelModel& model);
// The uncensored preference of a person's stop (trial_observation's distance when kNone).
std::optional<double> trial_preference_m(const TrialRecord& trial, double reaction_time_s);
// The person's reaction time for labels: their latest valid test, else kReactionTimePriorS.
double person_reaction_time_s(const PreferenceStore& store, std::int64_t person_row);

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
  // The label model; its reaction time is the person's (person_reaction_time_s) unless set.
  LabelModel label_model;
  bool reaction_time_from_store = true;
  // The personal model = the fine-tuned network + this bearing correction (bearing_correction.hpp)
  // of the training trials' exact preferences, found through `comfort` (the robot's search).
  BearingCorrectionOptions correction;
  ComfortOptions comfort;
};

struct PersonalizeResult {
  proxemics::ModelData model;
  FineTuneReport report;
  std::int64_t model_version_row = 0;  // id in model_versions
  std::vector<std::int64_t> training_trial_ids, validation_trial_ids, outlier_trial_ids;
  double reaction_time_s = 0;  // what the labels used
  BearingCorrectionReport correction;
  int censored_training_trials = 0;
};

// The person's physical trials that say something about their preference (trial_observation:
// their own stops, and halts at the floor) in store order, and the ids of the uncensored ones
// the Isolation Forest flags as outliers, judged on their corrected preference (empty when
// options.remove_outliers is false). personalize_person() removes exactly these.
std::vector<TrialRecord> person_stops(const PreferenceStore& store, std::int64_t person_row);
std::vector<std::int64_t> outlier_stop_ids(const std::vector<TrialRecord>& stops,
                                           const PersonalizeOptions& options,
                                           double reaction_time_s = kReactionTimePriorS);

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

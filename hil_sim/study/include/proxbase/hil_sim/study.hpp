// The study reproduced in-process (the study's §III-A / §IV-A protocol) on
// simulated people: for each person, RS trials for validation and test, ATL and RS training sets
// of equal size, outlier removal over the person's stops, fine-tuning of the general model on
// each training set, and evaluation of the general model, FT-ATL and FT-RS on the test trials.
// The labels, fine-tuning and evaluation are the same functions the on-robot path uses; where
// the trials come from is a StudyTrialSource: hil_sim's simulated approach in-process
// (run_study), or real preference sessions against the daemon over DDS and the drive simulator
// on vcan (hil_sim/scenario's HIL study, `proxbase study` by default).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "proxbase/hil_sim/simulated_person.hpp"
#include "proxbase/personalize/bearing_correction.hpp"
#include "proxbase/personalize/fine_tune.hpp"
#include "proxbase/personalize/isolation_forest.hpp"
#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/offline_model.hpp"
#include "proxbase/personalize/personalize.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/stats.hpp"

namespace proxbase::hil_sim {

// A 7 m x 5 m conference room, the person seated in the middle facing the long side.
proxemics::Scene default_study_room();
// The study's approach: 0.3 m/s, the drives' quick stop after a Stop, the robot's 0.35 m floor.
ApproachOptions study_approach();

struct StudyOptions {
  int people = 24;
  std::uint64_t seed = 1;
  int training_trials = 18;    // per condition (ATL and RS: equal size)
  int atl_batch = 6;           // ATL retrains after each labelled batch
  int validation_trials = 6;   // RS
  int test_trials = 9;         // RS
  bool remove_outliers = true;
  personalize::StopOutlierOptions outliers;
  // The study's other condition: the person also stops a virtual robot on the tablet, once at
  // each bearing of their physical stops (all four sets). Simulated in-process in every mode
  // (the virtual robot never moves the base), with a VirtualUser of its own, so the physical
  // trials, the fine-tuning and every existing figure are the same with or without it.
  bool virtual_condition = true;
  // Learning rates tried on the validation trials (the best one per person is kept). The
  // study's single setting is {5e-5}; see docs/personalization.md for the measurement.
  std::vector<double> learning_rates = personalize::default_learning_rates();
  personalize::FineTuneOptions fine_tune;
  personalize::LabelOptions labels;
  personalize::ComfortOptions comfort;
  PopulationOptions population;
  // "family" (draw_population, the project's own people) or "extended" (people unlike them,
  // draw_extended_population).
  std::string population_kind = "family";
  ApproachOptions approach = study_approach();
  // Each approach starts as far as the room allows along its bearing (up to 3 m,
  // personalize::start_distance_in_room), as the companion's sessions do; false: approach.start_m.
  bool start_from_room = true;
  // The label (docs/personalization.md): true, press distance + speed x the person's reaction
  // time (measured by the companion's task, reaction_task), censored trials as one-sided
  // constraints; false, the distance at rest (the old label, for comparison).
  bool corrected_labels = true;
  bool reaction_task = true;       // false: every person gets kReactionTimePriorS
  personalize::BearingCorrectionOptions correction;  // the personal model's
  bool fine_tune_network = true;
  // The bearing correction also fits the validation stops (fine-tuning only chose its epoch and
  // rate on them): every stop the person made counts.
  bool correction_uses_validation = true;   // false: the personal model = the general network + correction
  double smoother_width_deg = 20;  // the kernel-smoother baseline's Gaussian sd
  // The slow last stretch, as the daemon drives it for a session (session::SessionOptions):
  // from slow_zone_m beyond the running (general) model's comfort distance along the bearing, at
  // slow_speed_mps; 0 = off. In-process here; the HIL study's sessions ask the daemon for it.
  double slow_zone_m = 0.6;
  double slow_speed_mps = 0.15;
  personalize::BearingRange range;
  personalize::AtlSampler::Options atl;
  proxemics::Scene room = default_study_room();  // room and person pose (robot pose ignored)
};

struct SimTrial {
  double bearing_rad = 0;
  double stop_distance_m = 0;      // at rest
  double start_m = 0;              // where the approach started
  double speed_mps = 0;            // commanded
  std::optional<double> press_distance_m;  // the person's press (empty: halted at the floor)
  double press_speed_mps = 0;
  personalize::Censoring censoring = personalize::Censoring::kNone;
  double preference_m = 0;         // the simulated truth at this bearing (evaluation only)
  bool outlier = false;        // flagged by the Isolation Forest
  bool planted_outlier = false;  // the simulated person's distracted press (ground truth)
  std::int64_t trial_row = 0;    // preference-store id (HIL study); 0 in-process
  std::optional<proxemics::Scene> scene;  // the recorded scene (HIL); in-process: options.room
};

// What a trial says about the preference, by the store's label model
// (personalize::trial_observation); corrected = false: the old at-rest label, censored trials
// dropped.
std::optional<personalize::TrialObservation> sim_observation(const SimTrial& trial,
                                                             double reaction_time_s, bool corrected);

// What a HIL study measured for one person (absent in-process).
struct HilPersonStats {
  int approaches = 0;                 // trials run, all sets
  int person_stops = 0;               // of which the person stopped
  int base_faults = 0;                // sessions ended by a watchdog/fault, Reset and resumed
  std::vector<double> trial_overhead_s;  // per trial: whole trial step - the robot's travel time
  std::vector<double> travel_s;          // per trial: approach command -> base at rest
  double seconds = 0;                 // wall time of this person (trials, fine-tuning, swap)
  std::int64_t atl_model_row = 0, rs_model_row = 0;  // model_versions rows in the store
  std::uint32_t installed_model_version = 0;  // FT-ATL model written to the daemon's model path
  std::uint32_t daemon_model_version = 0;     // what ComfortRadius reported afterwards (0 = none)
  double swap_seconds = 0;            // model file written -> ComfortRadius reports it
};

struct ConditionResult {
  double mae = 0;            // score MAE on the test labels
  // mean |comfort distance - where the test trials came to rest| (the at-rest figure)
  double comfort_cm = 0;
  // mean |comfort distance - the person's preference| at the test bearings (the headline: the
  // simulated truth, where the person wants the robot; no trial noise)
  double comfort_pref_cm = 0;
  double bearing_sd_deg = 0; // spread of the training bearings (0 for the general model)
  double learning_rate = 0;
  personalize::FineTuneReport report;
};

struct PersonResult {
  PersonProfile profile;
  // atl, rs: the personal models (fine-tuned + bearing correction); rs_network: FT-RS alone;
  // smoother, own_median: baselines over the person's RS training preferences (no model).
  ConditionResult general, atl, rs, rs_network, smoother, own_median;
  double reaction_time_s = 0;      // what the labels used (measured, or the prior)
  bool reaction_measured = false;
  int censored_trials = 0;         // all sets
  personalize::BearingCorrectionReport rs_correction;
  double ks_atl_vs_rs = 0;   // KS statistic between the ATL and RS training bearings
  int outliers_removed = 0;
  int planted_outliers = 0;
  std::vector<SimTrial> atl_train, rs_train, validation, test;
  // The virtual condition (StudyOptions::virtual_condition); outlier flags from a forest over
  // these stops alone (the shift between conditions is not an outlier).
  std::vector<SimTrial> virtual_trials;
  int virtual_outliers_removed = 0;
  std::optional<HilPersonStats> hil;
};

// The study appendix's per-person comparisons of the two conditions, before and after outlier
// removal: the spread (sample sd) of the stop distances in each condition, and
// |mean virtual stop - mean physical stop|. Physical = all four sets. NaN where a condition has
// too few stops (sd: fewer than 2; mean: none).
struct ConditionComparison {
  double physical_sd_before_m = 0, physical_sd_after_m = 0;
  double virtual_sd_before_m = 0, virtual_sd_after_m = 0;
  double abs_mean_diff_before_m = 0, abs_mean_diff_after_m = 0;
  int physical_stops = 0, virtual_stops = 0;
  int physical_outliers = 0, virtual_outliers = 0;
};
ConditionComparison compare_conditions(const PersonResult& person);

struct StudySummary {
  double mean_mae_general = 0, sd_mae_general = 0;
  double mean_mae_atl = 0, sd_mae_atl = 0;
  double mean_mae_rs = 0, sd_mae_rs = 0;
  double improvement_atl = 0, improvement_rs = 0;  // relative to general, fraction
  double median_cm_general = 0, median_cm_atl = 0, median_cm_rs = 0;
  // The headline: vs the person's preference; and the baselines.
  double median_pref_cm_general = 0, median_pref_cm_atl = 0, median_pref_cm_rs = 0;
  double median_pref_cm_rs_network = 0, median_pref_cm_smoother = 0, median_pref_cm_own_median = 0;
  personalize::PairedTTest rs_vs_smoother_pref, rs_vs_general_pref;  // lower-tailed, cm
  struct Kind {
    std::string kind;
    int people = 0;
    double general = 0, rs = 0, rs_network = 0, smoother = 0, own_median = 0, atl = 0;  // median cm
    personalize::PairedTTest rs_vs_smoother, rs_vs_general;
  };
  std::vector<Kind> kinds;         // per person kind, in population order
  int censored_trials = 0;
  personalize::PairedTTest rs_vs_atl, rs_vs_general, atl_vs_general, atl_vs_rs;  // Table I rows (lower-tailed)
  personalize::Correlation spread_vs_mae;   // bearing sd vs MAE, ATL and RS models pooled
  personalize::Correlation ks_vs_atl_mae;   // KS(ATL, RS) vs FT-ATL MAE
  double max_fine_tune_seconds = 0;
  // Fine-tuned models (ATL and RS) in which the robot's plausibility gate refused at least one
  // epoch better on validation (FineTuneOptions::gate): the kept epoch is an earlier one.
  int gate_constrained_models = 0;
  // HIL study only (0 in-process): pooled over every trial of every person.
  double median_trial_overhead_s = 0, p90_trial_overhead_s = 0, median_travel_s = 0;
  double median_person_seconds = 0;
  int model_swaps_confirmed = 0;      // people whose FT model the daemon reported
  // Virtual condition (0 without it): mean over people of |mean virtual - mean physical|.
  double mean_abs_diff_before_m = 0, mean_abs_diff_after_m = 0;
  int people_with_both_conditions = 0;
};

struct StudyResult {
  StudyOptions options;
  std::string mode = "in-process";    // or "hil"
  std::vector<std::uint64_t> seeds;   // pool_studies: the seeds pooled (else empty)
  std::vector<PersonResult> people;
  StudySummary summary;
};

enum class StudySet { kValidation, kTest, kRsTraining, kAtlTraining };
const char* to_string(StudySet set) noexcept;

// Where a person's trials come from, and how a training set becomes a fine-tuned model. The
// protocol (which bearings, in which order, ATL retrained after each batch), the evaluation and
// the report are run_person()'s, the same for every source.
class StudyTrialSource {
 public:
  virtual ~StudyTrialSource() = default;
  virtual std::string mode() const = 0;
  virtual void begin_person(const PersonProfile& profile, std::uint64_t seed) = 0;
  // Approaches at these bearings (scene convention); the trials the person stopped, in order
  // (a halt or a timeout is not a preference).
  virtual std::vector<SimTrial> run_trials(const std::vector<double>& bearings, StudySet set) = 0;
  // Flags r's trials as Isolation-Forest outliers over all the person's stops; sets
  // r.outliers_removed.
  virtual void flag_outliers(PersonResult& r) = 0;
  // The general model fine-tuned on training (kRsTraining or kAtlTraining), validated on
  // r.validation (outliers skipped).
  virtual personalize::FineTuneResult fine_tune(const proxemics::ModelData& general, StudySet training,
                                   const PersonResult& r) = 0;
  virtual void end_person(PersonResult& /*r*/, const personalize::FineTuneResult* /*atl*/,
                          const personalize::FineTuneResult* /*rs*/) {}
};

// training_domain: features of the SocNav1 dev scenarios (the ATL sampler model's class 0).
// The in-process study (hil_sim's simulated approach).
StudyResult run_study(const proxemics::ModelData& general,
                      const std::vector<proxemics::FeatureVector>& training_domain,
                      const StudyOptions& options);
// The same protocol on any trial source (the HIL study passes its DDS/vcan source).
StudyResult run_study(const proxemics::ModelData& general,
                      const std::vector<proxemics::FeatureVector>& training_domain,
                      const StudyOptions& options, StudyTrialSource& source);

// Several studies of the same options but their seeds, as one: every person (ids renumbered
// in order), the summary over all of them; options.seed is the first study's.
StudyResult pool_studies(const std::vector<StudyResult>& studies);

// The outlier options run_person uses for this person (the forest's seed varies per person).
personalize::StopOutlierOptions person_outlier_options(const StudyOptions& options, int person_id);

// The seed of one person's trials (their VirtualUser, samplers) in a study of this seed.
std::uint64_t person_seed(std::uint64_t study_seed, int person_id) noexcept;

// Where this person, on average, stops the robot approaching at that bearing.
double expected_stop_distance_m(const PersonProfile& person, double bearing_rad,
                                const ApproachOptions& approach);
// The population a study of these options draws.
std::vector<PersonProfile> study_population(const StudyOptions& options);

// Records every person's stops (the four physical sets and the virtual trials, each a session
// with its Condition; person "sim-<id>") in a preference store, in-process results only (a HIL
// study's physical trials are in its own store already). The scenario is the study room with
// the robot at the stop. Returns the number of trials recorded.
int record_study_trials(const StudyResult& result, personalize::PreferenceStore& store);

// Writes report.md, people.csv and summary.json into dir (created if needed); with the virtual
// condition also conditions.csv and the two-condition sections of report.md.
void write_study_report(const StudyResult& result, const std::filesystem::path& dir);
std::string summary_json(const StudyResult& result);

}  // namespace proxbase::hil_sim

// The personal model's bearing correction (docs/personalization.md, "The personal model").
//
// The network's comfort distance changes smoothly with bearing: the bearing reaches it only
// through two of its 14 inputs, and fine-tuning on 18 stops cannot bend it within 10-20 degrees.
// Some people's preferences do (a bad ear, a favourite side, a step between their sides). So
// the personal model is the fine-tuned network plus a Gaussian process over bearing fitted to
// the residuals of the person's own (outlier-free) corrected stops and, as one-sided residuals,
// their halts at the floor (BearingObservation):
//   comfort(theta) = network(theta) + r(theta),   r ~ GP(mean of the residuals, k_RQ),
// hyper-parameters by marginal likelihood (learning/mapping/gp.hpp, the one GP). Where the
// person has no stops r returns to their mean residual (their overall offset); where they have
// many it follows them. r is stored at kBearingCorrectionKnots bearings in the model file (v2)
// and added by the RT predictor (proxemics_rt), so the daemon, the hot swap and the
// plausibility gate see the same personal model as this code.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/offline_model.hpp"

namespace proxbase::personalize {

// One trial the correction learns from. kNone: a stop, preference_m = the corrected preference.
// kCloserThan: a halt at the floor, preference_m = its bound (the person wants less than it); it
// enters as the one-sided residual min(0, bound - network): it pulls a network that halts beyond
// the bound back to it and says nothing where the network already halts nearer. Without it the
// correction of a person who wants the robot near sees only the stops they made before the floor,
// the farthest of their preferences, and pushes every bearing outwards (docs/personalization.md,
// "The personal model"). kFartherThan trials are left out (a farther-than bound at an early press
// is the most uncertain label there is: it moved the anticipators outwards, measured).
struct BearingObservation {
  proxemics::Scene scene;   // the trial's room and person
  double bearing_rad = 0;
  double preference_m = 0;  // the corrected preference (kNone), or the censored trial's bound
  Censoring censoring = Censoring::kNone;
};

struct BearingCorrectionOptions {
  bool enabled = true;
  int min_points = 4;             // fewer: no correction
  // Length scales tried (rad): 5-60 degrees.
  std::vector<double> length_scales = {0.09, 0.13, 0.18, 0.26, 0.35, 0.52, 0.79, 1.05};
  std::vector<double> alphas = {1.0, 10.0};
  std::vector<double> noise_ratios = {0.03, 0.1, 0.3, 1.0, 3.0};
  double max_abs_m = 0.6;         // a larger value is clipped (the file allows 1 m)
  // Floor halts (kCloserThan observations) enter as one-sided residuals; false: left out.
  bool floor_halts = true;
  // A stop whose residual lies more than this many robust sds (1.4826 x the median absolute
  // deviation of the stops' residuals, at least min_trim_sd_m) from their median is left out of
  // the fit: a distracted press the Isolation Forest kept pulls a GP as much as it pulls a mean.
  // 0 = keep every stop. Needs at least 6 stops.
  double trim_sds = 3.0;
  double min_trim_sd_m = 0.05;
};

struct BearingCorrectionReport {
  int points = 0;
  double length_scale_rad = 0, noise_ratio = 0, mean_residual_m = 0;
  double max_abs_m = 0;
  int floor_halts = 0;            // kCloserThan observations among the points
  int trimmed = 0;                // stops left out by trim_sds
  int gate_shrinks = 0;           // times the correction was halved for the gate
  bool applied = false;
  bool on_fallback = false;       // fitted on the fallback network (see with_bearing_correction)
  std::string gate_refusal;       // when even the halved corrections were refused
};

// The knots (kBearingCorrectionKnots values, m) for these residuals at these bearings; empty
// when there are fewer than options.min_points.
std::vector<float> fit_bearing_correction(const std::vector<double>& bearings_rad,
                                          const std::vector<double>& residuals_m,
                                          const BearingCorrectionOptions& options,
                                          BearingCorrectionReport* report = nullptr);

// The residuals (observed - network) that fit_bearing_correction should see: the indices of
// `residuals` kept by options.trim_sds (censored residuals are never trimmed).
std::vector<std::size_t> untrimmed_residuals(const std::vector<double>& residuals,
                                             const std::vector<Censoring>& censoring,
                                             const BearingCorrectionOptions& options);

// `model` (its own correction ignored) plus the correction fitted to these observations
// through the robot's comfort search (floor halts as one-sided residuals when
// options.floor_halts, farther-than trials left out, stops beyond options.trim_sds trimmed).
// gate (FineTuneOptions::gate): a corrected model the gate refuses gets its correction halved,
// up to 4 times, then none (the fine-tuned model alone).
// fallback (the model fine-tuning started from): when the fine-tuned network's comfort distances
// are farther from the person's own stops than the fallback's (mean |residual|, in-sample, so
// this favours the fine-tuned one: it happens only when fine-tuning broke the crossing, e.g. a
// ray that is never comfortable), the correction is fitted on the fallback instead.
proxemics::ModelData with_bearing_correction(
    const proxemics::ModelData& model, const std::vector<BearingObservation>& observations,
    const ComfortOptions& comfort, const BearingCorrectionOptions& options,
    const std::function<std::string(const proxemics::ModelData&)>& gate,
    BearingCorrectionReport* report = nullptr, const proxemics::ModelData* fallback = nullptr);

}  // namespace proxbase::personalize

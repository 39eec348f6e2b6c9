// The personal model's bearing correction (docs/personalization.md, "The personal model").
//
// The network's comfort distance changes smoothly with bearing: the bearing reaches it only
// through two of its 14 inputs, and fine-tuning on 18 stops cannot bend it within 10-20 degrees.
// Some people's preferences do (a bad ear, a favourite side, a step between their sides). So
// the personal model is the fine-tuned network plus a Gaussian process over bearing fitted to
// the residuals of the person's own (uncensored, outlier-free) corrected stops:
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

#include "proxbase/personalize/offline_model.hpp"

namespace proxbase::personalize {

struct BearingObservation {
  proxemics::Scene scene;   // the trial's room and person
  double bearing_rad = 0;
  double preference_m = 0;  // the corrected, uncensored preference
};

struct BearingCorrectionOptions {
  bool enabled = true;
  int min_points = 4;             // fewer: no correction
  // Length scales tried (rad): 5-60 degrees.
  std::vector<double> length_scales = {0.09, 0.13, 0.18, 0.26, 0.35, 0.52, 0.79, 1.05};
  std::vector<double> alphas = {1.0, 10.0};
  std::vector<double> noise_ratios = {0.03, 0.1, 0.3, 1.0, 3.0};
  double max_abs_m = 0.6;         // a larger value is clipped (the file allows 1 m)
};

struct BearingCorrectionReport {
  int points = 0;
  double length_scale_rad = 0, noise_ratio = 0, mean_residual_m = 0;
  double max_abs_m = 0;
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

// `model` (its own correction ignored) plus the correction fitted to these observations
// through the robot's comfort search. gate (FineTuneOptions::gate): a corrected model the gate
// refuses gets its correction halved, up to 4 times, then none (the fine-tuned model alone).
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

// Training labels from one stop (docs/design.md §6). A person who stopped the robot at d* on a ray says:
// comfortable from d* outwards, not closer. Points along that ray get the score
//   y(d) = 100 * sigma((d - d*) / s),   sigma(x) = 1 / (1 + e^-x),  s ~ 0.1 m,
// so y(d*) = 50 (= the default comfort threshold tau), y -> 100 far out, -> 0 close in. Each point
// becomes a training example: the 14 features of the scene with the robot at that point on the
// ray (proxemics::compute_features, the one feature implementation) and the target score.
#pragma once

#include <cstdint>
#include <vector>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::personalize {

struct LabelOptions {
  double softness_m = 0.1;      // s
  double min_distance_m = 0.25; // nearest labelled point
  double max_distance_m = 2.5;  // farthest labelled point (clipped by the room)
  double step_m = 0.05;         // spacing along the ray
  // Loss weight of a point: 1 + near_weight * exp(-((d - d*) / near_width_m)^2 / 2). The points
  // near d* carry where the 50-crossing is; the plateaus far from it dominate an unweighted loss.
  // 10 (measured, docs/personalization.md): comfort error on held-out trials of two development
  // populations 8.2 -> 7.8 and 8.3 -> 7.0 cm (median); 0 = the unweighted loss.
  double near_weight = 10.0;
  double near_width_m = 0.1;
};

struct LabelledExample {
  proxemics::FeatureVector features{};
  float score = 0;          // target, 0..100
  double distance_m = 0;    // robot distance along the ray
  double bearing_rad = 0;
  double stop_distance_m = 0;  // the stop d* the label came from (its 50-crossing)
  float weight = 1;            // loss weight (LabelOptions::near_weight)
  std::int64_t trial_id = 0;  // which stop it came from (for grouping/validation splits)
};

double label_score(double distance_m, double stop_distance_m, double softness_m) noexcept;

// Points on the ray whose features cannot be computed (robot outside the room) are skipped.
std::vector<LabelledExample> labels_from_stop(const proxemics::Scene& base, double bearing_rad,
                                              double stop_distance_m,
                                              const LabelOptions& options = {},
                                              std::int64_t trial_id = 0);

}  // namespace proxbase::personalize

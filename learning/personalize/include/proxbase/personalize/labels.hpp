// Training labels from one stop (docs/design.md §6). A person who stopped the robot at d* on a ray says:
// comfortable from d* outwards, not closer. Points along that ray get the score
//   y(d) = 100 * sigma((d - d*) / s),   sigma(x) = 1 / (1 + e^-x),  s ~ 0.1 m,
// so y(d*) = 50 (= the default comfort threshold tau), y -> 100 far out, -> 0 close in. Each point
// becomes a training example: the 14 features of the scene with the robot at that point on the
// ray (proxemics::compute_features, the one feature implementation) and the target score.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::personalize {

// A trial whose stop says only on which side of a distance the person's preference lies
// (docs/personalization.md, "Censored trials"): kCloserThan, the base halted at its floor
// before the person's press arrived (they want it nearer than the floor + speed x their
// reaction time, or did not mind);
// kFartherThan, the person pressed in the first moments of the approach (they want more room
// than the start gave: more than the corrected press distance).
enum class Censoring { kNone, kCloserThan, kFartherThan };
const char* to_string(Censoring censoring) noexcept;
Censoring censoring_from_string(const std::string& text);  // throws StoreError (store)

// The label model (docs/personalization.md, "The label"). A person presses Stop when the robot
// reaches the distance they want, one reaction time later: the base was then at the press
// distance, moving at the press speed, so what they wanted is
//   preference = press distance + press speed x reaction time
// (then the base brakes on: the distance at rest says how the base brakes, not what they want).
double corrected_preference_m(double press_distance_m, double press_speed_mps,
                              double reaction_time_s) noexcept;
// A press before the base has travelled kEarlyPressWindowS at the commanded speed says "more
// room than this": the person could not have pressed later than their reaction to the start.
inline constexpr double kEarlyPressWindowS = 1.0;
Censoring press_censoring(double start_distance_m, double press_distance_m,
                          double commanded_speed_mps) noexcept;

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

// A one-sided observation: kCloserThan (the person is comfortable at bound_m and farther: points
// from bound_m outwards, scored as a stop kCensoredMarginM inside the bound) and kFartherThan
// (uncomfortable at bound_m and nearer: points up to bound_m, scored as a stop kCensoredMarginM
// beyond it). Unit loss weights: no point says where the crossing is, only on which side.
// kNone is labels_from_stop.
inline constexpr double kCensoredMarginM = 0.2;
std::vector<LabelledExample> labels_from_observation(const proxemics::Scene& base,
                                                     double bearing_rad, double distance_m,
                                                     Censoring censoring,
                                                     const LabelOptions& options = {},
                                                     std::int64_t trial_id = 0);

// Points on the ray whose features cannot be computed (robot outside the room) are skipped.
std::vector<LabelledExample> labels_from_stop(const proxemics::Scene& base, double bearing_rad,
                                              double stop_distance_m,
                                              const LabelOptions& options = {},
                                              std::int64_t trial_id = 0);

}  // namespace proxbase::personalize

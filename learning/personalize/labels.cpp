#include "proxbase/personalize/labels.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "proxbase/personalize/scenario.hpp"

namespace proxbase::personalize {

double label_score(double distance_m, double stop_distance_m, double softness_m) noexcept {
  return 100.0 / (1.0 + std::exp(-(distance_m - stop_distance_m) / softness_m));
}

double corrected_preference_m(double press_distance_m, double press_speed_mps,
                              double reaction_time_s) noexcept {
  return press_distance_m + std::max(0.0, press_speed_mps) * std::max(0.0, reaction_time_s);
}

Censoring press_censoring(double start_distance_m, double press_distance_m,
                          double commanded_speed_mps) noexcept {
  return start_distance_m - press_distance_m < commanded_speed_mps * kEarlyPressWindowS
             ? Censoring::kFartherThan
             : Censoring::kNone;
}

std::vector<LabelledExample> labels_from_observation(const proxemics::Scene& base,
                                                     double bearing_rad, double distance_m,
                                                     Censoring censoring,
                                                     const LabelOptions& options,
                                                     std::int64_t trial_id) {
  if (censoring == Censoring::kNone) {
    return labels_from_stop(base, bearing_rad, distance_m, options, trial_id);
  }
  const bool closer = censoring == Censoring::kCloserThan;
  const double as_if = closer ? distance_m - kCensoredMarginM : distance_m + kCensoredMarginM;
  auto all = labels_from_stop(base, bearing_rad, as_if, options, trial_id);
  std::vector<LabelledExample> out;
  for (auto& e : all) {
    if (closer ? e.distance_m < distance_m - 1e-9 : e.distance_m > distance_m + 1e-9) continue;
    e.weight = 1.0f;
    e.stop_distance_m = distance_m;
    out.push_back(e);
  }
  return out;
}

std::vector<LabelledExample> labels_from_stop(const proxemics::Scene& base, double bearing_rad,
                                              double stop_distance_m, const LabelOptions& options,
                                              std::int64_t trial_id) {
  if (!(options.softness_m > 0) || !(options.step_m > 0) || !(options.near_width_m > 0) ||
      !(options.near_weight >= 0) || !(options.max_distance_m >= options.min_distance_m))
    throw std::invalid_argument(
        "labels_from_stop: softness, step and near width must be > 0, near weight >= 0, "
        "max distance >= min distance");
  std::vector<LabelledExample> out;
  const int steps =
      static_cast<int>(std::floor((options.max_distance_m - options.min_distance_m) /
                                  options.step_m + 1e-9));
  for (int i = 0; i <= steps; ++i) {
    const double d = options.min_distance_m + i * options.step_m;
    LabelledExample e;
    if (proxemics::compute_features(scene_on_ray(base, bearing_rad, d), e.features) !=
        proxemics::FeatureStatus::kOk)
      continue;
    e.score = static_cast<float>(label_score(d, stop_distance_m, options.softness_m));
    e.distance_m = d;
    e.bearing_rad = bearing_rad;
    e.stop_distance_m = stop_distance_m;
    const double z = (d - stop_distance_m) / options.near_width_m;
    e.weight = static_cast<float>(1.0 + options.near_weight * std::exp(-0.5 * z * z));
    e.trial_id = trial_id;
    out.push_back(e);
  }
  return out;
}

}  // namespace proxbase::personalize

#include "proxbase/personalize/labels.hpp"

#include <cmath>
#include <stdexcept>

#include "proxbase/personalize/scenario.hpp"

namespace proxbase::personalize {

double label_score(double distance_m, double stop_distance_m, double softness_m) noexcept {
  return 100.0 / (1.0 + std::exp(-(distance_m - stop_distance_m) / softness_m));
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

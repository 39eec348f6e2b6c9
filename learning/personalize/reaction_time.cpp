#include "proxbase/personalize/reaction_time.hpp"

#include <algorithm>
#include <cmath>

namespace proxbase::personalize {

namespace {
double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

ReactionSummary summarise_reaction_taps(const std::vector<double>& taps) {
  ReactionSummary s;
  s.kept.assign(taps.size(), false);
  std::vector<double> plausible;
  for (std::size_t i = 0; i < taps.size(); ++i) {
    if (!std::isfinite(taps[i]) || taps[i] > kMaxPlausibleReactionS) {
      ++s.lapses;
    } else if (taps[i] < kMinPlausibleReactionS) {
      ++s.anticipations;
    } else {
      s.kept[i] = true;
      plausible.push_back(taps[i]);
    }
  }
  if (static_cast<int>(plausible.size()) < kMinKeptTaps) {
    std::fill(s.kept.begin(), s.kept.end(), false);
    return s;
  }
  const double m = median_of(plausible);
  std::vector<double> dev;
  for (double t : plausible) dev.push_back(std::abs(t - m));
  // 1.4826 makes the MAD a consistent sd for normal taps; a floor of 20 ms keeps five nearly
  // equal taps from making a 30 ms difference an outlier.
  const double scale = std::max(0.02, 1.4826 * median_of(dev));
  std::vector<double> kept;
  for (std::size_t i = 0; i < taps.size(); ++i) {
    if (!s.kept[i]) continue;
    if (std::abs(taps[i] - m) > kOutlierMads * scale) {
      s.kept[i] = false;
      ++s.outliers;
    } else {
      kept.push_back(taps[i]);
    }
  }
  if (static_cast<int>(kept.size()) < kMinKeptTaps) {
    std::fill(s.kept.begin(), s.kept.end(), false);
    return s;
  }
  s.reaction_time_s = median_of(kept);
  return s;
}

double reaction_time_or_prior(const std::optional<double>& measured_s) noexcept {
  return measured_s && std::isfinite(*measured_s) && *measured_s > 0 ? *measured_s
                                                                     : kReactionTimePriorS;
}

}  // namespace proxbase::personalize

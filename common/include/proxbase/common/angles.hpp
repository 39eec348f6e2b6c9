// Angles: the one wrap and the degree conversions (pi is std::numbers::pi). RT-safe.
#pragma once

#include <cmath>
#include <numbers>

namespace proxbase {

// To (-pi, pi]; a non-finite angle gives 0 (a heading that is not a number steers straight
// rather than by NaN).
inline double wrap_angle(double rad) noexcept {
  if (!std::isfinite(rad)) return 0.0;
  const double a = std::remainder(rad, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}
inline constexpr double deg_to_rad(double deg) noexcept { return deg * std::numbers::pi / 180.0; }
inline constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / std::numbers::pi; }

}  // namespace proxbase

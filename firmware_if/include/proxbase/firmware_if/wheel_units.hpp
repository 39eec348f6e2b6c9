// Wheel units: the drive speaks motor-encoder counts (0x6064, counts) and counts/s (0x606C,
// 0x60FF) and counts/s^2 (0x6083..0x6085); the controller speaks metres at the wheel's rim.
// One place converts, through the gear ratio, encoder resolution and wheel radius.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace proxbase::firmware_if {

struct WheelGeometry {
  double gear_ratio = 1.0;               // motor revolutions per wheel revolution
  double encoder_counts_per_rev = 4096;  // encoder counts per motor revolution (after quadrature)
  double wheel_radius_m = 0.05;          // wheel radius, m
  bool inverted = false;                 // drive mounted mirrored: +m/s at the rim = -counts/s
};

// Encoder counts per metre travelled at the rim (signed by `inverted`). // RT
constexpr double counts_per_metre(const WheelGeometry& g) noexcept {
  const double c = g.encoder_counts_per_rev * g.gear_ratio / (2.0 * std::numbers::pi * g.wheel_radius_m);
  return g.inverted ? -c : c;
}

constexpr bool is_valid(const WheelGeometry& g) noexcept {
  return g.gear_ratio > 0.0 && g.encoder_counts_per_rev > 0.0 && g.wheel_radius_m > 0.0 &&
         std::isfinite(g.gear_ratio) && std::isfinite(g.encoder_counts_per_rev) && std::isfinite(g.wheel_radius_m);
}

// Rounds to the nearest integer and saturates to int32; NaN maps to 0 (fail safe: no motion). // RT
inline std::int32_t saturate_i32(double x) noexcept {
  if (std::isnan(x)) return 0;
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  const double r = std::round(x);
  if (r <= lo) return std::numeric_limits<std::int32_t>::min();
  if (r >= hi) return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(r);
}
// Magnitude, for the u32 ramp objects 0x6083..0x6085. // RT
inline std::uint32_t saturate_u32_magnitude(double x) noexcept {
  if (std::isnan(x)) return 0;
  const double r = std::round(std::fabs(x));
  if (r >= static_cast<double>(std::numeric_limits<std::uint32_t>::max())) return std::numeric_limits<std::uint32_t>::max();
  return static_cast<std::uint32_t>(r);
}

// RT
inline std::int32_t mps_to_counts_per_s(const WheelGeometry& g, double v_mps) noexcept {
  return saturate_i32(v_mps * counts_per_metre(g));
}
constexpr double counts_per_s_to_mps(const WheelGeometry& g, std::int32_t counts_per_s) noexcept {
  return static_cast<double>(counts_per_s) / counts_per_metre(g);
}
inline std::int32_t metres_to_counts(const WheelGeometry& g, double m) noexcept {
  return saturate_i32(m * counts_per_metre(g));
}
constexpr double counts_to_metres(const WheelGeometry& g, std::int32_t counts) noexcept {
  return static_cast<double>(counts) / counts_per_metre(g);
}
// Accelerations are magnitudes (ramp objects are unsigned). // RT
inline std::uint32_t mps2_to_counts_per_s2(const WheelGeometry& g, double a_mps2) noexcept {
  return saturate_u32_magnitude(a_mps2 * counts_per_metre(g));
}
constexpr double counts_per_s2_to_mps2(const WheelGeometry& g, std::uint32_t counts_per_s2) noexcept {
  const double c = counts_per_metre(g);
  return static_cast<double>(counts_per_s2) / (c < 0 ? -c : c);
}

}  // namespace proxbase::firmware_if

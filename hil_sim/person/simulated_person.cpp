#include "proxbase/hil_sim/simulated_person.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace proxbase::hil_sim {

double PersonProfile::preferred_distance_m(double bearing_rad) const noexcept {
  const double b = std::remainder(bearing_rad, 2.0 * std::numbers::pi);
  const double c = std::abs(b) <= std::numbers::pi / 2 ? std::pow(std::abs(std::cos(b)), shape) : 0.0;
  double d = side_m + (front_m - side_m) * c + asymmetry_m * std::sin(b);
  if (bump_m != 0.0) {
    const double z = std::remainder(b - bump_center_rad, 2.0 * std::numbers::pi) / bump_width_rad;
    d += bump_m * std::exp(-0.5 * z * z);
  }
  if (step_m != 0.0) d += step_m * std::tanh(b / (5.0 * std::numbers::pi / 180.0));
  return std::clamp(d, min_m, max_m);
}

double PersonProfile::virtual_preferred_distance_m(double bearing_rad) const noexcept {
  return std::max(kMinVirtualPreferenceM,
                  virtual_scale * preferred_distance_m(bearing_rad) + virtual_offset_m);
}

std::vector<PersonProfile> draw_population(int people, std::uint64_t seed,
                                           const PopulationOptions& o) {
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  std::vector<PersonProfile> out;
  for (int i = 0; i < people; ++i) {
    PersonProfile p;
    p.id = i;
    p.front_m = uniform(o.front_min_m, o.front_max_m);
    p.side_m = p.front_m * uniform(o.side_ratio_min, o.side_ratio_max);
    p.asymmetry_m = std::clamp(std::normal_distribution<double>(0.0, o.asymmetry_sd_m)(rng),
                               -o.asymmetry_max_m, o.asymmetry_max_m);
    p.shape = uniform(o.shape_min, o.shape_max);
    p.stop_noise_sd_m = uniform(o.noise_sd_min_m, o.noise_sd_max_m);
    p.reaction_delay_mean_s = uniform(o.delay_mean_min_s, o.delay_mean_max_s);
    p.reaction_delay_sd_s = uniform(o.delay_sd_min_s, o.delay_sd_max_s);
    p.outlier_probability = uniform(0.0, o.outlier_probability_max);
    out.push_back(p);
  }
  std::mt19937_64 virtual_rng(seed ^ 0x5652'5649'5254'5541ULL);
  auto clipped_normal = [&](double mean, double sd, double lo, double hi) {
    return std::clamp(std::normal_distribution<double>(mean, sd)(virtual_rng), lo, hi);
  };
  for (auto& p : out) {
    p.virtual_scale = clipped_normal(o.virtual_scale_mean, o.virtual_scale_sd,
                                     o.virtual_scale_min, o.virtual_scale_max);
    p.virtual_offset_m = clipped_normal(o.virtual_offset_mean_m, o.virtual_offset_sd_m,
                                        o.virtual_offset_min_m, o.virtual_offset_max_m);
  }
  return out;
}

const std::vector<std::string>& extended_population_kinds() {
  static const std::vector<std::string> kinds = {"family", "bump",        "dip",  "step",
                                                 "roomy",  "close", "anticipator", "noisy"};
  return kinds;
}

std::vector<PersonProfile> draw_extended_population(int people, std::uint64_t seed) {
  // The family's draws first (their shape, side, asymmetry), then each kind's own traits from
  // a stream of its own.
  auto out = draw_population(people, seed);
  std::mt19937_64 rng(seed ^ 0x4558'5445'4E44'4544ULL);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const auto& kinds = extended_population_kinds();
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (auto& p : out) {
    p.kind = kinds[static_cast<std::size_t>(p.id) % kinds.size()];
    p.min_m = 0.25;
    p.max_m = 2.4;
    p.reaction_delay_mean_s = uniform(0.5, 0.9);
    p.reaction_delay_sd_s = uniform(0.05, 0.15);
    const double sign = uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0;
    const double centre = uniform(-75.0, 75.0) * kDeg;
    const double width = uniform(8.0, 15.0) * kDeg;
    if (p.kind == "bump") {
      p.bump_m = uniform(0.2, 0.45);
      p.bump_center_rad = centre;
      p.bump_width_rad = width;
    } else if (p.kind == "dip") {
      p.bump_m = -uniform(0.15, 0.35);
      p.bump_center_rad = centre;
      p.bump_width_rad = width;
    } else if (p.kind == "step") {
      p.step_m = sign * uniform(0.15, 0.35);
    } else if (p.kind == "roomy") {
      p.front_m = uniform(1.6, 2.2);
      p.side_m = p.front_m * uniform(0.75, 0.95);
    } else if (p.kind == "close") {
      p.front_m = uniform(0.4, 0.6);
      p.side_m = p.front_m * uniform(0.75, 1.0);
      p.asymmetry_m *= 0.5;
    } else if (p.kind == "anticipator") {
      p.anticipation_s = uniform(0.2, 0.45);
    } else if (p.kind == "noisy") {
      p.stop_noise_sd_m = uniform(0.08, 0.15);
      p.outlier_probability = uniform(0.1, 0.2);
    }
  }
  return out;
}

VirtualUser::VirtualUser(PersonProfile profile, std::uint64_t seed)
    : profile_(std::move(profile)), rng_(seed), task_rng_(seed ^ 0x5254'5441'534BULL) {}

std::vector<double> VirtualUser::reaction_task(int taps) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> delay(profile_.reaction_delay_mean_s, profile_.reaction_delay_sd_s);
  std::vector<double> out;
  for (int i = 0; i < taps; ++i) {
    const double u = unit(task_rng_);
    if (u < 0.08) {
      out.push_back(0.12 * unit(task_rng_));           // tapped before the target
    } else if (u < 0.13) {
      out.push_back(2.2 + 2.0 * unit(task_rng_));      // looked away
    } else {
      out.push_back(std::max(0.1, delay(task_rng_)));
    }
  }
  return out;
}

void VirtualUser::begin_trial(double bearing_rad, RobotCondition condition) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  outlier_ = unit(rng_) < profile_.outlier_probability;
  if (outlier_) {
    intended_m_ = 0.3 + 1.7 * unit(rng_);  // anywhere 0.3..2.0 m
  } else {
    std::normal_distribution<double> noise(0.0, profile_.stop_noise_sd_m);
    const double preferred = condition == RobotCondition::kVirtual
                                 ? profile_.virtual_preferred_distance_m(bearing_rad)
                                 : profile_.preferred_distance_m(bearing_rad);
    intended_m_ = preferred + noise(rng_);
  }
  std::normal_distribution<double> delay(profile_.reaction_delay_mean_s,
                                         profile_.reaction_delay_sd_s);
  delay_s_ = std::max(0.05, delay(rng_) - profile_.anticipation_s);
  decided_at_s_ = -1;
  sent_ = false;
}

bool VirtualUser::update(double t_s, double distance_m) {
  if (sent_) return false;
  if (decided_at_s_ < 0 && distance_m <= intended_m_) decided_at_s_ = t_s;
  if (decided_at_s_ >= 0 && t_s >= decided_at_s_ + delay_s_) {
    sent_ = true;
    return true;
  }
  return false;
}

namespace {

ApproachOutcome approach(VirtualUser& user, const ApproachOptions& o) {
  ApproachOutcome out;
  double d = o.start_m, v = o.speed_mps, t = 0;
  bool braking = false;
  while (v > 0) {
    if (!braking && user.update(t, d)) {
      braking = true;
      out.stopped_by_person = true;
      out.stop_command_m = d;
      out.press_speed_mps = v;
    }
    if (braking) {
      v = std::max(0.0, v - o.decel_mps2 * o.dt_s);
    } else if (o.slow_speed_mps > 0 && d <= o.slow_from_m) {
      v = std::min(v, o.slow_speed_mps);
    }
    d -= v * o.dt_s;
    t += o.dt_s;
    if (d <= o.min_m) {  // the robot's own halt: the person never pressed (or too late)
      d = o.min_m;
      if (!braking) out.stop_command_m = d;
      break;
    }
  }
  out.stop_distance_m = d;
  out.duration_s = t;
  return out;
}

}  // namespace

ApproachOutcome simulate_approach(VirtualUser& user, double bearing_rad,
                                  const ApproachOptions& o) {
  user.begin_trial(bearing_rad);
  return approach(user, o);
}

ApproachOutcome simulate_virtual_approach(VirtualUser& user, double bearing_rad,
                                          const ApproachOptions& options) {
  user.begin_trial(bearing_rad, RobotCondition::kVirtual);
  ApproachOptions o = options;
  o.decel_mps2 = std::numeric_limits<double>::infinity();  // v - inf * dt clamps to 0 at once
  return approach(user, o);
}

}  // namespace proxbase::hil_sim

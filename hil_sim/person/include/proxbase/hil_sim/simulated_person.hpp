// Simulated people for preference sessions (documented in docs/personalization.md).
//
// Population model: each person has a preferred stop distance by approach bearing theta
// (measured from the person's facing direction, positive towards the side the scene-frame
// orientation increases, see proxbase/personalize/scenario.hpp):
//   c(theta) = |cos theta|^shape for |theta| <= 90 deg, 0 behind;
//   d(theta) = side + (front - side) * c(theta) + asymmetry * sin(theta), clamped to the
//              population's [0.45, 1.5] m.
// So people want more room in front ("wider front"), and one side more than the other. On each
// trial the person *intends* to stop at d(theta) + N(0, stop_noise_sd) (or, with probability
// outlier_probability, at a uniform random distance: a distracted or accidental press), and the
// Stop reaches the robot reaction_delay later (per-trial delay ~ N(mean, sd), >= 0.05 s).
// Everything is seeded: the same seed draws the same population and the same trials.
//
// The study's two conditions: with the physical base, or with a virtual robot on the tablet.
// People do not stop the two alike (the study: 0 to almost 100 cm apart in the mean). Each
// person's virtual-condition preference is virtual_scale * d(theta) + virtual_offset, drawn per
// person (scale ~ N(0.85, 0.04) clipped to [0.7, 1.0], offset ~ N(-0.10, 0.03) m clipped to
// [-0.25, 0.05] m: most people let the virtual robot closer, by 15-40 cm at these distances,
// with a spread of about 5 cm between people). The noise, reaction delay and outlier rate are the
// same in both conditions; the virtual robot halts at the touch (no braking distance).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace proxbase::hil_sim {

struct PersonProfile {
  int id = 0;
  double front_m = 1.0;          // preferred distance straight ahead
  double side_m = 0.7;           // at +-90 deg (before asymmetry)
  double asymmetry_m = 0.0;      // added * sin(theta): > 0 wants more room at positive bearings
  double shape = 1.0;            // exponent of |cos theta|; larger = narrower front lobe
  double stop_noise_sd_m = 0.05; // trial-to-trial spread of the intended stop
  double reaction_delay_mean_s = 0.3;
  double reaction_delay_sd_s = 0.07;
  double outlier_probability = 0.05;
  double min_m = 0.45;           // clamp of the preferred distance
  double max_m = 1.5;
  double virtual_scale = 1.0;     // virtual-condition preference = scale * d(theta) + offset
  double virtual_offset_m = 0.0;
  // The extended population (draw_extended_population; all 0 in the family above):
  std::string kind = "family";
  double bump_m = 0.0;            // + bump * exp(-((theta - c) / w)^2 / 2): > 0 a bump (a bad
  double bump_center_rad = 0.0;   // ear: more room on a narrow range), < 0 a dip (a favourite
  double bump_width_rad = 0.2;    // side)
  double step_m = 0.0;            // + step * tanh(theta / 5 deg): a strong left/right step
  // Presses this much sooner than their reaction time says (they see the robot coming and
  // anticipate its arrival): the trial's delay is the reaction delay minus this, >= 0.05 s.
  double anticipation_s = 0.0;

  double preferred_distance_m(double bearing_rad) const noexcept;
  // In the virtual condition; at least kMinVirtualPreferenceM.
  double virtual_preferred_distance_m(double bearing_rad) const noexcept;
};

inline constexpr double kMinVirtualPreferenceM = 0.3;

enum class RobotCondition { kPhysical, kVirtual };

struct PopulationOptions {
  double front_min_m = 0.6, front_max_m = 1.5;
  double side_ratio_min = 0.55, side_ratio_max = 0.95;  // side = front * ratio
  double asymmetry_sd_m = 0.08, asymmetry_max_m = 0.2;
  double shape_min = 0.5, shape_max = 2.0;
  double noise_sd_min_m = 0.02, noise_sd_max_m = 0.08;
  double delay_mean_min_s = 0.15, delay_mean_max_s = 0.45;
  double delay_sd_min_s = 0.03, delay_sd_max_s = 0.10;
  double outlier_probability_max = 0.10;  // per person ~ U(0, max)
  // Virtual-condition distortion, per person ~ N(mean, sd) clipped. Drawn from a stream of its
  // own (seeded from the population seed), so adding it left every other draw as it was.
  double virtual_scale_mean = 0.85, virtual_scale_sd = 0.04;
  double virtual_scale_min = 0.7, virtual_scale_max = 1.0;
  double virtual_offset_mean_m = -0.10, virtual_offset_sd_m = 0.03;
  double virtual_offset_min_m = -0.25, virtual_offset_max_m = 0.05;
};

std::vector<PersonProfile> draw_population(int people, std::uint64_t seed,
                                           const PopulationOptions& options = {});

// People unlike the family above (issue 26's population), in equal numbers of each kind, in
// this order (person i is of kind i % 8):
//   family      draw_population's person, but reacting in 0.5-0.9 s
//   bump        a narrow bump: +0.2..0.45 m over 8-15 deg somewhere in -75..75 deg
//   dip         a narrow dip: -0.15..0.35 m over 8-15 deg
//   step        a strong left/right step: +-0.15..0.35 m across straight ahead
//   roomy       front 1.6-2.2 m (more than a 2 m start gives)
//   close       front 0.4-0.6 m (some stops would be nearer than the 0.35 m floor)
//   anticipator presses 0.2-0.45 s sooner than their measured reaction time says
//   noisy       stop noise 8-15 cm and 10-20 % outlier presses
// Every kind: reaction delay mean 0.5-0.9 s (sd 0.05-0.15 s), the preference clamped to
// 0.25-2.4 m. The virtual-condition traits are drawn as in draw_population.
const std::vector<std::string>& extended_population_kinds();
std::vector<PersonProfile> draw_extended_population(int people, std::uint64_t seed);

// Decides when a person presses Stop while the robot approaches. Feed it the robot's distance
// over time (any rate); it answers "send Stop now" once, after the reaction delay.
class VirtualUser {
 public:
  VirtualUser(PersonProfile profile, std::uint64_t seed);

  // Starts a trial at this bearing: draws the intended stop distance and the reaction delay
  // (the same draws in both conditions; only the preference they are drawn around differs).
  void begin_trial(double bearing_rad, RobotCondition condition = RobotCondition::kPhysical);
  // t_s: monotonic time; distance_m: current person-robot distance. True exactly once per trial,
  // at the first update at or after (time the robot crossed the intended distance + delay).
  bool update(double t_s, double distance_m);

  // The companion's reaction-time task as this person does it: `taps` reaction times (s), from
  // their reaction delay (no anticipation: the target's moment cannot be foreseen), with an
  // occasional anticipation (a tap before the target, 8 %) or lapse (looked away, 5 %). A
  // stream of its own: the trials are the same whether or not the task is done.
  std::vector<double> reaction_task(int taps);
  const PersonProfile& profile() const noexcept { return profile_; }
  double intended_stop_m() const noexcept { return intended_m_; }
  double reaction_delay_s() const noexcept { return delay_s_; }
  bool outlier_trial() const noexcept { return outlier_; }
  bool decided() const noexcept { return decided_at_s_ >= 0; }

 private:
  PersonProfile profile_;
  std::mt19937_64 rng_;
  std::mt19937_64 task_rng_;
  double intended_m_ = 0;
  double delay_s_ = 0;
  bool outlier_ = false;
  double decided_at_s_ = -1;
  bool sent_ = false;
};

// In-process approach for fast studies: the robot drives straight in from start_m at speed_mps
// (stepping dt_s), the user's Stop starts a constant deceleration ramp (the drives' quick-stop
// deceleration); the robot never goes closer than min_m (it halts there by itself: not a
// preference, stopped_by_person = false).
struct ApproachOptions {
  double start_m = 2.0;
  double speed_mps = 0.3;
  double decel_mps2 = 1.0;
  double min_m = 0.25;
  double dt_s = 0.005;
  // The last stretch at a lower speed: below slow_from_m the robot drives at slow_speed_mps
  // (0 = no slow stretch). A press there is less far from where the person wanted the robot.
  double slow_from_m = 0;
  double slow_speed_mps = 0;
};
struct ApproachOutcome {
  double stop_distance_m = 0;   // where the robot came to rest
  double stop_command_m = 0;    // distance when the Stop arrived (= pressed: no link in-process)
  double press_speed_mps = 0;   // the robot's speed then
  double duration_s = 0;
  bool stopped_by_person = false;
};
ApproachOutcome simulate_approach(VirtualUser& user, double bearing_rad,
                                  const ApproachOptions& options = {});
// The virtual condition: the same approach on the tablet, in the person's virtual preference;
// the virtual robot halts where it is when the touch arrives (options.decel_mps2 is not used).
ApproachOutcome simulate_virtual_approach(VirtualUser& user, double bearing_rad,
                                          const ApproachOptions& options = {});

}  // namespace proxbase::hil_sim

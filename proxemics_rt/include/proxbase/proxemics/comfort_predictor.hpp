// Comfort distance along an approach ray and the comfort-radius profile (DESIGN §5). RT-safe.
//
// Geometry (scene frame and orientation convention of features.hpp, metres / RADIANS): the
// approach bearing theta is measured from the person's facing, in the scene's orientation sense
// (theta = 0: straight ahead of the person; the robot stands at person + d * u(person_orientation
// + theta) with u(a) = (sin a, -cos a), facing the person, as personalize::scene_on_ray places
// it). The features then have hr_sin = sin theta, hr_cos = cos theta.
//
// Algorithm, per ray: candidates d = far, far - step, ... down to near (default 2.5 m to 0.25 m at
// 1 cm: 226 points), scores by ONE batched engine call. Features: along a ray the robot faces
// the person from a fixed bearing, so its orientation, and with it the robot-centred frame's
// rotation, is constant: only hr_dist and r_n/r_s/r_w/r_e change. The farthest candidate goes
// through compute_features (the one implementation); the others reuse its constant features and
// cast the 4 robot rays in the once-rotated room with features.cpp's formulas and tolerances
// (tested equal to compute_features; ~15x cheaper than calling it per candidate). Candidates whose robot position is outside the room are skipped; the scan starts
// at the farthest in-room candidate and ends at the first out-of-room candidate after it (the base
// cannot drive through a wall). The scores of that contiguous run are smoothed along d by a
// centred moving average of 2 * smooth_half_window + 1 candidates (default 5 = 5 cm), truncated at
// the ends of the run. Walking in from far, the comfort distance is the last candidate whose
// smoothed score is still >= tau before the first one below it ("nearest distance at which the
// score is still >= tau", reached without crossing an uncomfortable zone).
//
// Conservative answers (flag != kOk, distance = far_m, i.e. never come closer than 2.5 m): no
// model, non-finite input, degenerate room, person outside the room, no candidate in the room,
// already uncomfortable at the farthest candidate, a non-finite network output.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "proxbase/proxemics/engine.hpp"
#include "proxbase/proxemics/features.hpp"

namespace proxbase::proxemics {

inline constexpr int kMaxRayCandidates = 512;
inline constexpr int kProfileBearings = 36;  // every 10 degrees, bearing k * 10 deg, k = 0..35

struct ComfortConfig {
  double far_m = 2.5;     // first candidate, m
  double near_m = 0.25;   // last candidate, m
  double step_m = 0.01;   // spacing, m
  float tau = 50.0f;      // comfort threshold on the 0..100 score
  int smooth_half_window = 2;  // moving average over 2h+1 candidates along d; 0 = none
};

enum class ComfortFlag : std::uint8_t {
  kOk = 0,
  kNoModel,             // the engine has no model loaded
  kNonFinite,           // NaN/inf in the person pose, bearing or room
  kDegenerateRoom,
  kPersonOutsideRoom,
  kNoCandidateInRoom,   // every candidate robot position on the ray is outside the room
  kNeverComfortable,    // already below tau at the farthest in-room candidate
  kModelOutputInvalid,  // a non-finite score where one was needed
};
const char* to_string(ComfortFlag flag) noexcept;

struct ComfortResult {
  double distance_m = 2.5;   // comfort distance along the ray (far_m when flag != kOk)
  double bearing_rad = 0.0;
  ComfortFlag flag = ComfortFlag::kNoModel;
  bool reached_near_limit = false;  // comfortable all the way to near_m
  int candidates_in_room = 0;
  int candidates_skipped = 0;       // outside the room (or beyond a wall along the ray)
};

struct ComfortProfile {
  std::array<ComfortResult, kProfileBearings> rays{};  // rays[k]: bearing k * 10 degrees
};

class ComfortPredictor {
 public:
  ComfortPredictor() = default;
  // Non-RT. Refuses (false + reason) far <= near, step <= 0, more than kMaxRayCandidates
  // candidates, non-finite tau, negative smoothing; the old configuration stays.
  bool configure(const ComfortConfig& config, std::string* error = nullptr);
  const ComfortConfig& config() const noexcept { return config_; }
  int candidate_count() const noexcept { return count_; }

  // RT. One instance per thread (it owns its scratch buffers).
  ComfortResult comfort_distance(const DefaultEngine& engine, Vec2 person,
                                 double person_orientation_rad, const RoomPolygon& room,
                                 double bearing_rad) noexcept;
  // RT. The 36-bearing comfort-radius profile.
  void profile(const DefaultEngine& engine, Vec2 person, double person_orientation_rad,
               const RoomPolygon& room, ComfortProfile& out) noexcept;

  // The last ray's candidates (for tools and tests): distance, raw and smoothed score; entries
  // of skipped candidates have NaN scores.
  double candidate_distance(int i) const noexcept { return config_.far_m - i * config_.step_m; }
  float raw_score(int i) const noexcept { return raw_[static_cast<std::size_t>(i)]; }
  float smoothed_score(int i) const noexcept { return smoothed_[static_cast<std::size_t>(i)]; }
  // Features the last ray used for candidate i; false when it was skipped.
  bool candidate_features(int i, FeatureVector& out) const noexcept;

  // RT. Scene with the robot on the ray at distance d, facing the person.
  static Scene scene_on_ray(Vec2 person, double person_orientation_rad, const RoomPolygon& room,
                            double bearing_rad, double distance_m) noexcept;

 private:
  ComfortConfig config_{};
  int count_ = 226;
  int rows_ = 0;
  std::array<FeatureVector, kMaxRayCandidates> features_{};
  std::array<int, kMaxRayCandidates> index_{};  // candidate index of each evaluated row
  std::array<float, kMaxRayCandidates> batch_scores_{};
  std::array<float, kMaxRayCandidates> raw_{};
  std::array<float, kMaxRayCandidates> smoothed_{};
};

}  // namespace proxbase::proxemics

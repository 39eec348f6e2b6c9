// Comfort distance along an approach ray and the comfort-radius profile (docs/design.md §5). RT-safe.
//
// Geometry (scene frame and orientation convention of features.hpp, metres / RADIANS): the
// approach bearing theta is measured from the person's facing, in the scene's orientation sense
// (theta = 0: straight ahead of the person; the robot stands at person + d * u(person_orientation
// + theta) with u(a) = (sin a, -cos a), facing the person, as personalize::scene_on_ray places
// it). The features then have hr_sin = sin theta, hr_cos = cos theta.
//
// Algorithm, per ray: candidates d = far, far - step, ... down to near (default 2.5 m to 0.25 m at
// 1 cm: 226 points), scored by the engine's batched kernel. Features: ray_features.hpp (the
// scene's walls prepared once per call, or once for the 36 rays of a profile; per ray the
// constants; per scored candidate only hr_dist and the robot's 4 wall distances; tested equal
// to compute_features), only for the candidates the search scores; whether each candidate is in
// the room is decided in one pass along the ray. Candidates whose robot position is outside the
// room are skipped; the scan starts
// at the farthest in-room candidate and ends at the first out-of-room candidate after it (the base
// cannot drive through a wall). The scores of that contiguous run are smoothed along d by a
// centred moving average of 2 * smooth_half_window + 1 candidates (default 5 = 5 cm), truncated at
// the ends of the run. Walking in from far, the comfort distance is the last candidate whose
// smoothed score is still >= tau before the first one below it ("nearest distance at which the
// score is still >= tau", reached without crossing an uncomfortable zone).
//
// Search (ComfortConfig::search): kExhaustive scores every candidate of the run, as above.
// kCoarseToFine looks at every coarse_stride-th candidate of the run, takes the first coarse
// sample whose raw score is below tau (or the last bracket when none is), and walks the smoothed
// scores of the 1 cm grid from the coarse sample before it (widened by the smoothing window)
// exactly as above (same sums, same order). It scores in batches, and only what that answer
// reads: the coarse samples far to near, kCoarseBatch at a time, until one is below tau; on the
// fine grid, the window of the row the walk is at, a few rows ahead. A row's score does not
// depend on the batch it is in (engine_test), so the answer is the one of scoring every coarse
// sample and the whole widened bracket at once (as before 2026-12-22), with fewer evaluations. If the
// walk crosses already at the bracket's first candidate it moves a bracket farther out; if it
// does not cross it moves a bracket nearer in; so the answer is always a true crossing of the
// smoothed 1 cm curve. It equals the exhaustive answer whenever no dip below tau lies entirely
// between two coarse samples before the first one the coarse grid sees (e.g. a monotone score);
// agreement over random scenes with the committed model is measured in the README.
// Precision (ComfortConfig::precision) is passed to the engine per call (int8 falls back to fp32
// on a CPU without AVX512-VNNI).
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
#include "proxbase/proxemics/ray_features.hpp"

namespace proxbase::proxemics {

inline constexpr int kMaxRayCandidates = 512;
inline constexpr int kProfileBearings = 36;  // every 10 degrees, bearing k * 10 deg, k = 0..35

enum class ComfortSearch : std::uint8_t { kExhaustive = 0, kCoarseToFine = 1 };
const char* to_string(ComfortSearch search) noexcept;

struct ComfortConfig {
  double far_m = 2.5;     // first candidate, m
  double near_m = 0.25;   // last candidate, m
  double step_m = 0.01;   // spacing, m
  float tau = 50.0f;      // comfort threshold on the 0..100 score
  int smooth_half_window = 2;  // moving average over 2h+1 candidates along d; 0 = none
  // Defaults from the measurements in proxemics_rt/README.md: coarse-to-fine at stride 8 gives
  // the exhaustive answer on 99.9 % of SocNav1 scenes with ~1/6 of the evaluations (speed:
  // docs/proxemics.md, "The RT path: speed"); int8 is faster still but moves the answer on a quarter
  // or more of the scenes (p99 1-2 cm, ~0.2 % change flag), so it is opt-in.
  ComfortSearch search = ComfortSearch::kCoarseToFine;
  int coarse_stride = 8;  // candidates between coarse samples (kCoarseToFine), 1..64
  EnginePrecision precision = EnginePrecision::kFp32;  // kInt8: fp32 where the CPU lacks it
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
  int evaluations = 0;              // network evaluations this ray cost
};

struct ComfortProfile {
  std::array<ComfortResult, kProfileBearings> rays{};  // rays[k]: bearing k * 10 degrees
};

class ComfortPredictor {
 public:
  ComfortPredictor() = default;
  // Non-RT. Refuses (false + reason) far <= near, step <= 0, more than kMaxRayCandidates
  // candidates, non-finite tau, negative smoothing, a coarse stride outside 1..64, an unknown
  // search or precision; the old configuration stays.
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
  // of skipped candidates (and, coarse-to-fine, of candidates never scored) have NaN scores.
  double candidate_distance(int i) const noexcept { return config_.far_m - i * config_.step_m; }
  float raw_score(int i) const noexcept { return raw_[static_cast<std::size_t>(i)]; }
  float smoothed_score(int i) const noexcept { return smoothed_[static_cast<std::size_t>(i)]; }
  // Features the last ray used for candidate i; false when it was skipped.
  bool candidate_features(int i, FeatureVector& out) const noexcept;

  // RT. Scene with the robot on the ray at distance d, facing the person.
  static Scene scene_on_ray(Vec2 person, double person_orientation_rad, const RoomPolygon& room,
                            double bearing_rad, double distance_m) noexcept;

 private:
  // Coarse samples per engine call while looking for the first one below tau, and fine rows
  // scored ahead of the walk: a tile of 4 each (engine.hpp), measured in proxemics_bench.
  static constexpr int kCoarseBatch = 4;
  static constexpr int kFineAhead = 3;

  // RT helpers of comfort_distance (rows: the in-room run, far to near).
  ComfortResult ray(const DefaultEngine& engine, double bearing_rad) noexcept;
  bool build_run(double bearing_rad, ComfortResult& result) noexcept;
  int score_rows(const DefaultEngine& engine, int lo, int hi, int stride) noexcept;
  int score_window(const DefaultEngine& engine, int lo, int hi, int cap) noexcept;
  float smoothed_row(int r) const noexcept;
  void row_features(int r, FeatureVector& out) const noexcept;
  int first_crossing(int lo, int hi) noexcept;
  int first_crossing_scoring(const DefaultEngine& engine, int lo, int hi,
                             ComfortResult& result) noexcept;
  int search_exhaustive(const DefaultEngine& engine, ComfortResult& result) noexcept;
  int search_coarse_to_fine(const DefaultEngine& engine, ComfortResult& result) noexcept;

  ComfortConfig config_{};
  int count_ = 226;
  int rows_ = 0;
  // The scene's walls (prepared per comfort_distance, once per profile) and the current ray;
  // a row's features are computed only when it is scored (or asked for).
  SceneWalls walls_{};
  RayFeatures ray_{};
  std::array<bool, kMaxRayCandidates> inside_{};
  std::array<int, kMaxRayCandidates> index_{};  // candidate index of each evaluated row
  std::array<float, kMaxRayCandidates> batch_scores_{};  // raw score of each row
  std::array<bool, kMaxRayCandidates> scored_{};
  std::array<FeatureVector, kMaxRayCandidates> gather_{};  // features of one engine call's rows
  std::array<int, kMaxRayCandidates> gather_row_{};
  std::array<float, kMaxRayCandidates> gather_scores_{};
  std::array<float, kMaxRayCandidates> raw_{};
  std::array<float, kMaxRayCandidates> smoothed_{};
};

}  // namespace proxbase::proxemics

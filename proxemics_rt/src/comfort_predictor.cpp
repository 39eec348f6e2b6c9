#include "proxbase/proxemics/comfort_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace proxbase::proxemics {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

ComfortFlag flag_from(FeatureStatus status) noexcept {
  switch (status) {
    case FeatureStatus::kNonFinite: return ComfortFlag::kNonFinite;
    case FeatureStatus::kDegenerateRoom: return ComfortFlag::kDegenerateRoom;
    case FeatureStatus::kPersonOutsideRoom: return ComfortFlag::kPersonOutsideRoom;
    default: return ComfortFlag::kOk;
  }
}

}  // namespace

const char* to_string(ComfortSearch search) noexcept {
  switch (search) {
    case ComfortSearch::kExhaustive: return "exhaustive";
    case ComfortSearch::kCoarseToFine: return "coarse_to_fine";
  }
  return "unknown";
}

const char* to_string(ComfortFlag flag) noexcept {
  switch (flag) {
    case ComfortFlag::kOk: return "ok";
    case ComfortFlag::kNoModel: return "no model loaded";
    case ComfortFlag::kNonFinite: return "non-finite person pose, bearing or room";
    case ComfortFlag::kDegenerateRoom: return "degenerate room";
    case ComfortFlag::kPersonOutsideRoom: return "person outside the room";
    case ComfortFlag::kNoCandidateInRoom: return "no candidate position on the ray is in the room";
    case ComfortFlag::kNeverComfortable: return "uncomfortable already at the farthest candidate";
    case ComfortFlag::kModelOutputInvalid: return "non-finite model output";
  }
  return "unknown comfort flag";
}

bool ComfortPredictor::configure(const ComfortConfig& config, std::string* error) {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!std::isfinite(config.far_m) || !std::isfinite(config.near_m) || !(config.near_m > 0.0) ||
      !(config.far_m > config.near_m)) {
    return fail("comfort ray needs finite 0 < near_m < far_m");
  }
  if (!(config.step_m > 0.0)) return fail("comfort ray step_m must be > 0");
  const double n = std::floor((config.far_m - config.near_m) / config.step_m + 1e-9) + 1.0;
  if (n > kMaxRayCandidates) return fail("comfort ray has more candidates than kMaxRayCandidates");
  if (!std::isfinite(config.tau)) return fail("comfort threshold tau must be finite");
  if (config.smooth_half_window < 0 || config.smooth_half_window > 50) {
    return fail("smooth_half_window must be in [0, 50]");
  }
  if (config.search != ComfortSearch::kExhaustive &&
      config.search != ComfortSearch::kCoarseToFine) {
    return fail("unknown comfort search");
  }
  if (config.coarse_stride < 1 || config.coarse_stride > 64) {
    return fail("coarse_stride must be in [1, 64]");
  }
  if (config.precision != EnginePrecision::kFp32 && config.precision != EnginePrecision::kInt8) {
    return fail("unknown engine precision");
  }
  config_ = config;
  count_ = static_cast<int>(n);
  return true;
}

// RT
Scene ComfortPredictor::scene_on_ray(Vec2 person, double person_orientation_rad,
                                     const RoomPolygon& room, double bearing_rad,
                                     double distance_m) noexcept {
  Scene s;
  s.person = person;
  s.person_orientation = person_orientation_rad;
  s.room = room;
  const double a = person_orientation_rad + bearing_rad;
  s.robot = {person.x + distance_m * std::sin(a), person.y - distance_m * std::cos(a)};
  s.robot_orientation = std::remainder(a + std::numbers::pi, 2.0 * std::numbers::pi);
  return s;
}

// RT. The contiguous in-room run, far to near (index_); false (with result.flag set) when there
// is nothing to score.
bool ComfortPredictor::build_run(double bearing_rad, ComfortResult& result) noexcept {
  const FeatureStatus status = ray_.begin(walls_, bearing_rad);
  if (status != FeatureStatus::kOk) {
    result.flag = flag_from(status);
    return false;
  }
  ray_.inside_along(config_.far_m, config_.step_m, count_, inside_.data());
  int rows = 0;
  bool run_ended = false;
  for (int i = 0; i < count_; ++i) {
    if (run_ended || !inside_[static_cast<std::size_t>(i)]) {
      ++result.candidates_skipped;
      if (rows > 0) run_ended = true;  // a wall between this candidate and the person
      continue;
    }
    index_[static_cast<std::size_t>(rows++)] = i;
  }
  rows_ = rows;
  result.candidates_in_room = rows;
  if (rows == 0) {
    result.flag = ComfortFlag::kNoCandidateInRoom;
    return false;
  }
  return true;
}

// RT. Features of run row r: the ray constants, the distance and the 4 wall casts.
void ComfortPredictor::row_features(int r, FeatureVector& f) const noexcept {
  ray_.features_at(candidate_distance(index_[static_cast<std::size_t>(r)]), f);
}

// RT. Scores rows lo, lo + stride, ... up to hi (those not scored yet) in one engine call;
// returns how many it scored.
int ComfortPredictor::score_rows(const DefaultEngine& engine, int lo, int hi, int stride) noexcept {
  int n = 0;
  for (int r = lo; r <= hi; r += stride) {
    if (scored_[static_cast<std::size_t>(r)]) continue;
    row_features(r, gather_[static_cast<std::size_t>(n)]);
    gather_row_[static_cast<std::size_t>(n++)] = r;
    scored_[static_cast<std::size_t>(r)] = true;
  }
  if (n == 0) return 0;
  engine.predict_batch(gather_.data(), n, gather_scores_.data(), config_.precision);
  for (int k = 0; k < n; ++k) {
    const int r = gather_row_[static_cast<std::size_t>(k)];
    batch_scores_[static_cast<std::size_t>(r)] = gather_scores_[static_cast<std::size_t>(k)];
    raw_[static_cast<std::size_t>(index_[static_cast<std::size_t>(r)])] =
        gather_scores_[static_cast<std::size_t>(k)];
  }
  return n;
}

// RT. Makes rows lo..hi scored: when one is not, scores every unscored row from lo to
// kFineAhead rows past hi (the walk will read them next), but not past cap, in one call.
int ComfortPredictor::score_window(const DefaultEngine& engine, int lo, int hi, int cap) noexcept {
  for (int r = lo; r <= hi; ++r) {
    if (!scored_[static_cast<std::size_t>(r)]) {
      const int end = std::max(hi, std::min(hi + kFineAhead, cap));
      return score_rows(engine, r, end, 1);
    }
  }
  return 0;
}

// RT. Centred moving average along d over the run, truncated at its ends; NaN scores poison
// their window (conservative). Every row of the window must be scored.
float ComfortPredictor::smoothed_row(int r) const noexcept {
  const int h = config_.smooth_half_window;
  const int lo = r - h < 0 ? 0 : r - h;
  const int hi = r + h >= rows_ ? rows_ - 1 : r + h;
  float sum = 0.0f;
  for (int j = lo; j <= hi; ++j) sum += batch_scores_[static_cast<std::size_t>(j)];
  return sum / static_cast<float>(hi - lo + 1);
}

// RT. First row in [lo, hi] whose smoothed score is below tau or non-finite; hi + 1 if none.
int ComfortPredictor::first_crossing(int lo, int hi) noexcept {
  for (int r = lo; r <= hi; ++r) {
    const float s = smoothed_row(r);
    smoothed_[static_cast<std::size_t>(index_[static_cast<std::size_t>(r)])] = s;
    if (!std::isfinite(s) || s < config_.tau) return r;
  }
  return hi + 1;
}

// RT. first_crossing, scoring each row's smoothing window as the walk reaches it, never past the
// widened bracket (so it scores a subset of what scoring the bracket at once would).
int ComfortPredictor::first_crossing_scoring(const DefaultEngine& engine, int lo, int hi,
                                             ComfortResult& result) noexcept {
  const int h = config_.smooth_half_window;
  const int last = rows_ - 1;
  const int cap = hi + h > last ? last : hi + h;
  for (int r = lo; r <= hi; ++r) {
    result.evaluations +=
        score_window(engine, r - h < 0 ? 0 : r - h, r + h > last ? last : r + h, cap);
    const float s = smoothed_row(r);
    smoothed_[static_cast<std::size_t>(index_[static_cast<std::size_t>(r)])] = s;
    if (!std::isfinite(s) || s < config_.tau) return r;
  }
  return hi + 1;
}

// RT
int ComfortPredictor::search_exhaustive(const DefaultEngine& engine,
                                        ComfortResult& result) noexcept {
  result.evaluations += score_rows(engine, 0, rows_ - 1, 1);
  return first_crossing(0, rows_ - 1);
}

// RT. See the header: coarse samples far to near until one is below tau, then the 1 cm grid
// around it, scored as the walk goes.
int ComfortPredictor::search_coarse_to_fine(const DefaultEngine& engine,
                                            ComfortResult& result) noexcept {
  const int k = config_.coarse_stride;
  const int last = rows_ - 1;
  // The coarse samples are rows 0, k, 2k, ... before the last row.
  int hi = last;
  for (int r0 = 0; r0 < last && hi == last; r0 += k * kCoarseBatch) {
    const int r1 = std::min(r0 + k * (kCoarseBatch - 1), last - 1);
    result.evaluations += score_rows(engine, r0, r1, k);
    for (int r = r0; r <= r1; r += k) {
      if (!(batch_scores_[static_cast<std::size_t>(r)] >= config_.tau)) {
        hi = r;
        break;
      }
    }
  }
  // The coarse sample before row r.
  auto coarse_before = [k](int r) noexcept { return r <= 0 ? 0 : (r - 1) / k * k; };
  int lo = coarse_before(hi);
  for (;;) {
    const int start = lo - config_.smooth_half_window < 0 ? 0 : lo - config_.smooth_half_window;
    const int cross = first_crossing_scoring(engine, start, hi, result);
    if (cross == start && start > 0) {  // crossed before this bracket: look farther out
      hi = start;
      lo = coarse_before(start);
      continue;
    }
    if (cross <= hi || hi == last) return cross;
    lo = hi;  // still comfortable: the next bracket nearer in
    hi = hi + k > last ? last : hi + k;
  }
}

// RT
ComfortResult ComfortPredictor::comfort_distance(const DefaultEngine& engine, Vec2 person,
                                                 double person_orientation_rad,
                                                 const RoomPolygon& room,
                                                 double bearing_rad) noexcept {
  (void)walls_.prepare(person, person_orientation_rad, room);
  return ray(engine, bearing_rad);
}

// RT. One ray in the scene walls_ holds.
ComfortResult ComfortPredictor::ray(const DefaultEngine& engine, double bearing_rad) noexcept {
  ComfortResult result;
  result.distance_m = config_.far_m;
  result.bearing_rad = bearing_rad;
  rows_ = 0;
  for (int i = 0; i < count_; ++i) {
    raw_[static_cast<std::size_t>(i)] = smoothed_[static_cast<std::size_t>(i)] = kNaN;
    scored_[static_cast<std::size_t>(i)] = false;
  }
  if (!engine.loaded()) {
    result.flag = ComfortFlag::kNoModel;
    return result;
  }
  const Vec2 person = walls_.person();
  if (!std::isfinite(bearing_rad) || !std::isfinite(person.x) || !std::isfinite(person.y) ||
      !std::isfinite(walls_.person_orientation())) {
    result.flag = ComfortFlag::kNonFinite;
    return result;
  }
  if (!build_run(bearing_rad, result)) return result;
  const int cross = config_.search == ComfortSearch::kExhaustive
                        ? search_exhaustive(engine, result)
                        : search_coarse_to_fine(engine, result);
  // Walking in from far, the comfort distance is the last row before the crossing.
  if (cross == 0) {
    result.flag = std::isfinite(smoothed_[static_cast<std::size_t>(index_[0])])
                      ? ComfortFlag::kNeverComfortable
                      : ComfortFlag::kModelOutputInvalid;
    return result;
  }
  const int comfortable = cross - 1;
  result.flag = ComfortFlag::kOk;  // an invalid output nearer in only ends the walk early
  result.distance_m = candidate_distance(index_[static_cast<std::size_t>(comfortable)]);
  result.reached_near_limit = index_[static_cast<std::size_t>(comfortable)] == count_ - 1;
  // A personal model's bearing correction moves the answer along the ray, never beyond the run
  // of in-room candidates (the base cannot stop behind a wall or nearer than near_m).
  if (engine.has_bearing_correction()) {
    const double nearest = candidate_distance(index_[static_cast<std::size_t>(rows_ - 1)]);
    const double farthest = candidate_distance(index_[0]);
    const double d = std::clamp(result.distance_m + engine.bearing_correction_m(bearing_rad),
                                nearest, farthest);
    result.distance_m = d;
    result.reached_near_limit = d <= candidate_distance(count_ - 1) + 1e-9;
  }
  return result;
}

bool ComfortPredictor::candidate_features(int i, FeatureVector& out) const noexcept {
  for (int r = 0; r < rows_; ++r) {
    if (index_[static_cast<std::size_t>(r)] == i) {
      row_features(r, out);
      return true;
    }
  }
  return false;
}

// RT. The 36 rays share the scene's prepared walls.
void ComfortPredictor::profile(const DefaultEngine& engine, Vec2 person,
                               double person_orientation_rad, const RoomPolygon& room,
                               ComfortProfile& out) noexcept {
  (void)walls_.prepare(person, person_orientation_rad, room);
  for (int k = 0; k < kProfileBearings; ++k) {
    const double bearing = k * (2.0 * std::numbers::pi / kProfileBearings);
    out.rays[static_cast<std::size_t>(k)] = ray(engine, bearing);
  }
}

}  // namespace proxbase::proxemics

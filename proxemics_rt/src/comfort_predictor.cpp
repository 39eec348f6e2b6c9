#include "proxbase/proxemics/comfort_predictor.hpp"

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

// RT
ComfortResult ComfortPredictor::comfort_distance(const DefaultEngine& engine, Vec2 person,
                                                 double person_orientation_rad,
                                                 const RoomPolygon& room,
                                                 double bearing_rad) noexcept {
  ComfortResult result;
  result.distance_m = config_.far_m;
  result.bearing_rad = bearing_rad;
  for (int i = 0; i < count_; ++i) raw_[static_cast<std::size_t>(i)] = smoothed_[i] = kNaN;
  if (!engine.loaded()) {
    result.flag = ComfortFlag::kNoModel;
    return result;
  }
  if (!std::isfinite(bearing_rad) || !std::isfinite(person.x) || !std::isfinite(person.y) ||
      !std::isfinite(person_orientation_rad)) {
    result.flag = ComfortFlag::kNonFinite;
    return result;
  }
  // Features of the contiguous in-room run, far to near.
  Scene scene = scene_on_ray(person, person_orientation_rad, room, bearing_rad, config_.far_m);
  const double a = person_orientation_rad + bearing_rad;
  const double ux = std::sin(a), uy = -std::cos(a);
  int rows = 0;
  bool run_ended = false;
  for (int i = 0; i < count_; ++i) {
    const double d = candidate_distance(i);
    scene.robot = {person.x + d * ux, person.y + d * uy};
    FeatureVector& f = features_[static_cast<std::size_t>(rows)];
    const FeatureStatus status = run_ended ? FeatureStatus::kRobotOutsideRoom
                                           : compute_features(scene, f);
    if (status == FeatureStatus::kOk) {
      index_[static_cast<std::size_t>(rows++)] = i;
      continue;
    }
    if (status != FeatureStatus::kRobotOutsideRoom) {  // scene-wide problem: no answer
      result.flag = flag_from(status);
      return result;
    }
    ++result.candidates_skipped;
    if (rows > 0) run_ended = true;  // a wall between this candidate and the person
  }
  result.candidates_in_room = rows;
  if (rows == 0) {
    result.flag = ComfortFlag::kNoCandidateInRoom;
    return result;
  }
  engine.predict_batch(features_.data(), rows, batch_scores_.data());

  // Moving average along d over the run; NaN scores poison their window (conservative).
  const int h = config_.smooth_half_window;
  for (int r = 0; r < rows; ++r) {
    raw_[static_cast<std::size_t>(index_[static_cast<std::size_t>(r)])] = batch_scores_[r];
  }
  float comfort_found = -1.0f;
  for (int r = 0; r < rows; ++r) {
    const int lo = r - h < 0 ? 0 : r - h;
    const int hi = r + h >= rows ? rows - 1 : r + h;
    float sum = 0.0f;
    for (int j = lo; j <= hi; ++j) sum += batch_scores_[static_cast<std::size_t>(j)];
    const float s = sum / static_cast<float>(hi - lo + 1);
    smoothed_[static_cast<std::size_t>(index_[static_cast<std::size_t>(r)])] = s;
    if (!std::isfinite(s)) {
      result.flag = ComfortFlag::kModelOutputInvalid;
      break;
    }
    if (s < config_.tau) break;
    comfort_found = static_cast<float>(r);
  }
  if (result.flag == ComfortFlag::kModelOutputInvalid && comfort_found < 0.0f) return result;
  if (comfort_found < 0.0f) {
    result.flag = ComfortFlag::kNeverComfortable;
    return result;
  }
  const int last = static_cast<int>(comfort_found);
  result.flag = ComfortFlag::kOk;  // an invalid output nearer in only ends the walk early
  result.distance_m = candidate_distance(index_[static_cast<std::size_t>(last)]);
  result.reached_near_limit = index_[static_cast<std::size_t>(last)] == count_ - 1;
  return result;
}

// RT
void ComfortPredictor::profile(const DefaultEngine& engine, Vec2 person,
                               double person_orientation_rad, const RoomPolygon& room,
                               ComfortProfile& out) noexcept {
  for (int k = 0; k < kProfileBearings; ++k) {
    const double bearing = k * (2.0 * std::numbers::pi / kProfileBearings);
    out.rays[static_cast<std::size_t>(k)] =
        comfort_distance(engine, person, person_orientation_rad, room, bearing);
  }
}

}  // namespace proxbase::proxemics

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

// Along one ray the robot's orientation is constant, so the robot-centred frame only translates:
// compute_features(scene at d) sees the room rotated once, R (room - robot_0), shifted by
// q(d) = R (robot_d - robot_0). RayGeometry precomputes that rotated room and the per-edge terms
// of features.cpp's ray casting (same formulas, same tolerances, without a hypot per edge per
// call), so each candidate costs 4 axis casts and one point-in-polygon test. Only hr_dist and
// r_n/r_s/r_w/r_e change along the ray; the test checks the result against compute_features.
constexpr double kEps = 1e-9;  // features.cpp's tolerance

struct EdgeTerms {
  Vec2 a, e;
  double elen2, utol;
  bool parallel_x, parallel_y;  // |cross(d, e)| <= tol for d along y / along x
};

class RayGeometry {
 public:
  // Returns false when the room has too few vertices (caller already validated via
  // compute_features, so this does not happen in practice).
  bool init(const RoomPolygon& rotated, int n) noexcept {
    n_ = n;
    for (int i = 0; i < n; ++i) {
      EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      t.a = rotated.vertices[static_cast<std::size_t>(i)];
      const Vec2 b = rotated.vertices[static_cast<std::size_t>((i + 1) % n)];
      t.e = {b.x - t.a.x, b.y - t.a.y};
      t.elen2 = t.e.x * t.e.x + t.e.y * t.e.y;
      const double elen = std::sqrt(t.elen2);
      const double tol = kEps * (elen > 1.0 ? elen : 1.0);
      t.utol = kEps / (elen > kEps ? elen : 1.0);
      t.parallel_y = std::fabs(t.e.x) <= tol;  // cross((0, +-1), e) = -+e.x
      t.parallel_x = std::fabs(t.e.y) <= tol;  // cross((+-1, 0), e) = +-e.y
    }
    return n >= 3;
  }

  // features.cpp's ray_distance_to_boundary for d = (dx, dy), an axis direction.
  double cast(Vec2 p, double dx, double dy) const noexcept {
    double best = std::numeric_limits<double>::infinity();
    const bool along_y = dx == 0.0;
    for (int i = 0; i < n_; ++i) {
      const EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      const Vec2 ap{t.a.x - p.x, t.a.y - p.y};
      if (along_y ? t.parallel_y : t.parallel_x) {
        if (std::fabs(ap.x * dy - ap.y * dx) > kEps) continue;
        const double ta = ap.x * dx + ap.y * dy;
        const double tb = (t.a.x + t.e.x - p.x) * dx + (t.a.y + t.e.y - p.y) * dy;
        double tt = std::numeric_limits<double>::infinity();
        if (ta >= 0.0 && tb >= 0.0) tt = ta < tb ? ta : tb;
        else if (ta >= 0.0 || tb >= 0.0) tt = 0.0;
        if (tt < best) best = tt;
        continue;
      }
      const double denom = dx * t.e.y - dy * t.e.x;
      const double tt = (ap.x * t.e.y - ap.y * t.e.x) / denom;
      const double u = (ap.x * dy - ap.y * dx) / denom;
      if (tt >= -kEps && u >= -t.utol && u <= 1.0 + t.utol) {
        const double tc = tt < 0.0 ? 0.0 : tt;
        if (tc < best) best = tc;
      }
    }
    return best;
  }

  // features.cpp's point_in_polygon (on-edge within kEps counts as inside).
  bool inside(Vec2 p) const noexcept {
    bool in = false;
    for (int i = 0; i < n_; ++i) {
      const EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      const Vec2 ap{p.x - t.a.x, p.y - t.a.y};
      double u = t.elen2 > 0.0 ? (ap.x * t.e.x + ap.y * t.e.y) / t.elen2 : 0.0;
      u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
      const double cx = t.a.x + u * t.e.x - p.x, cy = t.a.y + u * t.e.y - p.y;
      if (cx * cx + cy * cy <= kEps * kEps) return true;
      const Vec2 b{t.a.x + t.e.x, t.a.y + t.e.y};
      // features.cpp walks edges (j -> i) = (prev -> this); crossing parity is direction-free.
      if ((t.a.y > p.y) != (b.y > p.y)) {
        const double x_cross = t.a.x + (p.y - t.a.y) * (b.x - t.a.x) / (b.y - t.a.y);
        if (p.x < x_cross) in = !in;
      }
    }
    return in;
  }

 private:
  std::array<EdgeTerms, kMaxRoomVertices> edges_{};
  int n_ = 0;
};

int open_count(const RoomPolygon& room) noexcept {
  int n = room.count;
  if (n < 0) return 0;
  if (n > kMaxRoomVertices) n = kMaxRoomVertices;
  if (n >= 2 && room.vertices[0].x == room.vertices[static_cast<std::size_t>(n - 1)].x &&
      room.vertices[0].y == room.vertices[static_cast<std::size_t>(n - 1)].y) {
    --n;
  }
  return n;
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
  rows_ = 0;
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
  // Features of the contiguous in-room run, far to near. The farthest candidate goes through
  // compute_features (scene-wide checks and the ray-constant features); the rest reuse them.
  const double a = person_orientation_rad + bearing_rad;
  const double ux = std::sin(a), uy = -std::cos(a);
  const Scene far_scene = scene_on_ray(person, person_orientation_rad, room, bearing_rad,
                                       candidate_distance(0));
  FeatureVector base{};
  const FeatureStatus far_status = compute_features(far_scene, base);
  if (far_status != FeatureStatus::kOk && far_status != FeatureStatus::kRobotOutsideRoom) {
    result.flag = flag_from(far_status);
    return result;
  }
  if (far_status != FeatureStatus::kOk) {  // constants from the person alone: any in-room d
    FeatureVector probe{};
    Scene s = far_scene;
    bool found = false;
    for (int i = 1; i < count_ && !found; ++i) {
      s.robot = {person.x + candidate_distance(i) * ux, person.y + candidate_distance(i) * uy};
      found = compute_features(s, probe) == FeatureStatus::kOk;
    }
    if (!found) {
      result.flag = ComfortFlag::kNoCandidateInRoom;
      result.candidates_skipped = count_;
      return result;
    }
    base = probe;
  }
  // The robot-centred frame of the farthest candidate (features.cpp: R(-phi) (v - robot_0)).
  const double phi = far_scene.robot_orientation;
  const double c = std::cos(phi), sn = std::sin(phi);
  auto to_frame = [&](Vec2 v) noexcept {
    const Vec2 w{v.x - far_scene.robot.x, v.y - far_scene.robot.y};
    return Vec2{c * w.x + sn * w.y, -sn * w.x + c * w.y};
  };
  const int n_vertices = open_count(room);
  RoomPolygon rotated;
  rotated.count = n_vertices;
  for (int i = 0; i < n_vertices; ++i) {
    rotated.vertices[static_cast<std::size_t>(i)] = to_frame(room.vertices[static_cast<std::size_t>(i)]);
  }
  RayGeometry geometry;
  geometry.init(rotated, n_vertices);
  int rows = 0;
  bool run_ended = false;
  for (int i = 0; i < count_; ++i) {
    const double d = candidate_distance(i);
    const Vec2 q = to_frame({person.x + d * ux, person.y + d * uy});
    if (run_ended || !geometry.inside(q)) {
      ++result.candidates_skipped;
      if (rows > 0) run_ended = true;  // a wall between this candidate and the person
      continue;
    }
    FeatureVector& f = features_[static_cast<std::size_t>(rows)];
    f = base;
    f[static_cast<int>(Feature::kHrDist)] = static_cast<float>(d);
    f[static_cast<int>(Feature::kRN)] = static_cast<float>(geometry.cast(q, 0.0, 1.0));
    f[static_cast<int>(Feature::kRS)] = static_cast<float>(geometry.cast(q, 0.0, -1.0));
    f[static_cast<int>(Feature::kRW)] = static_cast<float>(geometry.cast(q, -1.0, 0.0));
    f[static_cast<int>(Feature::kRE)] = static_cast<float>(geometry.cast(q, 1.0, 0.0));
    index_[static_cast<std::size_t>(rows++)] = i;
  }
  rows_ = rows;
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

bool ComfortPredictor::candidate_features(int i, FeatureVector& out) const noexcept {
  for (int r = 0; r < rows_; ++r) {
    if (index_[static_cast<std::size_t>(r)] == i) {
      out = features_[static_cast<std::size_t>(r)];
      return true;
    }
  }
  return false;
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

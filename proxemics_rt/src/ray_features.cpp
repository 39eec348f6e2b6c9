// Incremental features along approach rays (ray_features.hpp). RT: no allocation, no exceptions.
#include "proxbase/proxemics/ray_features.hpp"

#include <cmath>
#include <limits>

namespace proxbase::proxemics {
namespace {

// features.cpp's tolerances.
constexpr double kEps = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Wall crossings of the ray's line are found with a looser tolerance than the on-edge rule, so
// that every candidate whose inside test could be decided by rounding or by that rule lies near
// a recorded crossing and is tested exactly; a wall within 1e-3 rad of the line's direction makes
// every test exact.
constexpr double kCrossingMargin = 1e-6;  // m, and relative on the edge parameter
constexpr double kNearParallel = 1e-3;

double cross(Vec2 a, Vec2 b) noexcept { return a.x * b.y - a.y * b.x; }
Vec2 sub(Vec2 a, Vec2 b) noexcept { return {a.x - b.x, a.y - b.y}; }
bool finite(Vec2 p) noexcept { return std::isfinite(p.x) && std::isfinite(p.y); }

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

// RT
FeatureStatus SceneWalls::prepare(Vec2 person, double person_orientation_rad,
                                  const RoomPolygon& room) noexcept {
  n_ = 0;
  person_ = person;
  orientation_ = person_orientation_rad;
  area_ = 0.0;
  // compute_features' order of checks.
  status_ = FeatureStatus::kNonFinite;
  if (!finite(person) || !std::isfinite(person_orientation_rad)) return status_;
  const int n = open_count(room);
  for (int i = 0; i < n; ++i) {
    if (!finite(room.vertices[static_cast<std::size_t>(i)])) return status_;
  }
  status_ = FeatureStatus::kDegenerateRoom;
  if (n < 3) return status_;
  double twice = 0.0;
  for (int i = 0; i < n; ++i) {
    twice += cross(room.vertices[static_cast<std::size_t>(i)],
                   room.vertices[static_cast<std::size_t>((i + 1) % n)]);
  }
  area_ = std::fabs(twice) * 0.5;
  if (!(area_ > kEps)) return status_;
  n_ = n;
  for (int i = 0; i < n; ++i) {
    Edge& t = edges_[static_cast<std::size_t>(i)];
    t.a = room.vertices[static_cast<std::size_t>(i)];
    t.b = room.vertices[static_cast<std::size_t>((i + 1) % n)];
    t.e = sub(t.b, t.a);
    t.elen2 = t.e.x * t.e.x + t.e.y * t.e.y;
    t.elen = std::sqrt(t.elen2);
    t.utol = kEps / (t.elen > kEps ? t.elen : 1.0);
    // distance to the segment >= distance to its line = |cross| / elen; a factor 2 of margin
    // keeps the reject clear of rounding, so only points near the line take the exact test.
    t.near_line = t.elen2 > 0.0 ? 2.0 * kEps * t.elen : kInf;
  }
  status_ = inside(person) ? FeatureStatus::kOk : FeatureStatus::kPersonOutsideRoom;
  return status_;
}

// RT. features.cpp's ray_distance_to_boundary over the prepared edges (d of unit length).
double SceneWalls::cast(Vec2 p, Vec2 d) const noexcept {
  double best = kInf;
  for (int i = 0; i < n_; ++i) {
    const Edge& t = edges_[static_cast<std::size_t>(i)];
    const Vec2 ap = sub(t.a, p);
    const double denom = cross(d, t.e);
    if (std::fabs(denom) <= kEps * (t.elen > 1.0 ? t.elen : 1.0)) {
      if (std::fabs(cross(ap, d)) > kEps) continue;
      const double ta = ap.x * d.x + ap.y * d.y;
      const double tb = (t.b.x - p.x) * d.x + (t.b.y - p.y) * d.y;
      double tt = kInf;
      if (ta >= 0.0 && tb >= 0.0) tt = ta < tb ? ta : tb;
      else if (ta >= 0.0 || tb >= 0.0) tt = 0.0;  // p lies on the edge itself
      if (tt < best) best = tt;
      continue;
    }
    const double tt = cross(ap, t.e) / denom;
    const double u = cross(ap, d) / denom;
    if (tt >= -kEps && u >= -t.utol && u <= 1.0 + t.utol) {
      const double tc = tt < 0.0 ? 0.0 : tt;
      if (tc < best) best = tc;
    }
  }
  return best;
}

// RT. features.cpp's point_in_polygon over the prepared edges.
bool SceneWalls::inside(Vec2 p) const noexcept {
  if (!finite(p)) return false;
  bool in = false;
  for (int i = 0; i < n_; ++i) {
    const Edge& t = edges_[static_cast<std::size_t>(i)];
    const Vec2 ap = sub(p, t.a);
    if (!(std::fabs(ap.x * t.e.y - ap.y * t.e.x) > t.near_line)) {
      double u = t.elen2 > 0.0 ? (ap.x * t.e.x + ap.y * t.e.y) / t.elen2 : 0.0;
      u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
      const double cx = t.a.x + u * t.e.x - p.x, cy = t.a.y + u * t.e.y - p.y;
      if (std::hypot(cx, cy) <= kEps) return true;
    }
    const Vec2 b = t.b;
    if ((t.a.y > p.y) != (b.y > p.y)) {
      const double x_cross = t.a.x + (p.y - t.a.y) * (b.x - t.a.x) / (b.y - t.a.y);
      if (p.x < x_cross) in = !in;
    }
  }
  return in;
}

// RT
FeatureStatus RayFeatures::begin(const SceneWalls& walls, double bearing_rad) noexcept {
  walls_ = &walls;
  linear_count_.fill(0);
  parallel_count_.fill(0);
  crossing_count_ = 0;
  all_exact_ = true;
  base_finite_ = false;
  if (walls.status() != FeatureStatus::kOk) return walls.status();
  if (!std::isfinite(bearing_rad)) return FeatureStatus::kNonFinite;
  person_ = walls.person();
  // ComfortPredictor::scene_on_ray's pose: along u(a), facing the person.
  const double a = walls.person_orientation() + bearing_rad;
  u_ = {std::sin(a), -std::cos(a)};
  phi_ = std::remainder(a + 3.14159265358979323846, 2.0 * 3.14159265358979323846);
  const double c = std::cos(phi_), s = std::sin(phi_);
  // R(phi) of the robot frame's axes (features.cpp rotates the scene by R(-phi)).
  dir_ = {Vec2{-s, c}, Vec2{s, -c}, Vec2{-c, -s}, Vec2{c, s}};

  // The constants, with compute_features' formulas (the robot at d = 1: only rounding depends
  // on d).
  const double theta = walls.person_orientation() - phi_;
  const Vec2 to_robot{c * u_.x + s * u_.y, -s * u_.x + c * u_.y};
  const double beta = std::atan2(to_robot.x, -to_robot.y);
  const double rel = beta - theta;
  base_[static_cast<int>(Feature::kHrSin)] = static_cast<float>(std::sin(rel));
  base_[static_cast<int>(Feature::kHrCos)] = static_cast<float>(std::cos(rel));
  base_[static_cast<int>(Feature::kOSin)] = static_cast<float>(std::sin(theta));
  base_[static_cast<int>(Feature::kOCos)] = static_cast<float>(std::cos(theta));
  for (int k = 0; k < 4; ++k) {
    base_[static_cast<std::size_t>(static_cast<int>(Feature::kHN) + k)] =
        static_cast<float>(walls.cast(person_, dir_[static_cast<std::size_t>(k)]));
  }
  base_[static_cast<int>(Feature::kArea)] = static_cast<float>(walls.area());
  base_finite_ = true;
  for (int f = 1; f < kFeatureCount; ++f) {
    base_finite_ = base_finite_ && std::isfinite(base_[static_cast<std::size_t>(f)]);
  }
  // compute_features' answer for a feature beyond float range (the area of a room 1e82 m across).
  if (!base_finite_) return FeatureStatus::kNonFinite;

  const int n = walls.edge_count();
  for (int k = 0; k < 4; ++k) {
    const Vec2 d = dir_[static_cast<std::size_t>(k)];
    for (int i = 0; i < n; ++i) {
      const SceneWalls::Edge& t = walls.edge(i);
      const double denom = cross(d, t.e);
      if (std::fabs(denom) <= kEps * (t.elen > 1.0 ? t.elen : 1.0)) {
        parallel_[static_cast<std::size_t>(k)][static_cast<std::size_t>(
            parallel_count_[static_cast<std::size_t>(k)]++)] = static_cast<std::uint8_t>(i);
        continue;
      }
      // ap = a - (person + d u) = w - d u.
      const Vec2 w = sub(t.a, person_);
      Linear& l = linear_[static_cast<std::size_t>(k)][static_cast<std::size_t>(
          linear_count_[static_cast<std::size_t>(k)]++)];
      l.t0 = cross(w, t.e) / denom;
      l.t1 = cross(u_, t.e) / denom;
      l.u0 = cross(w, d) / denom;
      l.u1 = cross(u_, d) / denom;
      l.utol = t.utol;
    }
  }

  // Where the line person + s u meets a wall: s u - v e = a - person.
  all_exact_ = false;
  for (int i = 0; i < n; ++i) {
    const SceneWalls::Edge& t = walls.edge(i);
    const Vec2 w = sub(t.a, person_);
    const double cr = cross(u_, t.e);
    if (!(std::fabs(cr) > kNearParallel * t.elen)) {
      // Along the line: it matters only if it comes near it.
      const double da = cross(w, u_);
      const double db = cross(sub(t.b, person_), u_);
      if (!((da > kCrossingMargin && db > kCrossingMargin) ||
            (da < -kCrossingMargin && db < -kCrossingMargin))) {
        all_exact_ = true;
      }
      continue;
    }
    const double v = cross(w, u_) / cr;
    if (v < -kCrossingMargin || v > 1.0 + kCrossingMargin) continue;
    // Insertion, descending.
    const double sl = cross(w, t.e) / cr;
    int j = crossing_count_++;
    while (j > 0 && crossings_[static_cast<std::size_t>(j - 1)] < sl) {
      crossings_[static_cast<std::size_t>(j)] = crossings_[static_cast<std::size_t>(j - 1)];
      --j;
    }
    crossings_[static_cast<std::size_t>(j)] = sl;
  }
  return FeatureStatus::kOk;
}

// RT. features.cpp's cast from the robot at d along robot direction k.
double RayFeatures::robot_cast(int k, double d) const noexcept {
  double best = kInf;
  const auto& lin = linear_[static_cast<std::size_t>(k)];
  const int nl = linear_count_[static_cast<std::size_t>(k)];
  for (int i = 0; i < nl; ++i) {
    const Linear& l = lin[static_cast<std::size_t>(i)];
    const double t = l.t0 - d * l.t1;
    const double u = l.u0 - d * l.u1;
    if (t >= -kEps && u >= -l.utol && u <= 1.0 + l.utol) {
      const double tc = t < 0.0 ? 0.0 : t;
      best = tc < best ? tc : best;
    }
  }
  const int np = parallel_count_[static_cast<std::size_t>(k)];
  if (np > 0) {
    const Vec2 p = robot_position(d);
    const Vec2 dir = dir_[static_cast<std::size_t>(k)];
    for (int j = 0; j < np; ++j) {
      const SceneWalls::Edge& t =
          walls_->edge(parallel_[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)]);
      const Vec2 ap = sub(t.a, p);
      if (std::fabs(cross(ap, dir)) > kEps) continue;
      const double ta = ap.x * dir.x + ap.y * dir.y;
      const double tb = (t.b.x - p.x) * dir.x + (t.b.y - p.y) * dir.y;
      double tt = kInf;
      if (ta >= 0.0 && tb >= 0.0) tt = ta < tb ? ta : tb;
      else if (ta >= 0.0 || tb >= 0.0) tt = 0.0;
      if (tt < best) best = tt;
    }
  }
  return best;
}

// RT
bool RayFeatures::inside(double d) const noexcept {
  return walls_ != nullptr && walls_->inside(robot_position(d));
}

// RT
void RayFeatures::inside_along(double far, double step, int count, bool* in) const noexcept {
  if (walls_ == nullptr || walls_->status() != FeatureStatus::kOk) {
    for (int i = 0; i < count; ++i) in[i] = false;
    return;
  }
  int k = 0;
  double previous_d = kInf;
  bool status = false;
  for (int i = 0; i < count; ++i) {
    const double d = far - i * step;
    // Crossings beyond the previous candidate (plus margin) are behind us.
    while (k < crossing_count_ &&
           crossings_[static_cast<std::size_t>(k)] > previous_d + kCrossingMargin) {
      ++k;
    }
    const bool near_crossing =
        k < crossing_count_ && crossings_[static_cast<std::size_t>(k)] >= d - kCrossingMargin;
    if (i == 0 || all_exact_ || near_crossing) status = walls_->inside(robot_position(d));
    in[i] = status;
    previous_d = d;
  }
}

// RT
void RayFeatures::features_at(double d, FeatureVector& out) const noexcept {
  out = base_;
  out[static_cast<int>(Feature::kHrDist)] = static_cast<float>(d);
  out[static_cast<int>(Feature::kRN)] = static_cast<float>(robot_cast(0, d));
  out[static_cast<int>(Feature::kRS)] = static_cast<float>(robot_cast(1, d));
  out[static_cast<int>(Feature::kRW)] = static_cast<float>(robot_cast(2, d));
  out[static_cast<int>(Feature::kRE)] = static_cast<float>(robot_cast(3, d));
}

// RT
FeatureStatus RayFeatures::at(double d, FeatureVector& out) const noexcept {
  if (walls_ == nullptr || walls_->status() != FeatureStatus::kOk) {
    return walls_ == nullptr ? FeatureStatus::kDegenerateRoom : walls_->status();
  }
  if (!std::isfinite(d)) return FeatureStatus::kNonFinite;
  if (!inside(d)) return FeatureStatus::kRobotOutsideRoom;
  features_at(d, out);
  if (!base_finite_ || !std::isfinite(out[0])) return FeatureStatus::kNonFinite;
  for (int f = static_cast<int>(Feature::kRN); f <= static_cast<int>(Feature::kRE); ++f) {
    if (!std::isfinite(out[static_cast<std::size_t>(f)])) return FeatureStatus::kNonFinite;
  }
  return FeatureStatus::kOk;
}

}  // namespace proxbase::proxemics

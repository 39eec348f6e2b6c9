// The 14 proxemics features (conventions in features.hpp). Everything here is RT: no allocation,
// no exceptions, fixed-size storage only.
#include "proxbase/proxemics/features.hpp"

#include <cmath>
#include <numbers>
#include <limits>

namespace proxbase::proxemics {
namespace {

// Tolerance for "on the edge" and for parallel segments, m. Rooms are metres across and
// SocNav1 stores whole centimetres, so 1e-9 m is far below any real feature.
constexpr double kEps = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

double cross(Vec2 a, Vec2 b) noexcept { return a.x * b.y - a.y * b.x; }
Vec2 sub(Vec2 a, Vec2 b) noexcept { return {a.x - b.x, a.y - b.y}; }

// Number of vertices ignoring a repeated closing vertex.
int open_count(const RoomPolygon& room) noexcept {
  int n = room.count;
  if (n < 0) return 0;
  if (n > kMaxRoomVertices) n = kMaxRoomVertices;
  if (n >= 2 && room.vertices[0].x == room.vertices[n - 1].x &&
      room.vertices[0].y == room.vertices[n - 1].y) {
    --n;
  }
  return n;
}

bool finite(Vec2 p) noexcept { return std::isfinite(p.x) && std::isfinite(p.y); }

double dist_point_segment(Vec2 p, Vec2 a, Vec2 b) noexcept {
  const Vec2 ab = sub(b, a);
  const Vec2 ap = sub(p, a);
  const double len2 = ab.x * ab.x + ab.y * ab.y;
  double t = len2 > 0.0 ? (ap.x * ab.x + ap.y * ab.y) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  const Vec2 c{a.x + t * ab.x - p.x, a.y + t * ab.y - p.y};
  return std::hypot(c.x, c.y);
}

// Rotation that maps the direction of orientation phi onto the direction of orientation 0
// (0, -1): with u(theta) = (sin theta, -cos theta), R u(theta) = u(theta - phi).
Vec2 rotate_by_minus(Vec2 v, double phi) noexcept {
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  return {c * v.x + s * v.y, -s * v.x + c * v.y};
}

}  // namespace

const char* to_string(FeatureStatus status) noexcept {
  switch (status) {
    case FeatureStatus::kOk: return "ok";
    case FeatureStatus::kNonFinite:
      return "non-finite pose or room coordinate, or a feature beyond float range";
    case FeatureStatus::kDegenerateRoom: return "degenerate room (fewer than 3 vertices or zero area)";
    case FeatureStatus::kPersonOutsideRoom: return "person outside the room";
    case FeatureStatus::kRobotOutsideRoom: return "robot outside the room";
  }
  return "unknown feature status";
}

// RT
double polygon_area(const RoomPolygon& room) noexcept {
  const int n = open_count(room);
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec2 a = room.vertices[i];
    const Vec2 b = room.vertices[(i + 1) % n];
    twice += cross(a, b);
  }
  return std::fabs(twice) * 0.5;
}

// RT. Crossing number with the half-open rule (an edge counts when exactly one endpoint is
// strictly above p), which counts a vertex lying on the horizontal ray once, not twice; points
// within kEps of an edge are inside by definition.
bool point_in_polygon(const RoomPolygon& room, Vec2 p) noexcept {
  const int n = open_count(room);
  if (n < 3 || !finite(p)) return false;
  bool inside = false;
  for (int i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = room.vertices[j];
    const Vec2 b = room.vertices[i];
    if (dist_point_segment(p, a, b) <= kEps) return true;
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x_cross = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x_cross) inside = !inside;
    }
  }
  return inside;
}

// RT. Exact segment/ray intersection for every edge, keeping the nearest hit: a vertex on the ray
// is hit by both its edges at the same distance (harmless under min), a concave room simply has
// several hits, and an edge collinear with the ray is hit at its nearer end.
double ray_distance_to_boundary(const RoomPolygon& room, Vec2 p, Vec2 d) noexcept {
  const int n = open_count(room);
  if (n < 2 || !finite(p) || !finite(d)) return kInf;
  const double dn = std::hypot(d.x, d.y);
  if (!(dn > 0.0)) return kInf;
  d = {d.x / dn, d.y / dn};
  double best = kInf;
  for (int i = 0; i < n; ++i) {
    const Vec2 a = room.vertices[i];
    const Vec2 b = room.vertices[(i + 1) % n];
    const Vec2 e = sub(b, a);
    const Vec2 ap = sub(a, p);
    const double denom = cross(d, e);
    const double elen = std::hypot(e.x, e.y);
    if (std::fabs(denom) <= kEps * (elen > 1.0 ? elen : 1.0)) {
      // Parallel: only a collinear edge can be hit, at its nearer endpoint ahead of p.
      if (std::fabs(cross(ap, d)) > kEps) continue;
      const double ta = ap.x * d.x + ap.y * d.y;
      const double tb = (b.x - p.x) * d.x + (b.y - p.y) * d.y;
      double t = kInf;
      if (ta >= 0.0 && tb >= 0.0) t = ta < tb ? ta : tb;
      else if (ta >= 0.0 || tb >= 0.0) t = 0.0;  // p lies on the edge itself
      if (t < best) best = t;
      continue;
    }
    const double t = cross(ap, e) / denom;  // along the ray, m
    const double u = cross(ap, d) / denom;  // along the edge, [0, 1]
    const double utol = kEps / (elen > kEps ? elen : 1.0);
    if (t >= -kEps && u >= -utol && u <= 1.0 + utol) {
      const double tc = t < 0.0 ? 0.0 : t;
      if (tc < best) best = tc;
    }
  }
  return best;
}

// RT
FeatureStatus compute_features(const Scene& scene, FeatureVector& out) noexcept {
  if (!finite(scene.person) || !finite(scene.robot) ||
      !std::isfinite(scene.person_orientation) || !std::isfinite(scene.robot_orientation)) {
    return FeatureStatus::kNonFinite;
  }
  const int n = open_count(scene.room);
  for (int i = 0; i < n; ++i) {
    if (!finite(scene.room.vertices[i])) return FeatureStatus::kNonFinite;
  }
  // Into the robot-centred frame: robot at the origin, facing -y.
  const double phi = scene.robot_orientation;
  RoomPolygon room;
  room.count = n;
  for (int i = 0; i < n; ++i) {
    room.vertices[i] = rotate_by_minus(sub(scene.room.vertices[i], scene.robot), phi);
  }
  const double area = polygon_area(room);
  if (n < 3 || !(area > kEps)) return FeatureStatus::kDegenerateRoom;
  const Vec2 person = rotate_by_minus(sub(scene.person, scene.robot), phi);
  const Vec2 robot{0.0, 0.0};
  const double theta = scene.person_orientation - phi;  // person's facing in the robot frame
  if (!point_in_polygon(room, person)) return FeatureStatus::kPersonOutsideRoom;
  if (!point_in_polygon(room, robot)) return FeatureStatus::kRobotOutsideRoom;

  const Vec2 to_robot = sub(robot, person);
  const double dist = std::hypot(to_robot.x, to_robot.y);
  // Bearing of the robot seen from the person, as an orientation (u(beta) points at the robot),
  // relative to the person's facing. A robot straight ahead gives (sin, cos) = (0, 1).
  const double beta = dist > 0.0 ? std::atan2(to_robot.x, -to_robot.y) : theta;
  const double rel = beta - theta;

  const Vec2 north{0.0, 1.0}, south{0.0, -1.0}, west{-1.0, 0.0}, east{1.0, 0.0};
  out[static_cast<int>(Feature::kHrDist)] = static_cast<float>(dist);
  out[static_cast<int>(Feature::kHrSin)] = static_cast<float>(std::sin(rel));
  out[static_cast<int>(Feature::kHrCos)] = static_cast<float>(std::cos(rel));
  out[static_cast<int>(Feature::kOSin)] = static_cast<float>(std::sin(theta));
  out[static_cast<int>(Feature::kOCos)] = static_cast<float>(std::cos(theta));
  out[static_cast<int>(Feature::kHN)] = static_cast<float>(ray_distance_to_boundary(room, person, north));
  out[static_cast<int>(Feature::kHS)] = static_cast<float>(ray_distance_to_boundary(room, person, south));
  out[static_cast<int>(Feature::kHW)] = static_cast<float>(ray_distance_to_boundary(room, person, west));
  out[static_cast<int>(Feature::kHE)] = static_cast<float>(ray_distance_to_boundary(room, person, east));
  out[static_cast<int>(Feature::kRN)] = static_cast<float>(ray_distance_to_boundary(room, robot, north));
  out[static_cast<int>(Feature::kRS)] = static_cast<float>(ray_distance_to_boundary(room, robot, south));
  out[static_cast<int>(Feature::kRW)] = static_cast<float>(ray_distance_to_boundary(room, robot, west));
  out[static_cast<int>(Feature::kRE)] = static_cast<float>(ray_distance_to_boundary(room, robot, east));
  out[static_cast<int>(Feature::kArea)] = static_cast<float>(area);
  // Coordinates finite as doubles can still give features beyond float's range (a room vertex
  // 1e82 m away: its area overflows to inf); such a vector must not be reported as ok (found by
  // fuzzing the SocNav1 loader).
  for (const float v : out) {
    if (!std::isfinite(v)) return FeatureStatus::kNonFinite;
  }
  return FeatureStatus::kOk;
}

}  // namespace proxbase::proxemics

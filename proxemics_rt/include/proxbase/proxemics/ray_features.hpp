// The 14 features along approach rays, incrementally (RT-safe: fixed storage, no allocation, no
// exceptions). The same features as compute_features(ComfortPredictor::scene_on_ray(...)), to
// rounding (features_test checks every candidate of many rays, concave rooms and rays that leave
// the room included), at a fraction of its cost:
//
//   * SceneWalls, once per scene (person, orientation, room): the checks that do not depend on
//     the robot (non-finite input, degenerate room, person outside), the room's area and each
//     wall's edge terms in the scene frame.
//   * RayFeatures, once per ray (a bearing from the person's facing; the robot on
//     person + d u(orientation + bearing), facing the person): the robot's orientation, and with
//     it the robot-centred frame's rotation, is the same at every d, so hr_sin, hr_cos, o_sin,
//     o_cos, the person's four wall distances and the area are constants of the ray; casting in
//     the scene frame along the rotated axes instead of rotating the room per candidate, each
//     robot cast's hit distance and edge parameter are linear in d (prepared per wall and
//     direction), and whether the robot is inside the room changes only where the ray's line
//     crosses a wall (exact point-in-polygon tests only near those crossings).
//   * Per candidate: hr_dist = d and the robot's four wall distances.
//
// Frames and tolerances are features.cpp's (1e-9 m on-edge rule, collinear walls hit at their
// nearer end); casting along rotated axes instead of rotating the room changes only rounding.
#pragma once

#include <array>
#include <cstdint>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::proxemics {

class SceneWalls {
 public:
  // RT. kOk, or what compute_features would answer for any robot position: kNonFinite,
  // kDegenerateRoom or kPersonOutsideRoom.
  FeatureStatus prepare(Vec2 person, double person_orientation_rad,
                        const RoomPolygon& room) noexcept;
  FeatureStatus status() const noexcept { return status_; }
  Vec2 person() const noexcept { return person_; }
  double person_orientation() const noexcept { return orientation_; }
  double area() const noexcept { return area_; }
  int edge_count() const noexcept { return n_; }

  // RT. features.cpp's ray_distance_to_boundary from p along the unit vector d (scene frame).
  double cast(Vec2 p, Vec2 d) const noexcept;
  // RT. features.cpp's point_in_polygon (within 1e-9 m of a wall counts as inside).
  bool inside(Vec2 p) const noexcept;

  struct Edge {
    Vec2 a, e;  // from vertex a along e to the next vertex
    // The next vertex itself: a + e need not round to it, and the inside test's half-open rule
    // is consistent at a vertex only if both its edges compare the same number (a ray through
    // a vertex otherwise counts it twice or never, and flips inside for the whole ray).
    Vec2 b;
    double elen = 0, elen2 = 0;
    double utol = 0;       // tolerance on the edge parameter, features.cpp's
    double near_line = 0;  // |cross(e, p - a)| above this: p is farther than 1e-9 m from the edge
  };
  const Edge& edge(int i) const noexcept { return edges_[static_cast<std::size_t>(i)]; }

 private:
  std::array<Edge, kMaxRoomVertices> edges_{};
  int n_ = 0;
  Vec2 person_{};
  double orientation_ = 0.0;
  double area_ = 0.0;
  FeatureStatus status_ = FeatureStatus::kDegenerateRoom;
};

class RayFeatures {
 public:
  // RT. Prepares the ray at this bearing (radians, from the person's facing). Returns the
  // scene's status, kNonFinite for a non-finite bearing, else kOk. `walls` must outlive the ray
  // (it is read by every call below).
  FeatureStatus begin(const SceneWalls& walls, double bearing_rad) noexcept;

  // RT. compute_features(scene_on_ray(..., d)) to rounding: kOk, kRobotOutsideRoom or
  // kNonFinite (a feature beyond float range); `out` is unspecified unless kOk.
  FeatureStatus at(double d, FeatureVector& out) const noexcept;

  // RT. Inside-room flags of the candidates d_i = far - i * step, i < count, in one pass along
  // the ray (exact tests only near a wall crossing); the same answers as inside(d_i) one by one.
  void inside_along(double far, double step, int count, bool* inside) const noexcept;
  // RT. Whether the robot at d is in the room (point-in-polygon, on a wall counts as in).
  bool inside(double d) const noexcept;
  // RT. The features at d, the robot assumed in the room (no status check).
  void features_at(double d, FeatureVector& out) const noexcept;

  Vec2 robot_position(double d) const noexcept {
    return {person_.x + d * u_.x, person_.y + d * u_.y};
  }
  double robot_orientation() const noexcept { return phi_; }

 private:
  // A robot cast (north, south, west, east of the robot frame) against one wall, linear in d:
  // hit distance t0 - d t1 and edge parameter u0 - d u1 (features.cpp's cross products, the
  // robot's position expanded as person + d u).
  struct Linear {
    double t0, t1, u0, u1, utol;
  };
  double robot_cast(int direction, double d) const noexcept;

  const SceneWalls* walls_ = nullptr;
  Vec2 person_{};
  Vec2 u_{};                   // unit vector from the person along the ray
  std::array<Vec2, 4> dir_{};  // robot frame's +y, -y, -x, +x in the scene frame
  double phi_ = 0.0;
  FeatureVector base_{};  // the ray's constant features
  bool base_finite_ = false;
  std::array<std::array<Linear, kMaxRoomVertices>, 4> linear_{};
  std::array<int, 4> linear_count_{};
  // Walls parallel to a robot cast direction (features.cpp's collinear case, d-dependent): by
  // index, cast exactly per candidate.
  std::array<std::array<std::uint8_t, kMaxRoomVertices>, 4> parallel_{};
  std::array<int, 4> parallel_count_{};
  // Where the ray's line meets a wall (line parameter, descending), and whether some wall runs
  // (nearly) along the line, which makes every inside test exact.
  std::array<double, kMaxRoomVertices> crossings_{};
  int crossing_count_ = 0;
  bool all_exact_ = false;
};

}  // namespace proxbase::proxemics

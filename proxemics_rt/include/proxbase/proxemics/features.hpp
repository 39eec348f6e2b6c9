// The 14 proxemics features: one implementation shared by training, the RT engine and hil_sim.
//
// Frame and sign conventions (the "scene frame", SocNav1's, in metres):
//   * SocNav1 stores centimetres in the frame of its Qt acquisition tool (y points down on screen);
//     the robot sits at the origin facing -y. The scene frame is that frame scaled to metres.
//   * An orientation theta (radians here; SocNav1 stores degrees wrapped to (-180, 180]) faces the
//     unit vector (sin theta, -cos theta): theta = 0 faces -y, +pi/2 faces +x.
//   * "north" is +y, "south" -y, "west" -x, "east" +x *of the robot-centred frame* (robot at the
//     origin facing -y), which is the only frame SocNav1 ever shows the annotators.
// compute_features() first moves the scene into that robot-centred frame, so callers may pass a
// scene in any frame that uses the same orientation convention. Run-time frames (REP-103: x
// forward, y left, CCW angles) convert once, with scene_from_rep103().
#pragma once

#include <array>
#include <cstdint>

namespace proxbase::proxemics {

inline constexpr int kFeatureCount = 14;
inline constexpr int kMaxRoomVertices = 64;

enum class Feature : int {
  kHrDist = 0,  // person-robot distance, m
  kHrSin,       // sin of the robot's bearing seen from the person, relative to the person's facing
  kHrCos,
  kOSin,        // sin of the person's orientation relative to the robot's orientation
  kOCos,
  kHN,          // person -> nearest wall along +y (north), m
  kHS,          // along -y, m
  kHW,          // along -x, m
  kHE,          // along +x, m
  kRN,          // robot -> nearest wall along +y, m
  kRS,
  kRW,
  kRE,
  kArea,        // room area, m^2
};

inline constexpr std::array<const char*, kFeatureCount> kFeatureNames = {
    "hr_dist", "hr_sin", "hr_cos", "o_sin", "o_cos", "h_n", "h_s",
    "h_w",     "h_e",    "r_n",    "r_s",   "r_w",   "r_e", "a"};

using FeatureVector = std::array<float, kFeatureCount>;

struct Vec2 {
  double x = 0.0;  // m
  double y = 0.0;  // m
};

// A room outline in fixed storage (RT-safe). The closing vertex may be repeated or not.
struct RoomPolygon {
  std::array<Vec2, kMaxRoomVertices> vertices{};
  int count = 0;
};

struct Scene {
  Vec2 person;                   // m, scene frame
  double person_orientation = 0; // rad, SocNav1 convention (faces (sin, -cos))
  Vec2 robot;                    // m, scene frame
  double robot_orientation = 0;  // rad, same convention; SocNav1's robot: 0
  RoomPolygon room;
};

enum class FeatureStatus : std::uint8_t {
  kOk = 0,
  kNonFinite,       // NaN/inf in a pose or the room, or a feature beyond float range
  kDegenerateRoom,  // fewer than 3 distinct vertices or zero area
  kPersonOutsideRoom,
  kRobotOutsideRoom,
};

const char* to_string(FeatureStatus status) noexcept;

// RT-safe: no allocation, no exceptions. On a status other than kOk, `out` is left unspecified
// and callers must use their conservative fallback.
FeatureStatus compute_features(const Scene& scene, FeatureVector& out) noexcept;

// The world (REP-103) <-> scene frame conversion is world_frame.hpp's.

// Geometry helpers (exposed for tests).
double polygon_area(const RoomPolygon& room) noexcept;  // m^2, >= 0, concave-safe (shoelace)
bool point_in_polygon(const RoomPolygon& room, Vec2 p) noexcept;  // points on an edge count as in
// Distance from p along unit direction d to the nearest polygon edge; +inf when no edge is hit.
double ray_distance_to_boundary(const RoomPolygon& room, Vec2 p, Vec2 d) noexcept;

}  // namespace proxbase::proxemics

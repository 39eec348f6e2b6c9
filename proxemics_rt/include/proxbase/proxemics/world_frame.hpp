// The one adapter between the world and the predictor's scene frame. The base, the tracker and
// every DDS message speak REP-103 (odometry frame: x forward at start, y left, yaw CCW from +x,
// metres / radians); the features (features.hpp) and the model were made in SocNav1's scene
// frame, which is the floor seen with y down: (x, y) -> (x, -y), a CCW world yaw is a CW scene
// angle, world yaw 0 (facing +x) is scene orientation +pi/2. A bearing in the IDL convention (CCW
// from the person's facing, world) is therefore the predictor's bearing -beta, and the IDL
// profile ray k (k * 10 deg CCW) is the predictor's ray (36 - k) % 36. Nothing else converts.
// RT throughout: noexcept, no allocation.
#pragma once

#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/features.hpp"

namespace proxbase::proxemics {

struct WorldPose {
  double x = 0.0;    // m, REP-103
  double y = 0.0;    // m
  double yaw = 0.0;  // rad, CCW from +x
};

Vec2 scene_point_from_rep103(Vec2 world) noexcept;
double scene_orientation_from_rep103_yaw(double world_yaw) noexcept;
inline Vec2 world_point_from_scene(Vec2 scene) noexcept { return {scene.x, -scene.y}; }
inline double scene_bearing_from_idl(double idl_bearing) noexcept { return -idl_bearing; }
// Index into ComfortProfile::rays of the IDL profile entry k (k * 360 / kProfileBearings deg CCW).
inline int scene_ray_of_idl_profile_entry(int k) noexcept {
  return (kProfileBearings - k) % kProfileBearings;
}

// A room polygon given in the world (count clipped to kMaxRoomVertices), in the scene frame.
RoomPolygon scene_room_from_world(const Vec2* world_vertices, int count) noexcept;
// Person, robot and room (already scene frame) as the features read them.
Scene scene_from_world(const WorldPose& person, const WorldPose& robot,
                       const RoomPolygon& scene_room) noexcept;

// The predictor asked in world terms: the comfort distance for a person at `person` with the
// robot on IDL bearing idl_bearing, in a room given in the scene frame.
ComfortResult comfort_distance_in_world(ComfortPredictor& predictor,
                                        const DefaultEngine& engine, const WorldPose& person,
                                        const RoomPolygon& scene_room, double idl_bearing) noexcept;
// The comfort profile for that person, entry k of `idl_radius` = the IDL bearing k * 10 deg;
// returns true when every ray has a comfort distance.
bool comfort_profile_in_world(ComfortPredictor& predictor, const DefaultEngine& engine,
                              const WorldPose& person, const RoomPolygon& scene_room,
                              ComfortProfile& scratch, float (&idl_radius)[kProfileBearings]) noexcept;

}  // namespace proxbase::proxemics

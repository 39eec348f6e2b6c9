#include "proxbase/proxemics/world_frame.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace proxbase::proxemics {

Vec2 scene_point_from_rep103(Vec2 world) noexcept { return {world.x, -world.y}; }  // RT

double scene_orientation_from_rep103_yaw(double world_yaw) noexcept {  // RT
  return std::remainder(std::numbers::pi / 2.0 - world_yaw, 2.0 * std::numbers::pi);
}

RoomPolygon scene_room_from_world(const Vec2* world_vertices, int count) noexcept {  // RT
  RoomPolygon room{};
  room.count = std::clamp(count, 0, kMaxRoomVertices);
  for (int i = 0; i < room.count; ++i) {
    room.vertices[static_cast<std::size_t>(i)] =
        scene_point_from_rep103(world_vertices[static_cast<std::size_t>(i)]);
  }
  return room;
}

Scene scene_from_world(const WorldPose& person, const WorldPose& robot,
                       const RoomPolygon& scene_room) noexcept {  // RT
  Scene s{};
  s.person = scene_point_from_rep103({person.x, person.y});
  s.person_orientation = scene_orientation_from_rep103_yaw(person.yaw);
  s.robot = scene_point_from_rep103({robot.x, robot.y});
  s.robot_orientation = scene_orientation_from_rep103_yaw(robot.yaw);
  s.room = scene_room;
  return s;
}

ComfortResult comfort_distance_in_world(ComfortPredictor& predictor,
                                        const DefaultEngine& engine, const WorldPose& person,
                                        const RoomPolygon& scene_room,
                                        double idl_bearing) noexcept {  // RT
  return predictor.comfort_distance(engine, scene_point_from_rep103({person.x, person.y}),
                                    scene_orientation_from_rep103_yaw(person.yaw), scene_room,
                                    scene_bearing_from_idl(idl_bearing));
}

bool comfort_profile_in_world(ComfortPredictor& predictor, const DefaultEngine& engine,
                              const WorldPose& person, const RoomPolygon& scene_room,
                              ComfortProfile& scratch,
                              float (&idl_radius)[kProfileBearings]) noexcept {  // RT
  predictor.profile(engine, scene_point_from_rep103({person.x, person.y}),
                    scene_orientation_from_rep103_yaw(person.yaw), scene_room, scratch);
  bool all_ok = true;
  for (int k = 0; k < kProfileBearings; ++k) {
    const ComfortResult& ray = scratch.rays[static_cast<std::size_t>(scene_ray_of_idl_profile_entry(k))];
    idl_radius[k] = static_cast<float>(ray.distance_m);
    all_ok = all_ok && ray.flag == ComfortFlag::kOk;
  }
  return all_ok;
}

}  // namespace proxbase::proxemics

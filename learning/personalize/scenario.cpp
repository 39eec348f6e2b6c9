#include "proxbase/personalize/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

namespace proxbase::personalize {

proxemics::Scene scene_on_ray(const proxemics::Scene& base, double bearing_rad,
                              double distance_m) noexcept {
  proxemics::Scene s = base;
  const double a = base.person_orientation + bearing_rad;
  s.robot = {base.person.x + distance_m * std::sin(a), base.person.y - distance_m * std::cos(a)};
  s.robot_orientation = wrap_angle(a + std::numbers::pi);
  return s;
}

namespace {
double segment_distance(proxemics::Vec2 p, proxemics::Vec2 a, proxemics::Vec2 b) noexcept {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}
bool disc_inside(const proxemics::RoomPolygon& room, proxemics::Vec2 p, double r) noexcept {
  bool inside = false;
  for (int i = 0, j = room.count - 1; i < room.count; j = i++) {
    const auto& a = room.vertices[static_cast<std::size_t>(i)];
    const auto& b = room.vertices[static_cast<std::size_t>(j)];
    if (((a.y > p.y) != (b.y > p.y)) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) inside = !inside;
    if (segment_distance(p, a, b) < r) return false;
  }
  return inside;
}
}  // namespace

double start_distance_in_room(const proxemics::Scene& base, double bearing_rad, double max_m,
                              double min_m, double clearance_m) noexcept {
  if (base.room.count < 3) return min_m;
  for (double d = max_m; d > min_m; d -= 0.01) {
    if (disc_inside(base.room, scene_on_ray(base, bearing_rad, d).robot, clearance_m)) return d;
  }
  return min_m;
}

proxemics::Scene rectangular_room_scene(double x0, double y0, double x1, double y1,
                                        proxemics::Vec2 person, double orientation_rad) {
  proxemics::Scene s;
  s.person = person;
  s.person_orientation = orientation_rad;
  s.room.vertices[0] = {x0, y0};
  s.room.vertices[1] = {x1, y0};
  s.room.vertices[2] = {x1, y1};
  s.room.vertices[3] = {x0, y1};
  s.room.count = 4;
  s.robot = person;
  return s;
}

std::string scene_to_json(const proxemics::Scene& scene) {
  nlohmann::json j;
  j["person"] = {{"x", scene.person.x}, {"y", scene.person.y},
                 {"orientation_rad", scene.person_orientation}};
  j["robot"] = {{"x", scene.robot.x}, {"y", scene.robot.y},
                {"orientation_rad", scene.robot_orientation}};
  nlohmann::json room = nlohmann::json::array();
  for (int i = 0; i < scene.room.count; ++i)
    room.push_back({scene.room.vertices[i].x, scene.room.vertices[i].y});
  j["room"] = room;
  return j.dump();
}

proxemics::Scene scene_from_json(const std::string& text) {
  const auto j = nlohmann::json::parse(text);
  proxemics::Scene s;
  s.person = {j.at("person").at("x").get<double>(), j.at("person").at("y").get<double>()};
  s.person_orientation = j.at("person").at("orientation_rad").get<double>();
  s.robot = {j.at("robot").at("x").get<double>(), j.at("robot").at("y").get<double>()};
  s.robot_orientation = j.at("robot").at("orientation_rad").get<double>();
  const auto& room = j.at("room");
  if (room.size() > static_cast<std::size_t>(proxemics::kMaxRoomVertices))
    throw std::runtime_error("scene_from_json: room has too many vertices");
  s.room.count = static_cast<int>(room.size());
  for (std::size_t i = 0; i < room.size(); ++i)
    s.room.vertices[i] = {room[i].at(0).get<double>(), room[i].at(1).get<double>()};
  return s;
}

}  // namespace proxbase::personalize

// Approach-ray geometry and scene (de)serialisation for preference trials.
//
// Bearing convention (used by sessions, samplers, labels and the simulated person alike): the
// bearing theta of the robot is measured from the person's facing direction, in the same sense
// as the scene-frame orientation (features.hpp): a person with orientation phi faces
// (sin phi, -cos phi); the robot at bearing theta and distance d stands at
//   person + d * (sin(phi + theta), -cos(phi + theta)),
// facing the person (orientation phi + theta + pi). theta = 0: straight ahead. The feature
// hr_sin/hr_cos of such a scene is (sin theta, cos theta) up to the feature code's own sign
// convention (checked in labels_test).
#pragma once

#include <string>

#include "proxbase/common/angles.hpp"
#include "proxbase/proxemics/features.hpp"

namespace proxbase::personalize {

// The scene with the robot placed on the ray (bearing_rad, distance_m) of base's person.
proxemics::Scene scene_on_ray(const proxemics::Scene& base, double bearing_rad,
                              double distance_m) noexcept;

// Where an approach at this bearing starts: the farthest distance <= max_m (1 cm steps) at which
// the robot, a disc of clearance_m, stands wholly inside base's room; never below min_m (a room
// too small for min_m gives min_m, and the approach is the caller's to refuse). Rooms allow
// more room than a constant 2 m along most bearings, and a person who wants more than the start
// distance can only press at once (a censored trial).
inline constexpr double kMaxStartDistanceM = 3.0;
inline constexpr double kStartClearanceM = 0.35;
double start_distance_in_room(const proxemics::Scene& base, double bearing_rad,
                              double max_m = kMaxStartDistanceM, double min_m = 1.0,
                              double clearance_m = kStartClearanceM) noexcept;

// A rectangular room [x0, x1] x [y0, y1] (m, scene frame) with the person at `person` facing
// orientation_rad: the usual set-up of a preference session.
proxemics::Scene rectangular_room_scene(double x0, double y0, double x1, double y1,
                                        proxemics::Vec2 person, double orientation_rad);

// JSON form kept in the preference store: {"person":{"x","y","orientation_rad"},
// "robot":{"x","y","orientation_rad"},"room":[[x,y],...]} in metres / radians, scene frame.
std::string scene_to_json(const proxemics::Scene& scene);
proxemics::Scene scene_from_json(const std::string& text);  // throws std::runtime_error

// The project's angles (common/angles.hpp), used unqualified here.
using proxbase::deg_to_rad;
using proxbase::rad_to_deg;
using proxbase::wrap_angle;

}  // namespace proxbase::personalize

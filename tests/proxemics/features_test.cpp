// Feature values for hand-computed scenes (conventions in features.hpp).
#include "proxbase/proxemics/features.hpp"
#include "proxbase/proxemics/ray_features.hpp"
#include "proxbase/proxemics/world_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace pp = proxbase::proxemics;
using pp::Feature;

namespace {

pp::RoomPolygon make_room(std::initializer_list<pp::Vec2> pts) {
  pp::RoomPolygon r;
  for (auto p : pts) r.vertices[r.count++] = p;
  return r;
}

// 4 m x 4 m square centred on the robot: walls at x = +-2, y = +-2.
pp::RoomPolygon square() { return make_room({{-2, -2}, {2, -2}, {2, 2}, {-2, 2}, {-2, -2}}); }

float f(const pp::FeatureVector& v, Feature k) { return v[static_cast<int>(k)]; }

}  // namespace

TEST(Features, square_room_area_and_wall_distances) {
  pp::Scene s;
  s.room = square();
  s.person = {0.5, -1.0};  // 1 m ahead of the robot (robot faces -y), 0.5 m to +x
  s.person_orientation = 0.0;
  pp::FeatureVector v{};
  ASSERT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kOk);
  EXPECT_NEAR(f(v, Feature::kArea), 16.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHN), 3.0, 1e-6);  // +y from y = -1 to 2
  EXPECT_NEAR(f(v, Feature::kHS), 1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHW), 2.5, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHE), 1.5, 1e-6);
  for (Feature k : {Feature::kRN, Feature::kRS, Feature::kRW, Feature::kRE}) {
    EXPECT_NEAR(f(v, k), 2.0, 1e-6);
  }
  EXPECT_NEAR(f(v, Feature::kHrDist), std::hypot(0.5, 1.0), 1e-6);
}

TEST(Features, person_facing_the_robot_sees_it_straight_ahead) {
  pp::Scene s;
  s.room = square();
  s.person = {0.0, -1.0};          // ahead of the robot
  s.person_orientation = M_PI;     // faces +y, i.e. towards the robot
  pp::FeatureVector v{};
  ASSERT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kOk);
  EXPECT_NEAR(f(v, Feature::kHrDist), 1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHrSin), 0.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHrCos), 1.0, 1e-6);
  // Person's orientation relative to the robot's: opposite.
  EXPECT_NEAR(f(v, Feature::kOSin), 0.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kOCos), -1.0, 1e-6);
}

TEST(Features, person_facing_away_has_the_robot_behind) {
  pp::Scene s;
  s.room = square();
  s.person = {0.0, -1.0};
  s.person_orientation = 0.0;  // faces -y, away from the robot
  pp::FeatureVector v{};
  ASSERT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kOk);
  EXPECT_NEAR(f(v, Feature::kHrCos), -1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHrSin), 0.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kOCos), 1.0, 1e-6);
}

TEST(Features, robot_on_the_persons_right_gives_positive_bearing_sine) {
  // Person faces -y (theta = 0); the person's "turn right" towards +x is theta = +90 deg in
  // SocNav1's convention, so a robot to the +x side is at relative bearing +90 deg.
  pp::Scene s;
  s.room = square();
  s.robot = {1.0, 0.0};
  s.person = {0.0, 0.0};
  s.person_orientation = 0.0;
  pp::FeatureVector v{};
  ASSERT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kOk);
  EXPECT_NEAR(f(v, Feature::kHrSin), 1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHrCos), 0.0, 1e-6);
}

TEST(Features, rotating_and_translating_the_whole_scene_changes_nothing) {
  pp::Scene a;
  a.room = square();
  a.person = {0.7, -1.2};
  a.person_orientation = 0.4;
  pp::FeatureVector va{}, vb{};
  ASSERT_EQ(pp::compute_features(a, va), pp::FeatureStatus::kOk);
  // Rotate everything by +phi (orientations add phi) and shift by (3, -5).
  const double phi = 0.9;
  auto rot = [&](pp::Vec2 p) {
    // inverse of the feature code's rotate_by_minus: u(theta) -> u(theta + phi)
    const double c = std::cos(phi), s = std::sin(phi);
    return pp::Vec2{c * p.x - s * p.y + 3.0, s * p.x + c * p.y - 5.0};
  };
  pp::Scene b = a;
  for (int i = 0; i < b.room.count; ++i) b.room.vertices[i] = rot(a.room.vertices[i]);
  b.person = rot(a.person);
  b.robot = rot(a.robot);
  b.person_orientation = a.person_orientation + phi;
  b.robot_orientation = phi;
  ASSERT_EQ(pp::compute_features(b, vb), pp::FeatureStatus::kOk);
  for (int i = 0; i < pp::kFeatureCount; ++i) EXPECT_NEAR(va[i], vb[i], 1e-5) << pp::kFeatureNames[i];
}

TEST(Features, concave_room_ray_stops_at_the_nearest_wall) {
  // U-shaped room opening to +y: outer 6x4, notch x in [-1, 1], y in [0, 2] cut out of the top.
  pp::Scene s;
  s.room = make_room({{-3, -2}, {3, -2}, {3, 2}, {1, 2}, {1, 0}, {-1, 0}, {-1, 2}, {-3, 2}});
  s.robot = {-2.0, -1.0};
  s.person = {2.0, 1.0};
  pp::FeatureVector v{};
  ASSERT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kOk);
  EXPECT_NEAR(f(v, Feature::kArea), 24.0 - 4.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHW), 1.0, 1e-6);  // hits the notch wall x = 1
  EXPECT_NEAR(f(v, Feature::kHE), 1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kHN), 1.0, 1e-6);
  EXPECT_NEAR(f(v, Feature::kRE), 5.0, 1e-6);  // y = -1 runs under the notch
  // Inside the notch is outside the room.
  EXPECT_FALSE(pp::point_in_polygon(s.room, {0.0, 1.0}));
  s.person = {0.0, 1.0};
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kPersonOutsideRoom);
}

TEST(Features, ray_through_a_vertex_and_along_an_edge) {
  const pp::RoomPolygon diamond = make_room({{0, -2}, {2, 0}, {0, 2}, {-2, 0}});
  EXPECT_NEAR(pp::ray_distance_to_boundary(diamond, {0, 0}, {1, 0}), 2.0, 1e-9);
  EXPECT_NEAR(pp::ray_distance_to_boundary(diamond, {0, 0}, {0, -1}), 2.0, 1e-9);
  // Along the bottom edge of the square from its corner: collinear edge, hit at distance 0.
  EXPECT_NEAR(pp::ray_distance_to_boundary(square(), {-2, -2}, {1, 0}), 0.0, 1e-9);
  // From a point on the east wall, going east: on the boundary.
  EXPECT_NEAR(pp::ray_distance_to_boundary(square(), {2, 0}, {1, 0}), 0.0, 1e-9);
  // Outside, pointing away: no hit.
  EXPECT_TRUE(std::isinf(pp::ray_distance_to_boundary(square(), {5, 0}, {1, 0})));
}

TEST(Features, points_on_edges_and_vertices_count_as_inside) {
  EXPECT_TRUE(pp::point_in_polygon(square(), {2.0, 0.0}));
  EXPECT_TRUE(pp::point_in_polygon(square(), {2.0, 2.0}));
  EXPECT_TRUE(pp::point_in_polygon(square(), {0.0, -2.0}));
  EXPECT_FALSE(pp::point_in_polygon(square(), {2.0001, 0.0}));
  // A point level with a vertex (the crossing rule must not double count it).
  const pp::RoomPolygon diamond = make_room({{0, -2}, {2, 0}, {0, 2}, {-2, 0}});
  EXPECT_TRUE(pp::point_in_polygon(diamond, {-1.0, 0.0}));
  EXPECT_FALSE(pp::point_in_polygon(diamond, {-3.0, 0.0}));
}

TEST(Features, degenerate_and_non_finite_inputs_give_a_status) {
  pp::Scene s;
  pp::FeatureVector v{};
  s.room = make_room({{-1, -1}, {1, 1}, {-1, -1}});
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kDegenerateRoom);
  s.room = make_room({{-1, -1}, {0, 0}, {1, 1}});  // collinear: zero area
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kDegenerateRoom);
  s.room = square();
  s.person.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kNonFinite);
  s.person = {0, -1};
  s.robot = {9, 9};
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kRobotOutsideRoom);
}

TEST(Features, a_room_too_large_for_float_features_is_non_finite_not_ok) {
  // Found by fuzz/socnav1_fuzz: a vertex 1e82 m away is finite, but the room's area overflows
  // float, and the scene was reported ok with an infinite feature.
  pp::Scene s;
  pp::FeatureVector v{};
  s.room = make_room({{-2, -2}, {2, -2}, {2, 2}, {-2, 1e82}, {-2, -2}});
  s.person = {0, -1};
  EXPECT_EQ(pp::compute_features(s, v), pp::FeatureStatus::kNonFinite);
}

TEST(Features, rep103_conversion_maps_forward_and_left) {
  // REP-103 yaw 0 faces +x, which is scene orientation +90 deg (faces +x); yaw +90 deg faces
  // REP +y = scene -y, which is scene orientation 0.
  EXPECT_NEAR(pp::scene_orientation_from_rep103_yaw(0.0), M_PI / 2, 1e-12);
  EXPECT_NEAR(pp::scene_orientation_from_rep103_yaw(M_PI / 2), 0.0, 1e-12);
  const pp::Vec2 p = pp::scene_point_from_rep103({1.0, 2.0});
  EXPECT_DOUBLE_EQ(p.x, 1.0);
  EXPECT_DOUBLE_EQ(p.y, -2.0);
}

// world_frame.hpp: the one world <-> scene adapter.
TEST(WorldFrame, mirrors_the_world_into_the_scene_frame_and_back) {
  const pp::Scene s = pp::scene_from_world({1.0, 2.0, 0.0}, {3.0, -1.0, M_PI / 2}, {});
  EXPECT_DOUBLE_EQ(s.person.x, 1.0);
  EXPECT_DOUBLE_EQ(s.person.y, -2.0);
  EXPECT_NEAR(s.person_orientation, M_PI / 2, 1e-12);  // world yaw 0 faces +x: scene pi/2
  EXPECT_DOUBLE_EQ(s.robot.x, 3.0);
  EXPECT_DOUBLE_EQ(s.robot.y, 1.0);
  EXPECT_NEAR(s.robot_orientation, 0.0, 1e-12);
  const pp::Vec2 back = pp::world_point_from_scene(pp::scene_point_from_rep103({0.5, -0.25}));
  EXPECT_DOUBLE_EQ(back.x, 0.5);
  EXPECT_DOUBLE_EQ(back.y, -0.25);
}

TEST(WorldFrame, idl_bearings_and_profile_entries_map_to_the_mirrored_scene_rays) {
  EXPECT_DOUBLE_EQ(pp::scene_bearing_from_idl(0.3), -0.3);
  EXPECT_EQ(pp::scene_ray_of_idl_profile_entry(0), 0);
  EXPECT_EQ(pp::scene_ray_of_idl_profile_entry(9), 27);   // 90 deg CCW is scene -90 deg
  EXPECT_EQ(pp::scene_ray_of_idl_profile_entry(35), 1);
}

TEST(WorldFrame, a_room_with_more_vertices_than_the_polygon_holds_is_clipped_not_overrun) {
  std::vector<pp::Vec2> world(static_cast<std::size_t>(pp::kMaxRoomVertices) + 5, {1.0, 1.0});
  const pp::RoomPolygon room = pp::scene_room_from_world(world.data(), static_cast<int>(world.size()));
  EXPECT_EQ(room.count, pp::kMaxRoomVertices);
  EXPECT_DOUBLE_EQ(room.vertices[0].y, -1.0);
  EXPECT_EQ(pp::scene_room_from_world(world.data(), -3).count, 0);
}

// ---- Incremental features along approach rays (ray_features.hpp) -----------------------------

namespace {

// compute_features at candidate d of a ray, the robot placed as ComfortPredictor::scene_on_ray
// places it (kept here so that this test does not depend on the predictor).
pp::FeatureStatus reference_on_ray(pp::Vec2 person, double orientation, const pp::RoomPolygon& room,
                                   double bearing, double d, pp::FeatureVector& out) {
  pp::Scene s;
  s.person = person;
  s.person_orientation = orientation;
  s.room = room;
  const double a = orientation + bearing;
  s.robot = {person.x + d * std::sin(a), person.y - d * std::cos(a)};
  s.robot_orientation = std::remainder(a + M_PI, 2.0 * M_PI);
  return pp::compute_features(s, out);
}

struct RayCase {
  const char* name;
  pp::RoomPolygon room;
  pp::Vec2 person;
  double orientation;
};

std::vector<RayCase> ray_cases() {
  return {
      {"square", square(), {0.3, -0.4}, 0.2},
      {"square, axis-aligned person", square(), {0.0, 0.0}, 0.0},
      // The bench's L-shaped room (concave).
      {"L", make_room({{-3, -2.5}, {3.5, -2.5}, {3.5, 3}, {0.5, 3}, {0.5, 4}, {-3, 4}}), {0.2, 0.5}, 0.3},
      // U-shaped with slanted walls: rays leave the room through the notch and come back.
      {"U slanted",
       make_room({{-3, -3}, {3.2, -2.7}, {3, 3}, {1, 3.3}, {0.8, -1}, {-1, -1.2}, {-1, 3}, {-3.1, 2.9}}),
       {2.0, 0.7},
       1.1},
      // Axis-aligned U in whole centimetres (SocNav1 style), the person in one arm level with a
      // vertex: rays along walls and through vertices.
      {"U axis-aligned",
       make_room({{-3, -3}, {3, -3}, {3, 3}, {1, 3}, {1, -1}, {-1, -1}, {-1, 3}, {-3, 3}}),
       {2.0, 1.0},
       M_PI / 2},
      {"U axis-aligned, on a vertex line",
       make_room({{-3, -3}, {3, -3}, {3, 3}, {1, 3}, {1, -1}, {-1, -1}, {-1, 3}, {-3, 3}}),
       {1.0, 1.5},
       0.0},
      // A narrow corridor that the rays cross.
      {"corridor", make_room({{-4, -0.6}, {4, -0.6}, {4, 0.6}, {-4, 0.6}}), {0.1, 0.0}, 0.4},
  };
}

}  // namespace

// Every candidate of every ray (1 cm from 2.5 m to 0.25 m) at 72 bearings, including exact
// multiples of 90 degrees, in convex and concave rooms and rays that leave the room: the same
// status as compute_features, and features within 1e-5 (relative above 1 m).
TEST(RayFeatures, equal_compute_features_at_every_candidate_of_every_ray) {
  int compared = 0, outside = 0;
  for (const RayCase& c : ray_cases()) {
    pp::SceneWalls walls;
    ASSERT_EQ(walls.prepare(c.person, c.orientation, c.room), pp::FeatureStatus::kOk) << c.name;
    pp::RayFeatures ray;
    for (int b = 0; b < 72; ++b) {
      const double bearing = b * (2.0 * M_PI / 72);
      ASSERT_EQ(ray.begin(walls, bearing), pp::FeatureStatus::kOk);
      bool inside[226];
      ray.inside_along(2.5, 0.01, 226, inside);
      for (int i = 0; i < 226; ++i) {
        const double d = 2.5 - i * 0.01;
        pp::FeatureVector ref{}, got{};
        const pp::FeatureStatus want = reference_on_ray(c.person, c.orientation, c.room, bearing, d, ref);
        const pp::FeatureStatus have = ray.at(d, got);
        ASSERT_EQ(have, want) << c.name << " bearing " << b * 5 << " deg, d " << d;
        ASSERT_EQ(inside[i], want == pp::FeatureStatus::kOk)
            << c.name << " bearing " << b * 5 << " deg, d " << d;
        if (want != pp::FeatureStatus::kOk) {
          ++outside;
          continue;
        }
        for (int k = 0; k < pp::kFeatureCount; ++k) {
          ASSERT_NEAR(got[k], ref[k], 1e-5 * (1 + std::abs(ref[k])))
              << c.name << " bearing " << b * 5 << " deg, d " << d << " " << pp::kFeatureNames[k];
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 50000);
  EXPECT_GT(outside, 10000);  // the rays do leave the rooms
}

// Random scenes in random concave polygons (star-shaped around the person, 5 to 12 vertices).
TEST(RayFeatures, equal_compute_features_on_random_concave_rooms) {
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int compared = 0;
  for (int scene = 0; scene < 60; ++scene) {
    const int n = 5 + static_cast<int>(u(rng) * 8);
    pp::RoomPolygon room;
    for (int i = 0; i < n; ++i) {
      const double angle = (i + 0.8 * u(rng)) * 2.0 * M_PI / n;
      const double radius = 0.8 + 3.0 * u(rng);
      room.vertices[room.count++] = {radius * std::cos(angle), radius * std::sin(angle)};
    }
    const pp::Vec2 person{0.3 * (u(rng) - 0.5), 0.3 * (u(rng) - 0.5)};
    const double orientation = 2.0 * M_PI * u(rng);
    pp::SceneWalls walls;
    ASSERT_EQ(walls.prepare(person, orientation, room), pp::FeatureStatus::kOk);
    pp::RayFeatures ray;
    for (int b = 0; b < 12; ++b) {
      const double bearing = 2.0 * M_PI * u(rng);
      ASSERT_EQ(ray.begin(walls, bearing), pp::FeatureStatus::kOk);
      bool inside[226];
      ray.inside_along(2.5, 0.01, 226, inside);
      for (int i = 0; i < 226; ++i) {
        const double d = 2.5 - i * 0.01;
        pp::FeatureVector ref{}, got{};
        const pp::FeatureStatus want = reference_on_ray(person, orientation, room, bearing, d, ref);
        ASSERT_EQ(ray.at(d, got), want) << "scene " << scene << " d " << d;
        ASSERT_EQ(inside[i], want == pp::FeatureStatus::kOk) << "scene " << scene << " d " << d;
        if (want != pp::FeatureStatus::kOk) continue;
        for (int k = 0; k < pp::kFeatureCount; ++k) {
          ASSERT_NEAR(got[k], ref[k], 1e-5 * (1 + std::abs(ref[k])))
              << "scene " << scene << " d " << d << " " << pp::kFeatureNames[k];
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 20000);
}

TEST(RayFeatures, scene_statuses_are_compute_features_statuses) {
  pp::SceneWalls walls;
  const double nan = std::nan("");
  EXPECT_EQ(walls.prepare({nan, 0}, 0.0, square()), pp::FeatureStatus::kNonFinite);
  EXPECT_EQ(walls.prepare({0, 0}, nan, square()), pp::FeatureStatus::kNonFinite);
  pp::RoomPolygon bad = square();
  bad.vertices[1].y = std::numeric_limits<double>::infinity();
  EXPECT_EQ(walls.prepare({0, 0}, 0.0, bad), pp::FeatureStatus::kNonFinite);
  EXPECT_EQ(walls.prepare({0, 0}, 0.0, make_room({{0, 0}, {1, 0}, {2, 0}})),
            pp::FeatureStatus::kDegenerateRoom);
  EXPECT_EQ(walls.prepare({5, 0}, 0.0, square()), pp::FeatureStatus::kPersonOutsideRoom);
  pp::RayFeatures ray;
  pp::FeatureVector f{};
  EXPECT_EQ(ray.begin(walls, 0.0), pp::FeatureStatus::kPersonOutsideRoom);
  EXPECT_EQ(ray.at(1.0, f), pp::FeatureStatus::kPersonOutsideRoom);
  ASSERT_EQ(walls.prepare({0, 0}, 0.0, square()), pp::FeatureStatus::kOk);
  EXPECT_EQ(ray.begin(walls, nan), pp::FeatureStatus::kNonFinite);
  ASSERT_EQ(ray.begin(walls, 0.0), pp::FeatureStatus::kOk);
  EXPECT_EQ(ray.at(1.0, f), pp::FeatureStatus::kOk);
  EXPECT_EQ(ray.at(2.5, f), pp::FeatureStatus::kRobotOutsideRoom);  // 2 m to the wall
  // Features beyond float range are not ok (as compute_features).
  const pp::RoomPolygon huge = make_room({{-1e82, -1e82}, {1e82, -1e82}, {1e82, 1e82}, {-1e82, 1e82}});
  ASSERT_EQ(walls.prepare({0, 0}, 0.0, huge), pp::FeatureStatus::kOk);
  EXPECT_EQ(ray.begin(walls, 0.0), pp::FeatureStatus::kNonFinite);
}

#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include "proxbase/proxemics/comfort_predictor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include "limit_malloc.hpp"
#include "proxbase/proxemics/world_frame.hpp"
#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A hand-built network whose score depends only on hr_dist: the expected score rises with d and
// is exactly 50 at d = d0 (logit_k = beta * (k - 50) * (d - d0), uniform at d0).
ModelData distance_only_model(double d0, float beta = 0.2f) {
  ModelData m;
  m.model_version_id = 9;
  m.feature_mean.fill(0.0f);
  m.feature_std.fill(1.0f);
  const int dims[] = {14, 64, 64, 64, 101};
  for (int l = 0; l < 4; ++l) {
    LayerData layer;
    layer.in = dims[l];
    layer.out = dims[l + 1];
    layer.activation = l < 3 ? Activation::kRelu : Activation::kIdentity;
    layer.weight.assign(static_cast<std::size_t>(layer.in * layer.out), 0.0f);
    layer.bias.assign(static_cast<std::size_t>(layer.out), 0.0f);
    if (l < 3) {
      layer.weight[0] = 1.0f;  // unit 0 carries hr_dist (> 0) through the ReLUs
    } else {
      for (int k = 0; k < 101; ++k) {
        layer.weight[static_cast<std::size_t>(k * 64)] = beta * static_cast<float>(k - 50);
        layer.bias[static_cast<std::size_t>(k)] =
            -beta * static_cast<float>(k - 50) * static_cast<float>(d0);
      }
    }
    m.layers.push_back(std::move(layer));
  }
  return m;
}

RoomPolygon square_room(double x0, double y0, double x1, double y1) {
  RoomPolygon r;
  r.vertices[0] = {x0, y0};
  r.vertices[1] = {x1, y0};
  r.vertices[2] = {x1, y1};
  r.vertices[3] = {x0, y1};
  r.count = 4;
  return r;
}

class ComfortPredictorTest : public ::testing::Test {
 protected:
  void load(double d0) { ASSERT_TRUE(engine_->load(distance_only_model(d0))); }
  std::unique_ptr<DefaultEngine> engine_ = std::make_unique<DefaultEngine>();
  std::unique_ptr<ComfortPredictor> predictor_ = std::make_unique<ComfortPredictor>();
  RoomPolygon big_room_ = square_room(-5, -5, 5, 5);
};

TEST_F(ComfortPredictorTest, comfort_distance_is_where_a_monotone_score_crosses_tau) {
  for (double d0 : {0.6, 1.2, 1.9}) {
    load(d0);
    const ComfortResult r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
    EXPECT_EQ(r.flag, ComfortFlag::kOk);
    EXPECT_NEAR(r.distance_m, d0, 0.015) << "d0 " << d0;
    EXPECT_EQ(r.candidates_in_room, 226);
    EXPECT_EQ(r.candidates_skipped, 0);
    EXPECT_FALSE(r.reached_near_limit);
  }
}

TEST_F(ComfortPredictorTest, a_higher_tau_keeps_the_robot_farther) {
  load(1.0);
  double previous = 0.0;
  for (float tau : {30.0f, 50.0f, 70.0f, 90.0f}) {
    ComfortConfig c;
    c.tau = tau;
    ASSERT_TRUE(predictor_->configure(c));
    const ComfortResult r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
    ASSERT_EQ(r.flag, ComfortFlag::kOk);
    EXPECT_GT(r.distance_m, previous) << "tau " << tau;
    previous = r.distance_m;
  }
}

TEST_F(ComfortPredictorTest, always_and_never_comfortable_give_the_near_limit_and_the_far_fallback) {
  load(0.1);
  ComfortResult r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kOk);
  EXPECT_NEAR(r.distance_m, 0.25, 1e-9);
  EXPECT_TRUE(r.reached_near_limit);
  load(3.0);
  r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kNeverComfortable);
  EXPECT_EQ(r.distance_m, 2.5);
}

TEST_F(ComfortPredictorTest, non_finite_inputs_give_the_far_fallback_and_a_flag) {
  load(1.0);
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(predictor_->comfort_distance(*engine_, {nan, 0}, 0.0, big_room_, 0.0).flag,
            ComfortFlag::kNonFinite);
  EXPECT_EQ(predictor_->comfort_distance(*engine_, {0, 0}, inf, big_room_, 0.0).flag,
            ComfortFlag::kNonFinite);
  const ComfortResult r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, nan);
  EXPECT_EQ(r.flag, ComfortFlag::kNonFinite);
  EXPECT_EQ(r.distance_m, 2.5);
  RoomPolygon bad = big_room_;
  bad.vertices[2].x = nan;
  EXPECT_EQ(predictor_->comfort_distance(*engine_, {0, 0}, 0.0, bad, 0.0).flag,
            ComfortFlag::kNonFinite);
  RoomPolygon line = big_room_;
  line.count = 2;
  EXPECT_EQ(predictor_->comfort_distance(*engine_, {0, 0}, 0.0, line, 0.0).flag,
            ComfortFlag::kDegenerateRoom);
}

TEST_F(ComfortPredictorTest, person_outside_the_room_or_no_model_gives_the_far_fallback) {
  load(1.0);
  ComfortResult r = predictor_->comfort_distance(*engine_, {7, 0}, 0.0, big_room_, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kPersonOutsideRoom);
  EXPECT_EQ(r.distance_m, 2.5);
  auto empty = std::make_unique<DefaultEngine>();
  r = predictor_->comfort_distance(*empty, {0, 0}, 0.0, big_room_, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kNoModel);
  EXPECT_EQ(r.distance_m, 2.5);
}

TEST_F(ComfortPredictorTest, candidates_beyond_a_wall_are_skipped_and_a_near_wall_is_not_crossed) {
  load(0.5);
  // Person 1 m from the south wall (-y), facing it (orientation 0 faces -y): bearing 0 runs
  // through the wall; candidates from 2.5 m to just over 1 m are outside the room.
  const RoomPolygon room = square_room(-3, -1, 3, 3);
  ComfortResult r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, room, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kOk);
  EXPECT_NEAR(r.distance_m, 0.5, 0.015);
  EXPECT_GT(r.candidates_skipped, 140);
  EXPECT_EQ(r.candidates_in_room + r.candidates_skipped, 226);
  EXPECT_TRUE(std::isnan(predictor_->raw_score(0)));
  // The wall is nearer than the comfort distance: no admissible position on this ray.
  load(1.5);
  r = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, room, 0.0);
  EXPECT_EQ(r.flag, ComfortFlag::kNeverComfortable);
  EXPECT_EQ(r.distance_m, 2.5);
  // A concave (U-shaped) room: the ray leaves the room and re-enters; the far part is not used.
  RoomPolygon u;
  const Vec2 pts[] = {{-3, -3}, {3, -3}, {3, 3}, {1, 3}, {1, -1}, {-1, -1}, {-1, 3}, {-3, 3}};
  for (int i = 0; i < 8; ++i) u.vertices[static_cast<std::size_t>(i)] = pts[i];
  u.count = 8;
  load(0.5);
  // Person at (2, 1) in the right arm, bearing towards -x (orientation +90 deg faces +x, so
  // bearing 180 deg faces -x): the ray crosses the notch between x = 1 and x = -1.
  r = predictor_->comfort_distance(*engine_, {2, 1}, 90 * kDeg, u, 180 * kDeg);
  EXPECT_EQ(r.flag, ComfortFlag::kOk);
  EXPECT_NEAR(r.distance_m, 0.5, 0.015);
  EXPECT_GE(r.candidates_skipped, 226 - 101);  // only d <= 1 m is reachable
  EXPECT_LE(r.candidates_in_room, 76);
}

TEST_F(ComfortPredictorTest, profile_covers_36_bearings_every_10_degrees) {
  load(1.0);
  ComfortProfile profile;
  predictor_->profile(*engine_, {0, 0}, 30 * kDeg, big_room_, profile);
  for (int k = 0; k < kProfileBearings; ++k) {
    EXPECT_NEAR(profile.rays[k].bearing_rad, k * 10 * kDeg, 1e-12);
    EXPECT_EQ(profile.rays[k].flag, ComfortFlag::kOk);
    EXPECT_NEAR(profile.rays[k].distance_m, 1.0, 0.015);
  }
}

TEST_F(ComfortPredictorTest, the_robot_faces_the_person_and_the_bearing_is_the_feature_bearing) {
  const Scene s = ComfortPredictor::scene_on_ray({1, 2}, 40 * kDeg, big_room_, 70 * kDeg, 1.3);
  FeatureVector f{};
  ASSERT_EQ(compute_features(s, f), FeatureStatus::kOk);
  EXPECT_NEAR(f[0], 1.3, 1e-6);
  EXPECT_NEAR(f[1], std::sin(70 * kDeg), 1e-6);
  EXPECT_NEAR(f[2], std::cos(70 * kDeg), 1e-6);
}

TEST_F(ComfortPredictorTest, ray_features_equal_compute_features_at_every_candidate) {
  load(1.0);
  RoomPolygon u;  // concave, with slanted walls
  const Vec2 pts[] = {{-3, -3}, {3.2, -2.7}, {3, 3}, {1, 3.3}, {0.8, -1}, {-1, -1.2}, {-1, 3}, {-3.1, 2.9}};
  for (int i = 0; i < 8; ++i) u.vertices[static_cast<std::size_t>(i)] = pts[i];
  u.count = 8;
  int compared = 0;
  for (double bearing = 0.0; bearing < 6.28; bearing += 0.37) {
    const Vec2 person{2.0, 0.7};
    const double orientation = 1.1;
    (void)predictor_->comfort_distance(*engine_, person, orientation, u, bearing);
    for (int i = 0; i < predictor_->candidate_count(); ++i) {
      const Scene s = ComfortPredictor::scene_on_ray(person, orientation, u, bearing,
                                                     predictor_->candidate_distance(i));
      FeatureVector ref{}, got{};
      const bool in = compute_features(s, ref) == FeatureStatus::kOk;
      if (!predictor_->candidate_features(i, got)) continue;  // skipped (or beyond a wall)
      ASSERT_TRUE(in) << "bearing " << bearing << " candidate " << i;
      for (int f = 0; f < kFeatureCount; ++f) {
        EXPECT_NEAR(got[f], ref[f], 1e-5 * (1 + std::abs(ref[f]))) << kFeatureNames[f];
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);
}

// The HIL demo's scene (logged by the daemon at a "no comfort-distance prediction" halt): a
// square room around the person, turned 45 deg, the robot on its diagonal. In the scene frame the
// ray is horizontal and runs through two vertices; the in-room test's horizontal crossing ray
// then meets a vertex, whose two edges must compare the same number, or the whole ray (and the
// person) fall "outside".
TEST_F(ComfortPredictorTest, a_ray_along_a_diagonal_through_room_vertices_keeps_every_candidate_in_the_room) {
  load(1.0);
  RoomPolygon room;
  room.count = 4;
  room.vertices[0] = {4.2977803633475524, -4.2426490322615091};
  room.vertices[1] = {0.055139676228267265, -8.3451422241450677e-06};
  room.vertices[2] = {4.2977803633475524, 4.2426323419770613};
  room.vertices[3] = {8.5404210504668363, -8.3451422239623119e-06};
  const WorldPose person{4.2977803633475524, 8.3451422239366638e-06, -2.3561944901923448};
  const ComfortResult r =
      comfort_distance_in_world(*predictor_, *engine_, person, room, -0.78539816339744828);
  EXPECT_EQ(r.flag, ComfortFlag::kOk) << to_string(r.flag);
  EXPECT_EQ(r.candidates_in_room, predictor_->candidate_count());
  EXPECT_NEAR(r.distance_m, 1.0, 0.05);
}

// The same geometry as the HIL rig builds it (hil_rig.cpp place_person_ahead: a square of half
// size 3 m around the person, aligned with their facing, the robot 2 m away on a bearing of
// +-45 or +-135 deg), the robot's heading on an axis (to 1e-12 rad) so that the ray runs along a
// scene axis: the predictor's in-room answers equal compute_features' for every candidate.
TEST_F(ComfortPredictorTest, in_room_answers_along_axis_aligned_diagonals_equal_compute_features) {
  load(1.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int failed = 0, compared = 0;
  for (int it = 0; it < 4000; ++it) {
    const double rx = 3.0 * u(rng), ry = (it % 2 == 0 ? 1e-5 : 3.0) * u(rng);
    const double ryaw = (it / 2 % 4) * std::numbers::pi / 2 + (it / 8 % 2 == 0 ? 0.0 : 1e-12 * u(rng));
    const double theta = (it / 16 % 4 - 1.5) * std::numbers::pi / 2;  // -135, -45, 45, 135 deg
    const double px = rx + 2.0 * std::cos(ryaw), py = ry + 2.0 * std::sin(ryaw);
    const double yaw = std::remainder(ryaw + std::numbers::pi - theta, 2.0 * std::numbers::pi);
    const double c = std::cos(yaw), s = std::sin(yaw), h = 3.0;
    Vec2 world[4];
    int k = 0;
    for (const Vec2 v : {Vec2{-h, -h}, Vec2{h, -h}, Vec2{h, h}, Vec2{-h, h}}) {
      world[k++] = {px + c * v.x - s * v.y, py + s * v.x + c * v.y};
    }
    const RoomPolygon room = scene_room_from_world(world, 4);
    const double bearing =
        std::remainder(std::atan2(ry - py, rx - px) - yaw, 2.0 * std::numbers::pi);
    const ComfortResult r =
        comfort_distance_in_world(*predictor_, *engine_, WorldPose{px, py, yaw}, room, bearing);
    failed += r.flag != ComfortFlag::kOk;
    // Candidate by candidate against the reference features (a convex room: the run is every
    // in-room candidate).
    const Vec2 p = scene_point_from_rep103({px, py});
    const double o = scene_orientation_from_rep103_yaw(yaw);
    for (int i = 0; i < predictor_->candidate_count(); i += 7) {
      FeatureVector ref{}, got{};
      const Scene sc = ComfortPredictor::scene_on_ray(p, o, room, scene_bearing_from_idl(bearing),
                                                      predictor_->candidate_distance(i));
      EXPECT_EQ(predictor_->candidate_features(i, got), compute_features(sc, ref) == FeatureStatus::kOk)
          << "case " << it << " candidate " << i;
      ++compared;
    }
  }
  EXPECT_EQ(failed, 0);
  EXPECT_GT(compared, 100000);
}

TEST_F(ComfortPredictorTest, rays_and_profiles_make_no_heap_allocation) {
  load(1.0);
  ComfortProfile profile;
  // Warm-up: one pass of the same calls touches their code and stack pages (mlockall does on
  // the robot), so the guard sees only what the steady state does.
  (void)predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
  predictor_->profile(*engine_, {0, 0}, 0.0, big_room_, profile);
  ::proxbase::testing::AllocationGuard guard;
  for (int i = 0; i < 20; ++i) {
    (void)predictor_->comfort_distance(*engine_, {0.1 * i, 0}, 0.0, big_room_, 0.3 * i);
    predictor_->profile(*engine_, {0, 0}, 0.1 * i, big_room_, profile);
  }
  EXPECT_EQ(guard.counts().allocations, 0);
  EXPECT_EQ(guard.counts().minor_page_faults, 0);
}

// ---- Search modes ---------------------------------------------------------------------------

ComfortConfig with_search(ComfortSearch search, EnginePrecision precision, int stride = 8) {
  ComfortConfig c;
  c.search = search;
  c.precision = precision;
  c.coarse_stride = stride;
  return c;
}

TEST_F(ComfortPredictorTest, coarse_to_fine_gives_the_exhaustive_answer_on_the_hand_made_cases) {
  auto exhaustive = std::make_unique<ComfortPredictor>();
  const RoomPolygon wall_room = square_room(-3, -1, 3, 3);
  RoomPolygon u;
  const Vec2 pts[] = {{-3, -3}, {3, -3}, {3, 3}, {1, 3}, {1, -1}, {-1, -1}, {-1, 3}, {-3, 3}};
  for (int i = 0; i < 8; ++i) u.vertices[static_cast<std::size_t>(i)] = pts[i];
  u.count = 8;
  struct Case {
    double d0;
    const RoomPolygon* room;
    Vec2 person;
    double orientation, bearing;
  };
  const Case cases[] = {{0.6, &big_room_, {0, 0}, 0.0, 0.0},     {1.2, &big_room_, {0, 0}, 0.0, 1.0},
                        {1.9, &big_room_, {0, 0}, 0.3, 2.0},     {0.1, &big_room_, {0, 0}, 0.0, 0.0},
                        {3.0, &big_room_, {0, 0}, 0.0, 0.0},     {2.47, &big_room_, {0, 0}, 0.0, 0.5},
                        {0.26, &big_room_, {0, 0}, 0.0, 0.5},    {0.5, &wall_room, {0, 0}, 0.0, 0.0},
                        {1.5, &wall_room, {0, 0}, 0.0, 0.0},     {0.5, &u, {2, 1}, 90 * kDeg, 180 * kDeg}};
  for (EnginePrecision precision : {EnginePrecision::kFp32, EnginePrecision::kInt8}) {
    for (int stride : {1, 3, 8, 16, 64}) {
      for (float tau : {30.0f, 50.0f, 80.0f}) {
        for (const Case& c : cases) {
          load(c.d0);
          ComfortConfig fast = with_search(ComfortSearch::kCoarseToFine, precision, stride);
          ComfortConfig full = with_search(ComfortSearch::kExhaustive, precision);
          fast.tau = full.tau = tau;
          ASSERT_TRUE(predictor_->configure(fast));
          ASSERT_TRUE(exhaustive->configure(full));
          const ComfortResult a =
              predictor_->comfort_distance(*engine_, c.person, c.orientation, *c.room, c.bearing);
          const ComfortResult b =
              exhaustive->comfort_distance(*engine_, c.person, c.orientation, *c.room, c.bearing);
          EXPECT_EQ(a.flag, b.flag) << "d0 " << c.d0 << " stride " << stride << " tau " << tau;
          EXPECT_EQ(a.distance_m, b.distance_m) << "d0 " << c.d0 << " stride " << stride;
          EXPECT_EQ(a.reached_near_limit, b.reached_near_limit);
          EXPECT_EQ(a.candidates_in_room, b.candidates_in_room);
          EXPECT_EQ(b.evaluations, b.candidates_in_room);
          if (stride >= 8 && b.candidates_in_room == 226) {
            EXPECT_LT(a.evaluations, 226 / 3) << "d0 " << c.d0 << " stride " << stride;
          }
        }
      }
    }
  }
}

// On a network whose score is not monotone along the ray, coarse-to-fine may miss a dip between
// two coarse samples, but its answer is always a true crossing of the smoothed 1 cm curve: the
// smoothed score there is >= tau and the next candidate's is < tau (or the run ends).
TEST_F(ComfortPredictorTest, coarse_to_fine_always_answers_a_true_crossing_of_the_smoothed_curve) {
  const ModelData model = testing::random_model({14, 64, 64, 64, 101}, 3, 5, 3);
  ASSERT_TRUE(engine_->load(model));
  auto exhaustive = std::make_unique<ComfortPredictor>();
  ASSERT_TRUE(exhaustive->configure(with_search(ComfortSearch::kExhaustive, EnginePrecision::kFp32)));
  ASSERT_TRUE(predictor_->configure(with_search(ComfortSearch::kCoarseToFine, EnginePrecision::kFp32)));
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int identical = 0, ok = 0;
  const int kScenes = 300;
  for (int i = 0; i < kScenes; ++i) {
    const Vec2 person{1.5 * u(rng), 1.5 * u(rng)};
    const double orientation = 3.0 * u(rng), bearing = 3.0 * u(rng);
    const ComfortResult a = predictor_->comfort_distance(*engine_, person, orientation, big_room_, bearing);
    const ComfortResult b = exhaustive->comfort_distance(*engine_, person, orientation, big_room_, bearing);
    ASSERT_EQ(a.candidates_in_room, b.candidates_in_room);
    identical += a.flag == b.flag && a.distance_m == b.distance_m;
    if (a.flag != ComfortFlag::kOk) continue;
    ++ok;
    const int k = static_cast<int>(std::lround((2.5 - a.distance_m) / 0.01));
    // exhaustive's smoothed curve covers every candidate up to its own crossing; recompute the
    // full curve at tau = -1 (never crosses) to read any candidate.
    ComfortConfig all = with_search(ComfortSearch::kExhaustive, EnginePrecision::kFp32);
    all.tau = -1.0f;
    auto reader = std::make_unique<ComfortPredictor>();
    ASSERT_TRUE(reader->configure(all));
    (void)reader->comfort_distance(*engine_, person, orientation, big_room_, bearing);
    EXPECT_GE(reader->smoothed_score(k), 50.0f) << "scene " << i;
    if (!a.reached_near_limit && k + 1 < reader->candidate_count() &&
        std::isfinite(reader->smoothed_score(k + 1))) {
      EXPECT_LT(reader->smoothed_score(k + 1), 50.0f) << "scene " << i;
    }
  }
  EXPECT_GT(ok, 50);
  EXPECT_GE(identical, kScenes * 9 / 10);  // measured with the committed model: README
}

// The coarse-to-fine search as it was before it scored in batches (2026-12-22): every coarse
// sample scored first, then the whole widened bracket; from the run's raw scores (every row
// scored by an exhaustive predictor, the same bits as any batch gives them: engine_test), the
// row the walk crosses at (0: never comfortable).
int reference_coarse_to_fine(const std::vector<float>& raw, int k, int h, float tau) {
  const int rows = static_cast<int>(raw.size());
  const int last = rows - 1;
  auto smoothed = [&](int r) {
    const int lo = r - h < 0 ? 0 : r - h;
    const int hi = r + h >= rows ? rows - 1 : r + h;
    float sum = 0.0f;
    for (int j = lo; j <= hi; ++j) sum += raw[static_cast<std::size_t>(j)];
    return sum / static_cast<float>(hi - lo + 1);
  };
  auto first_crossing = [&](int lo, int hi) {
    for (int r = lo; r <= hi; ++r) {
      const float s = smoothed(r);
      if (!std::isfinite(s) || s < tau) return r;
    }
    return hi + 1;
  };
  int hi = last;
  for (int r = 0; r < last; r += k) {
    if (!(raw[static_cast<std::size_t>(r)] >= tau)) {
      hi = r;
      break;
    }
  }
  auto coarse_before = [k](int r) { return r <= 0 ? 0 : (r - 1) / k * k; };
  int lo = coarse_before(hi);
  for (;;) {
    const int start = lo - h < 0 ? 0 : lo - h;
    const int cross = first_crossing(start, hi);
    if (cross == start && start > 0) {
      hi = start;
      lo = coarse_before(start);
      continue;
    }
    if (cross <= hi || hi == last) return cross;
    lo = hi;
    hi = hi + k > last ? last : hi + k;
  }
}

// The batched search answers what the search scoring every coarse sample and the whole bracket
// answered, on random networks (scores not monotone along the ray) and rooms that cut the rays.
TEST_F(ComfortPredictorTest, batched_coarse_to_fine_gives_the_unbatched_searchs_answer) {
  RoomPolygon u;
  const Vec2 pts[] = {{-3, -3}, {3.2, -2.7}, {3, 3}, {1, 3.3}, {0.8, -1}, {-1, -1.2}, {-1, 3}, {-3.1, 2.9}};
  for (int i = 0; i < 8; ++i) u.vertices[static_cast<std::size_t>(i)] = pts[i];
  u.count = 8;
  const RoomPolygon* rooms[] = {&big_room_, &u};
  auto reader = std::make_unique<ComfortPredictor>();
  std::mt19937 rng(44);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int compared = 0, fewer = 0;
  for (unsigned seed : {3u, 4u, 5u}) {
    ASSERT_TRUE(engine_->load(testing::random_model({14, 64, 64, 64, 101}, seed, 5, 3, ScoreMode::kArgmax)));
    for (int stride : {1, 4, 8, 16}) {
      for (float tau : {30.0f, 50.0f, 70.0f}) {
        ComfortConfig fast = with_search(ComfortSearch::kCoarseToFine, EnginePrecision::kFp32, stride);
        fast.tau = tau;
        ASSERT_TRUE(predictor_->configure(fast));
        ComfortConfig all = with_search(ComfortSearch::kExhaustive, EnginePrecision::kFp32);
        all.tau = -1e9f;  // never crosses: every row of the run is scored
        ASSERT_TRUE(reader->configure(all));
        for (int scene = 0; scene < 12; ++scene) {
          const RoomPolygon& room = *rooms[scene % 2];
          const Vec2 person = scene % 2 == 0 ? Vec2{1.5 * uni(rng), 1.5 * uni(rng)}
                                             : Vec2{2.0 + 0.3 * uni(rng), 0.7 + 0.5 * uni(rng)};
          const double orientation = 3.0 * uni(rng), bearing = 3.0 * uni(rng);
          const ComfortResult got = predictor_->comfort_distance(*engine_, person, orientation, room, bearing);
          const ComfortResult full = reader->comfort_distance(*engine_, person, orientation, room, bearing);
          ASSERT_EQ(got.candidates_in_room, full.candidates_in_room);
          if (full.flag == ComfortFlag::kNoCandidateInRoom) continue;
          std::vector<float> raw;
          std::vector<int> index;
          FeatureVector f{};
          for (int i = 0; i < reader->candidate_count(); ++i) {
            if (!reader->candidate_features(i, f)) continue;
            raw.push_back(reader->raw_score(i));
            index.push_back(i);
          }
          ASSERT_EQ(static_cast<int>(raw.size()), full.candidates_in_room);
          const int cross = reference_coarse_to_fine(raw, stride, 2, tau);
          if (cross == 0) {
            EXPECT_NE(got.flag, ComfortFlag::kOk) << "scene " << scene;
            EXPECT_EQ(got.distance_m, 2.5);
          } else {
            EXPECT_EQ(got.flag, ComfortFlag::kOk) << "scene " << scene;
            EXPECT_EQ(got.distance_m, reader->candidate_distance(index[static_cast<std::size_t>(cross - 1)]))
                << "seed " << seed << " stride " << stride << " tau " << tau << " scene " << scene;
          }
          fewer += got.evaluations < full.evaluations;
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 300);
  EXPECT_GT(fewer, compared / 2);
}

TEST_F(ComfortPredictorTest, every_search_and_precision_makes_no_heap_allocation) {
  load(1.0);
  ComfortProfile profile;
  for (ComfortSearch search : {ComfortSearch::kExhaustive, ComfortSearch::kCoarseToFine}) {
    for (EnginePrecision precision : {EnginePrecision::kFp32, EnginePrecision::kInt8}) {
      ASSERT_TRUE(predictor_->configure(with_search(search, precision)));
      (void)predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);  // warm-up
      predictor_->profile(*engine_, {0, 0}, 0.0, big_room_, profile);
      ::proxbase::testing::AllocationGuard guard;
      for (int i = 0; i < 10; ++i) {
        (void)predictor_->comfort_distance(*engine_, {0.1 * i, 0}, 0.0, big_room_, 0.3 * i);
        predictor_->profile(*engine_, {0, 0}, 0.1 * i, big_room_, profile);
      }
      EXPECT_EQ(guard.counts().allocations, 0) << to_string(search) << " " << to_string(precision);
      EXPECT_EQ(guard.counts().minor_page_faults, 0);
    }
  }
}

TEST(ComfortConfig, refuses_a_coarse_stride_outside_1_to_64_and_unknown_modes) {
  ComfortPredictor p;
  ComfortConfig c;
  std::string why;
  c.coarse_stride = 0;
  EXPECT_FALSE(p.configure(c, &why));
  EXPECT_NE(why.find("coarse_stride"), std::string::npos);
  c.coarse_stride = 65;
  EXPECT_FALSE(p.configure(c));
  c = {};
  c.search = static_cast<ComfortSearch>(7);
  EXPECT_FALSE(p.configure(c));
  c = {};
  c.precision = static_cast<EnginePrecision>(9);
  EXPECT_FALSE(p.configure(c));
  EXPECT_EQ(p.config().coarse_stride, 8);
  EXPECT_STREQ(to_string(ComfortSearch::kCoarseToFine), "coarse_to_fine");
}

TEST(ComfortConfig, refuses_inverted_or_oversized_rays) {
  ComfortPredictor p;
  ComfortConfig c;
  c.far_m = 0.2;
  EXPECT_FALSE(p.configure(c));
  c = {};
  c.step_m = 0.001;
  std::string why;
  EXPECT_FALSE(p.configure(c, &why));
  EXPECT_NE(why.find("kMaxRayCandidates"), std::string::npos);
  c = {};
  c.tau = std::nanf("");
  EXPECT_FALSE(p.configure(c));
  EXPECT_EQ(p.candidate_count(), 226);
}

TEST_F(ComfortPredictorTest, a_personal_bearing_correction_moves_the_answer_along_the_ray_within_the_room) {
  ModelData m = distance_only_model(1.0);
  m.bearing_correction_m.assign(kBearingCorrectionKnots, 0.0f);
  m.bearing_correction_m[0] = 0.2f;                                // straight ahead: +20 cm
  m.bearing_correction_m[kBearingCorrectionKnots / 4] = -0.3f;     // 90 deg: -30 cm
  ASSERT_TRUE(engine_->load(m));
  ASSERT_TRUE(engine_->has_bearing_correction());
  const auto ahead = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0);
  EXPECT_NEAR(ahead.distance_m, 1.2, 0.015);
  const auto side = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, M_PI / 2);
  EXPECT_NEAR(side.distance_m, 0.7, 0.015);
  // Half way between two knots: half of each.
  const auto between = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, M_PI / 72);
  EXPECT_NEAR(between.distance_m, 1.1, 0.015);
  // Never behind a wall: a room whose wall is 1.1 m ahead keeps the answer in the room.
  const auto walled = predictor_->comfort_distance(*engine_, {0, 0}, 0.0, square_room(-5, -1.1, 5, 5), 0.0);
  EXPECT_LE(walled.distance_m, 1.1);
  // Without a correction the same engine answers the network's distance.
  ASSERT_TRUE(engine_->load(distance_only_model(1.0)));
  EXPECT_FALSE(engine_->has_bearing_correction());
  EXPECT_NEAR(predictor_->comfort_distance(*engine_, {0, 0}, 0.0, big_room_, 0.0).distance_m, 1.0, 0.015);
}

}  // namespace
}  // namespace proxbase::proxemics

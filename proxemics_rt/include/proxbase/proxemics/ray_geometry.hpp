// Ray casting along one approach ray (comfort_predictor.cpp's helper, in a header so the
// predictor can keep one per ray between its scoring steps). RT-safe.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::proxemics::ray_detail {

// Along one ray the robot's orientation is constant, so the robot-centred frame only translates:
// compute_features(scene at d) sees the room rotated once, R (room - robot_0), shifted by
// q(d) = R (robot_d - robot_0). RayGeometry precomputes that rotated room and the per-edge terms
// of features.cpp's ray casting (same formulas, same tolerances, without a hypot per edge per
// call), so each candidate costs 4 axis casts and one point-in-polygon test. Only hr_dist and
// r_n/r_s/r_w/r_e change along the ray; the test checks the result against compute_features.
constexpr double kEps = 1e-9;  // features.cpp's tolerance

struct EdgeTerms {
  Vec2 a, e;
  double elen2, utol;
  double near_line;  // |cross(e, p - a)| above this: p is farther than kEps from the edge
  bool parallel_x, parallel_y;  // |cross(d, e)| <= tol for d along y / along x
};

class RayGeometry {
 public:
  // Returns false when the room has too few vertices (caller already validated via
  // compute_features, so this does not happen in practice).
  bool init(const RoomPolygon& rotated, int n) noexcept {
    n_ = n;
    for (int i = 0; i < n; ++i) {
      EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      t.a = rotated.vertices[static_cast<std::size_t>(i)];
      const Vec2 b = rotated.vertices[static_cast<std::size_t>((i + 1) % n)];
      t.e = {b.x - t.a.x, b.y - t.a.y};
      t.elen2 = t.e.x * t.e.x + t.e.y * t.e.y;
      const double elen = std::sqrt(t.elen2);
      const double tol = kEps * (elen > 1.0 ? elen : 1.0);
      t.utol = kEps / (elen > kEps ? elen : 1.0);
      // distance to the segment >= distance to its line = |cross| / elen; a factor 2 of margin
      // keeps the reject clear of rounding, so only points near the line take the exact test.
      t.near_line = t.elen2 > 0.0 ? 2.0 * kEps * elen : std::numeric_limits<double>::infinity();
      t.parallel_y = std::fabs(t.e.x) <= tol;  // cross((0, +-1), e) = -+e.x
      t.parallel_x = std::fabs(t.e.y) <= tol;  // cross((+-1, 0), e) = +-e.y
    }
    return n >= 3;
  }

  // features.cpp's ray_distance_to_boundary for d = (dx, dy), an axis direction.
  double cast(Vec2 p, double dx, double dy) const noexcept {
    double best = std::numeric_limits<double>::infinity();
    const bool along_y = dx == 0.0;
    for (int i = 0; i < n_; ++i) {
      const EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      const Vec2 ap{t.a.x - p.x, t.a.y - p.y};
      if (along_y ? t.parallel_y : t.parallel_x) {
        if (std::fabs(ap.x * dy - ap.y * dx) > kEps) continue;
        const double ta = ap.x * dx + ap.y * dy;
        const double tb = (t.a.x + t.e.x - p.x) * dx + (t.a.y + t.e.y - p.y) * dy;
        double tt = std::numeric_limits<double>::infinity();
        if (ta >= 0.0 && tb >= 0.0) tt = ta < tb ? ta : tb;
        else if (ta >= 0.0 || tb >= 0.0) tt = 0.0;
        if (tt < best) best = tt;
        continue;
      }
      const double denom = dx * t.e.y - dy * t.e.x;
      const double tt = (ap.x * t.e.y - ap.y * t.e.x) / denom;
      const double u = (ap.x * dy - ap.y * dx) / denom;
      if (tt >= -kEps && u >= -t.utol && u <= 1.0 + t.utol) {
        const double tc = tt < 0.0 ? 0.0 : tt;
        if (tc < best) best = tc;
      }
    }
    return best;
  }

  // features.cpp's point_in_polygon (on-edge within kEps counts as inside).
  bool inside(Vec2 p) const noexcept {
    bool in = false;
    for (int i = 0; i < n_; ++i) {
      const EdgeTerms& t = edges_[static_cast<std::size_t>(i)];
      const Vec2 ap{p.x - t.a.x, p.y - t.a.y};
      if (!(std::fabs(ap.x * t.e.y - ap.y * t.e.x) > t.near_line)) {
        double u = t.elen2 > 0.0 ? (ap.x * t.e.x + ap.y * t.e.y) / t.elen2 : 0.0;
        u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
        const double cx = t.a.x + u * t.e.x - p.x, cy = t.a.y + u * t.e.y - p.y;
        if (cx * cx + cy * cy <= kEps * kEps) return true;
      }
      const Vec2 b{t.a.x + t.e.x, t.a.y + t.e.y};
      // features.cpp walks edges (j -> i) = (prev -> this); crossing parity is direction-free.
      if ((t.a.y > p.y) != (b.y > p.y)) {
        const double x_cross = t.a.x + (p.y - t.a.y) * (b.x - t.a.x) / (b.y - t.a.y);
        if (p.x < x_cross) in = !in;
      }
    }
    return in;
  }

 private:
  std::array<EdgeTerms, kMaxRoomVertices> edges_{};
  int n_ = 0;
};

}  // namespace proxbase::proxemics::ray_detail

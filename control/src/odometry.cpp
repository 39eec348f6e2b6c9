#include "proxbase/control/odometry.hpp"

#include <cmath>

namespace proxbase::control {

void Odometry::reset(const Pose2d& pose, double left_position, double right_position) noexcept {
  pose_ = pose;
  last_left_ = left_position;
  last_right_ = right_position;
  has_reference_ = true;
  v_ = 0.0;
  w_ = 0.0;
}

void Odometry::update(double left_position, double right_position, double dt_s) noexcept {  // RT
  if (!std::isfinite(left_position) || !std::isfinite(right_position)) return;
  if (!has_reference_) {
    last_left_ = left_position;
    last_right_ = right_position;
    has_reference_ = true;
    return;
  }
  const double dl = left_position - last_left_;
  const double dr = right_position - last_right_;
  last_left_ = left_position;
  last_right_ = right_position;
  const double ds = 0.5 * (dl + dr);
  const double dtheta = (dr - dl) / params_.track_width;
  // Exact arc: chord of length 2R sin(dtheta/2) along the mean heading. For small dtheta the
  // series of sin(x)/x avoids the 0/0.
  const double half = 0.5 * dtheta;
  const double sinc = std::abs(half) < 1e-6 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const double heading = pose_.yaw + half;
  pose_.x += ds * sinc * std::cos(heading);
  pose_.y += ds * sinc * std::sin(heading);
  pose_.yaw = wrap_angle(pose_.yaw + dtheta);
  if (dt_s > 0.0) {
    v_ = ds / dt_s;
    w_ = dtheta / dt_s;
  }
}

}  // namespace proxbase::control

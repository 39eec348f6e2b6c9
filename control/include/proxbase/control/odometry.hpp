// Differential-drive odometry from wheel positions, integrated exactly along circular arcs.
#pragma once

#include "proxbase/control/types.hpp"

namespace proxbase::control {

struct OdometryParams {
  double track_width = 0.30;  // m, distance between the wheel contact points
};

class Odometry {
 public:
  explicit Odometry(OdometryParams params) noexcept : params_(params) {}

  // Sets the pose and takes the given wheel positions as the reference for the next update.
  void reset(const Pose2d& pose, double left_position, double right_position) noexcept;  // RT

  // Wheel positions are rim arc lengths (m, + forward). The first call after construction only
  // latches the reference. Each step is integrated as an arc of constant curvature, exact for
  // constant wheel speeds within the step. Non-finite input is ignored (pose kept). RT.
  void update(double left_position, double right_position, double dt_s) noexcept;

  const Pose2d& pose() const noexcept { return pose_; }
  double linear_velocity() const noexcept { return v_; }   // m/s, last step
  double angular_velocity() const noexcept { return w_; }  // rad/s, last step

 private:
  OdometryParams params_;
  Pose2d pose_{};
  double last_left_ = 0.0;
  double last_right_ = 0.0;
  bool has_reference_ = false;
  double v_ = 0.0;
  double w_ = 0.0;
};

}  // namespace proxbase::control

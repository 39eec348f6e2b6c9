#include "proxbase/hil_sim/diff_drive_base.hpp"

#include <cmath>

#include "proxbase/common/angles.hpp"

namespace proxbase::hil_sim {

DiffDriveBase::DiffDriveBase(const BaseGeometry& geometry, const BasePose& start)
    : geometry_(geometry), pose_(start) {}

void DiffDriveBase::integrate_wheel_distances(double left_m, double right_m) {
  const double ds = 0.5 * (left_m + right_m);
  const double dtheta = (right_m - left_m) / geometry_.track_width_m;
  const double yaw0 = pose_.yaw_rad;
  if (std::fabs(dtheta) < 1e-9) {
    // Straight line (the arc formula's limit; avoids dividing by ~0).
    pose_.x_m += ds * std::cos(yaw0 + 0.5 * dtheta);
    pose_.y_m += ds * std::sin(yaw0 + 0.5 * dtheta);
  } else {
    const double r = ds / dtheta;  // signed radius of the centre's arc
    pose_.x_m += r * (std::sin(yaw0 + dtheta) - std::sin(yaw0));
    pose_.y_m -= r * (std::cos(yaw0 + dtheta) - std::cos(yaw0));
  }
  pose_.yaw_rad = wrap_angle(yaw0 + dtheta);
  travelled_m_ += std::fabs(ds);
}

void DiffDriveBase::update_from_encoders(double left_counts, double right_counts) {
  if (!have_reference_) {
    have_reference_ = true;
  } else {
    integrate_wheel_distances(
        (left_counts - last_left_counts_) / firmware_if::counts_per_metre(geometry_.left_wheel),
        (right_counts - last_right_counts_) / firmware_if::counts_per_metre(geometry_.right_wheel));
  }
  last_left_counts_ = left_counts;
  last_right_counts_ = right_counts;
}

}  // namespace proxbase::hil_sim

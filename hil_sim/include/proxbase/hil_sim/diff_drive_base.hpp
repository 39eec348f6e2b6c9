// DiffDriveBase: the kinematics of a differential-drive base. Integrates the two wheels'
// travelled distances into a planar pose in the odometry frame, REP-103 (x forward, y left,
// yaw counter-clockwise from +x, radians). Each step assumes constant wheel velocities over the
// step, so the motion is an exact circular arc (a straight line when both wheels agree).
#pragma once

#include <cstdint>

#include <proxbase/firmware_if/wheel_units.hpp>

namespace proxbase::hil_sim {

// The same wheel description the master's drivers use (firmware_if::WheelGeometry: gear ratio,
// encoder resolution, radius, mirrored mounting), so both sides convert counts identically.
struct BaseGeometry {
  firmware_if::WheelGeometry left_wheel;
  firmware_if::WheelGeometry right_wheel;
  double track_width_m = 0.30;  // distance between the wheel contact points
};

struct BasePose {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;  // wrapped to (-pi, pi]
};

class DiffDriveBase {
 public:
  explicit DiffDriveBase(const BaseGeometry& geometry, const BasePose& start = {});

  // Advances by the wheels' travelled distances (m, forward positive) over one step.
  void integrate_wheel_distances(double left_m, double right_m);
  // Advances from the drives' encoder positions (counts, as the drive reports them); the first
  // call only latches the reference.
  void update_from_encoders(double left_counts, double right_counts);

  const BasePose& pose() const { return pose_; }
  double travelled_m() const { return travelled_m_; }  // path length of the base centre
  void set_pose(const BasePose& pose) { pose_ = pose; }
  const BaseGeometry& geometry() const { return geometry_; }

 private:
  BaseGeometry geometry_;
  BasePose pose_;
  double travelled_m_ = 0.0;
  bool have_reference_ = false;
  double last_left_counts_ = 0.0;
  double last_right_counts_ = 0.0;
};

}  // namespace proxbase::hil_sim

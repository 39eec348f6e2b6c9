// A small differential-drive plant for controller tests (the full CiA 402 simulator is hil_sim's):
// per wheel a profile-velocity ramp (0x6083/0x6084, quick stop 0x6085) followed by a first-order
// motor lag, integrated at 1 kHz; commands act one loop period late (RPDO applied at SYNC) and
// feedback is sampled at the cycle start (TPDO). Quick stop ends in Switch On Disabled (0x605A=2).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "proxbase/control/approach_controller.hpp"
#include "proxbase/control/odometry.hpp"

namespace proxbase::control::test {

struct PlantParams {
  double profile_accel = 0.8;     // m/s^2 (0x6083)
  double profile_decel = 0.8;     // m/s^2 (0x6084)
  double quick_stop_decel = 1.5;  // m/s^2 (0x6085)
  double motor_lag_s = 0.04;      // s, first-order velocity lag (deliberately != compensation)
  double track_width = 0.30;      // m
  int enable_cycles = 3;          // cycles from Enable to Operation Enabled
};

class Plant {
 public:
  explicit Plant(PlantParams p, Pose2d start) : p_(p), pose_(start), odom_({p.track_width}) {
    odom_.reset(start, 0.0, 0.0);
  }

  // Feedback for the controller at the start of a cycle.
  void feedback(ControllerInputs& in) const {
    for (int i = 0; i < 2; ++i) {
      in.drives[i].operation_enabled = enabled_[i];
      in.drives[i].quick_stop_active = quick_stop_[i];
      in.drives[i].velocity = vel_[i];
    }
    in.base_pose = odom_.pose();
  }

  // Applies last cycle's command (one-period pipeline) and integrates one period.
  void step(const ControllerOutputs& out, double period_s) {
    const ControllerOutputs cmd = pending_;
    pending_ = out;
    if (!has_pending_) {
      has_pending_ = true;
      integrate(period_s);
      return;
    }
    apply(cmd);
    integrate(period_s);
    odom_.update(pos_[0], pos_[1], period_s);
  }

  const Pose2d& true_pose() const { return pose_; }
  double wheel_velocity(int i) const { return vel_[i]; }
  bool enabled(int i) const { return enabled_[i]; }

 private:
  void apply(const ControllerOutputs& cmd) {
    const std::array<double, 2> target{cmd.left_velocity, cmd.right_velocity};
    for (int i = 0; i < 2; ++i) {
      halt_[i] = false;
      switch (cmd.command) {
        case DriveCommand::kEnable:
        case DriveCommand::kHold:
        case DriveCommand::kHalt:
          if (!enabled_[i] && !quick_stop_[i]) {
            if (++enable_count_[i] >= p_.enable_cycles) enabled_[i] = true;
          }
          if (enabled_[i]) {
            target_[i] = cmd.command == DriveCommand::kEnable ? target[i] : 0.0;
            halt_[i] = cmd.command == DriveCommand::kHalt;
          }
          break;
        case DriveCommand::kQuickStop:
          if (enabled_[i]) quick_stop_[i] = true;
          target_[i] = 0.0;
          break;
        case DriveCommand::kDisable:
          enabled_[i] = false;
          enable_count_[i] = 0;
          target_[i] = 0.0;
          break;
      }
    }
  }

  void integrate(double period_s) {
    constexpr int kSub = 10;
    const double dt = period_s / kSub;
    for (int s = 0; s < kSub; ++s) {
      for (int i = 0; i < 2; ++i) {
        double goal = enabled_[i] && !quick_stop_[i] && !halt_[i] ? target_[i] : 0.0;
        double rate = std::abs(goal) > std::abs(ref_[i]) ? p_.profile_accel : p_.profile_decel;
        if (quick_stop_[i]) rate = p_.quick_stop_decel;
        ref_[i] = std::clamp(goal, ref_[i] - rate * dt, ref_[i] + rate * dt);
        vel_[i] += (ref_[i] - vel_[i]) * (dt / p_.motor_lag_s);
        pos_[i] += vel_[i] * dt;
        if (quick_stop_[i] && ref_[i] == 0.0 && std::abs(vel_[i]) < 1e-4) {
          quick_stop_[i] = false;  // 0x605A = 2: ramp done -> Switch On Disabled
          enabled_[i] = false;
          enable_count_[i] = 0;
        }
      }
      const double v = 0.5 * (vel_[0] + vel_[1]);
      const double w = (vel_[1] - vel_[0]) / p_.track_width;
      pose_.x += v * std::cos(pose_.yaw + 0.5 * w * dt) * dt;
      pose_.y += v * std::sin(pose_.yaw + 0.5 * w * dt) * dt;
      pose_.yaw = wrap_angle(pose_.yaw + w * dt);
    }
  }

  PlantParams p_;
  Pose2d pose_;
  Odometry odom_;
  std::array<double, 2> target_{}, ref_{}, vel_{}, pos_{};
  std::array<bool, 2> enabled_{}, quick_stop_{}, halt_{};
  std::array<int, 2> enable_count_{};
  ControllerOutputs pending_{};
  bool has_pending_ = false;
};

}  // namespace proxbase::control::test

float64 x      # m, world frame (REP-103)
float64 y      # m, world frame
float64 theta  # rad, heading in the world frame, CCW from +x, (-pi, pi]

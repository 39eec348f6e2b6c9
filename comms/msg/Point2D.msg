float64 x  # m, world frame (REP-103)
float64 y  # m, world frame

# Topic /proxemics/person_pose
builtin_interfaces/Time stamp  # time of the observation
string<=32 person_id
float64 x    # m, world frame (REP-103)
float64 y    # m, world frame
float64 yaw  # rad, the person's facing direction, CCW from +x

# Topic /proxemics/stop_event: every halt, with the full scenario.
builtin_interfaces/Time stamp          # at rest
builtin_interfaces/Time trigger_stamp  # stop triggered
string<=32 person_id
uint32 trial_id
uint32 approach_sequence
uint8 reason                           # StopReason constants
string<=32 stop_source
float32 stop_distance                  # m, at rest
float32 trigger_distance               # m, when triggered
float32 trigger_speed                  # m/s, when triggered
float32 bearing                        # rad, at rest
float32 commanded_bearing              # rad
float32 predicted_comfort_distance     # m
uint32 model_version
proxbase_msgs/Pose2D person_pose       # world frame
proxbase_msgs/Pose2D robot_pose        # world frame, at rest
uint32 room_vertex_count               # 3..64
proxbase_msgs/Point2D[64] room         # m, world frame, CCW
float32[14] features                   # docs/design.md section 5, model order

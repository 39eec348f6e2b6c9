# Topic /proxemics/room (latched): simple polygon, counter-clockwise, world frame.
uint32 MAX_VERTICES=64
builtin_interfaces/Time stamp
uint32 vertex_count                        # 3..64 used entries
proxbase_msgs/Point2D[64] vertices         # m, world frame

# Topic /proxemics/comfort_radius (DDS rt/proxemics/comfort_radius). Source of truth: comms/idl/proxbase_msgs.idl
# bearing: direction of the robot as seen from the person, relative to the person's facing, CCW+, rad.
uint16 FLAG_RADIUS_VALID=1
uint16 FLAG_PROFILE_VALID=2
uint16 FLAG_PERSON_STALE=4
uint16 FLAG_ROOM_UNKNOWN=8
uint16 FLAG_NEVER_COMFORTABLE=16
uint16 PROFILE_SIZE=36
builtin_interfaces/Time stamp  # time of the geometry the prediction used
string<=32 person_id
float32 bearing                # rad, current bearing of the robot
float32 radius                 # m, predicted comfort distance along the current bearing
float32[36] profile            # m, comfort distance at bearing k*10 deg (k = 0..35, CCW from facing)
float32 threshold              # score (0..100) tau
uint32 model_version
string<=32 model_owner         # whose model answered: "general", or the person_id of their own
uint16 flags                   # FLAG_*

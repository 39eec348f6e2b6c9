# Topic /proxemics/approach_command
uint8 HALT_AT_COMFORT_DISTANCE=0
uint8 HALT_ON_USER_STOP=1
uint8 CANCEL=2
builtin_interfaces/Time stamp
string<=32 person_id
float32 bearing         # rad, approach bearing (robot as seen from the person, CCW+)
float32 start_distance  # m
float32 speed_limit     # m/s, > 0
float32 min_distance    # m, safety floor, > 0
uint8 halt_policy       # HALT_AT_COMFORT_DISTANCE / HALT_ON_USER_STOP / CANCEL
uint32 trial_id         # 0 = none; echoed in StopEvent
uint32 sequence_number  # echoed in StopEvent

# Topic /proxemics/base_state
uint8 MODE_DISABLED=0
uint8 MODE_ENABLING=1
uint8 MODE_IDLE=2
uint8 MODE_APPROACHING=3
uint8 MODE_HALTING=4
uint8 MODE_HALTED=5
uint8 MODE_STOPPED_LATCHED=6
uint8 MODE_FAULT=7
uint8 DRIVE_UNKNOWN=0
uint8 DRIVE_NOT_READY_TO_SWITCH_ON=1
uint8 DRIVE_SWITCH_ON_DISABLED=2
uint8 DRIVE_READY_TO_SWITCH_ON=3
uint8 DRIVE_SWITCHED_ON=4
uint8 DRIVE_OPERATION_ENABLED=5
uint8 DRIVE_QUICK_STOP_ACTIVE=6
uint8 DRIVE_FAULT_REACTION_ACTIVE=7
uint8 DRIVE_FAULT=8
uint8 DRIVE_COUNT=2
builtin_interfaces/Time stamp
proxbase_msgs/Pose2D pose          # odometry pose, world frame
float32 linear_velocity            # m/s
float32 angular_velocity           # rad/s
float32[2] wheel_velocity          # rad/s, [0] left, [1] right
float32 commanded_linear_velocity  # m/s
uint8 mode                         # MODE_*
uint8[2] drive_state               # DRIVE_*
uint16[2] drive_statusword         # raw 0x6041
uint16[2] drive_error_code         # last EMCY code, 0 = none
uint8 stop_reason                  # StopReason constants
bool stop_latched
bool stop_publisher_alive
float32 comfort_distance           # m, 0 = none
float32 person_distance            # m, 0 = no person
uint32 approach_sequence
float32 loop_period_us             # us
float32 wakeup_latency_p50_us      # us
float32 wakeup_latency_p99_us      # us
float32 wakeup_latency_max_us      # us
float32 cycle_time_p50_us          # us
float32 cycle_time_p99_us          # us
float32 cycle_time_max_us          # us
uint64 cycles
uint64 overruns
uint8[2] drive_nmt_state           # NMT state of the latest heartbeat, 255 = none
float32[2] drive_feedback_age_ms   # ms since the latest TPDO1, -1 = none
bool feedback_fresh                # both drives' feedback within the configured age
uint8 reset_refusal                # 0 none, 1 stop not released for the debounce, 2 fault persists
bool dead_man                      # watchdog.dead_man
float32 min_person_distance        # m, hard floor
bool dds_security                  # DDS Security on (false = announced dds.security: off)

# proxbase robot configuration (Kuri-class differential-drive base, two CiA 402 wheel drives).
# Every key, its type, unit and range is declared once in control/config/robot_config.cpp and
# listed in config/README.md; unknown keys, wrong types and out-of-range values refuse start-up
# with the key named. Values here are the documented defaults.

geometry:
  wheel_radius: 0.05        # m; Kuri-class base: ~10 cm wheels
  track_width: 0.28         # m; wheel contact points, ~30 cm wide base

drives:
  # Per drive: its node, mounting, and the drive data checked and used at start (identity from
  # the drive's EDS: `proxbase drives import FILE.eds`; the identity below is hil_sim's
  # simulated drive, so a real drive refuses start, naming what it found, until it is set).
  left:
    node_id: 1              # CANopen node id
    inverted: true          # mirrored motor: + motor velocity = wheel backward
    sdo_timeout_s: 1.0      # s per start-up SDO attempt (CiA 301 sets no limit)
    sdo_retries: 2          # further attempts after a timeout
    device_type: 0x00020192 # expected 0x1000 (CiA 402 servo drive); 0 = not checked
    vendor_id: 0x00505842   # expected 0x1018 sub 1
    product_code: 0x00000402  # expected 0x1018 sub 2
    pdo_mapping: write      # write the PDO layout | verify a fixed mapping
    rpdo_layout: '1: 0x6040 0x60FF'             # RPDO n: objects (quoted: YAML)
    tpdo_layout: '1: 0x6041 0x606C; 2: 0x6064'  # statusword + velocity on one TPDO
  right:
    node_id: 2
    inverted: false
    sdo_timeout_s: 1.0
    sdo_retries: 2
    device_type: 0x00020192
    vendor_id: 0x00505842
    product_code: 0x00000402
    pdo_mapping: write
    rpdo_layout: '1: 0x6040 0x60FF'
    tpdo_layout: '1: 0x6041 0x606C; 2: 0x6064'
  gear_ratio: 10.0          # motor rev per wheel rev
  encoder_counts_per_rev: 4096   # counts per motor rev (0x6064)
  velocity_unit: counts_per_s    # unit of 0x60FF / 0x606C: counts_per_s | rpm
  heartbeat_period_s: 0.05  # s, drives' producer period (0x1017)
  heartbeat_timeout_s: 0.2  # s, consumer timeout both ways (0x1016)
  abort_connection_option: 3     # 0x6007: quick stop on master heartbeat loss, NMT Stopped, reset, bus-off (CiA 402; not on pre-operational: the daemon stops that one by SDO)

limits:
  max_speed: 0.33           # m/s, the study's approach speed
  max_wheel_speed: 0.5      # m/s per wheel
  accel: 0.5                # m/s^2; also the drives' profile acceleration 0x6083
  decel: 0.5                # m/s^2, planned deceleration of the approach
  max_decel: 0.8            # m/s^2, hard bound; drives' profile deceleration 0x6084 (Halt ramp)
  quick_stop_decel: 1.5     # m/s^2, category 1 ramp (0x6085)
  max_angular_speed: 1.2    # rad/s
  angular_accel: 3.0        # rad/s^2

controller:
  heading_gain: 2.5         # 1/s
  turn_in_place_enter_deg: 20
  turn_in_place_exit_deg: 5
  stop_margin: 0.0          # m beyond the comfort distance
  lag_compensation_s: 0.03  # s, drive velocity lag the profile looks ahead by
  lookahead_periods: 1.0    # RPDO acts at the next SYNC
  arrive_tolerance: 0.002   # m
  creep_speed: 0.02         # m/s
  standstill_speed: 0.002   # m/s

loop:
  rate_hz: 200              # Hz, 1..1000; SYNC at the same rate
  fifo_priority: 80
  lock_memory: true

can:
  interface: vcan0          # the HIL rig's bus; the robot package's config names can0
  bitrate: 500000           # bit/s, set by the bring-up (proxbase-can-setup), not by the daemon
  restart_ms: 100           # ms, controller restart after bus-off (the daemon latches a stop anyway)

dds:
  domain: 0
  security:                 # DDS Security on (`security: off` lets anyone on the network command the base; announced)
    pki: /etc/proxbase/pki  # made once with `proxbase security init /etc/proxbase/pki`
    identity: daemon        # the robot daemon's participant in that PKI

model:
  path: ../models/default.pxbm   # the general model; relative to this file
  people_dir: ""            # per-person models <dir>/<person_id>/model.pxbm; "" = general model for all
  comfort_threshold: 50     # tau, score 0..100
  search: coarse_to_fine    # coarse_to_fine | exhaustive
  coarse_stride: 8          # candidates (cm) between coarse samples
  precision: fp32           # fp32 | int8 (AVX512-VNNI; fp32 where the CPU lacks it)

watchdog:
  pose_max_age_s: 0.5       # s, by the controller's own receive time
  max_consecutive_overruns: 5
  dead_man: true            # lost stop-publisher liveliness = latched stop (false is announced)
  stop_release_debounce_s: 0.1   # s after the last Stop before a Reset is honoured (earlier: refused)
  feedback_max_age_periods: 10   # a drive's TPDO1 older than this many loop periods = cat 1 fault
  feedback_mismatch_mps: 0.05    # m/s a wheel may differ from what its command explains ...
  feedback_mismatch_s: 0.2       # ... for this long

safety:                     # the hard envelope: no model, command or margin goes inside it
  person_radius: 0.15       # m
  robot_radius: 0.17        # m
  margin: 0.03              # m; floor = 0.35 m centre to centre
  model_min_comfort_m: 0.4  # m, a model predicting less on the probe set is refused
  model_max_comfort_m: 3.0  # m, ... or more

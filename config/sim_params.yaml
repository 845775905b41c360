# Parameters of the gear_rig sim node (ros2 run gear_rig sim --ros-args --params-file this.yaml).
# Every parameter with its default; see docs/ros.md. SI units.
# Keyed "/**" (any node name and namespace), so the file still applies under a remap such as -r __ns:=/rig2.
# The node refuses a parameter it does not have, so give this file to the sim node only.
/**:
  ros__parameters:
    config: ""                   # rig YAML; empty = the installed CM gearbox (config/cm_rig.yaml)
    scenario: ""                 # scenario YAML (timetable of speed/torque/fault changes); empty = none
    duration_s: 0.0              # stop after this much simulated time; 0 = until shut down
    sample_rate_hz: 50000.0
    block_duration_s: 0.01       # simulated time per vibration message; a block must stay < 512 KB
    typed_rate_hz: 50.0          # Imu / Vector3Stamped / WrenchStamped / JointState rate
    realtime: true               # false: as fast as possible, publishing /clock
    seed: 0
    instance_seed: 0
    start_transient: false       # true: start from rest (the start transient) instead of the steady state
    initial_speed_rad_s: 0.0
    initial_torque_n_m: 0.0
    max_mode_frequency_hz: 0.0   # 0 = automatic
    motor_time_constant_s: 0.05
    max_accel_rad_s2: 2000.0
    sensors: ""                  # YAML/JSON list of sensor specs; empty = engine default
    channels: ""                 # comma-separated channel names to compute and publish; empty = every channel
    faults: ""                   # YAML/JSON per Faults.from_dict; settable while running
    max_speed_rad_s: 1000.0      # |cmd/speed| above this is refused; settable while running
    max_torque_n_m: 2000.0       # |cmd/torque| above this is refused; settable while running
    max_lag_s: 1.0               # real time: a lag beyond this re-anchors the schedule
    diagnostics_period_s: 1.0
    wait_for_subscribers: 0      # start once this many subscribers match on vibration
    blas_threads: 1              # OpenBLAS threads; 1 keeps block times steady; 0 = leave as is
    record: ""                   # MCAP file (or directory/) to record to; empty = none
    record_compression: lz4      # lz4 keeps up at 100 kHz; zstd compresses noise only ~4 % better
    record_topics: ""            # more topics to record, comma-separated (e.g. a monitor's); empty = none
    cm_period_s: 0.1             # window of the live CM levels on cm/<sensor>/...; 0 = none
    cm_bands_hz: "[[10, 1000], [1000, 10000]]"   # bands of the CM band levels (Hz)
    record_max_file_mb: 0.0      # > 0: a split rosbag2 set of files of this size (docs/recording.md)
    record_max_file_s: 0.0       # > 0: ... or of this duration
    record_min_free_mb: 256.0    # stop recording cleanly (the file finished) below this free space; 0 = off

# Run-up of the input shaft from rest to 6000 rpm with load-torque steps, for order analysis and
# spectrograms (mesh12 sweeps 0 -> 2300 Hz, through the first modes near 807, 1345 and 1472 Hz).
# Use:  gear-rig simulate --scenario config/scenarios/speed_ramp.yaml --duration 5 --out out/ramp.mcap
# Times in s, speed in rpm of the input shaft (shaft1), torque in N m on the output shaft (shaft3).
name: speed_ramp
events:
  - {time_s: 0.0, speed_rpm: 0, torque_n_m: 20}
  - {time_s: 0.2, speed_rpm: 6000, ramp_s: 4.0}   # 1500 rpm/s, well inside the drive's accel limit
  - {time_s: 1.5, torque_n_m: 100}
  - {time_s: 3.0, torque_n_m: 200}
  - {time_s: 4.5, torque_n_m: 50}

# The main job of scripts/run.sh (README, "Two commands"): a 12 s test-rig session on the built-in CM gearbox
# (config/cm_rig.yaml: motor drive under its speed loop, hunting-tooth gears, a real unit's variability).
# Run-up to 3000 rpm under light load, load raised, a cracked tooth appears on gear1 (labelled on
# /gear_rig/fault_state), then a run-up to 6000 rpm with the fault present.
# Times in s (simulation time), speed in rpm of the input shaft (shaft1), torque in N m on the output shaft.
name: demo
events:
  - {time_s: 0.0, speed_rpm: 0, torque_n_m: 20}
  - {time_s: 0.1, speed_rpm: 3000, ramp_s: 2.0}
  - {time_s: 3.0, torque_n_m: 150, ramp_s: 0.5}
  - time_s: 6.0
    faults:
      tooth_defects: [{gear: gear1, tooth: 3, severity: 0.5, kind: crack}]
  - {time_s: 8.0, speed_rpm: 6000, ramp_s: 3.0}

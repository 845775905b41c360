# Constant speed and load; a cracked tooth on gear1 (the input pinion: 22 teeth on the CM gearbox) from t = 1 s.
# Expect sidebands around the mesh12 frequency spaced by shaft1's speed (50 Hz at 3000 rpm) after 1 s.
# Use:  gear-rig simulate --scenario config/scenarios/tooth_crack.yaml --duration 2 --out out/crack.npz
name: tooth_crack
events:
  - {time_s: 0.0, speed_rpm: 3000, torque_n_m: 100}
  - time_s: 1.0
    faults:
      tooth_defects: [{gear: gear1, tooth: 3, severity: 0.5, kind: crack}]

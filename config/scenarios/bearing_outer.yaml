# Constant speed and load; a 0.5 mm outer-race spall on bearing b1a (shaft1's drive end, a 6211-class ball
# bearing: BPFO = 4.08 x the shaft rate) from t = 1 s.
# Expect, on the housing accelerometer acc_b1a.y after 1 s, impacts every 1 / BPFO (9.8 ms at 1500 rpm) ringing the
# housing; the kurtogram's band and its envelope spectrum show BPFO = 102 Hz and its harmonics (docs/bearing-defects.md).
# Use:  gear-rig simulate --scenario config/scenarios/bearing_outer.yaml --duration 4 --out out/brg.npz
name: bearing_outer
events:
  - {time_s: 0.0, speed_rpm: 1500, torque_n_m: 200}
  - time_s: 1.0
    faults:
      bearing_defects: [{bearing: b1a, kind: outer, size_mm: 0.5}]

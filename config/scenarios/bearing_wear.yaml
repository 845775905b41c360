# Constant speed and load; bearing b2a (shaft2, gear-2 end) loses 60 % of its stiffness at t = 1 s,
# later 80 %. The first (mesh-coupled) mode moves down from about 807 Hz; the torque steps after each
# change make the rig ring at its natural frequencies (visible in the spectrogram and the waveforms).
# Use:  gear-rig simulate --scenario config/scenarios/bearing_wear.yaml --duration 3 --out out/wear.mcap
name: bearing_wear
events:
  - {time_s: 0.0, speed_rpm: 3000, torque_n_m: 100}
  - time_s: 1.0
    faults:
      bearing_stiffness_loss: [{bearing: b2a, fraction: 0.6}]
  - {time_s: 1.5, torque_n_m: 150}
  - time_s: 2.0
    faults:
      bearing_stiffness_loss: [{bearing: b2a, fraction: 0.8}]
  - {time_s: 2.5, torque_n_m: 100}

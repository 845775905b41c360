# The shipped example fleet (issue 11): 2 speeds x 2 loads x (healthy + 3 fault kinds x 3 sizes) x 3 instances
# x 2 noise seeds = 240 runs of 3 s at 10 kHz (0.2 simulated hours, about 290 MB of MCAP).
#   gear-rig dataset config/datasets/example.yaml --out out/example
#   gear-rig score out/example
# Faults start at 1 s (the first second of a faulty run is healthy), so `score` also measures detection delays.
# Each instance seed is another physical gearbox (its own ISO 1328 class-5 tooth errors); faults are sized physically:
# crack depth as a fraction of the root thickness, chips in mm of profile lost (docs/datasets.md).
name: example
rigs: [builtin]                 # the installed CM gearbox (config/cm_rig.yaml)
duration_s: 3.0
sample_rate_hz: 10000.0
channels: [tacho, shaft1.speed, acc_b1a.x, acc_b2a.x, acc_b3a.x]   # the housing's horizontal direction (docs/cm.md)
format: mcap
design:
  mode: grid
  speeds:
    - {rpm: 1500}
    - {rpm: 3000}
  loads_n_m: [200.0, 800.0]
  faults:
    - {kind: healthy}
    - {kind: tooth_crack, target: gear1, tooth: 3, sizes: [0.2, 0.4, 0.7]}
    - {kind: tooth_chip, target: gear3, tooth: 5, sizes: [0.5, 1.5, 4.0]}
    - {kind: bearing_stiffness_loss, target: b2a, sizes: [0.2, 0.5, 0.8]}
  onsets_s: [1.0]
  instances: 3
  noise_seeds: 2

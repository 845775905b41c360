# The condition-monitoring gearbox rig (docs/variability.md): the built-in rig of `gear-rig sim`, `simulate`,
# `dataset` and the demo. It is the seed paper's three-shaft helical train (config/three_shaft_rig.yaml, which the
# paper's studies keep) made into a machine a CM engineer would recognise:
#   - hunting-tooth gear sets, 22:47 and 23:61 (no common factor: every tooth meets every tooth, so a gear's fault
#     stays in its own shaft's synchronous average); the tooth sums of the paper's 23:46 and 21:63 are kept, so the
#     centre distances, the housing and its bearing points are those of the paper's rig; ratio 5.67 instead of 6;
#   - a motor on a flexible coupling under a speed loop, a dynamometer load with its torque fluctuation
#     (docs/drive.md), sized for the loads of the example fleet (800 N m at 3000 rpm: 141 N m at the input);
#   - the paper's 5 um eccentricities of gears 1 and 3 replaced by residual unbalance drawn per instance (ISO 21940-11
#     G6.3) with the rest of a real unit's variability: coupling misalignment, probe runout, bearing clearances, and
#     per run the oil temperature and set points (the `variability` section below);
#   - the housing, bearings and sensors of the paper's rig (docs/housing.md, docs/sensors.md).
# Every value not from the paper is ASSUMED (marked). Units are SI; keys say them (_m, _kg, _n_per_m, _deg ...).
name: cm_rig

materials:
  steel:                       # assumed: structural steel
    youngs_modulus_pa: 2.07e11
    poisson_ratio: 0.3
    density_kg_per_m3: 7850.0

shafts:
  - name: shaft1               # input shaft; its first bending mode is the paper's 3rd mode
    material: steel
    segments:                  # assumed geometry (calibrated)
      - {length_m: 0.258, outer_diameter_m: 0.055, elements: 12}
  - name: shaft2               # idler carrying gears 2 and 3
    material: steel
    segments:
      - {length_m: 0.158, outer_diameter_m: 0.0426, elements: 12}
  - name: shaft3               # output shaft
    material: steel
    segments:
      - {length_m: 0.160, outer_diameter_m: 0.080, elements: 12}

gears:                         # mass and inertias computed from pitch diameter, face width and bore
  - name: gear1
    shaft: shaft1
    node: 6
    teeth: 22                  # assumed: hunting-tooth with gear2 (gcd 1)
    normal_module_m: 0.0025     # assumed
    normal_pressure_angle_deg: 20.0   # assumed (standard)
    helix_angle_deg: 20.0      # given
    hand: left                 # condition 3: beta12 = +20 deg
    face_width_m: 0.050        # assumed (calibrated)
    accuracy_grade: 5          # assumed: ISO 1328-1:2013 flank tolerance class of ground gears (test-rig quality)
  - name: gear2
    shaft: shaft2
    node: 4
    teeth: 47
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: right
    face_width_m: 0.020        # assumed (calibrated)
    accuracy_grade: 5
  - name: gear3
    shaft: shaft2
    node: 8
    teeth: 23                  # assumed: hunting-tooth with gear4 (gcd 1)
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: left                 # condition 3: beta34 = +20 deg
    face_width_m: 0.022        # assumed (calibrated)
    accuracy_grade: 5
  - name: gear4
    shaft: shaft3
    node: 8
    teeth: 61
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: right
    face_width_m: 0.036        # assumed (calibrated)
    accuracy_grade: 5

bearings:                      # assumed (calibrated): stiff preloaded bearings at both ends of every shaft
  # each sits in the housing point of its own name (housing_point defaults to the bearing's name)
  # rolling_elements (assumed): deep-groove ball bearings of the shafts' bores (SKF catalogue geometry, normal
  # clearance C0: 6211 on shaft1's 55 mm, 6208 on shaft2's 42.6 mm journal, 6216 on shaft3's 80 mm), for the
  # defect frequencies and the load zone of localized defects (docs/bearing-defects.md); the linear stiffness above
  # stays each bearing's mean stiffness
  - {name: b1a, shaft: shaft1, node: 0,  kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,
     rolling_elements: &b6211 {kind: ball, count: 10, element_diameter_m: 0.014288, pitch_diameter_m: 0.0775,
                               radial_clearance_m: 1.0e-5}}
  - {name: b1b, shaft: shaft1, node: 12, kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, rolling_elements: *b6211}
  - {name: b2a, shaft: shaft2, node: 0,  kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,
     rolling_elements: &b6208 {kind: ball, count: 9, element_diameter_m: 0.0127, pitch_diameter_m: 0.060,
                               radial_clearance_m: 7.0e-6}}
  - {name: b2b, shaft: shaft2, node: 12, kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, rolling_elements: *b6208}
  - {name: b3a, shaft: shaft3, node: 0,  kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,
     rolling_elements: &b6216 {kind: ball, count: 10, element_diameter_m: 0.01905, pitch_diameter_m: 0.110,
                               radial_clearance_m: 1.2e-5}}
  - {name: b3b, shaft: shaft3, node: 12, kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, rolling_elements: *b6216}

meshes:
  - name: mesh12
    gear_a: gear1
    gear_b: gear2
    stiffness_n_per_m: 3.1e8   # given
    damping_n_s_per_m: 3.1e2   # given (Table 3, first column)
    azimuth_deg: 0.0           # given (Table 2, condition 3)
    mesh_model: contact        # tooth contact per sample: time-varying stiffness, tooth errors, contact loss
    tooth_stiffness: potential_energy   # the stiffness's shape along the path; its mean is stiffness_n_per_m
    backlash_m: 1.2e-4         # assumed: normal backlash of a 2.5 mm module pair at this centre distance
    hunting_tooth: true        # checked: the tooth counts have no common factor
  - name: mesh34
    gear_a: gear3
    gear_b: gear4
    stiffness_n_per_m: 4.14e8  # given
    damping_n_s_per_m: 4.14e2  # given
    azimuth_deg: 0.0           # given
    mesh_model: contact        # tooth contact per sample: time-varying stiffness, tooth errors, contact loss
    tooth_stiffness: potential_energy   # the stiffness's shape along the path; its mean is stiffness_n_per_m
    backlash_m: 1.2e-4         # assumed: normal backlash of a 2.5 mm module pair at this centre distance
    hunting_tooth: true        # checked: the tooth counts have no common factor

drive:
  shaft: shaft1
  direction: ccw
  mesh_sign_convention: physical
  kind: motor                  # a motor rotor and a dynamometer on couplings, under a PI speed controller (docs/drive.md)
  motor:                       # ASSUMED: a 55 kW permanent-magnet servo motor, rated 175 N m at 3000 rpm
    rotor_inertia_kg_m2: 0.06                 # assumed: catalogue rotor inertia of 150-200 N m PM servo motors
    coupling_stiffness_n_m_per_rad: 1.2e5     # assumed: a double-flex steel disc coupling of ~400 N m rating
    coupling_damping_n_m_s_per_rad: 0.5       # assumed: light laminae hysteresis, about 1 % of critical
    node: 0                    # the coupling sits on shaft1's drive end, by bearing b1a
    ripple:                    # assumed: about 1 % and 0.5 % of the rated torque
      - {order: 12, amplitude_n_m: 1.75}      # the 6th electrical harmonic of back-EMF and current: 6 p per revolution
      - {order: 36, amplitude_n_m: 0.9}       # cogging of 36 slots against 4 poles: lcm(36, 2 p) = 36 per revolution
  load:                        # ASSUMED: an eddy-current dynamometer on the output shaft
    inertia_kg_m2: 0.2                        # assumed: the dynamometer rotor with its flange
    coupling_stiffness_n_m_per_rad: 4.0e5     # assumed: a disc coupling of ~1500 N m rating
    coupling_damping_n_m_s_per_rad: 6.0       # assumed: about 1 % of critical
    shaft: shaft3
    fluctuation: {rms_n_m: 4.0, bandwidth_hz: 30.0}   # assumed: the dynamometer's torque control, 0.4-2 % RMS of
                                                      # the 200-1000 N m loads, up to 30 Hz
  controller:                  # ASSUMED: the speed loop of an industrial servo inverter
    bandwidth_hz: 8.0          # assumed: a stiff but ordinary speed loop, 5-10 Hz
    damping_ratio: 0.75        # assumed
    torque_limit_n_m: 350.0    # assumed: 2 x the rated torque
    speed_filter_time_constant_s: 3.0e-4      # assumed: the encoder speed estimate's low-pass
    rate_limit_rad_s2: 500.0   # assumed: 0 to 3000 rpm in 0.63 s at most
    sample_divisor: 5          # assumed: a 10 kHz speed loop at the engine's default 50 kHz

variability:                   # one unit of this drawing and its day (docs/variability.md): tolerances, not draws
  balance: {grade: G6.3, speed_rpm: 3000}     # assumed: ISO 21940-11 G6.3 (general machinery parts) at the
                                              # rated 3000 rpm of the input shaft
  coupling:                    # assumed: alignment within the tolerance of a 3000 rpm machine (offset 0.05 mm,
    parallel_tolerance_mm: 0.05              # angularity 0.05 mm per 100 mm; Piotrowski, Shaft Alignment
    angular_tolerance_mrad: 0.5              # Handbook, 3rd ed. 2006, suggested tolerances)
    flex_plane_spacing_m: 0.1
  probe_runout: {max_total_um: 6.0, electrical_share: 0.4}   # API 670: combined runout <= 6 um peak to peak
  bearings: {clearance_spread: 0.4, reference_load_n: 2000.0}   # assumed: clearances within +-40 % of nominal (C0)
  oil:                         # assumed: ISO VG 220 mineral gear oil (220 cSt at 40 C, 19.4 at 100 C)
    viscosity_40_cst: 220.0
    viscosity_100_cst: 19.4
    reference_c: 40.0          # the rig's mesh damping, stiffness and backlash hold at 40 C
    start_mean_c: 35.0         # assumed: a run starts at 35 +- 6 C (a cold morning or a gearbox still warm)
    start_sd_c: 6.0
    equilibrium_mean_c: 55.0   # assumed: and warms towards 55 +- 4 C with a 20 min time constant
    equilibrium_sd_c: 4.0
    warm_time_constant_s: 1200.0
  set_points:                  # assumed: the drive's speed reference to 0.2 %, the dynamometer's torque to 2 % RMS
    speed_offset_rms: 0.002
    speed_wander_rms: 0.0005
    load_offset_rms: 0.02
    load_wander_rms: 0.005

damping:
  damping_ratio: 0.04          # given
  modes: [1, 2]                # assumed: fitted at the first two elastic modes (of the rig with its housing rigid
                               # and its drive ideal: this rig keeps the default rig's alpha and beta)

# ASSUMED gearbox housing (issue 10; docs/housing.md): a cast casing on four elastomer mounts, with its two end walls,
# which carry the bearings, as bodies of their own on springs (the wall modes are the casing modes, 1.4-7 kHz), so
# that the bearings no longer stand on rigid ground. Rig axes: x along the shaft centres (shaft1 at x = 0, shaft2 at
# 0.0918 m, shaft3 at 0.2035 m, from the meshes), y perpendicular to them (up), z along the shafts; z = 0 at
# shaft1's node 0, shafts 2 and 3 sit 0.0763 m and 0.0750 m further along z so that the gears of a mesh share a
# plane. The seed paper's studies (gear-rig conditions / sweep / mesh-damping) run with this housing made rigid.
housing:
  kind: lumped
  bodies:
    - name: casing             # box, base and feet: 24 kg, centre of mass below the shaft line
      mass_kg: 24.0
      position_m: [0.11, -0.03, 0.13]
      inertia_kg_m2: [0.44, 0.70, 0.61]     # about its centre of mass: a 0.38 x 0.24 x 0.30 m shell
    - name: wall_a             # end wall at the shafts' node-0 ends (bearings b1a, b2a, b3a)
      mass_kg: 4.0
      position_m: [0.11, 0.0, 0.03]
      inertia_kg_m2: [0.0195, 0.0485, 0.0675]   # a 0.38 x 0.24 m plate
    - name: wall_b             # end wall at the other ends (b1b, b2b, b3b)
      mass_kg: 4.0
      position_m: [0.11, 0.0, 0.245]
      inertia_kg_m2: [0.0195, 0.0485, 0.0675]
  points:
    - {name: b1a, body: wall_a, position_m: [0.0, 0.0, 0.0]}
    - {name: b2a, body: wall_a, position_m: [0.0918, 0.0, 0.0763]}
    - {name: b3a, body: wall_a, position_m: [0.2035, 0.0, 0.075]}
    - {name: b1b, body: wall_b, position_m: [0.0, 0.0, 0.258]}
    - {name: b2b, body: wall_b, position_m: [0.0918, 0.0, 0.2343]}
    - {name: b3b, body: wall_b, position_m: [0.2035, 0.0, 0.235]}
    - {name: wall_a_joint, body: wall_a, position_m: [0.11, 0.0, 0.03]}
    - {name: casing_a, body: casing, position_m: [0.11, 0.0, 0.03]}
    - {name: wall_b_joint, body: wall_b, position_m: [0.11, 0.0, 0.245]}
    - {name: casing_b, body: casing, position_m: [0.11, 0.0, 0.245]}
    - {name: foot1, body: casing, position_m: [-0.06, -0.14, 0.0]}
    - {name: foot2, body: casing, position_m: [0.28, -0.14, 0.0]}
    - {name: foot3, body: casing, position_m: [-0.06, -0.14, 0.26]}
    - {name: foot4, body: casing, position_m: [0.28, -0.14, 0.26]}
  springs:                     # each end wall's joint to the casing: stiff in its plane, soft out of it (the wall
                               # modes); dampers of about 2 % of critical on them
    - {name: joint_a, point_a: wall_a_joint, point_b: casing_a,
       kxx_n_per_m: 6.0e9, kyy_n_per_m: 6.0e9, kzz_n_per_m: 3.0e8,
       ktx_n_m_per_rad: 6.0e6, kty_n_m_per_rad: 6.0e6, ktz_n_m_per_rad: 3.0e7,
       cxx_n_s_per_m: 6.2e3, cyy_n_s_per_m: 6.2e3, czz_n_s_per_m: 1.4e3,
       ctx_n_m_s_per_rad: 14.0, cty_n_m_s_per_rad: 14.0, ctz_n_m_s_per_rad: 57.0}
    - {name: joint_b, point_a: wall_b_joint, point_b: casing_b,
       kxx_n_per_m: 6.0e9, kyy_n_per_m: 6.0e9, kzz_n_per_m: 3.0e8,
       ktx_n_m_per_rad: 6.0e6, kty_n_m_per_rad: 6.0e6, ktz_n_m_per_rad: 3.0e7,
       cxx_n_s_per_m: 6.2e3, cyy_n_s_per_m: 6.2e3, czz_n_s_per_m: 1.4e3,
       ctx_n_m_s_per_rad: 14.0, cty_n_m_s_per_rad: 14.0, ctz_n_m_s_per_rad: 57.0}
  mounts:                      # four elastomer mounts under the feet, about 5 % of critical: the housing alone
                               # has its six modes on them at 52-118 Hz (41-108 Hz with the rotors in it)
    - {name: mount1, point: foot1, kxx_n_per_m: 1.5e6, kyy_n_per_m: 2.5e6, kzz_n_per_m: 1.5e6,
       cxx_n_s_per_m: 400.0, cyy_n_s_per_m: 500.0, czz_n_s_per_m: 400.0}
    - {name: mount2, point: foot2, kxx_n_per_m: 1.5e6, kyy_n_per_m: 2.5e6, kzz_n_per_m: 1.5e6,
       cxx_n_s_per_m: 400.0, cyy_n_s_per_m: 500.0, czz_n_s_per_m: 400.0}
    - {name: mount3, point: foot3, kxx_n_per_m: 1.5e6, kyy_n_per_m: 2.5e6, kzz_n_per_m: 1.5e6,
       cxx_n_s_per_m: 400.0, cyy_n_s_per_m: 500.0, czz_n_s_per_m: 400.0}
    - {name: mount4, point: foot4, kxx_n_per_m: 1.5e6, kyy_n_per_m: 2.5e6, kzz_n_per_m: 1.5e6,
       cxx_n_s_per_m: 400.0, cyy_n_s_per_m: 500.0, czz_n_s_per_m: 400.0}

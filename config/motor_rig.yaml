# The default rig (config/three_shaft_rig.yaml: the seed paper's three-shaft helical train with its assumed
# housing), driven by a motor under a speed controller and loaded by an inertia (drive.kind: motor, docs/drive.md):
# every key outside `drive:` is that file's. The drive's values are ASSUMED (marked below, with the reasoning).
#
# The three-shaft, two-mesh helical gear train of the seed paper (Zhu, Zhang, Zou, JVE 2589, after
# Kubur et al. 2004), in its working condition 3: shaft 1 drives, counter-clockwise, gears 1 and 3
# left-handed, both centre lines along +x (alpha12 = alpha34 = 0).
#
# GIVEN by the paper: k12 = 3.1e8 N/m, k34 = 4.14e8 N/m, helix angle 20 deg, Rayleigh damping ratio
# 0.04, mesh damping c12 = 3.1e2, c34 = 4.14e2 N s/m (its Table 3, first column), unbalance on gears
# 1 and 3 (its Table 4, G6.3, eccentricity 5 um), layout of the three shafts on one line (Table 2).
# ASSUMED here (the paper does not give them; every value marked "assumed" below): material, shaft
# lengths and diameters, element counts, bearing positions and stiffnesses, tooth counts, module,
# pressure angle, face widths, bores, gear positions, the modes that the Rayleigh fit uses.
# Calibration: only assumed geometry was tuned, so that condition 3 gives the paper's first three
# frequencies (808.33, 1345.6, 1468.0 Hz) within 5 % (see docs/validation.md, "The paper's example and studies").
#
# Units are SI; keys say them (_m, _kg, _n_per_m, _deg ...). Angles in degrees.
name: motor_rig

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
    teeth: 23                  # assumed
    normal_module_m: 0.0025     # assumed
    normal_pressure_angle_deg: 20.0   # assumed (standard)
    helix_angle_deg: 20.0      # given
    hand: left                 # condition 3: beta12 = +20 deg
    face_width_m: 0.050        # assumed (calibrated)
    accuracy_grade: 5          # assumed: ISO 1328-1:2013 flank tolerance class of ground gears (test-rig quality)
    eccentricity_m: 5.0e-6     # given: G6.3 -> 5 um (Table 4: 4750 at phase 0)
    eccentricity_phase_deg: 0.0
  - name: gear2
    shaft: shaft2
    node: 4
    teeth: 46
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: right
    face_width_m: 0.020        # assumed (calibrated)
    accuracy_grade: 5
  - name: gear3
    shaft: shaft2
    node: 8
    teeth: 21
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: left                 # condition 3: beta34 = +20 deg
    face_width_m: 0.022        # assumed (calibrated)
    accuracy_grade: 5
    eccentricity_m: 5.0e-6     # given: Table 4, 1450 at phase 0
    eccentricity_phase_deg: 0.0
  - name: gear4
    shaft: shaft3
    node: 8
    teeth: 63
    normal_module_m: 0.0025
    helix_angle_deg: 20.0
    hand: right
    face_width_m: 0.036        # assumed (calibrated)
    accuracy_grade: 5

bearings:                      # assumed (calibrated): stiff preloaded bearings at both ends of every shaft
  # each sits in the housing point of its own name (housing_point defaults to the bearing's name)
  # rolling_elements (assumed): deep-groove ball bearings of the shafts' bores (SKF catalogue geometry, normal
  # clearance C0: 6211 on shaft1's 55 mm, 6209 (45 mm bore: the smallest 62-series bore that
  # goes over shaft2's 42.6 mm journal; 85 mm OD, 9 x 1/2 in balls on a 65 mm pitch circle), 6216 on shaft3's 80 mm), for the
  # defect frequencies and the load zone of localized defects (docs/bearing-defects.md); the linear stiffness above
  # stays each bearing's mean stiffness
  - {name: b1a, shaft: shaft1, node: 0,  kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,
     rolling_elements: &b6211 {kind: ball, count: 10, element_diameter_m: 0.014288, pitch_diameter_m: 0.0775,
                               radial_clearance_m: 1.0e-5}}
  - {name: b1b, shaft: shaft1, node: 12, kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, rolling_elements: *b6211}
  - {name: b2a, shaft: shaft2, node: 0,  kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, kzz_n_per_m: 1.67e9,
     rolling_elements: &b6209 {kind: ball, count: 9, element_diameter_m: 0.0127, pitch_diameter_m: 0.065,
                               radial_clearance_m: 7.0e-6}}
  - {name: b2b, shaft: shaft2, node: 12, kxx_n_per_m: 3.0e9, kyy_n_per_m: 3.0e9, rolling_elements: *b6209}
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
  - name: mesh34
    gear_a: gear3
    gear_b: gear4
    stiffness_n_per_m: 4.14e8  # given
    damping_n_s_per_m: 4.14e2  # given
    azimuth_deg: 0.0           # given
    mesh_model: contact        # tooth contact per sample: time-varying stiffness, tooth errors, contact loss
    tooth_stiffness: potential_energy   # the stiffness's shape along the path; its mean is stiffness_n_per_m
    backlash_m: 1.2e-4         # assumed: normal backlash of a 2.5 mm module pair at this centre distance

drive:
  shaft: shaft1
  direction: ccw               # condition 3: sgn = +1
  mesh_sign_convention: physical
  kind: motor                  # a motor rotor and a load inertia on couplings, under a PI speed controller
  # The drive's modes in this rig (gear-rig modal config/motor_rig.yaml --modes 9; docs/drive.md, "The drive in
  # the model"), open loop, all far above the 8 Hz speed loop (closed-loop rigid poles -38.2 +/- 33.6j 1/s with
  # J = 0.0443 kg m^2 at the input):
  #   94.2 Hz (zeta 0.054) and 139.5 Hz (0.029): the load on its coupling, split in two by the housing rocking about
  #     z on its mounts (123.2 Hz with the housing rigid);
  #   477.5 Hz (0.017): the train (0.0037 kg m^2 at the input) swinging between the couplings against the motor
  #     rotor, which is 9.5 x heavier and nearly still: sqrt(k / J_train) puts any disc coupling at 400-600 Hz (30-150
  #     Hz would take a ~1e3 N m/rad elastomer coupling); mesh12 crosses it at 1246 rpm.
  motor:                       # ASSUMED: a 7.5 kW 4-pole (p = 2) permanent-magnet synchronous motor in an IEC 132M
                               # frame, rated 48 N m at 1500 rpm (IE4/IE5 PM motors share the induction motors' frames)
    rotor_inertia_kg_m2: 0.035                # assumed: catalogue rotor inertia of 7.5 kW 4-pole 132M motors, 0.03-0.04
    coupling_stiffness_n_m_per_rad: 3.0e4     # assumed: a steel single-disc coupling of ~100 N m rated torque
                                              # (catalogue torsional stiffness 2-5e4 N m/rad)
    coupling_damping_n_m_s_per_rad: 0.25      # assumed: light laminae hysteresis, a loss factor c w / k of 0.025
                                              # at the 477 Hz motor mode, about 1 % of critical
    node: 0                    # the coupling sits on shaft1's drive end, by bearing b1a
    ripple:                    # assumed: about 1 % and 0.5 % of the rated torque
      - {order: 12, amplitude_n_m: 0.5}       # the 6th electrical harmonic of back-EMF and current: 6 p per revolution
      - {order: 36, amplitude_n_m: 0.25}      # cogging of 36 slots against 4 poles: lcm(36, 2 p) = 36 per revolution
  load:                        # ASSUMED: a dynamometer (or brake and flywheel) on the output shaft
    inertia_kg_m2: 0.2                        # assumed: a small eddy-current dynamometer rotor with its flange
    coupling_stiffness_n_m_per_rad: 1.5e5     # assumed: a disc coupling of ~500 N m rated torque (the output turns at
                                              # 1/6 of the input with 6 x its torque)
    coupling_damping_n_m_s_per_rad: 3.0       # assumed: a loss factor of 0.018 at the 139.5 Hz load mode, about
                                              # 1 % of critical
    shaft: shaft3              # the output shaft (the train's load shaft); node: the default, its last node 12
    fluctuation: {rms_n_m: 4.5, bandwidth_hz: 30.0}   # assumed: 3 % RMS of a 150 N m load, up to 30 Hz
  controller:                  # ASSUMED: the speed loop of an industrial servo inverter
    bandwidth_hz: 8.0          # assumed: a stiff but ordinary speed loop, 5-10 Hz
    damping_ratio: 0.75        # assumed
    torque_limit_n_m: 60.0     # assumed: 2.4 x the 25 N m that a 150 N m output load takes at the input (ratio 6)
    speed_filter_time_constant_s: 3.0e-4      # assumed: the encoder speed estimate's low-pass
    rate_limit_rad_s2: 500.0   # assumed: 0 to 1500 rpm in 0.3 s at most
    sample_divisor: 5          # assumed: a 10 kHz speed loop at the engine's default 50 kHz
    # the loop reads the motor rotor's rigid speed (the engine does not put an encoder in the loop: docs/drive.md)
  encoders:
    - {name: enc_motor, location: motor, lines_per_rev: 1024,   # assumed: a 1024-line incremental encoder on the
       jitter_rms_s: 2.0e-8, counter_clock_hz: 8.0e7,            # motor's non-drive end, an 80 MHz counter clock
       speed_window_s: 1.0e-3}
    - {name: tacho3, location: "shaft3:12", lines_per_rev: 1, index: false}   # assumed: a 1/rev tacho on shaft3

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

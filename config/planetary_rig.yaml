# A small industrial planetary-helical reducer (issue 23; docs/planetary.md): a motor at 1500 rpm drives the sun of a
# planetary stage (ring fixed in the casing, three planets, carrier out at 262.5 rpm), then a parallel helical stage
# to the output at 73.6 rpm. Ratio 5.714 x 3.565 = 20.37: a 15 kW class unit (95 N m in, 1.9 kN m out).
#
# SOURCES of the sizes. The tooth counts and the helix angles are those of the NREL Gearbox Reliability Collaborative
# gearbox (Oyague 2011, "Gearbox Reliability Collaborative (GRC) Description and Loading", NREL technical report,
# doi:10.2172/1030848): planetary stage 21/39/99 teeth, three planets, 20 deg normal pressure angle, 7.5 deg helix;
# intermediate parallel stage 23/82 teeth, 14 deg helix. Its modules (10 and 8.25 mm) are scaled here by 0.3 to
# 3 mm and 2.5 mm, the size of a small industrial unit; the face widths are assumed with the usual proportions
# (about one sun pitch diameter for the planetary stage, about 18 modules for the helical pair). ASSUMED (marked
# below): shaft and bearing sizes, bearing stiffnesses (rolling-bearing orders of magnitude, 1e8-1e9 N/m, as in Lin &
# Parker 1999's example, k_p = 1e8 N/m, and the default rig), the carrier's mass, the ring's seat, the housing.
#
# Rig axes: x from the stage axis towards the output shaft, y up, z along the shafts; the input shaft's node 0 at
# z = 0, the stage plane at z = 0.20 m (the input shaft's node 10 and the carrier shaft's node 0), the output shaft
# at x = 0.13527 m (the parallel stage's centre distance), its node 0 at z = 0.20 m like the carrier shaft's.
name: planetary_rig

materials:
  steel:                       # assumed: case-hardening gear steel
    youngs_modulus_pa: 2.07e11
    poisson_ratio: 0.3
    density_kg_per_m3: 7850.0

shafts:
  - name: input                # motor shaft with the sun overhung at its end (a semi-floating sun)
    material: steel
    segments:
      - {length_m: 0.20, outer_diameter_m: 0.045, elements: 10}   # assumed
  - name: carrier              # the carrier's shaft: the stage's output, the parallel stage's pinion
    material: steel
    segments:
      - {length_m: 0.12, outer_diameter_m: 0.070, elements: 4}    # assumed: the carrier hub
      - {length_m: 0.18, outer_diameter_m: 0.045, elements: 6}    # assumed: the pinion shaft
  - name: output
    material: steel
    segments:
      - {length_m: 0.30, outer_diameter_m: 0.080, elements: 10}   # assumed

planetary_stages:
  - name: stage1
    material: steel
    normal_module_m: 0.003     # GRC's 10 mm x 0.3
    normal_pressure_angle_deg: 20.0   # GRC
    helix_angle_deg: 7.5       # GRC
    sun_hand: left             # assumed (the planets are right-handed, the ring like them)
    face_width_m: 0.060        # assumed: b / d_sun = 0.95
    accuracy_grade: 6          # assumed: ground industrial gears
    sun:
      teeth: 21                # GRC
      shaft: input
      node: 10                 # the shaft's end, 0.10 m beyond its second bearing
    ring:
      teeth: 99                # GRC (= 21 + 2 x 39)
      addendum_coefficient: 0.8   # assumed: a shortened ring tip (1.0 would reach into the planets' root fillets)
      fixed: true              # bolted into the casing
      rim_outer_diameter_m: 0.340   # assumed
      housing_point: ring_seat
      support:                 # assumed: a bolted flange seat, about 2 % of critical damping
        {kxx_n_per_m: 2.0e9, kyy_n_per_m: 2.0e9, kzz_n_per_m: 1.0e9, ktx_n_m_per_rad: 5.0e6, kty_n_m_per_rad: 5.0e6,
         ktz_n_m_per_rad: 6.0e7, cxx_n_s_per_m: 4.0e3, cyy_n_s_per_m: 4.0e3, czz_n_s_per_m: 3.0e3,
         ctx_n_m_s_per_rad: 10.0, cty_n_m_s_per_rad: 10.0, ctz_n_m_s_per_rad: 100.0}
    carrier:
      shaft: carrier
      node: 0
      mass_kg: 9.0             # assumed: two 15 mm plates of 0.23 m diameter with three pins
      polar_inertia_kg_m2: 0.060
      diametral_inertia_kg_m2: 0.035
    planets:
      count: 3                 # GRC; (21 + 99) / 3 = 40: equally spaced planets assemble
      teeth: 39                # GRC
      first_angle_deg: 90.0    # planet 1 at the top, the others at 210 and 330 deg
      bore_diameter_m: 0.045   # assumed: the planet bearing's outer ring
      bearing:                 # assumed: a pair of cylindrical roller bearings 30 mm apart on each pin
        radial_n_per_m: 5.0e8
        axial_n_per_m: 1.0e8
        tilt_n_m_per_rad: 1.1e5
        radial_damping_n_s_per_m: 1.0e3
        axial_damping_n_s_per_m: 5.0e2
        rolling_elements:      # assumed: 13 rollers of 6 x 8 mm on a 33 mm pitch circle (for planet-bearing defects)
          {kind: roller, count: 13, element_diameter_m: 0.006, pitch_diameter_m: 0.033, roller_length_m: 0.008,
           radial_clearance_m: 1.0e-5}
    sun_planet_mesh: {stiffness_n_per_m: geometry, damping_n_s_per_m: 1.0e3}   # geometry; damping assumed
    ring_planet_mesh: {stiffness_n_per_m: geometry, damping_n_s_per_m: 1.0e3}
    ring_sensors:              # an accelerometer on the casing over the ring, at the top (docs/planetary.md)
      - {name: ring_top, angle_deg: 90.0, housing_point: ring_top}
    transfer_path: {window: hann, width_deg: 180.0}   # assumed: a planet's ring mesh is seen within +-90 deg

gears:                         # the parallel stage (tooth counts and helix from the GRC intermediate stage)
  - {name: pinion, shaft: carrier, node: 6, teeth: 23, normal_module_m: 0.0025, helix_angle_deg: 14.0, hand: left,
     face_width_m: 0.045, accuracy_grade: 6}
  - {name: wheel, shaft: output, node: 6, teeth: 82, normal_module_m: 0.0025, helix_angle_deg: 14.0, hand: right,
     face_width_m: 0.040, accuracy_grade: 6}

meshes:
  - {name: mesh_pw, gear_a: pinion, gear_b: wheel, stiffness_n_per_m: geometry, damping_n_s_per_m: 5.0e2,
     azimuth_deg: 0.0, backlash_m: 1.2e-4}

bearings:                      # assumed stiffnesses; each sits in the housing point of its own name
  - {name: b_in_a, shaft: input, node: 0, kxx_n_per_m: 4.0e8, kyy_n_per_m: 4.0e8, kzz_n_per_m: 2.0e8}
  # the sun floats (as in industrial planetary stages): the input shaft's second support is its floating coupling, a
  # radially soft double gear coupling (assumed 2e6 N/m). With the sun held stiffly the parallel stage's pinion force
  # on the carrier shaft would unload a planet; floating, the load-sharing factor is 1.02 (docs/planetary.md)
  - {name: b_in_b, shaft: input, node: 5, kxx_n_per_m: 2.0e6, kyy_n_per_m: 2.0e6}
  - {name: b_c_a, shaft: carrier, node: 2, kxx_n_per_m: 1.0e9, kyy_n_per_m: 1.0e9, kzz_n_per_m: 4.0e8}
  - {name: b_c_b, shaft: carrier, node: 10, kxx_n_per_m: 1.0e9, kyy_n_per_m: 1.0e9}
  - {name: b_o_a, shaft: output, node: 2, kxx_n_per_m: 1.0e9, kyy_n_per_m: 1.0e9, kzz_n_per_m: 4.0e8}
  - {name: b_o_b, shaft: output, node: 10, kxx_n_per_m: 1.0e9, kyy_n_per_m: 1.0e9}

drive:
  shaft: input
  direction: ccw
  encoders:
    - {name: tacho_out, location: "output:10", lines_per_rev: 1, index: false}   # assumed: a 1/rev keyphasor

damping:
  damping_ratio: 0.03          # assumed
  frequencies_hz: [500.0, 4000.0]

# ASSUMED housing: a cast casing (with the ring seat and the middle wall that carries the carrier's and the output's
# first bearings) on four mounts, an input cover and an output cover as bodies of their own on stiff joints.
housing:
  kind: lumped
  bodies:
    - name: casing             # a 0.45 x 0.40 x 0.55 m casting with its base
      mass_kg: 60.0
      position_m: [0.07, -0.05, 0.25]
      inertia_kg_m2: [2.8, 2.6, 1.8]
    - name: cover_in           # the input cover: a cartridge with both input bearings
      mass_kg: 5.0
      position_m: [0.0, 0.0, 0.05]
      inertia_kg_m2: [0.030, 0.030, 0.050]
    - name: cover_out          # the output end wall
      mass_kg: 6.0
      position_m: [0.07, 0.0, 0.50]
      inertia_kg_m2: [0.060, 0.040, 0.090]
  points:
    - {name: b_in_a, body: cover_in, position_m: [0.0, 0.0, 0.0]}
    - {name: b_in_b, body: cover_in, position_m: [0.0, 0.0, 0.10]}
    - {name: ring_seat, body: casing, position_m: [0.0, 0.0, 0.20]}
    - {name: ring_top, body: casing, position_m: [0.0, 0.17, 0.20]}      # where a ring accelerometer would sit
    - {name: b_c_a, body: casing, position_m: [0.0, 0.0, 0.26]}
    - {name: b_o_a, body: casing, position_m: [0.13527, 0.0, 0.26]}
    - {name: b_c_b, body: cover_out, position_m: [0.0, 0.0, 0.50]}
    - {name: b_o_b, body: cover_out, position_m: [0.13527, 0.0, 0.50]}
    - {name: cover_in_joint, body: cover_in, position_m: [0.0, 0.0, 0.12]}
    - {name: casing_in, body: casing, position_m: [0.0, 0.0, 0.12]}
    - {name: cover_out_joint, body: cover_out, position_m: [0.07, 0.0, 0.50]}
    - {name: casing_out, body: casing, position_m: [0.07, 0.0, 0.50]}
    - {name: foot1, body: casing, position_m: [-0.15, -0.22, 0.0]}
    - {name: foot2, body: casing, position_m: [0.29, -0.22, 0.0]}
    - {name: foot3, body: casing, position_m: [-0.15, -0.22, 0.50]}
    - {name: foot4, body: casing, position_m: [0.29, -0.22, 0.50]}
  springs:                     # bolted covers: stiff in their plane, softer out of it; ~2 % of critical
    - {name: joint_in, point_a: cover_in_joint, point_b: casing_in,
       kxx_n_per_m: 4.0e9, kyy_n_per_m: 4.0e9, kzz_n_per_m: 1.0e9,
       ktx_n_m_per_rad: 2.0e7, kty_n_m_per_rad: 2.0e7, ktz_n_m_per_rad: 4.0e7,
       cxx_n_s_per_m: 5.6e3, cyy_n_s_per_m: 5.6e3, czz_n_s_per_m: 2.8e3,
       ctx_n_m_s_per_rad: 30.0, cty_n_m_s_per_rad: 30.0, ctz_n_m_s_per_rad: 55.0}
    - {name: joint_out, point_a: cover_out_joint, point_b: casing_out,
       kxx_n_per_m: 6.0e9, kyy_n_per_m: 6.0e9, kzz_n_per_m: 5.0e8,
       ktx_n_m_per_rad: 1.0e7, kty_n_m_per_rad: 1.0e7, ktz_n_m_per_rad: 4.0e7,
       cxx_n_s_per_m: 7.6e3, cyy_n_s_per_m: 7.6e3, czz_n_s_per_m: 2.2e3,
       ctx_n_m_s_per_rad: 25.0, cty_n_m_s_per_rad: 25.0, ctz_n_m_s_per_rad: 60.0}
  mounts:                      # elastomer mounts, about 5 % of critical
    - {name: mount1, point: foot1, kxx_n_per_m: 3.0e6, kyy_n_per_m: 5.0e6, kzz_n_per_m: 3.0e6,
       cxx_n_s_per_m: 900.0, cyy_n_s_per_m: 1100.0, czz_n_s_per_m: 900.0}
    - {name: mount2, point: foot2, kxx_n_per_m: 3.0e6, kyy_n_per_m: 5.0e6, kzz_n_per_m: 3.0e6,
       cxx_n_s_per_m: 900.0, cyy_n_s_per_m: 1100.0, czz_n_s_per_m: 900.0}
    - {name: mount3, point: foot3, kxx_n_per_m: 3.0e6, kyy_n_per_m: 5.0e6, kzz_n_per_m: 3.0e6,
       cxx_n_s_per_m: 900.0, cyy_n_s_per_m: 1100.0, czz_n_s_per_m: 900.0}
    - {name: mount4, point: foot4, kxx_n_per_m: 3.0e6, kyy_n_per_m: 5.0e6, kzz_n_per_m: 3.0e6,
       cxx_n_s_per_m: 900.0, cyy_n_s_per_m: 1100.0, czz_n_s_per_m: 900.0}

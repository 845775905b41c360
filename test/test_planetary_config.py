"""The rig file's `planetary_stages:` (docs/rig-format.md): what it reads, what it refuses, and the shipped example."""

from __future__ import annotations

import math

import pytest
from planetary_rigs import EXAMPLE_RIG, example_dict, rig_config, rig_dict

from gear_rig.errors import ConfigError
from gear_rig.model.config_load import load_config
from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.stiffness import mean_mesh_stiffness_n_per_m
from gear_rig.model.planetary.parse import SUPPORT_KEYS

from rigs import REPO_ROOT, config_from_dict


def test_the_example_rig_reads_with_its_stated_sizes():
    cfg = load_config(EXAMPLE_RIG)
    st = cfg.planetary_stages[0]
    assert (st.sun.teeth, st.planets.teeth, st.ring.teeth, st.planets.count) == (21, 39, 99, 3)
    assert st.fixed_member == "ring" and st.sun.shaft == "input" and st.carrier.shaft == "carrier"
    assert st.planets.equally_spaced
    assert [round(math.degrees(a), 9) for a in st.planets.angles_rad] == [90.0, 210.0, 330.0]
    # the sun's mass is the annulus of its pitch diameter over the shaft, like a gear's
    d = 21 * 0.003 / math.cos(math.radians(7.5))
    assert st.sun.mass_kg == pytest.approx(7850 * math.pi / 4 * (d**2 - 0.045**2) * 0.06, rel=1e-12)
    assert 1e8 < st.sun_planet.stiffness_n_per_m < 3e9 and 1e8 < st.ring_planet.stiffness_n_per_m < 3e9


def test_geometry_stiffness_of_the_sun_planet_mesh_is_the_parallel_meshes_model():
    """`stiffness_n_per_m: geometry` on the sun-planet mesh is the potential-energy mean of that external pair in
    model units (k / cos^2 beta), as for a parallel mesh; the ring-planet mesh (internal) is stiffer per tooth
    pair at the same width (a concave mate) and has the larger contact ratio, so it comes out stiffer."""
    st = load_config(EXAMPLE_RIG).planetary_stages[0]
    beta = st.helix_angle_rad
    pair = PairGeometry(21, 39, 0.003, math.radians(20.0), beta, 0.06)
    from gear_rig.model.gears.tooth_compliance import Material
    k = mean_mesh_stiffness_n_per_m(pair, material=Material(2.07e11, 0.3), bore_radius_2_m=0.0225)
    assert st.sun_planet.stiffness_n_per_m == pytest.approx(k / math.cos(beta) ** 2, rel=1e-12)
    assert st.ring_planet.stiffness_n_per_m > st.sun_planet.stiffness_n_per_m


def _with(mutate, base=None):
    d = base() if base else rig_dict()
    mutate(d["planetary_stages"][0])
    return d


def _set(path, value):
    def mutate(stage):
        node = stage
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return mutate


def _pop(path):
    def mutate(stage):
        node = stage
        for key in path[:-1]:
            node = node[key]
        node.pop(path[-1])
    return mutate


def _fix_carrier_too(stage):
    stage["carrier"] = {"mass_kg": 5.0, "polar_inertia_kg_m2": 0.04, "fixed": True,
                        "support": {k: 1e9 for k in SUPPORT_KEYS}}


def _unfix_ring(stage):
    stage["ring"] = {"teeth": 90, "shaft": "sun_shaft", "node": 0, "rim_outer_diameter_m": 0.34,
                     "addendum_coefficient": 0.8}


BAD = [
    (_set(["planets", "count"], 2), r"planetary_stages\[0\]\.planets\.count must be >= 3, got 2"),
    (_set(["planets", "count"], 8), r"planets\.count must be <= 7, got 8"),
    (_set(["ring", "teeth"], 91), r"ring\.teeth must be Z_s \+ 2 Z_p = 90 .*got 91"),
    (lambda st: st["sun"].update(teeth=29) or st["ring"].update(teeth=89),
     r"cannot be assembled \(Parker & Lin 2004\): \(Z_s \+ Z_r\) / N = 118/3 is not an integer"),
    (_set(["planets", "angles_deg"], [0.0, 100.0, 240.0]), r"\(Z_s \+ Z_r\) psi / 360 deg = 33\.3333 .*planet 2"),
    (_set(["planets", "angles_deg"], [0.0, 240.0, 120.0]), r"planets\.angles_deg must be 3 increasing angles"),
    (_set(["planets", "angles_deg"], [0.0, 30.0, 180.0]), r"planets 1 and 2 are 30 deg apart, so their tip circles"),
    (_fix_carrier_too, r"exactly one of sun, ring and carrier must be fixed \(fixed: true\), got ring, carrier"),
    (_unfix_ring, r"exactly one of sun, ring and carrier must be fixed \(fixed: true\), got none"),
    (_set(["ring", "shaft"], "sun_shaft"), r"ring\.shaft: a fixed ring is held by the housing, not on a shaft"),
    (_pop(["ring", "support"]), r"planetary_stages\[0\]\.ring\.support is required"),
    (_set(["ring", "support", "ktz_n_m_per_rad"], 0.0), r"ring\.support\.ktz_n_m_per_rad must be > 0, got 0\.0"),
    (_set(["carrier", "shaft"], "nowhere"), r"carrier\.shaft refers to unknown shaft 'nowhere'"),
    (_set(["carrier", "node"], 9), r"carrier\.node must be in 0\.\.4 for shaft 'carrier_shaft', got 9"),
    (_set(["carrier", "housing_point"], "p"), r"carrier\.housing_point is for a fixed member"),
    (_set(["helix_angle_deg"], 10.0), r"planetary_stages\[0\]\.sun_hand is required"),
    (_set(["sun_hand"], "left"), r"sun_hand must be 'spur' exactly when helix_angle_deg is 0, got 'left'"),
    (_set(["sun_planet_mesh", "stiffness_n_per_m"], -1.0), r"sun_planet_mesh\.stiffness_n_per_m must be > 0"),
    (_pop(["ring_planet_mesh"]), r"planetary_stages\[0\]\.ring_planet_mesh is required"),
    (_set(["planets", "bearing", "tilt_n_m_per_rad"], "stiff"), r"planets\.bearing\.tilt_n_m_per_rad must be a number"),
    (_set(["planets", "spin"], 1), r"planetary_stages\[0\]\.planets\.spin is not a known key"),
    (_set(["material"], "bronze"), r"material refers to unknown material 'bronze'"),
    (_set(["ring", "addendum_coefficient"], 1.0), r"involute interference: the ring's tip reaches the planet below"),
    (_set(["sun", "bore_diameter_m"], 0.2), r"sun\.bore_diameter_m must be smaller than the sun's pitch diameter"),
    (_set(["name"], "sun_shaft"), r"planetary_stages\[0\]\.name 'sun_shaft' is already used"),
]


@pytest.mark.parametrize(("mutate", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_stages_are_refused_with_the_key_path(mutate, message):
    with pytest.raises(ConfigError, match=message) as info:
        config_from_dict(_with(mutate))
    assert "\n" not in str(info.value)


def test_unequally_spaced_planets_that_assemble_are_read():
    """30 + 90 teeth: a planet may sit at any multiple of 3 deg from planet 1."""
    d = rig_dict()
    d["planetary_stages"][0]["planets"]["angles_deg"] = [10.0, 133.0, 250.0]
    planets = config_from_dict(d).planetary_stages[0].planets
    assert not planets.equally_spaced
    assert [round(math.degrees(a), 9) for a in planets.angles_rad] == [10.0, 133.0, 250.0]


def test_two_turning_members_on_one_shaft_are_refused():
    d = rig_dict(fixed="carrier")
    d["planetary_stages"][0]["ring"]["shaft"] = "sun_shaft"
    d["planetary_stages"][0]["ring"]["node"] = 0
    with pytest.raises(ConfigError, match=r"the sun and the ring are both on shaft 'sun_shaft', which would lock"):
        config_from_dict(d)


def test_a_fixed_member_sits_in_an_existing_housing_point():
    d = example_dict()
    d["planetary_stages"][0]["ring"]["housing_point"] = "nowhere"
    with pytest.raises(ConfigError, match=r"ring\.housing_point 'nowhere' is not a housing point \(housing points: "
                                          r"b_in_a"):
        config_from_dict(d)
    d["housing"] = {"kind": "rigid"}     # a rigid housing is ground: any name will do
    assert config_from_dict(d).planetary_stages[0].ring.housing_point == "nowhere"


def test_a_shaft_joined_only_through_a_stage_is_connected_and_a_loose_one_is_not():
    cfg = rig_config()
    assert cfg.planetary_stages[0].fixed_member == "ring"
    d = rig_dict()
    d["shafts"].append({"name": "loose", "material": "steel", "segments": [{"length_m": 0.1,
                                                                             "outer_diameter_m": 0.03}]})
    with pytest.raises(ConfigError, match=r"shaft 'loose' is not connected to the input shaft"):
        config_from_dict(d)


def test_every_stage_key_is_in_the_rig_format_reference():
    text = (REPO_ROOT / "docs" / "rig-format.md").read_text(encoding="utf-8")
    keys = {"planetary_stages", "normal_module_m", "sun_hand", "face_width_m", "accuracy_grade", "fixed", "support",
            "housing_point", "rim_outer_diameter_m", "addendum_coefficient", "count", "angles_deg",
            "first_angle_deg", "bore_diameter_m", "radial_n_per_m", "axial_n_per_m", "tilt_n_m_per_rad",
            "radial_damping_n_s_per_m", "axial_damping_n_s_per_m", "tilt_damping_n_m_s_per_rad",
            "sun_planet_mesh", "ring_planet_mesh", "mesh_model", "tooth_stiffness", "backlash_m", "ring_sensors",
            "transfer_path", "window", "width_deg", "local_mass_kg", "rolling_elements", *SUPPORT_KEYS}
    missing = sorted(k for k in keys if f"`{k}`" not in text)
    assert not missing, missing

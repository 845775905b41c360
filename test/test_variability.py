"""The models behind a unit's variability (gear_rig/model/variability/, gear_rig/model/coupling_misalignment.py):
closed forms, limits and the draws' bounds and streams; the rig-file section's errors; hunting-tooth checks."""

import math

import numpy as np
import pytest

from gear_rig.errors import ConfigError
from gear_rig.model.config_load import load_config, parse_config
from gear_rig.model.coupling_misalignment import Misalignment, coupling_loads
from gear_rig.model.geartrain import tooth_pairing
from gear_rig.model.variability import draw_instance, draw_run
from gear_rig.model.variability.instance import TrackRunout, draw_runout
from gear_rig.model.variability.oil import (
    backlash_change_m,
    bearing_stiffness_factor,
    kinematic_viscosity_cst,
    mesh_damping_factor,
    mesh_stiffness_factor,
    walther_constants,
)
from gear_rig.model.variability.spec import OilSpec, RunoutSpec
from gear_rig.model.variability.unbalance import permissible_unbalance_kg_m, shaft_mass_kg

from rigs import REPO_ROOT, mutated, set_at, to_yaml

CM_RIG = REPO_ROOT / "config" / "cm_rig.yaml"


@pytest.fixture(scope="module")
def cm():
    from gear_rig.model.assembly import assemble
    return assemble(load_config(CM_RIG))


def test_walther_viscosity_passes_through_its_two_points_and_is_straight_in_its_coordinates():
    nu = kinematic_viscosity_cst([40.0, 100.0], 220.0, 19.4)
    np.testing.assert_allclose(nu, [220.0, 19.4], rtol=1e-12)
    a, b = walther_constants(220.0, 19.4)
    t = np.linspace(0.0, 120.0, 13)
    y = np.log10(np.log10(kinematic_viscosity_cst(t, 220.0, 19.4) + 0.7))
    np.testing.assert_allclose(y, a - b * np.log10(t + 273.15), rtol=1e-12)
    assert np.all(np.diff(kinematic_viscosity_cst(t)) < 0)


def test_oil_temperature_effects_are_one_at_the_reference_and_go_the_stated_ways():
    oil = OilSpec()
    assert mesh_damping_factor(oil.reference_c, oil) == pytest.approx(1.0, abs=1e-12)
    assert mesh_damping_factor(20.0, oil) > 1.0 > mesh_damping_factor(60.0, oil)
    # c ~ nu^n: the ratio of two temperatures is the viscosity ratio to the n
    ratio = kinematic_viscosity_cst(20.0) / kinematic_viscosity_cst(60.0)
    assert mesh_damping_factor(20.0, oil) / mesh_damping_factor(60.0, oil) == pytest.approx(ratio ** 0.3, rel=1e-12)
    assert mesh_stiffness_factor(50.0, 40.0) == pytest.approx(1 - 10 * 3.3e-4, rel=1e-12)
    # a cast-iron housing grows less than the steel gears: warmer = less backlash, 2 a sin(alpha) d(alpha) dT
    db = backlash_change_m(60.0, 40.0, 0.1, math.radians(20.0))
    assert db == pytest.approx(2 * 0.1 * math.sin(math.radians(20.0)) * (10.5e-6 - 11.5e-6) * 20.0, rel=1e-12)


def test_a_bearing_with_less_clearance_is_stiffer(cm):
    g = cm.config.bearings[0].rolling_elements
    assert bearing_stiffness_factor(g, g.radial_clearance_m, 2000.0) == pytest.approx(1.0, rel=1e-12)
    f = [bearing_stiffness_factor(g, c * g.radial_clearance_m, 2000.0) for c in (0.5, 1.0, 1.5)]
    assert f[0] > f[1] > f[2] > 0.5


def test_iso_21940_permissible_unbalance_in_the_standards_units():
    # U_per [g mm] = 9549 G m / n (G mm/s, m kg, n rpm): 9549 = 60000 / (2 pi)
    for grade, mass, rpm in ((6.3, 12.0, 3000.0), (2.5, 0.8, 12000.0)):
        u = permissible_unbalance_kg_m(grade, mass, rpm * 2 * math.pi / 60) * 1e6
        assert u == pytest.approx(9549.3 * grade * mass / rpm, rel=1e-4)


def test_residual_unbalance_stays_within_its_grade_and_is_the_instances(cm):
    cfg, ratio = cm.config, dict(cm.train.speed_ratio)
    spec = cfg.variability.balance
    draws = [draw_instance(cfg, ratio, seed).unbalance for seed in range(40)]
    assert draws[0] == draw_instance(cfg, ratio, 0).unbalance
    assert draws[0] != draws[1]
    for shaft in cfg.shafts:
        own = [b for b in cfg.rigid_bodies if b.shaft == shaft.name]
        mass = shaft_mass_kg(shaft) + sum(b.mass_kg for b in own)
        u_per = permissible_unbalance_kg_m(spec.grade_mm_s, mass, spec.speed_rpm * RPM * abs(ratio[shaft.name]))
        totals = np.array([sum(r.unbalance_kg_m for r in d if r.body in {b.name for b in own}) for d in draws])
        assert np.all(totals <= u_per * (1 + 1e-12)) and np.all(totals >= spec.fraction_low * u_per * (1 - 1e-12))
        # a rotor's residual is static, on its heaviest body
        assert [r.body for r in draws[0] if r.body in {b.name for b in own}] == [max(own, key=lambda b: b.mass_kg).name]
    phases = np.array([r.phase_rad for d in draws for r in d])
    assert abs(np.mean(np.exp(1j * phases))) < 0.25       # no preferred angle


RPM = 2 * math.pi / 60


def test_runout_meets_api_670_and_a_round_eccentric_track_reads_as_a_forward_orbit(cm):
    rng = np.random.default_rng(5)
    spec = RunoutSpec(6e-6, 0.4)
    ptp = [draw_runout(spec, rng).peak_to_peak_m() for _ in range(50)]
    assert 0.3 * 6e-6 * (1 - 1e-3) <= min(ptp) and max(ptp) <= 6e-6 * (1 + 1e-9)
    # the probes' reading of a track that is a pure 1x eccentricity e at track angle beta
    from gear_rig.engine.base.types import default_sensors
    from gear_rig.engine.sensors.runout import ProbeRunout
    e, beta = 2e-6, 0.7
    track = TrackRunout((e * math.cos(beta),), (e * math.sin(beta),))
    specs = [s for s in default_sensors(cm) if s.name == "prox_b1a"]
    rows = [s for s in specs for _ in s.directions]
    runout = ProbeRunout(cm, rows, [s.name for s in cm.config.shafts], {"b1a": track})
    phi = np.linspace(0.0, 2 * math.pi, 17, endpoint=False)
    out = runout.values(phi[:, None] * np.ones(3), np.empty((len(phi), 2)))
    # (the look-up table's linear interpolation: within (2 pi / 1024)^2 / 8 of the amplitude)
    np.testing.assert_allclose(out[:, 0], e * np.cos(phi + beta), atol=5e-6 * e)
    np.testing.assert_allclose(out[:, 1], e * np.sin(phi + beta), atol=5e-6 * e)


def test_coupling_loads_are_a_static_and_a_2x_part_of_the_secondary_couple():
    phi = 2 * np.pi * np.arange(64) / 64
    torque = np.full(64, 100.0)
    m = Misalignment(parallel_m=2e-4, parallel_dir_rad=0.3, flex_plane_spacing_m=0.1)
    loads = coupling_loads(m, np.cos(phi), np.sin(phi), torque)
    spec = np.fft.rfft(loads, axis=0) / 64
    beta = 2e-4 / 0.1
    moment = 100.0 * math.tan(beta) / 2
    # moments: static |M| = T tan(beta) / 2 and a 2x of the same size; nothing at 1x or above 2x
    np.testing.assert_allclose(np.hypot(spec[0, 2].real, spec[0, 3].real), moment, rtol=1e-12)
    assert 2 * np.hypot(abs(spec[2, 2]), abs(spec[2, 3])) / math.sqrt(2) == pytest.approx(moment, rel=1e-12)
    others = np.delete(np.abs(spec), [0, 2], axis=0)
    assert others.max() < 1e-12 * moment
    # parallel misalignment: both flex planes alike, the spacer's shear is 2 M / L
    assert np.hypot(spec[0, 0].real, spec[0, 1].real) == pytest.approx(2 * moment / 0.1, rel=1e-12)
    # linear in the torque, zero without misalignment
    np.testing.assert_allclose(coupling_loads(m, np.cos(phi), np.sin(phi), 2 * torque), 2 * loads, rtol=1e-12)
    assert not np.any(coupling_loads(Misalignment(), np.cos(phi), np.sin(phi), torque))


def test_run_conditions_are_functions_of_time_with_their_stated_spread(cm):
    v = cm.config.variability
    runs = [draw_run(v, seed) for seed in range(400)]
    assert draw_run(v, 3) == runs[3] and runs[3] != runs[4]
    t = np.array([0.0, 1.0, 10.0])
    np.testing.assert_array_equal(runs[3].speed_factor(t), runs[3].speed_factor(t))
    starts = np.array([r.oil_temperature_c(0.0) for r in runs])
    assert abs(starts.mean() - v.oil.start_mean_c) < 1.5
    assert starts.std() == pytest.approx(math.hypot(v.oil.start_sd_c, v.oil.wander_rms_k), rel=0.15)
    # warms towards its equilibrium with the stated time constant
    r = runs[0]
    far = r.oil_temperature_c(20 * v.oil.warm_time_constant_s) - r.oil_wander(20 * v.oil.warm_time_constant_s)
    assert far == pytest.approx(r.oil_equilibrium_c, abs=1e-6)
    offsets = np.array([r.load_factor(0.0) for r in runs]) - 1.0
    expect = math.hypot(v.set_points.load_offset_rms, v.set_points.load_wander_rms)
    assert offsets.std() == pytest.approx(expect, rel=0.15)


def test_the_paper_rig_has_no_variability_and_the_cm_rig_hunting_teeth():
    paper = load_config(REPO_ROOT / "config" / "three_shaft_rig.yaml")
    assert paper.variability is None
    assert draw_instance(paper, {}, 3).unbalance == () and draw_run(None, 3).oil_start_c is None
    assert [p.common_factor for p in tooth_pairing(paper)] == [23, 21]
    cm = load_config(CM_RIG)
    assert [p.hunting for p in tooth_pairing(cm)] == [True, True]
    assert [p.hunting_period_pairs for p in tooth_pairing(cm)] == [22 * 47, 23 * 61]


@pytest.mark.parametrize("mutation, message", [
    (set_at(["meshes", 0, "hunting_tooth"], True), "common factor 23"),
    (set_at(["variability"], {"balance": {"grade": "G7x", "speed_rpm": 3000}}), "ISO 21940-11 grade"),
    (set_at(["variability"], {"coupling": {"parallel_tolerance_mm": 0.05, "angular_tolerance_mrad": 0.5,
                                            "flex_plane_spacing_m": 0.1}}), "needs drive.kind: motor"),
    (set_at(["variability"], {"oil": {"viscosity_40_cst": 100, "viscosity_100_cst": 200}}), "viscosity_100_cst"),
    (set_at(["variability"], {"probe_runout": {"max_total_um": 6, "colour": 1}}), "probe_runout.colour"),
])
def test_bad_variability_and_hunting_keys_are_one_line_errors(mutation, message):
    with pytest.raises(ConfigError, match=message) as info:
        parse_config(to_yaml(mutated(mutation)))
    assert "\n" not in str(info.value)

"""Forced response: Jeffcott closed form, direct vs modal superposition, linearity, peaks at critical speeds."""

import dataclasses
import math

import numpy as np
import pytest

from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.response import find_peaks, forced_response, gear_amplitudes_m, mesh_force_peaks, orbit
from gear_rig.model.assembly import assemble
from gear_rig.model.config import TEHarmonic
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG, bearing, config_from_dict, single_shaft_dict, unexcited_dict

E, L, D, MASS, ECC, ZETA = 2.1e11, 1.0, 0.05, 10.0, 1e-5, 0.05
K_JEFF = 48.0 * E * (math.pi * D**4 / 64.0) / L**3
W_N = math.sqrt(K_JEFF / MASS)


def jeffcott_model(zeta=ZETA, eccentricity=ECC):
    c = 2.0 * zeta * math.sqrt(K_JEFF * MASS)
    d = single_shaft_dict(length_m=L, outer_diameter_m=D, elements=20, shear=False, rotary_inertia=False,
                          material={"youngs_modulus_pa": E, "poisson_ratio": 0.3, "density_kg_per_m3": 1.0},
                          bearings=[bearing("left", 0, 1e13, kzz_n_per_m=1e9), bearing("right", 20, 1e13),
                                    bearing("damper", 10, 1.0, cxx_n_s_per_m=c, cyy_n_s_per_m=c)],
                          disks=[{"name": "disk", "shaft": "rotor", "node": 10, "mass_kg": MASS,
                                  "polar_inertia_kg_m2": 0.05, "eccentricity_m": eccentricity}])
    return assemble(config_from_dict(d))


def te_model(ecc_scale=1.0, te_scale=1.0):
    cfg = load_config(DEFAULT_RIG)
    meshes = tuple(dataclasses.replace(m, transmission_error=(TEHarmonic(1, 1e-6 * te_scale, 0.0),),
                                       stiffness_ratio_pp=0.2 * te_scale, mesh_model="linear") for m in cfg.meshes)
    gears = tuple(dataclasses.replace(g, eccentricity_m=g.eccentricity_m * ecc_scale) for g in cfg.gears)
    return assemble(dataclasses.replace(cfg, meshes=meshes, gears=gears))


@pytest.fixture(scope="module")
def rig():
    return te_model()


def rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("method", ["direct", "reduced", "modal"])
def test_jeffcott_matches_closed_form(method):
    model = jeffcott_model()
    r = np.linspace(0.3, 2.0, 35)
    res = forced_response(model, r * W_N, "unbalance", method)
    x = gear_amplitudes_m(model, res, "disk")["x"]
    exact = ECC * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * ZETA * r) ** 2)
    assert np.allclose(x, exact, rtol=0.01)
    assert np.allclose(gear_amplitudes_m(model, res, "disk")["y"], exact, rtol=0.01)


def test_modal_superposition_with_all_modes_equals_direct(rig):
    speeds = np.array([150.0, 400.0, 900.0])
    direct = forced_response(rig, speeds, "both", "direct", load_torque_n_m=100.0)
    modal = forced_response(rig, speeds, "both", "modal", load_torque_n_m=100.0)
    assert rel(modal.displacement, direct.displacement) < 1e-6
    assert rel(modal.mesh_force, direct.mesh_force) < 1e-6


def test_modal_superposition_converges_as_modes_are_added(rig):
    speeds = np.array([200.0, 600.0])
    direct = forced_response(rig, speeds, "both", "direct")
    errors = [rel(forced_response(rig, speeds, "both", "modal", n_modes=k, basis_size=rig.n_dof).displacement,
                  direct.displacement) for k in (10, 20, 40, 80)]
    assert all(a > b for a, b in zip(errors, errors[1:], strict=False))
    assert errors[-1] < 1e-3


MOTOR_RIG = DEFAULT_RIG.parent / "motor_rig.yaml"
# the reduced solver's stated accuracy against 'direct' (module doc of gear_rig.analysis.response), each curve
# relative to its own peak over 100-10000 rpm: measured 2.5e-10 / 1.5e-6 / 8e-7 (unbalance) and 3.4e-6 / 4.8e-5 /
# 4.9e-6 (TE) for mesh force / gear / housing on the default rig, likewise on the motor rig
REDUCED_TOLERANCE = {"mesh force": 1e-5, "gear": 1e-4, "housing": 1e-5}


@pytest.fixture(scope="module", params=["default", "motor"])
def full_rig(request):
    return assemble(load_config(DEFAULT_RIG if request.param == "default" else MOTOR_RIG))


@pytest.mark.parametrize("excitation, rigid_body", [("unbalance", "free"), ("te", "free"), ("unbalance", "prescribed")])
def test_reduced_solver_equals_direct_over_the_whole_speed_range(full_rig, excitation, rigid_body):
    """Issue 20 item 1: 'reduced' (Ritz basis with static correction) against 'direct' at 25 speeds over 100-10000
    rpm, every harmonic, the mesh forces and every gear's and housing point's amplitude in x, y and z. The former
    residual correction (stiffness-proportional damping only) put the eccentric-gear mesh force 3.3-7.2 % off and
    gear axial amplitudes up to 24 %."""
    model = full_rig
    speeds = np.linspace(100.0, 10000.0, 25) * 2 * np.pi / 60
    kw = dict(load_torque_n_m=100.0, rigid_body=rigid_body, parametric=False)   # the time-invariant solvers
    direct = forced_response(model, speeds, excitation, "direct", **kw)
    fast = forced_response(model, speeds, excitation, "reduced", **kw)
    assert fast.harmonic_names == direct.harmonic_names and len(direct.harmonic_names) >= 2

    def err(a, b):
        return np.abs(a - b).max() / np.abs(b).max()

    for k in range(direct.mesh_force.shape[2]):
        assert err(fast.mesh_force[:, :, k], direct.mesh_force[:, :, k]) < REDUCED_TOLERANCE["mesh force"]
    for body in model.config.rigid_bodies:
        for dof in model.gear_dofs(body.name)[:3]:
            assert err(fast.displacement[:, :, dof], direct.displacement[:, :, dof]) < REDUCED_TOLERANCE["gear"]
    assert model.housing_points
    for point in model.housing_points:
        P = model.point_matrix(point)
        for i in range(3):
            got, want = fast.displacement @ P[i], direct.displacement @ P[i]
            assert err(got, want) < REDUCED_TOLERANCE["housing"], (point, i)


def test_linearity_in_eccentricity():
    speeds = np.linspace(100.0, 1000.0, 9)
    a = forced_response(te_model(1.0, 0.0), speeds, "unbalance", "direct")
    b = forced_response(te_model(2.0, 0.0), speeds, "unbalance", "direct")
    assert np.allclose(b.displacement, 2.0 * a.displacement, rtol=1e-9, atol=0)
    assert np.allclose(b.mesh_force, 2.0 * a.mesh_force, rtol=1e-9, atol=0)


def test_unbalance_force_scales_with_speed_squared():
    model = jeffcott_model()
    # well below resonance the response is quasi-static: x = m e w^2 / k, so it quadruples with twice the speed
    x = gear_amplitudes_m(model, forced_response(model, [5.0, 10.0], "unbalance", "direct"), "disk")["x"]
    assert x[1] / x[0] == pytest.approx(4.0, rel=1e-3)
    assert x[0] == pytest.approx(MASS * ECC * 25.0 / K_JEFF, rel=1e-3)


def test_zero_excitation_gives_exactly_zero():
    model = assemble(config_from_dict(unexcited_dict()))
    res = forced_response(model, [100.0, 200.0], "both", "direct", load_torque_n_m=100.0)
    assert res.displacement.size == 0 or not np.any(res.displacement)
    assert not np.any(res.mesh_force_amplitude_n())
    assert mesh_force_peaks(model, res) == ()


def test_unbalance_peak_sits_at_the_campbell_critical_speed():
    model = jeffcott_model(zeta=0.01)
    speeds = np.linspace(0.5 * W_N, 1.5 * W_N, 201)
    res = forced_response(model, speeds, "unbalance", "direct")
    x = gear_amplitudes_m(model, res, "disk")["x"]
    peaks = find_peaks(model, res, x, np.abs(res.displacement[:, :, model.gear_dofs("disk")[0]]), "disk")
    crit = [c for c in campbell(model, speeds[::20], n_modes=2).critical_speeds if c.excitation == "rotor 1x"]
    assert len(peaks) == 1 and crit
    step = speeds[1] - speeds[0]
    assert min(abs(peaks[0].input_speed_rad_s - c.input_speed_rad_s) for c in crit) <= step
    assert peaks[0].frequency_hz == pytest.approx(W_N / (2 * math.pi), rel=0.01)


def test_gear_and_disk_amplitude_peaks_sit_at_the_modes():
    """The Jeffcott rotor has no mesh: its peaks come from the disk's amplitude (curves disk.x, disk.y; the axial
    curve is zero and skipped). On the default rig body peaks match modes like the mesh-force peaks do."""
    from gear_rig.analysis.response import amplitude_peaks, response_peaks
    model = jeffcott_model(zeta=0.01)
    res = forced_response(model, np.linspace(0.5 * W_N, 1.5 * W_N, 101), "unbalance", "direct")
    peaks = response_peaks(model, res)
    assert sorted(p.curve for p in peaks) == ["disk.x", "disk.y"]
    for p in peaks:
        assert p.unit == "m" and p.frequency_hz == pytest.approx(W_N / (2 * math.pi), rel=0.01)
        assert p.amplitude == pytest.approx(ECC / (2 * 0.01), rel=0.05)   # Jeffcott peak e / (2 zeta)
    speeds = np.linspace(100.0, 1000.0, 120) * 2 * math.pi / 60 * 6
    te = te_model()
    body = amplitude_peaks(te, forced_response(te, speeds, "te", load_torque_n_m=100.0))
    assert {p.curve.partition(".")[0] for p in body} >= {"gear1", "gear2", "gear3", "gear4"}
    for p in body:
        assert abs(p.excitation_hz - p.frequency_hz) < 0.05 * p.frequency_hz


def test_te_peaks_match_modes_and_orbit_closes(rig):
    speeds = np.linspace(100.0, 1000.0, 200) * 2 * math.pi / 60 * 10
    res = forced_response(rig, speeds, "te", load_torque_n_m=100.0)
    peaks = mesh_force_peaks(rig, res)
    assert peaks
    for p in peaks:
        assert abs(p.excitation_hz - p.frequency_hz) < 0.05 * p.frequency_hz
    orb = orbit(rig, forced_response(rig, [300.0], "both"), "gear1", 0)
    assert orb.x_m[0] == pytest.approx(orb.x_m[-1], abs=1e-6 * np.max(np.abs(orb.x_m)))

"""Analyses of a rig with a housing: mode names, Campbell, forced response at housing points, Rayleigh damping's
meaning, the ISO 1x housing velocity of the default rig, and the seed's studies on the rigid housing."""

import math

import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.balance import permissible_unbalance_kg_m, rotor_mass_kg, with_balance_grade
from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.analysis.response import forced_response, point_displacement, point_velocity_rms_m_s
from gear_rig.analysis.studies import damping_levels, stiffness_sweep, working_conditions
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.dofmap import HOUSING
from gear_rig.model.housing import rigid_housing
from gear_rig.model.housing.matrices import housing_matrices
from gear_rig.model.rigid import elastic_modes, rigid_body_modes

from housing_rigs import modal_dict
from rigs import DEFAULT_RIG, config_from_dict, default_dict, rpm_to_rad_s

CHECK_RPM = 3000.0


@pytest.fixture(scope="module")
def cfg():
    return load_config(DEFAULT_RIG)


@pytest.fixture(scope="module")
def model(cfg):
    return assemble(cfg)


@pytest.fixture(scope="module")
def grounded(cfg):
    return assemble(rigid_housing(cfg))


# -- modes -----------------------------------------------------------------------------------------------------------

def test_mount_modes_are_named_housing_modes_and_casing_modes_lie_in_1_to_10_khz(model):
    res = modal_analysis(model, 0.0, 40)
    hm = model.housing
    alone = np.sqrt(scipy.linalg.eigh(hm.K, hm.M, eigvals_only=True)) / (2 * np.pi)
    assert 40.0 <= alone[0] and alone[5] <= 200.0 and 1000.0 <= alone[6] and alone[-1] <= 10_000.0
    assert res.dominant_shafts[:6] == (HOUSING,) * 6 and res.whirls[:6] == ("none",) * 6
    assert 40.0 <= res.frequencies_hz[0] and res.frequencies_hz[5] < 200.0 < res.frequencies_hz[6]
    assert "housing" in res.kinds and all("housing" in c for c in res.couplings[:6])
    assert res.dominant_shafts[6] != HOUSING        # then the shaft modes, coupled to the housing


def test_housing_mode_damping_is_the_housings_own_when_the_bearings_are_soft():
    """Rayleigh damping is the shaft part's: with 1 N/m bearings (and stiffness-proportional Rayleigh damping: the
    mass-proportional term is a damper alpha m between each shaft mass and where it would sit in the housing, which
    soft bearings do not make small) the housing's modes keep the damping of the housing alone (its damped
    eigenproblem), and a modal housing's modes exactly their given ratios."""
    for d in (default_dict(), modal_dict(frequencies_hz=(1500.0, 3200.0), zetas=(0.02, 0.035))):
        d["damping"] = {"alpha_per_s": 0.0, "beta_s": 2e-5}
        for b in d["bearings"]:
            b["kxx_n_per_m"] = b["kyy_n_per_m"] = 1.0
            b.pop("kzz_n_per_m", None)
        m = assemble(config_from_dict(d))
        hm = m.housing
        n = hm.n_dof
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(hm.M, hm.K), -np.linalg.solve(hm.M, hm.C)]])
        s = np.linalg.eigvals(A)
        s = s[s.imag > 0]
        res = modal_analysis(m, 0.0, 60, "full")
        for root in s:
            k = np.argmin(np.abs(res.eigenvalues - root))
            assert res.eigenvalues[k] == pytest.approx(root, rel=2e-6)   # 1 N/m bearings shift it ~1e-6
            assert res.kinds[k] == "housing"
        if d["housing"]["kind"] == "modal":
            np.testing.assert_allclose(np.sort(-s.real / np.abs(s)), [0.02, 0.035], rtol=1e-12)


def test_rayleigh_damping_does_not_damp_the_rotors_riding_on_the_housing(model):
    """Everything translating together in x strains no shaft, bearing or mesh and moves no shaft relative to the
    housing: the only damping it meets is the mounts' (the default rig's bearings have no dampers). The rigid-body
    rotation of the train is not coupled to the elastic modes by C, so the free and prescribed forced responses
    agree (as for a grounded rig)."""
    u = np.zeros(model.n_dof)
    u[np.concatenate([model.dofs.shaft_dofs(s.name)[0::6] for s in model.config.shafts])] = 1.0
    u[model.dofs.housing_dofs()[0::6]] = 1.0
    mounts = sum(np.asarray(mt.damping)[0, 0] for mt in model.config.housing.mounts)
    assert u @ model.C @ u == pytest.approx(mounts, rel=1e-9)
    N = rigid_body_modes(model)
    _, phi = elastic_modes(model, 40)
    coupling = np.abs(N.T @ model.C @ phi)
    assert np.max(coupling) < 1e-9 * np.max(np.abs(phi.T @ model.C @ phi)), np.max(coupling)
    speeds = rpm_to_rad_s(np.array([1500.0, 3000.0]))
    free = forced_response(model, speeds, "unbalance", "direct")
    prescribed = forced_response(model, speeds, "unbalance", "direct", rigid_body="prescribed")
    np.testing.assert_allclose(prescribed.displacement, free.displacement, rtol=0,
                               atol=1e-9 * np.max(np.abs(free.displacement)))


def test_campbell_housing_curves_stay_flat_and_1x_crosses_the_mount_modes(model):
    speeds = rpm_to_rad_s(np.linspace(0.0, 6000.0, 13))
    res = campbell(model, speeds, n_modes=8)
    f = res.frequencies_hz
    for m in range(6):   # mount modes: no gyroscopics on the housing, the rotors' inside it are small
        assert np.ptp(f[:, m]) < 0.02 * f[0, m], (m, f[:, m])
    lowest = f[0, 0]
    crossings = [c for c in res.critical_speeds if c.excitation == "shaft1 1x" and c.mode == 0]
    assert crossings, res.critical_speeds
    assert crossings[0].input_speed_rad_s * 60 / (2 * math.pi) == pytest.approx(60 * lowest, rel=0.02)


# -- forced response at housing points ------------------------------------------------------------------------------

def test_reduced_and_modal_responses_at_housing_points_match_the_direct_solution(model):
    """The time-invariant solvers (each mesh at its mean stiffness: parametric=False): 'modal' with all modes equals
    'direct' to round-off; 'reduced' (the Ritz basis with static correction) within 1e-5 here (was 1 % with the
    quasi-static residual)."""
    speeds = rpm_to_rad_s(np.linspace(600.0, 6000.0, 28))
    direct = forced_response(model, speeds, "unbalance", "direct", parametric=False)
    for method, tol in (("reduced", 1e-5), ("modal", 1e-7)):
        other = forced_response(model, speeds, "unbalance", method, parametric=False)
        for p in ("b1a", "b3b", "foot2"):
            want = point_displacement(model, direct, p)
            got = point_displacement(model, other, p)
            assert np.max(np.abs(got - want)) < tol * np.max(np.abs(want)), (method, p)


def test_housing_velocity_peaks_where_1x_crosses_a_mount_mode(model):
    rpm = np.linspace(1500.0, 3500.0, 201)
    res = forced_response(model, rpm_to_rad_s(rpm), "unbalance", "direct")
    v = point_velocity_rms_m_s(model, res, "b1b")[:, 0]
    peak_rpm = rpm[np.argmax(v)]
    modes = undamped_basis(model, 10)
    f_mount = np.sqrt(modes.omega2[modes.rigid_body_modes:modes.rigid_body_modes + 6]) / (2 * np.pi)
    assert np.min(np.abs(peak_rpm / 60.0 - f_mount)) < 0.05 * peak_rpm / 60.0, (peak_rpm, f_mount)
    assert v.max() > 5 * v[0]


def test_a_rigid_housing_does_not_move(grounded):
    res = forced_response(grounded, rpm_to_rad_s(np.array([3000.0])), "unbalance", "direct")
    assert not np.any(point_velocity_rms_m_s(grounded, res, "b1a"))
    assert np.any(point_displacement(grounded, res, "gear1"))


# -- the ISO level of the default housing ----------------------------------------------------------------------------

def test_balance_grade_sets_each_rotors_permissible_unbalance(cfg, model):
    speed = rpm_to_rad_s(CHECK_RPM)
    balanced = with_balance_grade(cfg, 6.3, speed)
    U = permissible_unbalance_kg_m(cfg, 6.3, speed)
    for s in cfg.shafts:
        d = model.dofs.shaft_dofs(s.name)
        u = np.zeros(model.n_dof)
        u[d[0::6]] = 1.0
        assert rotor_mass_kg(cfg, s.name) == pytest.approx(u @ model.M @ u, rel=1e-9)   # from the mass matrix
        omega = abs(model.train.speed_ratio[s.name]) * speed
        assert U[s.name] == pytest.approx(6.3e-3 * rotor_mass_kg(cfg, s.name) / omega, rel=1e-12)
        bodies = [b for b in balanced.rigid_bodies if b.shaft == s.name]
        assert sum(b.mass_kg * b.eccentricity_m for b in bodies) == pytest.approx(U[s.name], rel=1e-12)
    with pytest.raises(ValueError, match="non-zero"):
        permissible_unbalance_kg_m(cfg, 6.3, 0.0)


def test_g63_unbalance_gives_an_iso_20816_healthy_housing_velocity_at_3000_rpm(cfg):
    """ISO 21940-11 grade G6.3 at 3000 rpm on every rotor: the 1x velocity at the bearing housing points, RMS over
    the three shafts' 1x lines, is in the 1-3 mm/s an ISO 20816-1 healthy machine shows (scripts/
    housing_calibration.py prints the numbers). The 1x lines alone: the meshes at their mean stiffness
    (parametric=False; the time-varying meshes add sidebands of the mesh harmonics, not 1x)."""
    speed = rpm_to_rad_s(CHECK_RPM)
    balanced = assemble(with_balance_grade(cfg, 6.3, speed))
    res = forced_response(balanced, [speed], "unbalance", "direct", mesh_eccentricity=False, parametric=False)
    radial = np.array([point_velocity_rms_m_s(balanced, res, b.name)[0, :2] for b in cfg.bearings])
    assert 1e-3 <= radial.max() <= 3e-3, radial
    assert radial.min() > 0.1e-3
    grounded = assemble(rigid_housing(with_balance_grade(cfg, 6.3, speed)))
    res = forced_response(grounded, [speed], "unbalance", "direct", parametric=False)
    shaft_v = [point_velocity_rms_m_s(grounded, res, f"{b.shaft}:{b.node}")[0, :2].max() for b in cfg.bearings]
    assert max(shaft_v) < 1e-5   # on rigid ground even the bearings' shaft nodes move < 0.01 mm/s (issue 10)


# -- the seed's studies run on the rigid housing -----------------------------------------------------------------------

def test_studies_give_the_same_results_with_or_without_the_housing(model, grounded):
    a, b = working_conditions(model, 3, conditions=(1, 3, 7)), working_conditions(grounded, 3, conditions=(1, 3, 7))
    assert a == b
    ks = np.geomspace(1e7, 1e9, 3)
    assert np.array_equal(stiffness_sweep(model, ks), stiffness_sweep(grounded, ks))
    assert np.array_equal(damping_levels(model, (1.0, 10.0)), damping_levels(grounded, (1.0, 10.0)))
    paper = np.array([808.33, 1345.6, 1468.0])
    assert np.all(np.abs(np.array(a[1].frequencies_hz) / paper - 1) < 0.05)
    assert modal_analysis(model, 0.0, 1).frequencies_hz[0] < 100.0   # the housing model itself is another rig


def test_housing_matrices_of_a_rigid_housing_are_none(cfg):
    assert housing_matrices(rigid_housing(cfg).housing) is None

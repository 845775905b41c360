"""The housing in the model: a rigid housing is exactly the old model; housing DOFs, points and their API; closed
forms of lumped housings; a modal housing against the lumped one it came from; the stiff and soft limits."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.analysis.response import forced_response
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.dofmap import HOUSING
from gear_rig.model.elements.bearing import bearing_stiffness
from gear_rig.model.housing import rigid_housing
from gear_rig.model.housing.matrices import housing_matrices
from gear_rig.model.rigid import rigid_body_modes

from housing_rigs import (
    BODY_INERTIA_KG_M2,
    BODY_MASS_KG,
    modal_dict,
    rotor_in_box_dict,
    rotor_mass_kg,
    two_mass_hz,
)
from rigs import DEFAULT_RIG, config_from_dict, default_dict, linear_dict

REFERENCE = Path(__file__).parent / "data" / "grounded_reference_183406a.npz"
MATRICES = ("M", "K", "C", "G", "mesh_vectors")


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


@pytest.fixture(scope="module")
def grounded():
    return assemble(rigid_housing(load_config(DEFAULT_RIG)))


def _undamped_hz(model, count):
    b = undamped_basis(model, count + 8)
    return np.sqrt(b.omega2[b.rigid_body_modes:b.rigid_body_modes + count]) / (2 * np.pi)


def _eigen_condition(model, count):
    """Componentwise condition number of each of the lowest `count` elastic w^2 of K u = w^2 M u:
    (|u|^T |K| |u| / w^2 + |u|^T |M| |u|) with u M-normalised."""
    b = undamped_basis(model, count + 8)
    r = b.rigid_body_modes
    u, w2 = np.abs(b.shapes[:, r:r + count]), b.omega2[r:r + count]
    return np.einsum("ij,ij->j", u, np.abs(model.K) @ u) / w2 + np.einsum("ij,ij->j", u, np.abs(model.M) @ u)


# -- a rigid housing is the model without a housing, bit for bit -------------------------------------------------------

def test_rigid_housing_no_housing_section_and_rigid_override_give_identical_matrices(grounded):
    d = default_dict()
    d.pop("housing")
    without = assemble(config_from_dict(d))
    d["housing"] = {"kind": "rigid"}
    rigid = assemble(config_from_dict(d))
    for m in (rigid, grounded):
        assert m.n_dof == without.n_dof == 6 * sum(s.n_nodes for s in m.config.shafts)
        assert m.housing is None and m.housing_points == ()
        for name in MATRICES:
            assert np.array_equal(getattr(m, name), getattr(without, name)), name
        assert (m.rayleigh_alpha_per_s, m.rayleigh_beta_s) == (without.rayleigh_alpha_per_s, without.rayleigh_beta_s)
    a, b = modal_analysis(grounded, 500.0, 20), modal_analysis(without, 500.0, 20)
    assert np.array_equal(a.eigenvalues, b.eigenvalues) and a.kinds == b.kinds and a.whirls == b.whirls


@pytest.mark.parametrize("housing", [None, {"kind": "rigid"}])
def test_grounded_rig_reproduces_the_model_before_the_housing(housing):
    """test/data/grounded_reference_183406a.npz holds the linear rig's matrices and analyses computed by the code
    before the housing existed (commit 183406a, scripts/make_grounded_reference.py). M, K, G and the mesh vectors
    are elementwise arithmetic and must match bit for bit; C, alpha, beta and the analyses go through LAPACK (the
    Rayleigh fit's eigen-solution), whose last bits may differ between machines, so they get 1e-12. C differs by the
    intended change of issue 20 (alpha off the rigid rotation), which the test applies to the reference."""
    d = linear_dict()
    if housing is not None:
        d["housing"] = housing
    m = assemble(config_from_dict(d))
    ref = np.load(REFERENCE)
    for name in ("M", "K", "G", "mesh_vectors"):
        assert np.array_equal(getattr(m, name), ref[name]), name
    # issue 20 item 7, the one intended change: alpha no longer damps the rigid-body rotation, alpha M -> alpha (M -
    # M N N^T M) with N the rigid-body modes (M-orthonormal); everything else, elastic damping included, is as then
    MN = m.M @ rigid_body_modes(m)
    want_C = ref["C"] - float(ref["alpha"]) * (MN @ MN.T)
    np.testing.assert_allclose(m.C, want_C, rtol=0, atol=1e-12 * np.max(np.abs(ref["C"])))
    assert m.rayleigh_alpha_per_s == pytest.approx(float(ref["alpha"]), rel=1e-12)
    assert m.rayleigh_beta_s == pytest.approx(float(ref["beta"]), rel=1e-12)
    for rpm in (0, 6000):
        r = modal_analysis(m, rpm * 2 * np.pi / 60, 20)
        np.testing.assert_allclose(r.eigenvalues, ref[f"modal_{rpm}_eigenvalues"], rtol=1e-9)
        labels = [f"{k}|{c}|{w}|{s}" for k, c, w, s in zip(r.kinds, r.couplings, r.whirls, r.dominant_shafts,
                                                                         strict=True)]
        assert labels == list(ref[f"modal_{rpm}_labels"])
    c = campbell(m, np.linspace(0, 10000, 6) * 2 * np.pi / 60, 8)
    np.testing.assert_allclose(c.frequencies_hz, ref["campbell_hz"], rtol=1e-9)
    np.testing.assert_allclose([[x.input_speed_rad_s, x.frequency_hz] for x in c.critical_speeds],
                               ref["campbell_critical"], rtol=1e-9)
    fr = forced_response(m, np.linspace(500, 12000, 24) * 2 * np.pi / 60, "both", "direct", load_torque_n_m=100.0)
    dofs = np.concatenate([m.gear_dofs(g.name)[:3] for g in m.config.gears])
    for got, want in ((fr.displacement[:, :, dofs], ref["response_gear_displacement"]),
                      (fr.mesh_force, ref["response_mesh_force"])):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.max(np.abs(want)))


def test_the_housing_does_not_change_the_rayleigh_coefficients(model, grounded):
    assert model.rayleigh_alpha_per_s == grounded.rayleigh_alpha_per_s > 0
    assert model.rayleigh_beta_s == grounded.rayleigh_beta_s > 0


# -- DOFs --------------------------------------------------------------------------------------------------------------

def test_housing_dofs_follow_the_shaft_dofs_unchanged(model, grounded):
    dofs, n_s = model.dofs, grounded.n_dof
    assert dofs.n_shaft_dof == n_s and dofs.n_dof == n_s + 18 and dofs.n_housing_dof == 18
    assert np.array_equal(dofs.housing_dofs(), np.arange(n_s, n_s + 18))
    for shaft in model.config.shafts:
        assert np.array_equal(dofs.shaft_dofs(shaft.name), grounded.dofs.shaft_dofs(shaft.name))
    for i in range(n_s):
        assert dofs.describe(i) == grounded.dofs.describe(i)
    assert dofs.describe(n_s) == (HOUSING, 0, "x") and dofs.describe(n_s + 6 + 5) == (HOUSING, 1, "theta_z")
    assert dofs.housing_labels[6 + 5] == ("wall_a", "theta_z")
    assert np.array_equal(dofs.direction_of_dof()[n_s:], np.tile(np.arange(6), 3))
    assert np.array_equal(dofs.direction_of_dof()[:n_s], grounded.dofs.direction_of_dof())
    assert dofs.group_names == ("shaft1", "shaft2", "shaft3", HOUSING)
    assert set(dofs.shaft_of_dof()[n_s:]) == {3} and np.array_equal(dofs.is_housing_dof()[n_s - 1:n_s + 1],
                                                                     [False, True])
    with pytest.raises(IndexError):
        dofs.describe(n_s + 18)
    # housing blocks: no gyroscopics, no mesh vector entries
    h = dofs.housing_dofs()
    assert not np.any(model.G[h]) and not np.any(model.G[:, h]) and not np.any(model.mesh_vectors[:, h])


def test_modal_housing_dofs_are_modal_coordinates():
    m = assemble(config_from_dict(modal_dict(frequencies_hz=(1500.0, 3200.0, 4100.0), zetas=(0.02,) * 3)))
    n_s = m.dofs.n_shaft_dof
    assert m.n_dof == n_s + 3
    assert m.dofs.describe(n_s + 2) == (HOUSING, 2, "modal") and m.dofs.housing_labels[2] == ("mode3", "modal")
    assert np.array_equal(m.dofs.direction_of_dof()[n_s:], [-1, -1, -1])
    h = np.ix_(m.dofs.housing_dofs(), m.dofs.housing_dofs())
    np.testing.assert_array_equal(m.M[h], np.eye(3))
    hm = housing_matrices(m.config.housing)
    np.testing.assert_allclose(hm.K, np.diag((2 * np.pi * np.array([1500.0, 3200.0, 4100.0])) ** 2))
    np.testing.assert_allclose(hm.C, np.diag(2 * 0.02 * 2 * np.pi * np.array([1500.0, 3200.0, 4100.0])))


# -- points and the API the engine uses --------------------------------------------------------------------------------

def test_point_matrix_is_rigid_body_motion_of_its_body(model):
    rng = np.random.default_rng(1)
    q = rng.normal(size=model.n_dof)
    body = {b.name: b for b in model.config.housing.bodies}
    for p in model.config.housing.points:
        b = body[p.body]
        k = [lab for lab, _ in model.dofs.housing_labels[::6]].index(p.body)
        u_r = q[model.dofs.n_shaft_dof + 6 * k:][:3]
        theta = q[model.dofs.n_shaft_dof + 6 * k + 3:][:3]
        expected = u_r + np.cross(theta, np.subtract(p.position_m, b.position_m))
        np.testing.assert_allclose(model.point_matrix(p.name) @ q, expected, rtol=1e-12)


def test_point_matrix_of_bearings_bodies_and_nodes(model, grounded):
    assert model.housing_points[:6] == ("b1a", "b2a", "b3a", "b1b", "b2b", "b3b")
    P = model.point_matrix("b2b")
    assert P.shape == (3, model.n_dof)
    d = model.gear_dofs("gear3")
    np.testing.assert_array_equal(model.point_matrix("gear3")[:, d[:3]], np.eye(3))
    node = model.dofs.node_dofs("shaft3", 5)
    np.testing.assert_array_equal(model.point_matrix("shaft3:5")[:, node[:3]], np.eye(3))
    assert not np.any(grounded.point_matrix("b1a"))            # a rigid housing is ground
    S, H = model.bearing_point_matrix("b3a")
    np.testing.assert_array_equal(H, model.point_matrix("b3a"))
    np.testing.assert_array_equal(S[:, model.dofs.node_dofs("shaft3", 0)[:3]], np.eye(3))
    L = model.bearing_relative_matrix("b3a")
    np.testing.assert_array_equal(L[:3], S - H)
    for bad in ("gear9", "shaft1:13", "shaft9:0", "b1"):
        with pytest.raises(ConfigError, match="is not a housing point"):
            model.point_matrix(bad)
    with pytest.raises(ConfigError, match="'gear1' is not a bearing"):
        model.bearing_point_matrix("gear1")


def test_bearings_are_the_only_shaft_housing_coupling_in_K(model):
    """K minus every bearing's L^T k L has no shaft-housing block: the bearings couple exactly through their
    relative motion (a check of the assembly by the API the engine will use for bearing faults)."""
    K = np.array(model.K)
    for b in model.config.bearings:
        L = model.bearing_relative_matrix(b.name)
        K -= L.T @ bearing_stiffness(b) @ L
    s, h = np.arange(model.dofs.n_shaft_dof), model.dofs.housing_dofs()
    assert np.max(np.abs(K[np.ix_(s, h)])) < 1e-6 and np.max(np.abs(K[np.ix_(h, s)])) < 1e-6


def test_a_bearing_force_pair_does_no_work_on_a_common_translation(model):
    """+F on the shaft node and -F on the housing point: no net work when shaft and housing translate together."""
    S, H = model.bearing_point_matrix("b2a")
    f = (S - H).T @ np.array([3.0, -2.0, 5.0])
    u = np.zeros(model.n_dof)
    u[np.concatenate([model.dofs.shaft_dofs(s.name)[0::6] for s in model.config.shafts])] = 1.0
    u[model.dofs.housing_dofs()[0::6]] = 1.0          # every body's reference point moves +x, no rotation
    assert abs(f @ u) < 1e-12
    assert f[model.dofs.index("shaft2", 0, "x")] == 3.0


# -- assembled housing: mass, rigid modes ------------------------------------------------------------------------------

def test_lumped_mass_matrix_about_any_reference_point_is_the_same_body(model):
    """Moving a body's reference point (its DOFs) while its centre of mass stays gives the same natural
    frequencies: the parallel-axis mass matrix and the point transfer matrices agree."""
    d = default_dict()
    casing = d["housing"]["bodies"][0]
    casing["centre_of_mass_m"] = list(casing["position_m"])
    casing["position_m"] = [0.3, 0.1, -0.05]
    moved = assemble(config_from_dict(d))
    f_moved, f = _undamped_hz(moved, 30), _undamped_hz(model, 30)
    # Two different matrices with the same spectrum: each solve is exact only to its own rounding. First-order
    # perturbation of K u = w^2 M u (M-normalised u) under entrywise relative perturbations eps of K and M gives
    # |d w^2| / w^2 <= eps kappa, kappa = (|u|^T |K| |u| / w^2 + |u|^T |M| |u|), the eigenvalue's componentwise
    # condition number (Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., ch. 7 and 12 for the
    # form; the parallel-axis terms and the eigen-solver each contribute a backward error of ~n eps). The
    # frequency's relative error is half that of w^2; n eps kappa is therefore the tolerance, with a factor 2.
    # Here kappa reaches 1.7e6 for the housing's rocking modes on its mounts (rotations and translations of
    # very different stiffness), so those agree to ~1e-9, the shaft modes to ~1e-13.
    kappa = np.maximum(_eigen_condition(model, 30), _eigen_condition(moved, 30))
    np.testing.assert_array_less(np.abs(f_moved - f) / f, model.n_dof * np.finfo(float).eps * kappa)
    h = np.ix_(moved.dofs.housing_dofs()[:6], moved.dofs.housing_dofs()[:6])
    assert not np.allclose(moved.M[h], model.M[h])  # the mass matrix itself changed


def test_housing_on_mounts_adds_no_rigid_body_mode(model, grounded):
    N, Ng = rigid_body_modes(model), rigid_body_modes(grounded)
    assert N.shape[1] == Ng.shape[1] == 1
    assert not np.any(N[model.dofs.housing_dofs()])
    np.testing.assert_allclose(np.abs(N[:grounded.n_dof]), np.abs(Ng), rtol=1e-12)
    assert np.linalg.norm(model.K @ N) < 1e-9 * np.linalg.norm(model.K, 2)


def test_matrices_of_a_rig_with_a_housing_are_symmetric_and_definite(model):
    for A in (model.M, model.K, model.C):
        assert np.max(np.abs(A - A.T)) < 1e-12 * np.max(np.abs(A))
    scipy.linalg.cholesky(model.M)
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    assert abs(w2[0]) < 1e-8 * w2[1] and w2[1] > 0
    assert np.min(scipy.linalg.eigh(model.C, eigvals_only=True)) > -1e-9 * np.max(np.abs(model.C))


# -- closed forms ------------------------------------------------------------------------------------------------------

def test_rigid_mass_on_mounts_with_a_rotor_in_it_gives_the_two_mass_and_single_mass_closed_forms():
    """One body on a mount at its centre of mass, a stiff rotor on two bearings that sit there: x and y are the
    two-mass chains rotor -2 k_b- body -k_mount- ground; z (no axial bearing stiffness) and the three rotations are
    sqrt(k / m) and sqrt(k_t / J) of the body alone."""
    kb, km, kt = 1e6, 4e6, 5e4
    cfg = config_from_dict(rotor_in_box_dict(kb, km, kt))
    f = _undamped_hz(assemble(cfg), 12)
    m1 = rotor_mass_kg(cfg)
    expected = [*two_mass_hz(m1, 2 * kb, BODY_MASS_KG, km), *two_mass_hz(m1, 2 * kb, BODY_MASS_KG, 1.5 * km),
                math.sqrt(2 * km / BODY_MASS_KG) / (2 * math.pi)]
    expected += [math.sqrt(k / j) / (2 * math.pi) for k, j in zip((kt, 2 * kt, 4 * kt), BODY_INERTIA_KG_M2,
                                                                            strict=True)]
    for fe in expected:
        nearest = f[np.argmin(np.abs(f - fe))]
        assert nearest == pytest.approx(fe, rel=2e-4), (fe, f)   # the rotor's bending (k_b / k_shaft ~ 2e-4)


def test_two_bodies_on_a_spring_give_the_two_mass_closed_form_when_the_bearings_are_soft():
    """A flexible housing: body B on the mount, body A on a spring to B, centres of mass, joint and mount at one
    place; 1 N/m bearings leave the housing on its own: x, y, z and the three rotations are two-mass chains."""
    d = rotor_in_box_dict(k_bearing_n_per_m=1.0)
    mA, mB, JA, JB = 3.0, 20.0, (0.02, 0.03, 0.04), (0.3, 0.4, 0.5)
    ks = (5e7, 6e7, 8e7, 2e4, 3e4, 4e4)
    km = (4e6, 6e6, 8e6, 5e4, 1e5, 2e5)
    c = [0.0, 0.0, 0.1]
    keys = ("kxx_n_per_m", "kyy_n_per_m", "kzz_n_per_m", "ktx_n_m_per_rad", "kty_n_m_per_rad", "ktz_n_m_per_rad")
    d["housing"] = {
        "kind": "lumped",
        "bodies": [{"name": "A", "mass_kg": mA, "position_m": c, "inertia_kg_m2": list(JA)},
                   {"name": "B", "mass_kg": mB, "position_m": c, "inertia_kg_m2": list(JB)}],
        "points": [{"name": "seat", "body": "A", "position_m": c}, {"name": "jB", "body": "B", "position_m": c}],
        "springs": [{"name": "s", "point_a": "seat", "point_b": "jB", **dict(zip(keys, ks, strict=True))}],
        "mounts": [{"name": "m", "point": "jB", **dict(zip(keys, km, strict=True))}],
    }
    f = np.sort(_undamped_hz(assemble(config_from_dict(d)), 40))
    inertias = (mA, mA, mA, *JA), (mB, mB, mB, *JB)
    for i in range(6):
        for fe in two_mass_hz(inertias[0][i], ks[i], inertias[1][i], km[i]):
            assert f[np.argmin(np.abs(f - fe))] == pytest.approx(fe, rel=1e-5), (i, fe)


# -- a modal housing ---------------------------------------------------------------------------------------------------

def _modal_from_lumped(d_lumped: dict, keep: int | None = None) -> dict:
    """The default rig with a modal housing made from its lumped housing's own modes (mass-normalised, at the
    bearing points, with rotations): the import from an FE model, done exactly."""
    cfg = config_from_dict(d_lumped)
    hm = housing_matrices(cfg.housing)
    w2, phi = scipy.linalg.eigh(hm.K, hm.M)
    keep = len(w2) if keep is None else keep
    d = copy.deepcopy(d_lumped)
    points = []
    for b in cfg.bearings:
        T = hm.point_rows[b.housing_point] @ phi[:, :keep]
        points.append({"name": b.housing_point, "translation_per_sqrt_kg": T[:3].T.tolist(),
                       "rotation_rad_per_m_sqrt_kg": T[3:].T.tolist()})
    d["housing"] = {"kind": "modal", "points": points,
                    "modes": [{"frequency_hz": float(np.sqrt(x) / (2 * np.pi)), "damping_ratio": 0.02}
                              for x in w2[:keep]]}
    return d


def test_modal_housing_from_the_lumped_housings_modes_gives_the_same_rig(model):
    """Cross-check of two independent descriptions: with all 18 housing modes the modal housing is the lumped one in
    other coordinates, so the rig's undamped frequencies agree to round-off; dropping the top modes is a
    Rayleigh-Ritz restriction, which can only raise them."""
    full = assemble(config_from_dict(_modal_from_lumped(default_dict())))
    np.testing.assert_allclose(_undamped_hz(full, 40), _undamped_hz(model, 40), rtol=1e-8)
    truncated = _undamped_hz(assemble(config_from_dict(_modal_from_lumped(default_dict(), keep=14))), 36)
    reference = _undamped_hz(model, 36)
    assert np.all(truncated >= reference * (1 - 1e-9)) and np.max(truncated / reference - 1) > 1e-4


def _housing_lines_hz(m):
    hm = m.housing
    return np.sqrt(scipy.linalg.eigh(hm.K, hm.M, eigvals_only=True)) / (2 * np.pi)


@pytest.mark.parametrize("bearing_k, scale, rel", [(1.0, 0.2, 1e-6), (3e9, 1e-3, 1e-3)],
                         ids=["soft bearings", "heavy housing"])
def test_modal_housing_frequencies_appear_in_the_rig_nearly_unshifted_when_weakly_coupled(bearing_k, scale, rel):
    d = modal_dict(frequencies_hz=(1500.0, 3200.0), scale=scale)
    for b in d["bearings"]:
        b["kxx_n_per_m"] = b["kyy_n_per_m"] = bearing_k
        b.pop("kzz_n_per_m", None)
    m = assemble(config_from_dict(d))
    res = modal_analysis(m, 0.0, 60)
    for fh in (1500.0, 3200.0):
        k = np.argmin(np.abs(res.undamped_frequencies_hz - fh))
        assert res.undamped_frequencies_hz[k] == pytest.approx(fh, rel=rel)
        assert res.kinds[k] == "housing" and res.dominant_shafts[k] == HOUSING


def test_modal_housing_coupled_through_real_bearings_shifts_its_modes():
    """With the rig's 3e9 N/m bearings and a light housing (modal mass 25 kg) the housing's lines move: the rotors
    load the housing. Each still appears as a mode with much of its energy in the housing, near its own line."""
    m = assemble(config_from_dict(modal_dict(frequencies_hz=(1500.0, 3200.0))))
    res = modal_analysis(m, 0.0, 60)
    frac = np.real(np.conj(res.shapes) * (m.M @ res.shapes))
    share = np.sum(frac[m.dofs.housing_dofs()], axis=0) / np.sum(frac, axis=0)
    for fh in (1500.0, 3200.0):
        near = np.abs(res.undamped_frequencies_hz / fh - 1) < 0.3
        k = np.flatnonzero(near)[np.argmax(share[near])]
        shift = res.undamped_frequencies_hz[k] / fh - 1
        assert share[k] > 0.3 and 1e-3 < abs(shift) < 0.3, (fh, res.undamped_frequencies_hz[k], share[k])


def test_modal_housing_mounts_add_to_its_stiffness():
    d = modal_dict(frequencies_hz=(1500.0, 3200.0))
    d["housing"]["mounts"] = [{"name": "m", "point": "b1a", "kxx_n_per_m": 5e7}]
    for b in d["bearings"]:
        b["kxx_n_per_m"] = b["kyy_n_per_m"] = 1.0
        b.pop("kzz_n_per_m", None)
    m = assemble(config_from_dict(d))
    t = np.array(d["housing"]["points"][0]["translation_per_sqrt_kg"])[:, 0]
    K = np.diag((2 * np.pi * np.array([1500.0, 3200.0])) ** 2) + 5e7 * np.outer(t, t)
    expected = np.sqrt(np.linalg.eigvalsh(K)) / (2 * np.pi)
    f = modal_analysis(m, 0.0, 60).undamped_frequencies_hz
    for fe in expected:
        assert f[np.argmin(np.abs(f - fe))] == pytest.approx(fe, rel=1e-6)


# -- limits ------------------------------------------------------------------------------------------------------------

def _scaled_housing(factor_springs: float, factor_mounts: float) -> dict:
    d = default_dict()
    for group, factor in (("springs", factor_springs), ("mounts", factor_mounts)):
        for s in d["housing"][group]:
            for key in [k for k in s if k.startswith(("k", "c"))]:
                s[key] *= factor
    return d


def test_a_stiff_housing_tends_to_the_grounded_rig(grounded):
    """Springs, mounts and their dampers x s: the first modes (damped frequencies and damping ratios, full
    state-space solution) converge to those on rigid ground, the error falling like 1/s."""
    ref = modal_analysis(grounded, 0.0, 8, "full")
    f_err, z_err = [], []
    for s in (1e4, 1e6, 1e8):
        res = modal_analysis(assemble(config_from_dict(_scaled_housing(s, s))), 0.0, 8, "full")
        f_err.append(np.max(np.abs(res.frequencies_hz / ref.frequencies_hz - 1)))
        z_err.append(np.max(np.abs(res.damping_ratios - ref.damping_ratios)))
    for e in (f_err, z_err):
        assert e[0] > 30 * e[1] > 900 * e[2], e
    assert f_err[2] < 1e-6 and z_err[2] < 1e-5, (f_err, z_err)


def test_soft_mounts_float_the_housing_with_the_rotors_in_it(model):
    """Mounts x s, s -> 0: the six mount modes fall like sqrt(s) (s = 1e-2, 1e-4; lower, round-off of omega^2 ~
    1e-16 max K/M starts to show), and every other mode tends to the rig with its
    housing floating freely (K without the mounts, computed here from the point matrices: its seven zero modes are
    the train's rotation and the six rigid motions of housing and rotors together)."""
    K_mounts = np.zeros((model.n_dof, model.n_dof))
    for mnt in model.config.housing.mounts:
        P = model.point_matrix(mnt.point_a)
        K_mounts += P.T @ np.asarray(mnt.stiffness)[:3, :3] @ P
    w2 = scipy.linalg.eigh(model.K - K_mounts, model.M, eigvals_only=True)
    free_hz = np.sqrt(w2[7:7 + 20]) / (2 * np.pi)
    assert np.max(np.abs(w2[:7])) < 1e-6 * w2[7]
    f2, f4 = (_undamped_hz(assemble(config_from_dict(_scaled_housing(1.0, s))), 26) for s in (1e-2, 1e-4))
    np.testing.assert_allclose(f4[:6], 0.1 * f2[:6], rtol=1e-4)
    assert np.max(f4[:6]) < 2.0 and f4[6] > 500.0
    err2, err4 = (np.max(np.abs(f[6:] / free_hz - 1)) for f in (f2, f4))
    assert err4 < 1e-6 and err2 > 30 * err4, (err2, err4)


def test_soft_bearings_leave_the_housing_on_its_own_and_the_shafts_free(model):
    """1 N/m bearings: the rig's modes are the housing's own (on its mounts) and the free gear train's (shafts,
    gears and meshes without bearings), each to ~1e-6."""
    d = default_dict()
    for b in d["bearings"]:
        b["kxx_n_per_m"] = b["kyy_n_per_m"] = 1.0
        b.pop("kzz_n_per_m", None)
    m = assemble(config_from_dict(d))
    f = _undamped_hz(m, 60)
    for fh in _housing_lines_hz(model):
        assert f[np.argmin(np.abs(f - fh))] == pytest.approx(fh, rel=1e-6)
    free = dict(default_dict())
    free.pop("housing")
    free["bearings"] = []
    f_free = _undamped_hz(assemble(config_from_dict(free)), 30)
    f_free = f_free[f_free > 1.0]
    for ff in f_free[:10]:
        assert f[np.argmin(np.abs(f - ff))] == pytest.approx(ff, rel=1e-6)

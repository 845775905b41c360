"""Rigid-body modes (issue 13, defects 1 and 2): decided by geometry, never listed as elastic modes, and
independent of how stiff the bearings are."""

import math

import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.damping import rayleigh_coefficients

from rigs import DEFAULT_RIG, bearing, config_from_dict, gear_pair_dict, mutated, rpm_to_rad_s, single_shaft_dict

METHODS = ("full", "reduced")


def free_torsion_shaft(k_bearing_n_per_m=1e6, damping=None):
    """The issue's case: 1.5 m, 50 mm, six elements on two radial bearings; free axially and in torsion, so
    exactly two rigid-body modes (axial translation, rotation about the axis)."""
    d = single_shaft_dict(length_m=1.5, outer_diameter_m=0.05, elements=6,
                          bearings=[bearing("a", 0, k_bearing_n_per_m), bearing("b", 6, k_bearing_n_per_m)])
    if damping:
        d["damping"] = damping
    return assemble(config_from_dict(d))


def free_axial_pair():
    """Two shafts, one helical mesh, radial bearings only, no damping at all: three rigid-body modes (the gear-train
    rotation and two axial/torsional motions that the single helical mesh leaves free)."""
    d = gear_pair_dict()
    for b in d["bearings"]:
        b.pop("kzz_n_per_m", None)
    return assemble(config_from_dict(d))


def _sorted_elastic_frequencies_hz(model, rigid: int, count: int) -> np.ndarray:
    """Independent reference: the plain generalized eigen-solution, minus the `rigid` lowest (counted by hand)."""
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    return np.sqrt(w2[rigid:rigid + count]) / (2 * math.pi)


# --- defect 1: rigid-body modes are not reported as modes --------------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_free_torsion_shaft_reports_no_zero_frequency_mode(method):
    model = free_torsion_shaft()
    res = modal_analysis(model, 0.0, 6, method)
    assert res.rigid_body_modes == 2
    assert len(res.frequencies_hz) == 6
    # undamped: the damped frequencies are the elastic undamped ones, the 2 rigid modes skipped
    np.testing.assert_allclose(res.frequencies_hz, _sorted_elastic_frequencies_hz(model, 2, 6), rtol=1e-8)
    assert "axial" not in res.kinds[:2] and "torsional" not in res.kinds[:2]  # the rigid motions are gone


@pytest.mark.parametrize("speed_rad_s", [0.0, 1000.0])
@pytest.mark.parametrize("method", METHODS)
def test_undamped_geared_pair_has_no_spurious_low_modes(method, speed_rad_s):
    """Without mass-proportional damping the rigid roots are a defective pair that round-off splits into
    ~1e-4 Hz 'modes' with damping ratios of either sign; none may be reported."""
    model = free_axial_pair()
    res = modal_analysis(model, speed_rad_s, 8, method)
    assert res.rigid_body_modes == 3
    assert len(res.frequencies_hz) == 8
    assert np.min(res.frequencies_hz) > 100.0, res.frequencies_hz
    assert np.all(np.abs(res.damping_ratios) < 1e-6), res.damping_ratios  # undamped: no +-0.17 ratios
    if speed_rad_s == 0.0:
        np.testing.assert_allclose(res.frequencies_hz, _sorted_elastic_frequencies_hz(model, 3, 8), rtol=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_modes_k_gives_k_elastic_modes_with_stable_numbering(method):
    model = free_axial_pair()
    few = modal_analysis(model, 0.0, 3, method)
    many = modal_analysis(model, 0.0, 10, method)
    assert len(few.frequencies_hz) == 3
    np.testing.assert_allclose(few.frequencies_hz, many.frequencies_hz[:3], rtol=1e-6)
    # mode k is the k-th elastic mode: no rigid root takes a number
    np.testing.assert_allclose(many.frequencies_hz, _sorted_elastic_frequencies_hz(model, 3, 10), rtol=1e-8)


def test_campbell_of_an_undamped_pair_has_no_flat_zero_curves_or_critical_speeds_at_rest():
    model = free_axial_pair()
    res = campbell(model, np.linspace(0.0, rpm_to_rad_s(6000.0), 7), n_modes=6)
    assert np.min(res.frequencies_hz) > 100.0
    assert res.critical_speeds, "the mesh frequency crosses the first modes below 6000 rpm"
    assert all(c.input_speed_rad_s > 0 for c in res.critical_speeds)


def test_rigid_count_of_the_default_rig_and_its_reported_modes():
    model = assemble(load_config(DEFAULT_RIG))
    basis = undamped_basis(model, 10)
    assert basis.rigid_body_modes == 1
    # the first elastic mode is a real one (the housing's lowest mode on its mounts, 41 Hz), not round-off
    assert basis.omega2[0] == 0.0 and basis.omega2[1] > (2 * math.pi * 30.0) ** 2
    # the rigid mode is the gear-train rotation (the tooth ratios), and it strains nothing
    q = basis.shapes[:, 0]
    assert np.linalg.norm(model.K @ q) < 1e-10 * np.linalg.norm(model.K, 2) * np.linalg.norm(q)
    np.testing.assert_allclose(basis.shapes.T @ model.M @ basis.shapes, np.eye(10), atol=1e-10)


# --- defect 2: the decision does not scale with the stiffest bearing ---------------------------------------------

@pytest.mark.parametrize("k_bearing", [1e15, 1e16, 1e17])
def test_very_stiff_bearings_keep_the_bending_modes_elastic(k_bearing):
    """With (near-)rigid supports the shaft is pinned-pinned: 45 Hz and 180 Hz bending pairs (two planes each).
    The reference is the same shaft on 1e12 N/m bearings, where nothing is ambiguous (stiffer bearings change
    the frequencies by ~3e-6 beyond that)."""
    ref = modal_analysis(free_torsion_shaft(1e12), 0.0, 4, "full").frequencies_hz
    assert ref[0] == pytest.approx(45.2, abs=0.1) and ref[2] == pytest.approx(180.4, abs=0.3)
    model = free_torsion_shaft(k_bearing)
    assert undamped_basis(model).rigid_body_modes == 2
    for method in METHODS:
        res = modal_analysis(model, 0.0, 4, method)
        assert res.rigid_body_modes == 2
        np.testing.assert_allclose(res.frequencies_hz, ref, rtol=2e-4)


@pytest.mark.parametrize("k_bearing", [1e9, 1e15, 1e16, 1e17])
def test_rayleigh_fit_with_very_stiff_bearings_uses_the_named_modes(k_bearing):
    """damping_ratio 0.02 at elastic modes 1 and 3 (45 Hz and 180 Hz; mode 2 is mode 1's other plane). With the
    bearing-scaled threshold the fit used 180/404 Hz and mode 1 got zeta 0.057."""
    model = free_torsion_shaft(k_bearing, {"damping_ratio": 0.02, "modes": [1, 3]})
    res = modal_analysis(model, 0.0, 4, "full")
    assert res.undamped_frequencies_hz[0] == pytest.approx(45.2, abs=0.1)
    assert res.undamped_frequencies_hz[2] == pytest.approx(180.2, abs=0.3)
    # 1e-3: the 2n state-space solve with 1e17 N/m entries carries ~1e-4 of round-off (the bug gave 0.057)
    np.testing.assert_allclose(res.damping_ratios, 0.02, rtol=1e-3)
    w = 2 * math.pi * res.undamped_frequencies_hz
    alpha, beta = rayleigh_coefficients(w[0], w[2], 0.02)
    assert model.rayleigh_alpha_per_s == pytest.approx(alpha, rel=1e-3)
    assert model.rayleigh_beta_s == pytest.approx(beta, rel=1e-3)


def test_engine_threshold_separates_the_rigid_eigenvalues_with_stiff_bearings():
    """The engine solves eigh(K, M) itself and splits it with rigid_body_threshold_rad2_s2(model)."""
    from gear_rig.model.assembly import rigid_body_threshold_rad2_s2
    for k_bearing, rigid in ((1e6, 2), (1e16, 2)):
        model = free_torsion_shaft(k_bearing)
        w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
        assert int(np.sum(w2 <= rigid_body_threshold_rad2_s2(model))) == rigid
    model = free_axial_pair()
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    assert int(np.sum(w2 <= rigid_body_threshold_rad2_s2(model))) == 3


def test_a_soft_spring_restrains_and_a_missing_one_does_not():
    """Rigidity is geometric: a 1 N/m axial spring makes the axial motion a (very low) elastic mode, while the
    count does not change with the stiffness of the springs that are there."""
    d = single_shaft_dict(length_m=1.5, outer_diameter_m=0.05, elements=6,
                          bearings=[bearing("a", 0, 1e9, kzz_n_per_m=1.0), bearing("b", 6, 1e9)])
    model = assemble(config_from_dict(d))
    basis = undamped_basis(model, 4)
    assert basis.rigid_body_modes == 1  # torsion only
    mass = float(np.sum(model.M[2::6, 2::6]))
    assert math.sqrt(basis.omega2[1]) == pytest.approx(math.sqrt(1.0 / mass), rel=1e-5)


def _stiff_bearing_rig(k_bearing):
    def stiffen(d):
        for b in d["bearings"]:
            b["kxx_n_per_m"] = b["kyy_n_per_m"] = k_bearing
    return assemble(config_from_dict(mutated(stiffen)))


def _rigid_bearing_limit_hz(model, count):
    """The lowest undamped elastic frequencies with the bearings' radial springs replaced by exact constraints
    (x, y of each shaft node tied to its housing point: the k -> infinity limit, an independent reference without
    any large number): the eigenproblem on the null space of the constraint rows, softest mounts kept."""
    rows = []
    K = model.K.copy()
    for b in model.config.bearings:
        L = model.bearing_relative_matrix(b.name)[:2]         # x, y of the shaft node relative to the housing point
        K -= L.T @ np.diag([b.kxx_n_per_m, b.kyy_n_per_m]) @ L
        rows.append(L)
    Z = scipy.linalg.null_space(np.vstack(rows))
    Kc, Mc = Z.T @ K @ Z, Z.T @ model.M @ Z
    w2 = scipy.linalg.eigh((Kc + Kc.T) / 2, (Mc + Mc.T) / 2, eigvals_only=True)
    return np.sqrt(w2[w2 > (2 * math.pi) ** 2][:count]) / (2 * math.pi)


@pytest.mark.parametrize("k_bearing", [1e15, 1e16, 1e17])
def test_reduced_modal_basis_of_very_stiff_bearings_on_a_soft_housing_is_the_rigid_bearing_limit(k_bearing):
    """Issue 20 item 6: the default rig (housing on 1.5e6 N/m mounts) with 1e15-1e17 N/m radial bearings spans 11-13
    decades of eigenvalue. The direct eigen-solution put the 45 Hz mode 0.3 % off at 1e17 (round-off of the largest
    eigenvalue); the undamped basis, solved inverted, gives the lowest modes of the k -> infinity limit (bearings as
    exact constraints) within 2e-5, and the reduced (QR damped) modes follow."""
    model = _stiff_bearing_rig(k_bearing)
    limit = _rigid_bearing_limit_hz(model, 6)
    basis = undamped_basis(model, 30)
    hz = np.sqrt(basis.omega2[basis.rigid_body_modes:basis.rigid_body_modes + 6]) / (2 * math.pi)
    np.testing.assert_allclose(hz, limit, rtol=2e-5)
    res = modal_analysis(model, 0.0, 6, "reduced")
    np.testing.assert_allclose(res.undamped_frequencies_hz, limit, rtol=2e-4)   # damping shifts |s| by ~zeta^2


def test_reduced_modal_refuses_a_stiffness_ratio_beyond_what_it_resolves():
    """Beyond the stiffness ratio max(K_ii/M_ii)/omega_1^2 = 1e14 the reduced method's lowest frequencies are
    round-off (1.6e-4 at 1e18 N/m on the soft housing): refused with the ratio in a one-line error. The 2n
    state-space solve (full) is off by 1.4e-3 at 1e16 already (its error is absolute), which the docs state."""
    from gear_rig.analysis.modal import stiffness_ratio
    from gear_rig.errors import ConfigError
    assert stiffness_ratio(_stiff_bearing_rig(1e15)) == pytest.approx(3.1e11, rel=0.05)
    modal_analysis(_stiff_bearing_rig(1e17), 0.0, 4, "reduced")
    with pytest.raises(ConfigError, match=r"method reduced\): the rig's stiffness ratio .* = 3\.\d+e\+14 exceeds "
                                          r"1e\+14 \(stiffest bearing 1e\+18 N/m"):
        modal_analysis(_stiff_bearing_rig(1e18), 0.0, 4, "reduced")

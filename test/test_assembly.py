"""Assembled matrices of the default rig: structure, mass, gear-train ratios, Rayleigh damping (item 8)."""

import dataclasses
import math
import re

import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.damping import rayleigh_coefficients, rayleigh_ratio
from gear_rig.model.dofmap import DIRECTIONS
from gear_rig.model.elements.disk import disk_gyroscopic
from gear_rig.model.elements.shaft import ShaftElement

from rigs import DEFAULT_RIG, bearing, config_from_dict, mutated, single_shaft_dict


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


def _sym_err(A):
    return np.max(np.abs(A - A.T)) / np.max(np.abs(A))


def test_mass_matrix_symmetric_positive_definite(model):
    assert _sym_err(model.M) < 1e-13
    scipy.linalg.cholesky(model.M)  # raises LinAlgError if not positive definite


def test_stiffness_symmetric_positive_semidefinite_with_one_zero_mode(model):
    assert _sym_err(model.K) < 1e-13
    w2 = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    assert abs(w2[0]) < 1e-8 * w2[1]
    assert np.all(w2[1:] > 0)
    assert w2[1] > (2 * math.pi * 10.0) ** 2  # the first elastic mode is a real frequency, not round-off


def test_damping_matrix_symmetric(model):
    assert _sym_err(model.C) < 1e-13


def test_gyroscopic_matrix_skew_symmetric(model):
    G = model.G
    assert np.max(np.abs(G + G.T)) < 1e-13 * np.max(np.abs(G))
    assert np.max(np.abs(G)) > 0


def _unit_speed_gyroscopic_block(cfg, shaft):
    """A shaft's gyroscopic block for unit spin of that shaft, from its elements and rigid bodies."""
    n = shaft.n_nodes
    block = np.zeros((6 * n, 6 * n))
    e = 0
    for seg in shaft.segments:
        el = ShaftElement(seg.length_m / seg.elements, seg.outer_diameter_m, seg.inner_diameter_m,
                          shaft.material.youngs_modulus_pa, shaft.material.shear_modulus_pa,
                          shaft.material.density_kg_per_m3, shaft.shear, shaft.rotary_inertia)
        for _ in range(seg.elements):
            idx = np.arange(6 * e, 6 * e + 12)
            block[np.ix_(idx, idx)] += el.G()
            e += 1
    for body in cfg.rigid_bodies:
        if body.shaft == shaft.name:
            idx = np.arange(6 * body.node, 6 * body.node + 6)
            block[np.ix_(idx, idx)] += disk_gyroscopic(body.polar_inertia_kg_m2)
    return block


def test_gyroscopic_blocks_scale_with_the_shaft_speed_ratios(model):
    cfg, dofs = model.config, model.dofs
    for shaft in cfg.shafts:
        idx = dofs.shaft_dofs(shaft.name)
        ratio = model.train.speed_ratio[shaft.name]
        expected = ratio * _unit_speed_gyroscopic_block(cfg, shaft)
        np.testing.assert_allclose(model.G[np.ix_(idx, idx)], expected, rtol=0,
                                   atol=1e-12 * np.max(np.abs(expected)))
        # a gear's tilt coupling: I_d th_x'' + ratio I_p Omega th_y' (sign follows the shaft's direction)
        for body in cfg.rigid_bodies:
            if body.shaft == shaft.name:
                tx = dofs.index(shaft.name, body.node, "theta_x")
                ty = dofs.index(shaft.name, body.node, "theta_y")
                assert np.sign(model.G[tx, ty]) == np.sign(ratio)
    # no gyroscopic coupling between shafts
    owner = dofs.shaft_of_dof()
    assert np.all(model.G[owner[:, None] != owner[None, :]] == 0.0)


def test_total_mass_from_the_mass_matrix(model):
    cfg, dofs = model.config, model.dofs
    expected = 0.0
    for shaft in cfg.shafts:
        rho = shaft.material.density_kg_per_m3
        for seg in shaft.segments:
            expected += rho * math.pi * (seg.outer_diameter_m**2 - seg.inner_diameter_m**2) / 4 * seg.length_m
    expected += sum(b.mass_kg for b in cfg.rigid_bodies)
    expected += sum(b.mass_kg for b in getattr(cfg.housing, "bodies", ()))   # a lumped housing's bodies
    for direction in ("x", "y", "z"):
        u = (dofs.direction_of_dof() == DIRECTIONS.index(direction)).astype(float)
        assert u @ model.M @ u == pytest.approx(expected, rel=1e-9)


def test_gear_masses_are_those_of_annular_disks(model):
    """mass = rho pi (r_pitch^2 - r_bore^2) b, bore = shaft diameter (computed here from the geometry)."""
    cfg = model.config
    for g in cfg.gears:
        shaft = cfg.shaft(g.shaft)
        r_pitch = g.teeth * g.normal_module_m / (2 * math.cos(g.helix_angle_rad))
        r_bore = shaft.outer_diameter_at_node_m(g.node) / 2
        mass = shaft.material.density_kg_per_m3 * math.pi * (r_pitch**2 - r_bore**2) * g.face_width_m
        assert g.mass_kg == pytest.approx(mass, rel=1e-12)
        assert g.polar_inertia_kg_m2 == pytest.approx(0.5 * mass * (r_pitch**2 + r_bore**2), rel=1e-12)


def test_shaft_speed_ratios_follow_tooth_counts_with_alternating_signs(model):
    cfg, train = model.config, model.train
    assert train.speed_ratio[cfg.drive.shaft] == pytest.approx(1.0, rel=1e-15)
    for m in cfg.meshes:
        a, b = cfg.gear(m.gear_a), cfg.gear(m.gear_b)
        ra, rb = train.speed_ratio[a.shaft], train.speed_ratio[b.shaft]
        assert ra * rb < 0  # an external mesh reverses the direction
        assert ra * a.teeth == pytest.approx(-rb * b.teeth, rel=1e-12)  # equal pitch-line speeds


def _rayleigh_variant():
    def mutate(d):
        for m in d["meshes"]:
            m["damping_n_s_per_m"] = 0.0
        for b in d["bearings"]:
            for key in [k for k in b if k.startswith("c")]:
                del b[key]
        d["damping"] = {"damping_ratio": 0.03, "modes": [1, 2]}
        d["housing"] = {"kind": "rigid"}   # the closed form is the grounded model's (test_housing_damping.py: housing)
    return config_from_dict(mutated(mutate))


def test_rayleigh_damping_gives_the_closed_form_ratios():
    model = assemble(_rayleigh_variant())
    zeta = model.config.damping.damping_ratio
    basis = undamped_basis(model)
    w = np.sqrt(basis.omega2[basis.rigid_body_modes:basis.rigid_body_modes + 10])
    alpha, beta = model.rayleigh_alpha_per_s, model.rayleigh_beta_s
    # the coefficients are the equal-ratio fit at the first two elastic modes
    assert beta == pytest.approx(2 * zeta / (w[0] + w[1]), rel=1e-9)
    assert alpha == pytest.approx(w[0] * w[1] * beta, rel=1e-9)
    MN = model.M @ basis.shapes[:, :basis.rigid_body_modes]     # alpha M without its rigid-body part (item 7)
    np.testing.assert_allclose(model.C, alpha * (model.M - MN @ MN.T) + beta * model.K, rtol=0,
                               atol=1e-12 * np.max(np.abs(model.C)))
    result = modal_analysis(model, 0.0, n_modes=10, method="full")
    np.testing.assert_allclose(result.damping_ratios, alpha / (2 * w) + beta * w / 2, rtol=1e-6)
    np.testing.assert_allclose(result.damping_ratios[:2], [zeta, zeta], rtol=1e-6)
    np.testing.assert_allclose(result.undamped_frequencies_hz, w / (2 * math.pi), rtol=1e-8)


@pytest.mark.parametrize("w1,w2,z1,z2", [(100.0, 300.0, 0.02, None), (2e3, 9e3, 0.01, 0.05),
                                         (5e3, 5.1e3, 0.04, 0.04)])
def test_rayleigh_coefficients_closed_form(w1, w2, z1, z2):
    alpha, beta = rayleigh_coefficients(w1, w2, z1, z2)
    if z2 is None or z2 == z1:
        assert beta == pytest.approx(2 * z1 / (w1 + w2), rel=1e-12)
        assert alpha == pytest.approx(w1 * w2 * 2 * z1 / (w1 + w2), rel=1e-12)
    z2 = z1 if z2 is None else z2
    assert alpha / (2 * w1) + beta * w1 / 2 == pytest.approx(z1, rel=1e-12)
    assert alpha / (2 * w2) + beta * w2 / 2 == pytest.approx(z2, rel=1e-12)
    assert rayleigh_ratio(alpha, beta, w1) == pytest.approx(z1, rel=1e-12)
    wm = math.sqrt(w1 * w2)  # equal-ratio fit: the minimum sqrt(alpha beta) lies between the two
    if z1 == z2:
        assert rayleigh_ratio(alpha, beta, wm) < z1


@pytest.mark.parametrize("w1,w2", [(300.0, 100.0), (100.0, 100.0), (0.0, 100.0)])
def test_rayleigh_coefficients_reject_bad_frequencies(w1, w2):
    with pytest.raises(ValueError, match=r"0 < omega1 < omega2"):
        rayleigh_coefficients(w1, w2, 0.02)


def _axisymmetric_rotor(modes, k_bearing_n_per_m=1e9):
    d = single_shaft_dict(length_m=1.5, outer_diameter_m=0.05, elements=6,
                          bearings=[bearing("a", 0, k_bearing_n_per_m), bearing("b", 6, k_bearing_n_per_m)])
    d["damping"] = {"damping_ratio": 0.02, "modes": modes}
    return config_from_dict(d)


@pytest.mark.parametrize("k_bearing", [1e9, 1e16])
def test_rayleigh_modes_that_are_a_degenerate_pair_are_refused(k_bearing):
    """Issue 13, defect 3: modes 1 and 2 of an axisymmetric rotor are one frequency in two planes; a fit at
    [1, 2] was silently a one-frequency fit (or a ValueError once round-off put omega2 below omega1). It is
    refused with the key path, the frequencies and the next distinct mode. 1e16 N/m bearings split the pair by
    round-off (~6e-5 of omega^2), which must not make it look distinct."""
    with pytest.raises(ConfigError, match=re.escape(
            "damping.modes [1, 2]: elastic modes 1 and 2 have the same frequency (45.2")) as info:
        assemble(_axisymmetric_rotor([1, 2], k_bearing))
    assert "e.g. [1, 3]" in str(info.value) and "\n" not in str(info.value)
    model = assemble(_axisymmetric_rotor([1, 3], k_bearing))   # modes of distinct frequency are fitted
    zeta = modal_analysis(model, 0.0, 4, "full").damping_ratios
    np.testing.assert_allclose(zeta, 0.02, rtol=1e-3)


def test_rayleigh_modes_beyond_the_elastic_modes_are_refused():
    d = single_shaft_dict(length_m=0.5, elements=1, bearings=[bearing("a", 0, 1e8), bearing("b", 1, 1e8)])
    d["damping"] = {"damping_ratio": 0.02, "modes": [1, 40]}
    with pytest.raises(ConfigError, match=re.escape("damping.modes [1, 40]: the rig has only")):
        assemble(config_from_dict(d))


RIGS_OF_EVERY_KIND = {
    "default (housing, ideal drive)": DEFAULT_RIG,
    "grounded, linear meshes": DEFAULT_RIG.parent.parent / "test" / "data" / "three_shaft_rig_d325442.yaml",
    "spur pair (grounded, ideal drive)": DEFAULT_RIG.parent / "spur_pair_rig.yaml",
    "motor drive": DEFAULT_RIG.parent / "motor_rig.yaml",
}


@pytest.mark.parametrize("path", RIGS_OF_EVERY_KIND.values(), ids=RIGS_OF_EVERY_KIND.keys())
def test_rayleigh_alpha_damps_the_vibration_and_not_the_free_rigid_rotation(path):
    """Issue 20 item 7: the train's free rotation (a rigid-body mode: a motion, not a vibration) has no damping,
    phi_r^T C phi_r = 0 to round-off, on every drive kind (alpha M on it would be a viscous torque to ground,
    253 1/s on the default rig). The elastic modes keep the closed-form Rayleigh damping: phi_i^T (C - C_discrete)
    phi_j = (alpha + beta w_i^2) delta_ij, C_discrete the same rig's dampers alone (its Rayleigh damping off), for the
    rigs without a housing (whose alpha acts on the shaft part relative to the housing)."""
    from gear_rig.model.rigid import elastic_modes, rigid_body_modes, train_rotation
    model = assemble(load_config(path))
    assert model.rayleigh_alpha_per_s > 100.0
    u = train_rotation(model)
    scale = np.abs(model.C).max() * np.abs(u).max()
    assert np.abs(model.C @ u).max() < 1e-12 * scale
    N = rigid_body_modes(model)
    assert np.abs(N.T @ model.C @ N).max() < 1e-12 * model.rayleigh_alpha_per_s
    if model.housing is not None or model.drive_couplings:
        return
    cfg = load_config(path)
    bare = assemble(dataclasses.replace(cfg, damping=dataclasses.replace(cfg.damping, damping_ratio=None,
                                                                        alpha_per_s=None, beta_s=None)))
    assert bare.rayleigh_alpha_per_s == 0.0 and bare.rayleigh_beta_s == 0.0
    w2, phi = elastic_modes(model, 20)
    got = phi.T @ (model.C - bare.C) @ phi
    want = np.diag(model.rayleigh_alpha_per_s + model.rayleigh_beta_s * w2)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())

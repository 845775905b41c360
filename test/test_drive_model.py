"""A motor drive's inertias as DOFs of the FE model (gear_rig/model/drive_coupling.py, assembly, dofmap, rigid; issue
12): an ideal drive adds nothing; a motor rig is its ideal twin plus the drive DOFs; the drive modes match the two-
and three-inertia closed forms, through a gear ratio too; the rigid torsional mode carries the drive; the gearbox's
Rayleigh damping is unchanged and acts on neither the drive nor the rigid rotation; every analysis runs on a motor
rig; config/motor_rig.yaml is the default rig with a motor drive whose modes lie above the speed loop's bandwidth."""

from __future__ import annotations

import copy
import dataclasses
import math

import matplotlib
import numpy as np
import pytest
import scipy.linalg

from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.modal import modal_analysis
from gear_rig.analysis.response import forced_response
from gear_rig.analysis.studies import frozen_damping
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.drive_coupling import drive_couplings, ideal_twin
from gear_rig.model.excitation import load_shaft
from gear_rig.model.housing import rigid_housing
from gear_rig.model.rigid import (
    elastic_modes,
    rigid_body_modes,
    rigid_body_threshold_rad2_s2,
    train_rotation,
)

from rigs import REPO_ROOT, STEEL, config_from_dict, default_dict, gear_pair_dict, single_shaft_dict

matplotlib.use("Agg")

CONTROLLER = {"bandwidth_hz": 5.0, "damping_ratio": 0.7, "torque_limit_n_m": 100.0}
MOTOR_RIG = REPO_ROOT / "config" / "motor_rig.yaml"


def with_motor(d: dict, jm: float, km: float, cm: float = 0.0, node: int | None = None, load: dict | None = None):
    d = copy.deepcopy(d)
    motor = {"rotor_inertia_kg_m2": jm, "coupling_stiffness_n_m_per_rad": km, "coupling_damping_n_m_s_per_rad": cm}
    if node is not None:
        motor["node"] = node
    d["drive"].update({"kind": "motor", "motor": motor, "controller": dict(CONTROLLER)})
    if load is not None:
        d["drive"]["load"] = load
    return config_from_dict(d)


def default_motor_cfg():
    return with_motor(default_dict(), 0.035, 3.0e4, 0.25,
                      load={"inertia_kg_m2": 0.2, "coupling_stiffness_n_m_per_rad": 1.5e5,
                            "coupling_damping_n_m_s_per_rad": 3.0})


@pytest.fixture(scope="module")
def motor_and_ideal():
    cfg = default_motor_cfg()
    return assemble(cfg), assemble(ideal_twin(cfg))


# A stiff, short rotor with a disk: in torsion nearly one rigid inertia J_t. Its shaft has a torsional stiffness
# G J_p / L ~ 8e6 N m/rad between the ends and the disk, so a coupling k makes the FE frequency lower than the rigid
# closed form by ~ k / (2 x 8e6) (first order in k: the series spring); the tests keep k / 8e6 <= 2.5e-5.
ROTOR_L_M, ROTOR_D_M, DISK_J = 0.2, 0.1, 0.02


def rotor_dict() -> dict:
    return single_shaft_dict(length_m=ROTOR_L_M, outer_diameter_m=ROTOR_D_M, elements=4,
                             disks=[{"name": "disk", "shaft": "rotor", "node": 2, "mass_kg": 5.0,
                                     "polar_inertia_kg_m2": DISK_J}])


def rotor_inertia_kg_m2() -> float:
    """The rotor's polar inertia from its geometry: rho pi D^4 L / 32 plus the disk's."""
    return STEEL["density_kg_per_m3"] * math.pi * ROTOR_D_M**4 * ROTOR_L_M / 32.0 + DISK_J


def chain_hz(inertias, stiffnesses) -> np.ndarray:
    """Natural frequencies (Hz) of a free torsional chain J_0 -k_0- J_1 -k_1- ... (the first is the rigid mode, 0)."""
    n = len(inertias)
    K = np.zeros((n, n))
    for i, k in enumerate(stiffnesses):
        K[np.ix_([i, i + 1], [i, i + 1])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    w2 = scipy.linalg.eigh(K, np.diag(inertias), eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * math.pi)


# --- the ideal drive and the DOF map --------------------------------------------------------------------------------

def test_an_ideal_drive_has_no_drive_dofs():
    model = assemble(config_from_dict(default_dict()))
    dofs = model.dofs
    assert model.drive_couplings == () and dofs.drive_labels == () and len(dofs.drive_dofs()) == 0
    assert model.drive_dof("motor") is None and dofs.drive_dof("load") is None
    assert dofs.n_dof == dofs.n_shaft_dof + dofs.n_housing_dof == 6 * 39 + 18


def test_the_drive_dofs_follow_the_housing_dofs(motor_and_ideal):
    model, ideal = motor_and_ideal
    d, d0 = model.dofs, ideal.dofs
    n0 = d0.n_dof
    assert (d.n_shaft_dof, d.n_housing_dof, d.housing_labels) == (d0.n_shaft_dof, d0.n_housing_dof, d0.housing_labels)
    assert d.drive_labels == (("motor", "shaft1"), ("load", "shaft3")) and d.n_dof == n0 + 2
    assert (model.drive_dof("motor"), model.drive_dof("load")) == (n0, n0 + 1)
    assert np.array_equal(d.drive_dofs(), [n0, n0 + 1]) and np.array_equal(d.housing_dofs(), d0.housing_dofs())
    assert d.describe(n0) == ("motor", 0, "theta_z") and d.describe(n0 + 1) == ("load", 0, "theta_z")
    assert d.describe(n0 - 1) == d0.describe(n0 - 1) and d.describe(5) == ("shaft1", 0, "theta_z")
    with pytest.raises(IndexError):
        d.describe(n0 + 2)
    assert np.array_equal(d.direction_of_dof(), np.concatenate([d0.direction_of_dof(), [5, 5]]))
    assert np.array_equal(d.shaft_of_dof(), np.concatenate([d0.shaft_of_dof(), [0, 2]]))
    assert np.array_equal(d.is_housing_dof(), np.concatenate([d0.is_housing_dof(), [False, False]]))
    assert d.group_names == d0.group_names
    motor, load = model.drive_couplings
    assert (motor.shaft, motor.node, load.shaft, load.node) == ("shaft1", 0, "shaft3", 12)   # the defaults
    assert load.shaft == load_shaft(model)


def test_a_motor_rig_is_its_ideal_twin_plus_the_drive(motor_and_ideal):
    model, ideal = motor_and_ideal
    default = config_from_dict(default_dict())
    assert dataclasses.replace(ideal.config, source_yaml=default.source_yaml) == default   # the twin: the default rig
    n0 = ideal.n_dof
    g = slice(0, n0)
    im, il = model.drive_dof("motor"), model.drive_dof("load")
    nm, nl = model.dofs.index("shaft1", 0, "theta_z"), model.dofs.index("shaft3", 12, "theta_z")
    assert np.array_equal(model.M[g, g], ideal.M) and np.array_equal(model.G[g, g], ideal.G)
    assert np.array_equal(model.mesh_vectors[:, g], ideal.mesh_vectors) and not model.mesh_vectors[:, n0:].any()
    assert not model.G[n0:].any() and not model.G[:, n0:].any()       # a rotation about the spin axis: no G
    assert model.M[im, im] == 0.035 and model.M[il, il] == 0.2 and np.count_nonzero(model.M[n0:]) == 2
    coupling = np.zeros_like(model.K)
    for i, j, k in ((im, nm, 3.0e4), (il, nl, 1.5e5)):
        coupling[np.ix_([i, j], [i, j])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    np.testing.assert_allclose(model.K - coupling, np.pad(ideal.K, (0, 2)), rtol=0, atol=1e-12 * np.abs(ideal.K).max())
    assert (model.rayleigh_alpha_per_s, model.rayleigh_beta_s) == (ideal.rayleigh_alpha_per_s, ideal.rayleigh_beta_s)
    assert ideal.rayleigh_alpha_per_s > 100.0      # the default rig's fit: a strong alpha, which makes the next test


def test_rayleigh_damps_the_gearbox_as_before_and_not_the_drive_or_the_rigid_rotation(motor_and_ideal):
    model, ideal = motor_and_ideal
    n0 = ideal.n_dof
    im, il = model.drive_dof("motor"), model.drive_dof("load")
    nm, nl = model.dofs.index("shaft1", 0, "theta_z"), model.dofs.index("shaft3", 12, "theta_z")
    dampers = np.zeros_like(model.C)
    for i, j, c in ((im, nm, 0.25), (il, nl, 3.0)):
        dampers[np.ix_([i, j], [i, j])] += c * np.array([[1.0, -1.0], [-1.0, 1.0]])
    rest = model.C - dampers
    assert not rest[n0:].any() and not rest[:, n0:].any()             # the drive DOFs: their couplings' dampers only
    _, phi = elastic_modes(ideal, 12)                                   # the gearbox's elastic modes
    np.testing.assert_allclose(phi.T @ rest[:n0, :n0] @ phi, phi.T @ ideal.C @ phi, rtol=0, atol=1e-9)
    N = rigid_body_modes(model)
    assert N.shape[1] == 1
    scale = np.abs(model.C).max() * np.abs(N).max()
    assert np.abs(model.C @ N).max() < 1e-10 * scale                   # the train's rigid rotation is undamped
    N0 = rigid_body_modes(ideal)                                        # nor the ideal twin's (issue 20 item 7)
    assert abs(float(N0[:, 0] @ ideal.C @ N0[:, 0])) < 1e-12 * ideal.rayleigh_alpha_per_s


# --- closed forms ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("node, rayleigh", [(0, None), (4, None), (0, {"alpha_per_s": 200.0, "beta_s": 1e-5})])
def test_a_motor_on_its_coupling_is_the_two_inertia_system(node, rayleigh):
    """With or without Rayleigh damping: alpha M on the drive DOFs would give this mode alpha / (2 w) = 0.62."""
    jt, jm, k, c = rotor_inertia_kg_m2(), 0.01, 200.0, 0.02
    d = rotor_dict()
    if rayleigh:
        d["damping"] = rayleigh
    model = assemble(with_motor(d, jm, k, c, node=node))
    assert model.rayleigh_alpha_per_s == (200.0 if rayleigh else 0.0)
    assert model.drive_couplings[0].node == node
    res = modal_analysis(model, 0.0, 3, method="full")
    w = math.sqrt(k * (1.0 / jm + 1.0 / jt))
    assert res.kinds[0] == "torsional" and res.dominant_shafts[0] == "rotor"
    assert res.rigid_body_modes == 6            # a free rotor (no bearings): its torsional rigid mode carries the motor
    assert res.undamped_frequencies_hz[0] == pytest.approx(w / (2 * math.pi), rel=3e-5)
    j_eff = jm * jt / (jm + jt)
    assert res.damping_ratios[0] == pytest.approx(c / (2.0 * math.sqrt(k * j_eff)), rel=1e-4)   # c alone damps it


def test_the_two_inertia_limit_is_approached_in_first_order_of_the_coupling_stiffness():
    jt, jm = rotor_inertia_kg_m2(), 0.01
    errors = []
    for k in (2.0e4, 2.0e3, 2.0e2):
        w2, _ = elastic_modes(assemble(with_motor(rotor_dict(), jm, k)), 1)
        errors.append(1.0 - math.sqrt(w2[0] / (k * (1.0 / jm + 1.0 / jt))))
    assert 0 < errors[0] < 2e-3
    assert errors[0] / errors[1] == pytest.approx(10.0, rel=0.02) and errors[1] / errors[2] == pytest.approx(10.0,
                                                                                                            rel=0.02)


def test_a_motor_and_a_load_make_the_three_inertia_chain():
    jt, jm, km, jl, kl = rotor_inertia_kg_m2(), 0.01, 200.0, 0.05, 150.0
    cfg = with_motor(rotor_dict(), jm, km, load={"inertia_kg_m2": jl, "coupling_stiffness_n_m_per_rad": kl})
    model = assemble(cfg)
    assert [(c.name, c.shaft, c.node) for c in model.drive_couplings] == [("motor", "rotor", 0), ("load", "rotor", 4)]
    w2, _ = elastic_modes(model, 2)
    np.testing.assert_allclose(np.sqrt(w2) / (2 * math.pi), chain_hz([jm, jt, jl], [km, kl])[1:], rtol=3e-5)


def test_a_load_behind_a_gear_ratio_is_reflected_by_the_ratio_squared():
    d = gear_pair_dict(helix_deg=0.0)
    ideal = assemble(config_from_dict(d))
    u = train_rotation(ideal)
    jt = float(u @ ideal.M @ u)                     # the train as one rigid inertia at the input shaft
    r = ideal.train.speed_ratio["sb"]
    assert r == pytest.approx(-20 / 35)
    jm, km, jl, kl = 4.0 * jt, 2.0, 0.02, 3.0
    model = assemble(with_motor(d, jm, km, load={"inertia_kg_m2": jl, "coupling_stiffness_n_m_per_rad": kl}))
    assert [(c.shaft, c.node) for c in model.drive_couplings] == [("sa", 0), ("sb", 4)]   # the defaults
    w2, _ = elastic_modes(model, 2)
    expected = chain_hz([jm, jt, jl * r**2], [km, kl * r**2])[1:]
    # the shafts (G J_p / L ~ 2e5 N m/rad from an end to the gear) and the mesh are springs: k / 2e5 ~ 1e-5
    np.testing.assert_allclose(np.sqrt(w2) / (2 * math.pi), expected, rtol=5e-5)


# --- the rigid-body mode --------------------------------------------------------------------------------------

def test_the_rigid_torsional_mode_carries_the_motor_and_the_load(motor_and_ideal):
    model, ideal = motor_and_ideal
    N, N0 = rigid_body_modes(model), rigid_body_modes(ideal)
    assert N.shape[1] == N0.shape[1] == 1
    n = N[:, 0]
    im, il = model.drive_dof("motor"), model.drive_dof("load")
    assert n[im] / n[model.dofs.index("shaft1", 0, "theta_z")] == pytest.approx(1.0, rel=1e-12)
    assert n[il] / n[model.dofs.index("shaft3", 12, "theta_z")] == pytest.approx(1.0, rel=1e-12)
    assert n[il] / n[im] == pytest.approx(1.0 / 6.0, rel=1e-12)           # shaft3 turns at 1/6 of the input
    assert np.abs(model.K @ n).max() < 1e-9 * np.abs(model.K).max() * np.abs(n).max()
    assert float(n @ model.M @ n) == pytest.approx(1.0, rel=1e-12)
    u = train_rotation(model)
    np.testing.assert_allclose(N @ (N.T @ model.M @ u), u, atol=1e-12)     # the train's rotation is that mode
    j_input = float(u @ model.M @ u)
    u0 = train_rotation(ideal)
    assert j_input == pytest.approx(float(u0 @ ideal.M @ u0) + 0.035 + 0.2 / 36.0, rel=1e-12)
    threshold = rigid_body_threshold_rad2_s2(model)
    w2_all = scipy.linalg.eigh(model.K, model.M, eigvals_only=True)
    assert np.sum(w2_all < threshold) == 1                                 # what the engine's reduction counts
    w2, _ = elastic_modes(model, 1)
    assert threshold == pytest.approx(0.5 * w2[0])


# --- analyses on a motor rig ---------------------------------------------------------------------------------------

def test_the_motor_rig_file_is_the_default_rig_with_a_motor_drive():
    cfg = load_config(MOTOR_RIG)
    assert cfg.drive.kind == "motor" and {e.name for e in cfg.drive.encoders} == {"enc_motor", "tacho3"}
    twin = ideal_twin(cfg)
    default = config_from_dict(default_dict())
    twin = dataclasses.replace(twin, name=default.name, drive=dataclasses.replace(twin.drive, encoders=()),
                               source_yaml=default.source_yaml)
    assert twin == default
    assert [c.name for c in drive_couplings(cfg)] == ["motor", "load"]


@pytest.fixture(scope="module")
def motor_rig():
    return assemble(load_config(MOTOR_RIG))


def test_modal_analysis_lists_the_drive_modes_above_the_speed_loop(motor_rig):
    grounded = assemble(rigid_housing(motor_rig.config))
    res = modal_analysis(grounded, 0.0, 3)
    full = modal_analysis(grounded, 0.0, 3, method="full")
    np.testing.assert_allclose(res.eigenvalues, full.eigenvalues, rtol=1e-5)
    # the load on its coupling (shaft3), then the train swinging on the motor coupling (shaft1)
    assert res.kinds[:2] == ("torsional", "torsional") and res.dominant_shafts[:2] == ("shaft3", "shaft1")
    # the rigid-train chain bounds them from above (the shafts' own torsional compliance lowers them)
    ideal = assemble(ideal_twin(grounded.config))
    jt = float(train_rotation(ideal) @ ideal.M @ train_rotation(ideal))
    chain = chain_hz([0.035, jt, 0.2 / 36], [3.0e4, 1.5e5 / 36])[1:]
    assert np.all(res.frequencies_hz[:2] < chain) and np.all(res.frequencies_hz[:2] > 0.85 * chain)
    with_housing = modal_analysis(motor_rig, 0.0, 12)
    drive = [f for f, kind in zip(with_housing.frequencies_hz, with_housing.couplings, strict=True)
             if "torsional" in kind]
    bandwidth = motor_rig.config.drive.controller.bandwidth_hz
    assert 30.0 < min(drive) < 150.0 and min(drive) > 10.0 * bandwidth


def test_campbell_on_a_motor_rig_finds_the_drive_mode_crossing_the_mesh_order(motor_rig):
    speeds = np.linspace(50.0, 300.0, 11)
    res = campbell(motor_rig, speeds, n_modes=9)
    motor_mode = modal_analysis(motor_rig, 0.0, 9).frequencies_hz[7]
    crossing = [c for c in res.critical_speeds if c.excitation == "mesh12 mesh" and c.mode == 7]
    assert len(crossing) == 1
    assert crossing[0].input_speed_rad_s == pytest.approx(2 * math.pi * crossing[0].frequency_hz / 23, rel=1e-9)
    assert crossing[0].frequency_hz == pytest.approx(motor_mode, rel=1e-3)   # no gyroscopic term: speed-independent


def test_forced_response_on_a_motor_rig(motor_rig):
    speeds = np.linspace(100.0, 160.0, 4)
    direct = forced_response(motor_rig, speeds, "both", method="direct", parametric=False)   # the modal method's
    modal = forced_response(motor_rig, speeds, "both", method="modal")         # model; all complex modes: exact
    peak = np.abs(direct.mesh_force).max()
    assert peak > 0 and np.abs(modal.mesh_force - direct.mesh_force).max() < 1e-6 * peak
    # the rigid rotation is undamped and does no work under unbalance and TE: free and prescribed agree
    prescribed = forced_response(motor_rig, speeds, "both", method="direct", rigid_body="prescribed",
                                 parametric=False)
    np.testing.assert_allclose(prescribed.mesh_force, direct.mesh_force, rtol=0, atol=1e-8 * peak)
    im = motor_rig.drive_dof("motor")
    assert np.abs(direct.displacement[..., im]).max() > 0                  # the motor rotor vibrates


def test_the_seed_studies_run_the_ideal_twin(motor_rig):
    assert frozen_damping(motor_rig) == frozen_damping(assemble(ideal_twin(motor_rig.config)))
    assert frozen_damping(motor_rig).drive.kind == "ideal"


def test_mode_shapes_draw_the_drive_inertias(motor_rig):
    from gear_rig.plots.modal import mode_shapes_figure

    res = modal_analysis(motor_rig, 0.0, 2)
    fig = mode_shapes_figure(motor_rig, res, 2)
    labels = [line.get_label() for line in fig.axes[4].get_lines()]      # the torsion row of mode 1
    assert "motor" in labels and "load" in labels
    matplotlib.pyplot.close(fig)

"""Excitation signals: time and frequency domains agree, sign conventions, torque path."""

import dataclasses
import math

import numpy as np
import pytest

from gear_rig.model import excitation as ex
from gear_rig.model.assembly import assemble
from gear_rig.model.config import TEHarmonic
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG, config_from_dict, unexcited_dict


def _rig_with_te():
    cfg = load_config(DEFAULT_RIG)
    meshes = tuple(dataclasses.replace(m, transmission_error=(TEHarmonic(1, 1e-6, 0.3), TEHarmonic(2, 3e-7, -1.0)),
                                       stiffness_ratio_pp=0.2, mesh_model="linear") for m in cfg.meshes)
    return assemble(dataclasses.replace(cfg, meshes=meshes))


@pytest.fixture(scope="module")
def model():
    return _rig_with_te()


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_time_and_frequency_domain_agree(model, direction):
    names, B = ex.unbalance_input_matrix(model)
    Bk, Bc = ex.mesh_input_matrices(model)
    bodies, meshes = ex.unbalance_bodies(model), ex.mesh_excitations(model)
    speed = direction * 310.0
    t = np.linspace(0.0, 0.04, 1601)
    u = ex.unbalance_signals(bodies, speed * t, speed, 0.0)
    d, dd = ex.mesh_displacement_signals(meshes, speed * t, speed, 80.0)
    f_time = u @ B.T + d @ Bk.T + dd @ Bc.T
    f_freq = np.zeros_like(f_time)
    for h in ex.harmonic_loads(model, "both", 80.0, direction):
        w = h.frequency_ratio * abs(speed)
        F = Bk @ h.delta + 1j * w * (Bc @ h.delta_c) + speed**2 * h.unbalance_shape
        f_freq += np.real(np.outer(np.exp(1j * w * t), F))
    assert names == ("gear1", "gear3")
    assert np.max(np.abs(f_time - f_freq)) < 1e-9 * np.max(np.abs(f_time))


def test_unbalance_force_rotates_with_its_shaft():
    """Shaft2 turns clockwise in condition 3: gear3's force vector turns clockwise too."""
    model = assemble(load_config(DEFAULT_RIG))
    bodies = ex.unbalance_bodies(model)
    g3 = next(b for b in bodies if b.name == "gear3")
    assert g3.speed_ratio < 0
    th = np.array([0.0, 0.01])
    u = ex.unbalance_signals((g3,), th, 1.0, 0.0)
    angle = np.arctan2(u[:, 1], u[:, 0])
    assert angle[1] < angle[0]
    assert np.allclose(np.hypot(u[:, 0], u[:, 1]), g3.mass_eccentricity_kg_m * g3.speed_ratio**2)


def test_acceleration_term():
    model = assemble(load_config(DEFAULT_RIG))
    b = ex.unbalance_bodies(model)[0]
    u = ex.unbalance_signals((b,), 0.0, 0.0, 100.0)
    assert u[0, 0] == pytest.approx(0.0)
    assert u[0, 1] == pytest.approx(-b.mass_eccentricity_kg_m * 100.0)


def test_delta_dot_is_the_rate_of_the_damped_part(model):
    meshes = ex.mesh_excitations(model)
    t = np.linspace(0.0, 0.01, 20001)
    speed = 200.0
    d, dd = ex.mesh_displacement_signals(meshes, speed * t, speed, 0.0)  # no load: no loaded TE
    num = np.gradient(d, t, axis=0)
    assert np.max(np.abs(num[5:-5] - dd[5:-5])) < 1e-4 * np.max(np.abs(dd))


def test_loaded_te_sign_and_size(model):
    meshes = ex.mesh_excitations(model)
    d, dd = ex.mesh_displacement_signals(meshes, 0.0, 0.0, 100.0, geometric=False, eccentricity=False)
    f0 = ex.mean_mesh_forces_n(model, 100.0)
    k = np.array([m.stiffness_n_per_m for m in model.train.meshes])
    assert np.allclose(d[0], -f0 / k * 0.1)  # at mesh phase 0 the mesh is stiffest: it deflects less
    assert np.all(dd == 0)


def test_load_path_and_mean_forces(model):
    assert ex.load_shaft(model) == "shaft3"
    f0 = ex.mean_mesh_forces_n(model, 50.0)
    for m, f in zip(model.train.meshes, f0, strict=True):
        gj = model.config.gear(m.driven_gear)
        torque = 50.0 * abs(model.train.speed_ratio["shaft3"] / model.train.speed_ratio[gj.shaft])
        assert f * m.base_radius_driven_m * math.cos(m.line_of_action_helix_rad) == pytest.approx(torque)


def test_mesh_input_matrix_columns(model):
    Bk, Bc = ex.mesh_input_matrices(model)
    for k, m in enumerate(model.train.meshes):
        assert np.allclose(Bk[:, k], m.stiffness_n_per_m * model.mesh_vectors[k])
        assert np.allclose(Bc[:, k], m.damping_n_s_per_m * model.mesh_vectors[k])


def test_no_excitation_gives_no_harmonics():
    model = assemble(config_from_dict(unexcited_dict()))
    assert ex.harmonic_loads(model, "both", 100.0) == ()
    assert ex.unbalance_input_matrix(model)[1].shape == (model.n_dof, 0)

"""The static load path of a rig with planetary stages: the elastic static deflection under a load vector, and from
it each stage mesh's force and each planet bearing's load.

q = K^+ f in the elastic subspace (the train's rigid rotation is free; a load that balances does no work on it), as
`gear_rig.engine.bearings.loads` does for the shaft bearings. The mesh force of a stage mesh is k a . q (compression
positive); planet n's bearing carries k_r (L q)_xy, L the planet-minus-pin motion of
`gear_rig.model.planetary.elements.planet_bearing_relative` (carrier-frame axes at carrier angle 0), the force of the
planet on its pin. A floating member, errors and the dynamic loads are not in it (the engine's contact meshes carry
those); the centrifugal preload m w_c^2 r_c of each planet bearing is added by `planet_bearing_loads`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from gear_rig.model.planetary.elements import planet_bearing_relative
from gear_rig.model.rigid import rigid_body_threshold_rad2_s2


def elastic_static(model, loads: np.ndarray) -> np.ndarray:
    """q [n_dof, cases] = K^+ loads [n_dof, cases] in the elastic subspace."""
    f = np.asarray(loads, dtype=float)
    w2, phi = scipy.linalg.eigh(model.K, model.M)
    elastic = w2 > rigid_body_threshold_rad2_s2(model)
    phi, w2 = phi[:, elastic], w2[elastic]
    return phi @ ((phi.T @ f.reshape(len(f), -1)) / w2[:, None])


def stage_mesh_forces(model, q: np.ndarray) -> np.ndarray:
    """[stage meshes (every stage's StageModel.meshes in turn), cases] mesh forces (N) of deflections q."""
    q = np.asarray(q, dtype=float).reshape(model.n_dof, -1)
    rows = [m.stiffness_n_per_m * m.vector for stage in model.planetary for m in stage.meshes]
    return np.array(rows).reshape(-1, model.n_dof) @ q


def planet_bearing_forces(model, q: np.ndarray) -> np.ndarray:
    """[stage planets (every stage's in turn), 2, cases]: x, y force (N, carrier frame) of each planet on its pin."""
    q = np.asarray(q, dtype=float).reshape(model.n_dof, -1)
    out = []
    for stage in model.planetary:
        cfg = stage.config
        k = cfg.planets.bearing.radial_n_per_m
        for n, dofs in enumerate(stage.planet_dofs):
            L = planet_bearing_relative(cfg.planets.angles_rad[n], cfg.carrier_radius_m)
            both = np.concatenate([dofs, stage.member_dofs["carrier"]])
            out.append(k * (L[:2] @ q[both]))
    return np.array(out).reshape(-1, 2, q.shape[1])


def centrifugal_preload_n(stage, input_speed_rad_s: float) -> np.ndarray:
    """[planets, 2]: the centrifugal force m w_c^2 r_c of each planet on its pin, radially outwards (carrier frame)."""
    cfg = stage.config
    w_c = stage.train.speed_ratio["carrier"] * input_speed_rad_s
    f = cfg.planets.mass_kg * w_c ** 2 * cfg.carrier_radius_m
    a = np.asarray(cfg.planets.angles_rad)
    return f * np.column_stack([np.cos(a), np.sin(a)])

"""Static radial loads of the bearings, for the load zone of the localized-defect model (bearing_defects.py).

Two static load cases of the linear model, superposed per block of samples:
  gravity   the shafts' own weight (shafts, gears, disks: the consistent mass matrix times a unit translation
            along -y, the rig's vertical axis, docs/housing.md), g = 9.81 m/s^2; the housing's weight goes to its
            mounts and does not load the bearings;
  torque    the load torque: the engine's torque input column (motor torque at the input, load torque at the
            output shaft, balanced), which loads the bearings through the meshes' mean forces.
Each case's static deflection q = K^+ f is taken in the elastic subspace (the torsional rigid-body rotation is
prescribed; neither load does work on it), the bearing's force on its housing is k L q (k the bearing's 6 x 6
stiffness, L its shaft-minus-housing motion), and its x, y part gives the radial load and the direction in which
the shaft presses on the bearing (the centre of the load zone).

A planet bearing's load (`<stage>.planet<n>`) is the pin's force on its planet in the carrier frame from the same
static solution (`gear_rig.model.planetary.loads`): the direction in which the pin presses on the elements.

Assumptions: the static load of the commanded load torque, updated every 512 samples (the engine's
LOAD_ZONE_SAMPLES; the dynamic mesh and unbalance forces, a motor drive's load fluctuation and ripple do not move
the load zone); a horizontal rig (gravity along -y); the mean tooth force of a contact mesh is the linear mesh's
(its mean stiffness is the linear one's).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from gear_rig.model.assembly import rigid_body_threshold_rad2_s2
from gear_rig.model.elements.bearing import bearing_stiffness

GRAVITY_M_S2 = 9.81


class BearingLoads:
    """load(torque_x_direction) -> {bearing: (radial load N, direction rad)} for the bearings in `bearings`."""

    def __init__(self, model, torque_column: np.ndarray, bearings: tuple[str, ...]):
        self.bearings = tuple(bearings)
        n = model.n_dof
        w2, phi = scipy.linalg.eigh(model.K, model.M)
        elastic = w2 > rigid_body_threshold_rad2_s2(model)
        phi, w2 = phi[:, elastic], w2[elastic]
        unit_y = np.zeros(n)
        for s in model.config.shafts:
            unit_y[model.dofs.shaft_dofs(s.name)[1::6]] = 1.0
        gravity = -GRAVITY_M_S2 * (model.M @ unit_y)
        loads = np.column_stack([gravity, np.asarray(torque_column, dtype=float)])
        q = phi @ ((phi.T @ loads) / w2[:, None])
        by_name = {b.name: b for b in model.config.bearings}
        self.gravity_n = np.zeros((len(self.bearings), 2))
        self.per_torque_n = np.zeros((len(self.bearings), 2))
        planets = _planet_bearings(model)
        for i, name in enumerate(self.bearings):
            if name in planets:     # a planet bearing: the pin's push on the planet (bearings/planet_defects.py)
                from gear_rig.model.planetary.loads import planet_bearing_forces
                f = -planet_bearing_forces(model, q)[planets[name]]
                self.per_torque_n[i] = f[:, 1]   # the planet's weight turns with the carrier: not in it
                continue
            L = model.bearing_relative_matrix(name)
            f = (bearing_stiffness(by_name[name]) @ (L @ q))[:2]
            self.gravity_n[i], self.per_torque_n[i] = f[:, 0], f[:, 1]

    def force_n(self, torque_x_direction: float) -> np.ndarray:
        """[bearings, 2]: the x, y force of each shaft on its bearing (N)."""
        return self.gravity_n + torque_x_direction * self.per_torque_n

    def load(self, torque_x_direction: float) -> dict:
        f = self.force_n(torque_x_direction)
        return {b: (float(math.hypot(*f[i])), float(math.atan2(f[i, 1], f[i, 0])))
                for i, b in enumerate(self.bearings)}


def _planet_bearings(model) -> dict:
    """{'<stage>.planet<n>': its row in `planet_bearing_forces`} of the model's stages."""
    out, k = {}, 0
    for stage in getattr(model, "planetary", ()):
        for n in range(stage.config.planets.count):
            out[f"{stage.name}.planet{n + 1}"] = k
            k += 1
    return out

"""Sliding friction and lubricant excitation at the contact meshes: the friction load of each mesh as two input
signals (the `friction` input group of gear_rig/engine/core/reduction.py), per block of samples.

Model (gear_rig.model.gears.friction for the tooth geometry): per contact mesh, with the mesh phase theta (base
pitches) and the mean tooth force F0 of the load torque (the quasi-static normal load),
  S(t) = sgn(w_1) mu(t) F0(t) sliding(theta),   M(t) = sgn(w_1) mu(t) F0(t) arm(theta)
(sliding, arm: the ideal pair's `FrictionShape`, interpolated linearly over a mesh cycle). The input columns put
-S along z x l on gear 1's centre and +S on gear 2's, the torques -M on gear 1 and M - T_1T_2 S on gear 2 (z axis).
The friction coefficient of a run: mu(t) = mu_run (1 + FILM_STD xi(t)), mu_run drawn per run seed uniformly in
MU_RANGE (lubricated ground steel gears: ISO/TR 14179-2's mean coefficients lie in this range; the oil's
temperature and condition of the day), xi a unit-variance first-order random process of corner FILM_CORNER_HZ
(the film's fluctuation: asperity contacts through a mixed-film EHL contact; Velex & Cahouet 2000 and Vaishya &
Singh 2001 take mu constant, this random part is an assumed lubricant component). So friction adds lines at the
mesh frequency and its harmonics across the line of action (where the tooth force has none) and, through mu(t), a
broadband random excitation of the mesh that changes from run to run.

Assumptions: the normal load is the quasi-static one of the commanded load torque, shared between the slices by
their stiffness (one-way coupling: the dynamic tooth force does not modulate the friction); the healthy pair's
shape for every pair (a damaged tooth's friction is the healthy one's); the drive flank (a torque reversal to the
coast flank keeps the drive flank's geometry); parallel meshes only (a planetary stage's sun-planet and ring-planet
meshes are frictionless). Random numbers in chunks: any cut of a run into blocks gives the
same samples (the filter state is carried).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

SEED_TAG = 0xF51C7
MU_RANGE = (0.04, 0.07)
FILM_STD = 0.10
FILM_CORNER_HZ = 1000.0
NOISE_CHUNK = 4096


def friction_columns(model, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The load shapes (n_dof) of mesh k's friction signals S and M (module docstring): S on the gear centres'
    x, y and gear 2's z torque, M on both gears' z torques."""
    from gear_rig.model.gears.pair import pair_of
    mesh = model.train.meshes[k]
    d1, d2 = model.gear_dofs(mesh.driving_gear), model.gear_dofs(mesh.driven_gear)
    a = np.asarray(model.mesh_vectors[k], dtype=float)     # over all DOFs: gear 1's x, y part is +n's
    line = a[d1[:2]] / math.hypot(*a[d1[:2]])           # the transverse line of action, from T_1 towards T_2
    tangent = np.array([-line[1], line[0]])            # z x l
    pair = pair_of(model.config, mesh.driving_gear, mesh.driven_gear)
    length = float(pair.roll_length_m(1, 0.0) + pair.roll_length_m(2, 0.0))
    s_col = np.zeros(model.n_dof)
    m_col = np.zeros(model.n_dof)
    s_col[d1[0]], s_col[d1[1]] = -tangent
    s_col[d2[0]], s_col[d2[1]] = tangent
    s_col[d2[5]] -= length
    m_col[d1[5]] -= 1.0
    m_col[d2[5]] += 1.0
    return s_col, m_col


class MeshFriction:
    """The friction signals of the contact meshes `tables` (MeshTables of gear_rig.engine.mesh.tables, those of
    the mesh-pair model), block by block: `signals(theta, input_speed, torque, out)`."""

    def __init__(self, model, tables, sample_rate_hz: float, run_seed: int):
        from gear_rig.model.excitation import mesh_excitations
        from gear_rig.model.gears.friction import friction_shape
        from gear_rig.model.gears.pair import material_of, mesh_phase, pair_of
        exc = mesh_excitations(model)
        n_par = len(model.train.meshes)     # a planetary stage's meshes (after the parallel ones) have no friction
        rubbing = [(j, t) for j, t in enumerate(tables) if t.model == 1 and t.mesh < n_par]
        self.meshes = tuple(t.mesh for _, t in rubbing)
        self.column_of = {k: j for j, k in enumerate(self.meshes)}       # the meshes' order in `theta`
        self._theta_col = [j for j, _ in rubbing]
        self._shape, self._f0, self._sigma = [], [], []
        for _, t in rubbing:
            mesh = model.train.meshes[t.mesh]
            gi = model.config.gear(mesh.driving_gear)
            shape = friction_shape(pair_of(model.config, gi.name, mesh.driven_gear), t.points_per_pitch,
                                   material=material_of(model.config, gi))
            self._shape.append((np.append(shape.sliding, shape.sliding[0]), np.append(shape.arm_m, shape.arm_m[0])))
            self._f0.append(abs(exc[t.mesh].force_per_load_torque_per_m))
            self._sigma.append(mesh_phase(model, t.mesh)[2])
        rng = np.random.Generator(np.random.SFC64(np.random.SeedSequence(int(run_seed), spawn_key=(SEED_TAG,))))
        self.mu_run = rng.uniform(*MU_RANGE, size=len(self.meshes))
        self._rng = rng
        self._noise = np.zeros((0, len(self.meshes)))
        r = math.exp(-2.0 * math.pi * FILM_CORNER_HZ / float(sample_rate_hz))
        self._filter = (np.array([math.sqrt(1.0 - r * r)]), np.array([1.0, -r]))
        # the film process starts in its stationary distribution (first-order filter state r y_-1, y_-1 ~ N(0, 1))
        self._zi = [np.array([r * y]) for y in rng.standard_normal(len(self.meshes))]

    def _draws(self, n: int) -> np.ndarray:
        while self._noise.shape[0] < n:
            self._noise = np.concatenate((self._noise, self._rng.standard_normal((NOISE_CHUNK, len(self.meshes)))))
        out, self._noise = self._noise[:n], self._noise[n:]
        return out

    def signals(self, theta: np.ndarray, input_speed_rad_s: np.ndarray, torque_n_m: np.ndarray,
                out: np.ndarray) -> np.ndarray:
        """out[n, 2 x meshes] = (S, M) per mesh (N, N m) for the contact meshes' phases theta[n, contact meshes],
        the input speed (rad/s, signed) and the load torque (N m) of each sample."""
        noise = self._draws(theta.shape[0])
        b, a = self._filter
        direction = np.sign(input_speed_rad_s)
        for j, col in enumerate(self._theta_col):
            xi, self._zi[j] = scipy.signal.lfilter(b, a, noise[:, j], zi=self._zi[j])
            load = self.mu_run[j] * (1.0 + FILM_STD * xi) * self._f0[j] * np.abs(torque_n_m)
            frac = np.mod(theta[:, col], 1.0)
            sliding, arm = self._shape[j]
            grid = np.arange(sliding.size) / (sliding.size - 1)
            sign = self._sigma[j] * direction * load
            out[:, 2 * j] = sign * np.interp(frac, grid, sliding)
            out[:, 2 * j + 1] = sign * np.interp(frac, grid, arm)
        return out

"""Gear-mesh contact in the engine: which meshes have a contact model, their tooth-pair tables, and the kernel call.

Model (per mesh; the kernel is gear_rig/engine/mesh/kernels.py `contact_scan`): the gear bodies' relative approach along
the line of action p = a . q (the seed's mesh vector) is shared by every tooth pair in contact. Pair n (counted along
the mesh, n = floor(theta) - l for the mesh phase theta in base pitches) is at path coordinate s = theta - n; it is in
contact for 0 <= s < epsilon_gamma with stiffness k_n(s) and separation e_n(s) = e_tooth1(s) + e_tooth2(s) (pitch,
profile and damage deviations of its two teeth, positive = material missing), so its compression is
d = p - delta - e_n(s) (delta: the configured transmission-error harmonics and eccentricities, as for linear meshes)
and it carries k_n(s) d while d > 0 (drive flank), nothing in the backlash gap, and k_n(s)(d + b) when d < -b (back
flank; the back flank is taken with the drive flank's stiffness at the same phase, as in Kahraman & Singh 1990).
The mesh damper c acts in proportion to the stiffness in contact, c K_A / k_m, so it vanishes when the teeth
separate. The mean of the ideal pair stiffness sum over a mesh cycle is the mesh stiffness of the linear model
(modal analysis), so only the fluctuation, the errors and the contact loss are new (Velex & Maatar 1996; Parker,
Vijayakar & Imajo 2000; Kahraman & Blankenship 1997 for the resulting softening and jumps).

Tables (`MeshTables`): the pair stiffness depends on the damage of its two teeth (a few variants per gear), the
separation is the sum of two per-tooth tables, so a mesh needs z1 + z2 error tables and a handful of stiffness
tables, whatever its hunting period lcm(z1, z2) (the tooth indices of pair n come from `t1map`, `t2map`).
"""

from __future__ import annotations

import threading
import weakref

import numpy as np

from gear_rig.engine.mesh import kernels
from gear_rig.engine.mesh.table_types import MeshTables, stack_tables

_TABLE_CACHES: dict[int, tuple[weakref.ref, dict]] = {}
_TABLE_CACHES_LOCK = threading.Lock()


def table_cache(model) -> dict:
    """The fault-independent tooth-pair tables of `model` (immutable), shared by all its engines: a fleet worker
    sets up an engine per run on one memoised model, and these tables cost about 60 ms a set-up on the default rig.
    Dropped with the model."""
    with _TABLE_CACHES_LOCK:
        entry = _TABLE_CACHES.get(id(model))
        if entry is not None and entry[0]() is model:
            return entry[1]
        cache: dict = {}
        _TABLE_CACHES[id(model)] = (weakref.ref(model), cache)
        weakref.finalize(model, _TABLE_CACHES.pop, id(model), None)
        return cache


class MeshContact:
    """The contact meshes of a model under engine settings, and their kernel arrays (rebuilt on tooth faults)."""

    def __init__(self, model, settings, shaft_names: list[str]):
        self.model, self.settings = model, settings
        self._cache = table_cache(model)
        self._instance_cache: dict = {}      # this engine's tooth-error tables (its instance seed)
        self.tables = self._build(None)
        self.meshes = np.array([t.mesh for t in self.tables], dtype=np.intp)
        self.n_meshes = len(self.tables)
        self._arrays = self._stack(self.tables) if self.tables else None
        nm = self.n_meshes           # the contact kernel's work arrays (it allocates nothing itself)
        self._work_obs = np.zeros(2 * nm)
        self._work_kl, self._work_el = np.zeros((nm, kernels.MAX_PAIRS)), np.zeros((nm, kernels.MAX_PAIRS))
        self._work_npair = np.zeros(nm, dtype=np.int64)
        self.phase_rates = [t.phase_rate for t in self.tables]
        self.phase_periods = [float(t.period) for t in self.tables]
        self.phase_offsets = [t.phase_offset for t in self.tables]

    def _build(self, faults) -> list[MeshTables]:
        from gear_rig.engine.mesh.tables import build_mesh_tables
        tables = build_mesh_tables(self.model, self.settings, faults, self._cache, self._instance_cache)
        shafts = [s.name for s in self.model.config.shafts]
        self._driving_shaft = [shafts.index(self.model.config.gear(self.model.train.meshes[t.mesh].driving_gear).shaft)
                               for t in tables]
        if self.model.planetary:    # the stages' meshes after the parallel ones (engine/mesh/stage_tables.py)
            from gear_rig.engine.mesh.stage_tables import build_stage_tables
            stage = build_stage_tables(self.model, self.settings, faults, self._cache, self._instance_cache)
            tables = tables + stage
            self._driving_shaft += [-1] * len(stage)
        return tables

    def feedback_columns(self, layout) -> np.ndarray:
        """The input columns of the contact meshes' feedback dF: a parallel mesh's in the `mesh_force` group, a stage
        mesh's in `stage_mesh_force` (core/reduction.py)."""
        n_par = len(self.model.train.meshes)
        mf = layout.slices["mesh_force"].start
        sf = layout.slices["stage_mesh_force"].start if "stage_mesh_force" in layout.slices else 0
        return np.array([mf + k if k < n_par else sf + k - n_par for k in self.meshes], dtype=np.intp)

    def set_faults(self, faults) -> None:
        if not self.tables:
            return
        tables = self._build(faults)
        if [t.mesh for t in tables] != list(self.meshes):
            raise ValueError("a fault change must not change which meshes have a contact model")
        self.tables = tables
        self._arrays = self._stack(tables)

    def _stack(self, tables) -> dict:
        """The kernel's arrays; a rig with planetary stages has its meshes solved as one coupled set (kernels.py)."""
        arrays = stack_tables(tables)
        if self.model.planetary:
            arrays["mesh_i"][:, 2] = 1
        return arrays

    def delta_views(self, u: np.ndarray, cols: np.ndarray, layout) -> tuple[np.ndarray, np.ndarray]:
        """delta and delta_dot [n, contact meshes] from the active input columns (zeros if not active)."""
        n = u.shape[0]
        where = {int(c): i for i, c in enumerate(cols)}
        d0, dd0 = layout.slices["delta"].start, layout.slices["ddelta"].start
        delta = np.zeros((n, self.n_meshes))
        ddelta = np.zeros((n, self.n_meshes))
        n_par = len(self.model.train.meshes)
        for j, k in enumerate(self.meshes):
            if k < n_par and d0 + k in where:     # (a stage mesh has no displacement excitation input)
                delta[:, j] = u[:, where[d0 + k]]
                ddelta[:, j] = u[:, where[dd0 + k]]
        return delta, ddelta

    def add_periodic_force(self, shaft, theta, torque_n_m, f, fb_cols) -> None:
        """Start state: add the contact feedback linearised about the static mesh deflection, dF = (K(theta) - k_m)
        p0 with K the ideal pairs' summed stiffness and p0 = F0 / k_m (the loaded transmission error of ideal
        gears), for the meshes whose driving gear is on `shaft`, at that shaft's angles theta[N] (rad); other
        shafts' angles are 0. shaft None: the constant part (zero: the mean of K is k_m). The tooth errors'
        hunting-period part is left to the start transient (a few mesh periods)."""
        if shaft is None or not self.tables:
            return
        from gear_rig.model.excitation import mesh_excitations
        exc = mesh_excitations(self.model)
        for j, t in enumerate(self.tables):
            if t.model != 1 or self._driving_shaft[j] != shaft:     # (stage meshes: -1, their periodic part is left to
                continue                                            # the start transient)
            ratio = self.model.train.speed_ratio[self.model.config.shafts[shaft].name]
            phase = t.phase_rate / ratio * theta + t.phase_offset      # theta is this shaft's own angle
            ideal = MeshTables(**{**t.__dict__, "v1": np.zeros_like(t.v1), "v2": np.zeros_like(t.v2),
                                  "e1": np.zeros_like(t.e1), "e2": np.zeros_like(t.e2)})
            K = ideal.pair_values(phase)[0].sum(axis=1)
            p0 = exc[t.mesh].force_per_load_torque_per_m * torque_n_m / t.stiffness_n_per_m
            f[:, fb_cols[j]] += (K - t.stiffness_n_per_m) * p0

    def scan(self, sys, parts, W, P, theta, delta, ddelta, z, dF, active, X, dFout, Fout, stats) -> None:
        a = self._arrays
        kernels.contact_scan(sys.lam_re, sys.lam_im, W, P, parts["cobs"], parts["dfb"], parts["gfb"], theta, delta,
                             ddelta, a["mesh_f"], a["mesh_i"], a["eps_q"], a["hunt"], a["t1map"], a["t2map"],
                             a["mapofs"], a["v1"], a["v2"], a["v1ofs"], a["v2ofs"], a["nv2"], a["kofs"], a["ktab"],
                             a["e1tab"], a["e2tab"], a["e1ofs"], a["e2ofs"], z, dF, active, X, dFout, Fout, stats,
                             self._work_obs, self._work_kl, self._work_el, self._work_npair)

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
        self._instance_cache = self._cache   # the tooth-error tables per instance seed, shared with its engines
        self.tables = self._build(None)
        self.meshes = np.array([t.mesh for t in self.tables], dtype=np.intp)
        self.n_meshes = len(self.tables)
        self._arrays = self._stack(self.tables) if self.tables else None
        nm = self.n_meshes           # the contact kernel's work arrays (it allocates nothing itself)
        self._work_obs = np.zeros(2 * nm)
        self._work_kl, self._work_el = np.zeros((nm, kernels.MAX_PAIRS)), np.zeros((nm, kernels.MAX_PAIRS))
        self._work_npair = np.zeros(nm, dtype=np.int64)
        self._pair_rows = np.zeros((nm, kernels.MAX_PAIRS, 3), dtype=np.int64)     # the kernel's table-row cache
        self._pair_floor = np.full(nm, np.iinfo(np.int64).min, dtype=np.int64)
        self._conditions = None          # (stiffness factor, damping factor, backlash change m) per contact mesh
        self.phase_rates = [t.phase_rate for t in self.tables]
        self.phase_periods = [float(t.period) for t in self.tables]
        self.phase_offsets = [t.phase_offset for t in self.tables]

    def _build(self, faults) -> list[MeshTables]:
        from gear_rig.engine.mesh.tables import build_mesh_tables
        tables = build_mesh_tables(self.model, self.settings, faults, self._cache, self._instance_cache)
        shafts = [s.name for s in self.model.config.shafts]
        self._driving_shaft = [shafts.index(self.model.config.gear(self.model.train.meshes[t.mesh].driving_gear).shaft)
                               for t in tables]
        self._driven_shaft = [shafts.index(self.model.config.gear(self.model.train.meshes[t.mesh].driven_gear).shaft)
                              for t in tables]
        if self.model.planetary:    # the stages' meshes after the parallel ones (engine/mesh/stage_tables.py)
            from gear_rig.engine.mesh.stage_tables import build_stage_tables
            stage = build_stage_tables(self.model, self.settings, faults, self._cache, self._instance_cache)
            tables = tables + stage
            self._driving_shaft += [-1] * len(stage)
            self._driven_shaft += [-1] * len(stage)
        return tables

    def feedback_columns(self, layout) -> np.ndarray:
        """The input columns of the contact meshes' feedback dF: a parallel mesh's in the `mesh_force` group, a stage
        mesh's in `stage_mesh_force` (core/reduction.py)."""
        n_par = len(self.model.train.meshes)
        mf = layout.slices["mesh_force"].start
        sf = layout.slices["stage_mesh_force"].start if "stage_mesh_force" in layout.slices else 0
        return np.array([mf + k if k < n_par else sf + k - n_par for k in self.meshes], dtype=np.intp)

    def set_faults(self, faults, tables=None, arrays=None) -> None:
        """Tables of resolved `faults` (built now unless given: build_mesh_tables of this model and settings, and
        their stack_tables arrays; a planetary rig's are always built here, with its stage meshes)."""
        if not self.tables:
            return
        tables = self._build(faults) if tables is None else list(tables)
        if [t.mesh for t in tables] != list(self.meshes):
            raise ValueError("a fault change must not change which meshes have a contact model")
        self.tables = tables
        self._arrays = self._stack(tables) if arrays is None else self._coupled(arrays)
        self._pair_floor[:] = np.iinfo(np.int64).min        # the cached table rows are the old tables'
        if self._conditions is not None:
            self.set_conditions(*self._conditions)

    def _stack(self, tables) -> dict:
        """The kernel's arrays; a rig with planetary stages has its meshes solved as one coupled set (kernels.py)."""
        return self._coupled(stack_tables(tables))

    def _coupled(self, arrays: dict) -> dict:
        if self.model.planetary:
            arrays["mesh_i"][:, 2] = 1
        return arrays

    def set_conditions(self, stiffness_factor, damping_factor, backlash_change_m) -> None:
        """The day's mesh conditions (gear_rig/engine/mesh/conditions.py): each contact mesh's tooth-pair stiffness
        times stiffness_factor[j], its tooth damper times damping_factor[j], its backlash plus backlash_change_m[j]
        (from the tables' values; the linear model's k_m and c_m stay, the contact feedback carries the difference).
        A constant-stiffness contact mesh (one virtual pair of stiffness k_m) keeps its stiffness. Kept for the tables
        a fault change builds."""
        if not self.tables:
            return
        sf = np.asarray(stiffness_factor, dtype=float)
        df = np.asarray(damping_factor, dtype=float)
        db = np.asarray(backlash_change_m, dtype=float)
        self._conditions = (sf, df, db)
        a = self._arrays
        if "ktab_base" not in a:
            a["ktab_base"] = a["ktab"].copy()
            rows = np.zeros(len(a["ktab"]), dtype=np.intp)
            for j, t in enumerate(self.tables):
                if t.model == 1:
                    rows[a["kofs"][j]:a["kofs"][j] + len(t.k_tables)] = j
            a["ktab_mesh"] = rows
        np.multiply(a["ktab_base"], sf[a["ktab_mesh"]][:, None], out=a["ktab"])
        for j, t in enumerate(self.tables):
            a["mesh_f"][j, 5] = df[j]
            a["mesh_f"][j, 2] = max(0.0, t.backlash_m + db[j])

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
        """Start state: add the contact feedback linearised about the static mesh deflection,
        dF = (K(theta) - k_m) p0 - sum_l k_l(theta) e_l(theta), K the summed stiffness of the pairs in contact,
        p0 = F0 / k_m (the loaded transmission error of ideal gears) and e_l the pairs' separations (tooth errors).
        Both parts are sums of functions of one shaft angle each: the pair stiffness and the driving gear's tooth
        deviations follow the driving gear's shaft (its tooth in contact and the mesh phase are functions of that
        shaft's angle), the driven gear's deviations follow the driven gear's shaft. So the meshes whose driving
        gear is on `shaft` get (K - k_m) p0 - sum k e1, those whose driven gear is on it get - sum k e2, at that
        shaft's angles theta[N] (rad; other shafts at 0). shaft None: the constant part (none: each shaft's
        function carries its own mean). A damaged tooth's stiffness counts with its own gear's shaft (a pair of two
        damaged teeth is linearised as the sum of the two)."""
        if shaft is None or not self.tables:
            return
        from gear_rig.model.excitation import mesh_excitations
        exc = mesh_excitations(self.model)
        for j, t in enumerate(self.tables):
            if t.model != 1 or shaft not in (self._driving_shaft[j], self._driven_shaft[j]):
                continue                # (stage meshes: -1, their periodic part is left to the start transient)
            ratio = self.model.train.speed_ratio[self.model.config.shafts[shaft].name]
            phase = t.phase_rate / ratio * theta + t.phase_offset      # theta is this shaft's own angle
            p0 = exc[t.mesh].force_per_load_torque_per_m * torque_n_m / t.stiffness_n_per_m
            zero = dict(v1=np.zeros_like(t.v1), v2=np.zeros_like(t.v2), e1=np.zeros_like(t.e1),
                        e2=np.zeros_like(t.e2))
            scale = 1.0 if self._conditions is None else float(self._conditions[0][j])   # the day's stiffness
            if shaft == self._driving_shaft[j]:
                own = MeshTables(**{**t.__dict__, **zero, "v1": t.v1, "e1": t.e1})
                k, e = own.pair_values(phase)
                k = k * scale if scale != 1.0 else k
                f[:, fb_cols[j]] += (k.sum(axis=1) - t.stiffness_n_per_m) * p0 - (k * e).sum(axis=1)
            if shaft == self._driven_shaft[j]:
                own = MeshTables(**{**t.__dict__, **zero, "v2": t.v2, "e2": t.e2})
                k, e = own.pair_values(phase)
                k = k * scale if scale != 1.0 else k
                f[:, fb_cols[j]] -= (k * e).sum(axis=1)
                if t.v2.any():
                    ideal = scale * MeshTables(**{**t.__dict__, **zero}).pair_values(phase)[0].sum(axis=1)
                    f[:, fb_cols[j]] += (k.sum(axis=1) - ideal) * p0

    def scan(self, sys, parts, W, P, theta, delta, ddelta, z, dF, active, X, dFout, Fout, stats) -> None:
        a = self._arrays
        kernels.contact_scan(sys.lam_re, sys.lam_im, W, P, parts["cobs"], parts["dfb"], parts["gfb"], theta, delta,
                             ddelta, a["mesh_f"], a["mesh_i"], a["eps_q"], a["hunt"], a["t1map"], a["t2map"],
                             a["mapofs"], a["v1"], a["v2"], a["v1ofs"], a["v2ofs"], a["nv2"], a["kofs"], a["ktab"],
                             a["e1tab"], a["e2tab"], a["e1ofs"], a["e2ofs"], z, dF, active, X, dFout, Fout, stats,
                             self._work_obs, self._work_kl, self._work_el, self._work_npair, self._pair_floor,
                             self._pair_rows)

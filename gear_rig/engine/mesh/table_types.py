"""The data of one contact mesh for the engine's kernel (`MeshTables`), the constant-stiffness mesh, and the
kernel's concatenated arrays of a set of meshes. The tables themselves are built from the gear geometry by
`gear_rig.engine.mesh.tables`; `gear_rig.engine.mesh.contact` runs the kernel on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeshTables:
    """One contact mesh's data for the kernel. Path grid: Q points per base pitch, G = ceil(eps Q) + 2 points
    (the last ones zero: a pair leaves contact smoothly over one grid step).

    mesh: index in model.train.meshes; model: 0 = constant stiffness k_m (no pair tables), 1 = pair tables;
    phase_rate: mesh phase (pitches) per radian of input-shaft angle; phase_offset: phase at angle 0; period: the
    hunting period (pairs) after which the same tooth pairs meet again; k_tables[combo, G] (N/m), combo = v1[tooth1] x
    n_v2 + v2[tooth2]; e1[tooth1, G], e2[tooth2, G] (m); t1map[n], t2map[n] (tooth indices of pair n mod period)."""

    mesh: int
    model: int
    stiffness_n_per_m: float
    damping_n_s_per_m: float
    backlash_m: float
    contact_loss: bool
    phase_rate: float
    phase_offset: float
    period: int
    epsilon_gamma: float = 0.0
    points_per_pitch: int = 1
    k_tables: np.ndarray | None = None
    v1: np.ndarray | None = None
    v2: np.ndarray | None = None
    e1: np.ndarray | None = None
    e2: np.ndarray | None = None
    t1map: np.ndarray | None = None
    t2map: np.ndarray | None = None

    @property
    def grid_points(self) -> int:
        return 2 if self.model == 0 else int(self.k_tables.shape[1])

    def pair_values(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k [n, pairs], e [n, pairs]) of the pairs in contact at phases theta (numpy reference of the kernel's
        table look-up; zero stiffness for slots beyond the pairs in contact)."""
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        if self.model == 0:
            return np.full((len(theta), 1), self.stiffness_n_per_m), np.zeros((len(theta), 1))
        Q, G = self.points_per_pitch, self.grid_points
        fl = np.floor(theta)
        x = (theta - fl) * Q
        i0 = x.astype(int)
        t = x - i0
        L = int(math.ceil(self.epsilon_gamma)) + 1
        k = np.zeros((len(theta), L))
        e = np.zeros((len(theta), L))
        for lag in range(L):
            gi = i0 + lag * Q
            ok = gi < G - 1
            n = (fl.astype(np.int64) - lag) % self.period
            t1, t2 = self.t1map[n], self.t2map[n]
            combo = self.v1[t1] * (int(self.v2.max()) + 1) + self.v2[t2]
            g = np.minimum(gi, G - 2)
            kk = self.k_tables[combo, g] * (1 - t) + self.k_tables[combo, g + 1] * t
            ee = (self.e1[t1, g] * (1 - t) + self.e1[t1, g + 1] * t + self.e2[t2, g] * (1 - t)
                  + self.e2[t2, g + 1] * t)
            k[:, lag] = np.where(ok, kk, 0.0)
            e[:, lag] = np.where(ok, ee, 0.0)
        return k, e

    def mean_stiffness_n_per_m(self, points: int = 4096) -> float:
        """Mean over the hunting period of the summed pair stiffness (N/m)."""
        if self.model == 0:
            return self.stiffness_n_per_m
        theta = (np.arange(points * self.period) + 0.5) / points
        return float(self.pair_values(theta)[0].sum(axis=1).mean())


def constant_tables(model, k: int, backlash_m: float = math.inf, contact_loss: bool = True) -> MeshTables:
    """A contact mesh with the linear model's constant stiffness and no tooth errors: only contact loss and
    backlash are new. With contact_loss False and no backlash it is exactly the linear mesh."""
    mesh = model.train.meshes[k]
    ratio = model.train.speed_ratio[model.config.gear(mesh.driving_gear).shaft]
    return MeshTables(k, 0, mesh.stiffness_n_per_m, mesh.damping_n_s_per_m, backlash_m, contact_loss,
                      phase_rate=abs(ratio) * mesh.driving_teeth / (2 * math.pi), phase_offset=0.0, period=1)


def stack_tables(tables: list[MeshTables]) -> dict:
    """The kernel's concatenated arrays for a list of meshes."""
    nm = len(tables)
    gmax = max([t.grid_points for t in tables] + [2])
    mesh_f = np.zeros((nm, 6))
    mesh_i = np.zeros((nm, 3), dtype=np.int64)      # (model, contact_loss, coupled: set by MeshContact)
    eps_q = np.zeros((nm, 3))
    hunt = np.ones(nm, dtype=np.int64)
    ofs = {name: np.zeros(nm, dtype=np.int64) for name in ("map", "v1", "v2", "k", "e1", "e2")}
    nv2 = np.ones(nm, dtype=np.int64)
    t1, t2, v1, v2, kt, e1, e2 = [], [], [], [], [], [], []
    counts = dict.fromkeys(ofs, 0)
    for m, t in enumerate(tables):
        mesh_f[m, :6] = (t.stiffness_n_per_m, t.damping_n_s_per_m, t.backlash_m, 1.0, 1.0, 1.0)
        mesh_i[m, :2] = (t.model, int(t.contact_loss))
        for name in ofs:
            ofs[name][m] = counts[name]
        if t.model == 0:
            continue
        hunt[m] = t.period
        eps_q[m] = (t.epsilon_gamma, t.points_per_pitch, t.grid_points - 1)
        nv2[m] = int(t.v2.max()) + 1
        pad = lambda a: np.pad(a, ((0, 0), (0, gmax - a.shape[1])))  # noqa: E731
        for name, lst, arr in (("map", t1, t.t1map), ("v1", v1, t.v1), ("v2", v2, t.v2), ("k", kt, pad(t.k_tables)),
                               ("e1", e1, pad(t.e1)), ("e2", e2, pad(t.e2))):
            lst.append(arr)
            counts[name] += len(arr)
        t2.append(t.t2map)

    def cat(lst, dtype, width=None):
        if lst:
            return np.ascontiguousarray(np.concatenate(lst).astype(dtype))
        return np.zeros((1, width), dtype) if width else np.zeros(1, dtype)

    return dict(mesh_f=mesh_f, mesh_i=mesh_i, eps_q=eps_q, hunt=hunt, t1map=cat(t1, np.int64),
                t2map=cat(t2, np.int64), mapofs=ofs["map"], v1=cat(v1, np.int64), v2=cat(v2, np.int64),
                v1ofs=ofs["v1"], v2ofs=ofs["v2"], nv2=nv2, kofs=ofs["k"], ktab=cat(kt, float, gmax),
                e1tab=cat(e1, float, gmax), e2tab=cat(e2, float, gmax), e1ofs=ofs["e1"], e2ofs=ofs["e2"])

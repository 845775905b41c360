"""Proximity-probe runout in the engine: each probe at a bearing reads its shaft's probe-track runout (the instance's
`TrackRunout`, gear_rig/model/variability/instance.py) on top of the journal's motion relative to the housing, before
its noise and anti-alias filter (the runout is in the gap the probe measures). A probe looking along direction psi
(x: 0, y: pi/2) at its shaft turned by phi reads r(psi - phi). Per sample that is a look-up: r is tabulated over one
revolution of the track at TABLE_POINTS points and interpolated linearly (the tracks hold orders up to 8, so the
interpolation is within 3e-4 of the highest order's amplitude), in a compiled kernel (`runout_rows`).
Probes elsewhere (a body or shaft node) and the z direction read none.
"""

from __future__ import annotations

import math

import numpy as np

from gear_rig.engine.base.jit import njit

TABLE_POINTS = 1024


@njit(refcount=False)
def runout_rows(phi, shaft, psi_rev, table, out):
    """out[k, j] = table[j] at the track angle (psi_j - phi[k, shaft_j]) / 2 pi (revolutions, periodic), linear
    between its TABLE_POINTS points (table[j] holds TABLE_POINTS + 1 values: the first repeated at the end)."""
    n = phi.shape[0]
    m = table.shape[1] - 1
    inv = 1.0 / (2.0 * math.pi)
    for k in range(n):
        for j in range(shaft.shape[0]):
            u = psi_rev[j] - phi[k, shaft[j]] * inv
            u -= math.floor(u)
            x = u * m
            i = int(x)
            if i >= m:
                i = m - 1
            f = x - i
            out[k, j] = table[j, i] + f * (table[j, i + 1] - table[j, i])


class ProbeRunout:
    """The runout of the sensor rows that are proximity probes at a bearing with a drawn track."""

    def __init__(self, model, sensor_channel_specs, shaft_names, tracks: dict):
        bearings = {b.name: b for b in model.config.bearings}
        rows, shafts, psi, tables, coef = [], [], [], [], []
        directions = {}
        grid = 2 * math.pi * np.arange(TABLE_POINTS + 1) / TABLE_POINTS
        for i, spec in enumerate(sensor_channel_specs):
            # a spec appears once per direction, in order: count which direction this row is
            seen = directions.setdefault(spec.name, 0)
            directions[spec.name] = seen + 1
            d = spec.directions[seen]
            if spec.kind != "proximity" or spec.location not in bearings or d == "z":
                continue
            track = tracks.get(spec.location)
            if track is None:
                continue
            rows.append(i)
            shafts.append(shaft_names.index(bearings[spec.location].shaft))
            psi.append(0.0 if d == "x" else 0.25)
            tables.append(track.radius_m(grid))
            # r(psi - phi) = sum_k A_k cos(k phi) + B_k sin(k phi) (for the start state's harmonics)
            a, b = np.asarray(track.cos_m), np.asarray(track.sin_m)
            k = np.arange(1, len(a) + 1)
            ang = 2 * math.pi * psi[-1] * k
            coef.append((a * np.cos(ang) + b * np.sin(ang), a * np.sin(ang) - b * np.cos(ang)))
        self.rows = np.asarray(rows, dtype=np.intp)
        self._shaft = np.asarray(shafts, dtype=np.int64)
        self._psi = np.asarray(psi, dtype=float)
        self._table = np.ascontiguousarray(np.array(tables).reshape(len(rows), TABLE_POINTS + 1))
        self._coef = coef

    @property
    def active(self) -> bool:
        return len(self.rows) > 0

    def add_steady(self, level: np.ndarray, phi0: np.ndarray, harmonic_index) -> None:
        """Add the runout to the start state's harmonic levels of the sensor rows: level[h, sensor row] of
        x_k = sum_h level_h mu_h^k (gear_rig.engine.core.start_state), harmonic_index(shaft, order) the index h of a
        shaft's signed order; phi0: the shaft angles at the first sample. cos(k phi) = (e^{ik phi} + e^{-ik phi}) / 2,
        so order +k carries (A - iB) / 2 e^{ik phi0} and order -k its conjugate."""
        for j, (row, s) in enumerate(zip(self.rows, self._shaft, strict=True)):
            A, B = self._coef[j]
            for k in range(1, len(A) + 1):
                c = 0.5 * (A[k - 1] - 1j * B[k - 1]) * np.exp(1j * k * phi0[s])
                level[harmonic_index(int(s), k), row] += c
                level[harmonic_index(int(s), -k), row] += np.conj(c)

    def values(self, phi: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Runout [n, rows] (m) of a block with the shaft angles phi [n, shafts] (rad) into out (C-contiguous)."""
        runout_rows(np.ascontiguousarray(phi), self._shaft, self._psi, self._table, out)
        return out

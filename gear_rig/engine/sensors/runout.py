"""Proximity-probe runout in the engine: each probe at a bearing reads its shaft's probe-track runout (the instance's
`TrackRunout`, gear_rig/model/variability/instance.py) on top of the journal's motion relative to the housing, before
its noise and anti-alias filter (the runout is in the gap the probe measures). A probe looking along direction psi
(x: 0, y: pi/2) at its shaft turned by phi reads r(psi - phi):
    r(psi - phi) = sum_k a_k cos(k (psi - phi)) + b_k sin(k (psi - phi)),
evaluated per block from the shaft's rigid angle (its cosine and sine, harmonics by the angle-addition recurrence).
Probes elsewhere (a body or shaft node) and the z direction read none.
"""

from __future__ import annotations

import math

import numpy as np


class ProbeRunout:
    """The runout of the sensor rows that are proximity probes at a bearing with a drawn track."""

    def __init__(self, model, sensor_channel_specs, shaft_names, tracks: dict):
        bearings = {b.name: b for b in model.config.bearings}
        rows, shafts, coef = [], [], []
        directions = {}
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
            psi = 0.0 if d == "x" else 0.5 * math.pi
            # r(psi - phi) = sum_k A_k cos(k phi) + B_k sin(k phi)
            a, b = np.asarray(track.cos_m), np.asarray(track.sin_m)
            k = np.arange(1, len(a) + 1)
            rows.append(i)
            shafts.append(shaft_names.index(bearings[spec.location].shaft))
            coef.append((a * np.cos(k * psi) + b * np.sin(k * psi), a * np.sin(k * psi) - b * np.cos(k * psi)))
        self.rows = np.asarray(rows, dtype=np.intp)
        self.orders = max((len(c[0]) for c in coef), default=0)
        K = self.orders
        # per shaft: the columns (rows of this object) it drives and their coefficients [2 K, columns] against the
        # harmonics [cos phi .. cos K phi, sin phi .. sin K phi]
        self._groups = []
        for s in sorted(set(shafts)):
            cols = [j for j, sh in enumerate(shafts) if sh == s]
            m = np.zeros((2 * K, len(cols)))
            for c, j in enumerate(cols):
                A, B = coef[j]
                m[:len(A), c], m[K:K + len(B), c] = A, B
            self._groups.append((s, np.asarray(cols, dtype=np.intp), m))

    @property
    def active(self) -> bool:
        return len(self.rows) > 0

    def values(self, cos: np.ndarray, sin: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Runout [n, rows] (m) of a block with cos / sin of the shaft angles [n, shafts] into out."""
        n, K = cos.shape[0], self.orders
        h = np.empty((2 * K, n))                # harmonics, one contiguous row each
        for s, cols, m in self._groups:
            c1, s1 = np.ascontiguousarray(cos[:, s]), np.ascontiguousarray(sin[:, s])
            h[0], h[K] = c1, s1
            for k in range(1, K):               # cos (k+1) phi, sin (k+1) phi by angle addition
                np.subtract(h[k - 1] * c1, h[K + k - 1] * s1, out=h[k])
                np.add(h[K + k - 1] * c1, h[k - 1] * s1, out=h[K + k])
            out[:, cols] = h.T @ m
        return out

"""Blocked scan of the diagonal recursion z_{j+1} = lam * z_j + w_j, vectorised over groups of `group` points.

Two short Python loops (`group` steps over all groups at once, then one step per group) instead of one per
point. Every point's value comes from the same arithmetic whatever the number of groups, so results do not
depend on how a run is cut into calls as long as groups start at the same indices.
"""

from __future__ import annotations

import numpy as np


class Scanner:
    """Scans of `len(lam)` complex states in groups of `group` points."""

    def __init__(self, lam: np.ndarray, group: int):
        self.lam, self.group = lam, group
        self.lam_pow = lam[None, :] ** np.arange(group)[:, None]
        self.lam_group = lam**group

    def run(self, z0: np.ndarray, w: np.ndarray, out: np.ndarray) -> np.ndarray:
        """States before each point into out[n_groups, group, nz] (any strides) from z0 and w[n_groups, group, nz].

        Returns the states at the group starts, [n_groups + 1, nz] (the last: after the last point).
        """
        G, lam = self.group, self.lam
        ng = w.shape[0]
        out[:, 0] = 0.0
        for i in range(1, G):
            np.multiply(out[:, i - 1], lam, out=out[:, i])
            out[:, i] += w[:, i - 1]
        ends = out[:, G - 1] * lam
        ends += w[:, G - 1]
        starts = np.empty((ng + 1, len(lam)), dtype=complex)
        starts[0] = z0
        lg = self.lam_group
        for g in range(ng):
            np.multiply(starts[g], lg, out=starts[g + 1])
            starts[g + 1] += ends[g]
        out += self.lam_pow[None, :, :] * starts[:-1, None, :]
        return starts


def numpy_scan(sys, W: np.ndarray, X: np.ndarray, z_split: np.ndarray) -> np.ndarray:
    """The engine's linear scan without numba: X[k, :2 nz] = z_k (split layout) for the injections W[k], in groups
    of 64 points (`Scanner`) then point by point; returns the state after the last point (split layout)."""
    nz = sys.n_states
    n = W.shape[0]
    G = 64
    full = n // G
    lam = sys.lam
    z = z_split[:nz] + 1j * z_split[nz:]
    if full:
        sc = Scanner(lam, G)
        w = W[:full * G, :nz] + 1j * W[:full * G, nz:]
        zs = np.empty((full, G, nz), dtype=complex)
        starts = sc.run(z, w.reshape(full, G, nz), zs)
        zs = zs.reshape(full * G, nz)
        X[:full * G, :nz], X[:full * G, nz:2 * nz] = zs.real, zs.imag
        z = starts[full]
    for k in range(full * G, n):
        X[k, :nz], X[k, nz:2 * nz] = z.real, z.imag
        z = lam * z + (W[k, :nz] + 1j * W[k, nz:])
    return np.concatenate([z.real, z.imag], axis=-1)

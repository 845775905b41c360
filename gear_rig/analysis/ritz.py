"""A Ritz basis with static correction for steady harmonic solves: kept undamped modes plus the static-correction
vectors of the load shapes and of the non-proportional dampers, M-orthonormal, with K, M, C, G projected on it.

The forced response Z(w, Omega) X = F, Z = K - w^2 M + i w (C + Omega G), is solved on X = V eta with
  V = [Phi_k, R S],   R = sum over the dropped elastic modes of phi phi^T / omega^2 (their static flexibility),
Phi_k the undamped modes below a cut-off and S the shapes whose response the dropped modes carry quasi-statically:
- the load shapes (the columns of F, real and imaginary parts: unbalance, mesh input vectors k a and c a), so that
  the static response K^+ F lies in the basis exactly (the mode-acceleration / static-correction method);
- the range of the non-proportional part of the damping, C - alpha M - beta K (mesh dampers c a a^T, bearing and
  housing dashpots, the part of alpha's vibration mass that is not alpha M): a kept mode's velocity drives these
  dampers, whose forces reach the dropped modes (beta K and alpha M do not couple undamped modes). Without them
  the eccentric-gear mesh force, a small difference of two large terms (k e ~ 1.5-2 kN against ~1.5 N), was 4-8 %
  off on the default rig (issue 20);
- the second-order vectors R M R S and R C R S (the next Krylov vectors: the dropped modes' inertia and damping
  acting on their static response), which take the error from second to fourth order in w / omega_dropped: with
  R S alone the gear amplitudes stayed 2e-3 off (gear3's axial unbalance response), with them 1e-6;
then the Rayleigh-Ritz projection on V, M-orthonormalised (V^T M V = I), with K, C, G projected in full (so
cross-coupled bearings and gyroscopics keep their kept-dropped coupling through the static vectors). This is the
Ritz form of Craig & Bampton's 1968 static (constraint) modes used for loads instead of interfaces, with the
Krylov continuation of the load-dependent Ritz vectors (Wilson, Yuan & Dickens 1982; Craig & Kurdila, Fundamentals
of Structural Dynamics, 2006, ch. 14; the modal-acceleration method: Cornwell, Craig & Johnson 1983).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.model.rigid import undamped_modes

_CUTOFF_FACTOR = 2.5      # kept modes below this x the highest excitation frequency (the static vectors do the rest)
_MIN_KEPT = 6             # elastic modes kept at the least
_RANGE_REL_TOL = 1e-10    # singular values of a shape set below this x the largest are dropped


@dataclass(frozen=True)
class ModalSpectrum:
    """All undamped modes of a model (rigid first, omega2 = 0), the non-proportional damper shapes, once per model."""

    omega2: np.ndarray
    shapes: np.ndarray
    rigid_body_modes: int
    damper_shapes: np.ndarray


@dataclass(frozen=True)
class RitzBasis:
    """V [n_dof, m] with V^T M V = I and the projected matrices (m x m)."""

    V: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    kept_modes: int


def spectrum(model) -> ModalSpectrum:
    """The undamped modes of `model` (all of them) and the range of its non-proportional damping."""
    w2, phi, n_rigid = undamped_modes(model)
    C_np = model.C - model.rayleigh_alpha_per_s * model.M - model.rayleigh_beta_s * model.K
    return ModalSpectrum(w2, phi, n_rigid, _range(C_np))


def _range(A: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the column space of A (SVD, relative tolerance)."""
    if not A.size or not np.any(A):
        return np.zeros((A.shape[0], 0))
    u, s, _ = np.linalg.svd(A, full_matrices=False)
    return u[:, s > _RANGE_REL_TOL * s[0]]


def kept_count(spec: ModalSpectrum, max_frequency_rad_s: float, cutoff_factor: float = _CUTOFF_FACTOR) -> int:
    """How many modes (rigid ones included) lie below cutoff_factor x max_frequency_rad_s (at least _MIN_KEPT
    elastic ones)."""
    cutoff = (cutoff_factor * max_frequency_rad_s) ** 2
    n = int(np.searchsorted(spec.omega2, cutoff))
    return min(len(spec.omega2), max(n, spec.rigid_body_modes + _MIN_KEPT))


def ritz_basis(model, spec: ModalSpectrum, load_shapes: np.ndarray, max_frequency_rad_s: float,
               prescribed: bool = False, cutoff_factor: float = _CUTOFF_FACTOR,
               second_order: bool = True) -> RitzBasis:
    """The Ritz basis of the module docstring for loads `load_shapes` [n_dof, k] (complex allowed) up to
    max_frequency_rad_s; prescribed: without the rigid-body modes (the response in the elastic subspace);
    second_order: with the R M R S and R C R S vectors."""
    nb = kept_count(spec, max_frequency_rad_s, cutoff_factor)
    first = spec.rigid_body_modes if prescribed else 0
    kept = spec.shapes[:, first:nb]
    S = np.asarray(load_shapes)
    S = np.hstack([S.real, S.imag]) if np.iscomplexobj(S) else S
    S = np.hstack([S, spec.damper_shapes])
    norms = np.linalg.norm(S, axis=0)
    S = S[:, norms > 0] / norms[norms > 0]          # unit columns: one relative tolerance for loads and dampers
    dropped, w2d = spec.shapes[:, nb:], spec.omega2[nb:]
    V = kept
    if dropped.shape[1] and S.shape[1]:
        # coordinates in the dropped modes (M-orthonormal): R S = dropped @ Y1 with Y1 = (dropped^T S) / w2, and the
        # second-order vectors R M R S = dropped @ (Y1 / w2) and R C R S (the dropped modes' inertia and damping)
        Y1 = _orthonormal((dropped.T @ S) / w2d[:, None])
        Y = Y1
        if second_order:
            Y2 = np.hstack([Y1 / w2d[:, None], (dropped.T @ (model.C @ (dropped @ Y1))) / w2d[:, None]])
            Y = _orthonormal(np.hstack([Y1, Y2]))
        if Y.shape[1]:
            _, W = np.linalg.eigh((Y.T * w2d) @ Y)     # diagonalise the static block's own stiffness (pseudo-modes)
            V = np.hstack([kept, dropped @ (Y @ W)])
    return RitzBasis(V, V.T @ model.K @ V, V.T @ model.C @ V, V.T @ model.G @ V, kept.shape[1])


def _orthonormal(Y: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the columns of Y (relative tolerance on the singular values)."""
    if not Y.size:
        return Y
    u, sv, _ = np.linalg.svd(Y, full_matrices=False)
    return u[:, sv > _RANGE_REL_TOL * sv[0]] if sv[0] > 0 else u[:, :0]

"""Damped modal analysis of M q'' + (C + Omega G) q' + K(Omega) q = 0.

K(Omega) = K + Omega^2 centripetal_K (`Model.stiffness_at`): a rig with planetary stages has the planets'
centripetal terms (docs/planetary.md); without stages it is K.

Two solvers that must agree:
- `full`: the state-space eigenproblem of size 2n, z = [q, q'].
- `reduced`: the "QR damped" method (ANSYS QRDAMP, used by the seed): project C and G on the lowest
  undamped modes, then solve the small state-space problem and expand the shapes.
Eigenvalues s = -zeta omega_n +/- i omega_d; frequencies reported are damped (omega_d / 2 pi).

Rigid-body modes are never reported. Their subspace N (r modes) comes from the geometry of the rig
(`gear_rig.model.rigid`), and it gives exactly 2r state-space eigenvalues: r at s = 0 (a free position) and r for
the free velocities (s = 0 again without damping, where round-off turns the Jordan pair into spurious roots
of ~1e-4 Hz with damping ratios of either sign; s = -alpha with mass-proportional damping; a gyroscopic
nutation of an unsupported rotor). Both solvers drop the 2r roots whose shapes lie most in N (kinetic-energy
fraction N^T M u); when no damping or gyroscopic term couples N to the elastic modes (Rayleigh, mesh and
bearing dampers on restrained directions) those roots are exactly the rigid ones and every other root has no
rigid part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.analysis.classify import classify_modes
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import Model
from gear_rig.model.rigid import elastic_modes, rigid_body_modes, undamped_modes

_MAX_ZETA = 0.995
_ZETA_RESOLUTION = 1e-9   # |zeta| below this is the eigen-solve's round-off (measured 1e-16 .. 4e-13 undamped): zero
# Stiffness ratio max(K_ii / M_ii) / omega_1^2 beyond which the reduced method's lowest frequencies are round-off
# (issue 20 item 6; measured on the default rig, its housing on 1.5e6 N/m mounts, with stiffened radial bearings,
# against the rigid-bearing limit): its basis (the inverted undamped solve, gear_rig.model.rigid.elastic_modes) is off
# by < 2e-5 up to 3e13 (1e17 N/m) and by 1.6e-4 at 3e14 (1e18 N/m). The 2n state-space solve of 'full' has no such
# guard: its error is absolute, ~ eps x the largest eigenvalue (5e-6 at 3e11, 1.4e-3 at 3e12 on that rig), and a rig
# whose only very low modes are a rotor on near-zero springs keeps its other modes right.
MAX_STIFFNESS_RATIO = 1e14


@dataclass(frozen=True)
class UndampedBasis:
    """Mass-normalised undamped modes (columns of `shapes`) and omega^2 (rad^2/s^2), ascending."""

    omega2: np.ndarray
    shapes: np.ndarray
    rigid_body_modes: int


@dataclass(frozen=True)
class ModalResult:
    """Elastic modes in ascending damped frequency; `shapes` is indexed by [global DOF, mode]."""

    input_speed_rad_s: float
    eigenvalues: np.ndarray
    shapes: np.ndarray
    kinds: tuple[str, ...]
    couplings: tuple[str, ...]
    whirls: tuple[str, ...]
    dominant_shafts: tuple[str, ...]
    rigid_body_modes: int
    method: str

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / (2.0 * np.pi)

    @property
    def undamped_frequencies_hz(self) -> np.ndarray:
        return np.abs(self.eigenvalues) / (2.0 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """zeta = -Re(s) / |s|; an undamped mode's round-off (|zeta| < 1e-9, never a physical ratio) is exactly 0,
        so that it never prints as -0.0000."""
        zeta = -self.eigenvalues.real / np.abs(self.eigenvalues)
        return np.where(np.abs(zeta) < _ZETA_RESOLUTION, 0.0, zeta)


def undamped_basis(model: Model, n_modes: int | None = None) -> UndampedBasis:
    """The lowest `n_modes` undamped modes (all when None) of K u = w^2 M u: the rigid-body modes first (omega2 = 0
    exactly, `gear_rig.model.rigid`), then the elastic modes solved in their M-orthogonal complement."""
    w2, phi, n_rigid = undamped_modes(model, n_modes)
    return UndampedBasis(w2, phi, n_rigid)


def _rigid_roots(rigid_fraction: np.ndarray, n_rigid: int) -> np.ndarray:
    """A mask of the 2 n_rigid roots whose shapes lie most in the rigid-body subspace (see the module doc)."""
    mask = np.zeros(len(rigid_fraction), dtype=bool)
    mask[np.argsort(-rigid_fraction, kind="stable")[:2 * n_rigid]] = True
    return mask


def _elastic(eigenvalues: np.ndarray, vectors: np.ndarray, n_dof_space: int, count: int | None,
             rigid: np.ndarray):
    """Keep one of each conjugate pair (Im > 0) of the oscillating elastic modes, ascending in frequency.

    `rigid` masks the rigid-body roots (`_rigid_roots`). Modes that stiffness-proportional damping makes
    overdamped (zeta >= 1) are real, but gyroscopic coupling can give them a tiny imaginary part, so a mode
    counts as oscillating only when its damping ratio is below _MAX_ZETA. (No test against the largest |s|:
    with 1e16 N/m bearings the overdamped top roots reach |s| ~ 1e12, and 1e-9 of that dropped 45 Hz modes.)"""
    zeta = -eigenvalues.real / np.maximum(np.abs(eigenvalues), 1e-300)
    keep = np.flatnonzero((eigenvalues.imag > 0) & (zeta < _MAX_ZETA) & ~rigid)
    order = keep[np.argsort(eigenvalues.imag[keep])]
    if count is not None:
        order = order[:count]
    return eigenvalues[order], vectors[:n_dof_space, order]


def _state_eig(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(M)
    minv_k = np.linalg.solve(M, K)
    minv_d = np.linalg.solve(M, D)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -minv_k
    a[n:, n:] = -minv_d
    return np.linalg.eig(a)


def _normalise(shapes: np.ndarray) -> np.ndarray:
    """Unit 2-norm, phase turned so that each mode's largest component is real and positive."""
    big = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
    return shapes * (np.abs(big) / big) / np.linalg.norm(shapes, axis=0)


def stiffness_ratio(model: Model, basis: UndampedBasis | None = None) -> float:
    """max(K_ii / M_ii) / omega_1^2: how many decades the rig's eigenvalues span (the largest diagonal stiffness-to-
    mass ratio against the lowest elastic omega^2, from `basis` when it holds it); inf without elastic modes."""
    if basis is not None and len(basis.omega2) > basis.rigid_body_modes:
        w2 = float(basis.omega2[basis.rigid_body_modes])
    else:
        low, _ = elastic_modes(model, 1)
        w2 = float(low[0]) if len(low) else 0.0
    top = float(np.max(np.abs(np.diag(model.K)) / np.diag(model.M)))
    return top / w2 if w2 > 0 else np.inf


def _check_conditioning(model: Model, method: str, basis: UndampedBasis | None) -> None:
    if method != "reduced":
        return
    ratio = stiffness_ratio(model, basis)
    if np.isfinite(ratio) and ratio > MAX_STIFFNESS_RATIO:
        k = max(max(b.kxx_n_per_m, b.kyy_n_per_m, b.kzz_n_per_m) for b in model.config.bearings) \
            if model.config.bearings else 0.0
        raise ConfigError(
            f"modal analysis (method {method}): the rig's stiffness ratio max(K_ii/M_ii)/omega_1^2 = {ratio:.3g} "
            f"exceeds {MAX_STIFFNESS_RATIO:.0e} (stiffest bearing {k:.3g} N/m against the lowest elastic mode), "
            f"where the eigen-solution's round-off reaches the lowest frequencies; soften the stiffest parts")


def modal_analysis(model: Model, input_speed_rad_s: float = 0.0, n_modes: int | None = 20,
                   method: str = "reduced", basis: UndampedBasis | None = None,
                   basis_size: int | None = None) -> ModalResult:
    """Damped modes at an input-shaft speed (rad/s, signed).

    method 'full' solves the 2n state-space problem; 'reduced' projects on `basis_size` undamped
    modes (default: max(2 n_modes + 20, 60), at most all; heavy non-proportional mesh damping
    converges slowly in the basis size: at 100x the nominal mesh damping 26 modes put the first frequency 0.7 %
    low, 60 modes 0.05 %), which is the seed's QR damped method. 'reduced' refuses a rig whose stiffness ratio
    (`stiffness_ratio`) exceeds MAX_STIFFNESS_RATIO (1e14) with a ConfigError naming it; below that its lowest
    frequencies are those of the undamped problem to ~2e-5 however stiff the bearings (issue 20).
    """
    damping = model.C + input_speed_rad_s * model.G
    if method not in ("full", "reduced"):
        raise ValueError(f"method must be 'full' or 'reduced', got {method!r}")
    if basis is None and method == "reduced":
        size = model.n_dof if n_modes is None else min(model.n_dof, basis_size or max(2 * n_modes + 20, 60))
        basis = undamped_basis(model, size)
    _check_conditioning(model, method, basis)
    if method == "full":
        s, v = _state_eig(model.M, damping, model.stiffness_at(input_speed_rad_s))
        N = rigid_body_modes(model)
        rigid = N.shape[1]
        u = v[:model.n_dof]
        fraction = np.sum(np.abs(N.T @ model.M @ u) ** 2, axis=0) / np.maximum(
            np.real(np.sum(np.conj(u) * (model.M @ u), axis=0)), 1e-300)
        eigenvalues, shapes = _elastic(s, v, model.n_dof, n_modes, _rigid_roots(fraction, rigid))
    else:
        phi = basis.shapes
        rigid = basis.rigid_body_modes
        m_r = np.eye(phi.shape[1])
        # phi^T K phi = diag(omega2) exactly: the beta K part projects onto beta omega2, not onto the round-off of
        # beta x a 1e17 N/m bearing (an identity: C - beta K + beta K)
        beta = model.rayleigh_beta_s
        projected = phi.T @ (damping - beta * model.K) @ phi + beta * np.diag(basis.omega2)
        k_r = np.diag(basis.omega2)
        if model.centripetal_K is not None:
            k_r = k_r + input_speed_rad_s**2 * (phi.T @ model.centripetal_K @ phi)
        s, y = _state_eig(m_r, projected, k_r)
        y_q = y[:phi.shape[1]]
        fraction = np.sum(np.abs(y_q[:rigid]) ** 2, axis=0) / np.maximum(np.sum(np.abs(y_q) ** 2, axis=0), 1e-300)
        eigenvalues, y_q = _elastic(s, y, phi.shape[1], n_modes, _rigid_roots(fraction, rigid))
        shapes = phi @ y_q
    shapes = _normalise(shapes)
    info = classify_modes(model, shapes, input_speed_rad_s)
    return ModalResult(input_speed_rad_s, eigenvalues, shapes, info.kinds, info.couplings, info.whirls,
                       info.dominant_shafts, rigid, method)

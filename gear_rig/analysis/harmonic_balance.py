"""Periodic steady state of a linear structure with periodically varying gear meshes: harmonic balance (Hill's method).

The structure (M, C + Omega G, K; the linear model with each mesh at its mean stiffness k_m and damper c) carries,
per mesh k, the difference dF_k between the tooth force of a time-varying mesh and the linear mesh's force:
  M q'' + (C + Omega G) q' + K q = f(t) - sum_k a_k dF_k(t),   p_k = a_k . q,   y_k = p_k - delta_k,
  dF_k = kappa_k(t) y_k + gamma_k(t) y_k' - E_k(t),   kappa_k = K_k(t) - k_m,   gamma_k = c_k kappa_k / k_m,
with K_k(t) the mesh's summed pair stiffness, E_k(t) = sum_pairs k_l e_l its tooth-error force (pair separations
e_l) and delta_k the displacement excitation of the linear mesh (geometric TE, eccentricity): the engine's contact
law while every pair stays in contact (gear_rig/engine/mesh/kernels.py, docs/mesh-physics.md; the damper acts in
proportion to the stiffness in contact). Everything is periodic with one fundamental w0, so the steady state is
  q(t) = sum_n Q_n e^{i n w0 t}   (n in a set of integer line orders, both signs; Q_{-n} = conj(Q_n)).
Hill's method (Hill 1886; for gears e.g. Velex & Maatar 1996, Perret-Liaudet 1996 in its spectral form): with the
structure's receptance H(w) = Z(w)^-1, Z = K - w^2 M + i w (C + Omega G), and its mesh receptance
R(w) = A^T H(w) A (A = [a_1 .. a_m]),
  y_n + R(w_n) sum_j T_nj y_j = A^T H(w_n) F_n - delta_n + R(w_n) E_n,
  (T y)_{k,n} = sum_j (kappa_{k,n-j} + i w_j gamma_{k,n-j}) y_{k,j}   (the convolution of the periodic stiffness),
one sparse linear system for the mesh deflections of every line at once, exact for the lines it holds; then
  dF_n = T y - E_n,   Q_n = H(w_n) (F_n - A dF_n),   tooth force F_k,n = (k_m + i w_n c_k) y_k,n + dF_k,n.
Truncation: lines outside the set are dropped (their coupling back is lost); `solve_periodic` is exact on its line
set, the line set's size is the accuracy knob (see gear_rig.analysis.periodic, which checks its convergence).

The structural receptance comes from a `Receptance`: `direct` (the full model, batched solves: exact) or `ritz`
(the Ritz basis with static correction of gear_rig.analysis.ritz, with the mesh vectors and the forcing among its
load shapes). This module imports no engine code: it is the reusable core (a periodic start state of the engine
could use it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from gear_rig.analysis import ritz


@dataclass(frozen=True)
class MeshModulation:
    """One mesh's periodic terms as two-sided Fourier lines: orders (integers, multiples of w0) and coefficients.

    stiffness: K(t) - k_m = sum_j stiffness[j] e^{i orders[j] w0 t} (N/m); error_force: E(t) at the same orders (N);
    stiffness_n_per_m, damping_n_s_per_m: k_m and c of the linear mesh (gamma = c kappa / k_m)."""

    orders: np.ndarray
    stiffness: np.ndarray
    error_force: np.ndarray
    stiffness_n_per_m: float
    damping_n_s_per_m: float


@dataclass(frozen=True)
class PeriodicSolution:
    """Lines [L] (orders, rad/s) and their phasors: displacement [L, n_dof] (m, rad), deflection y = p - delta and
    tooth_force [L, n_mesh] (m, N), two-sided: x(t) = Re-valued sum_n X_n e^{i w_n t}."""

    orders: np.ndarray
    frequencies_rad_s: np.ndarray
    displacement: np.ndarray
    deflection: np.ndarray
    tooth_force: np.ndarray


class Receptance:
    """H(w) of the structure at one input speed: `prepare(w, F, A)` returns (P0 = A^T H F [L, n_mesh],
    R = A^T H A [L, n_mesh, n_mesh], state), `expand(state, dF)` the displacements H (F - A dF) [L, n_dof]."""

    def prepare(self, w: np.ndarray, F: np.ndarray, A: np.ndarray):
        raise NotImplementedError

    def expand(self, state, dF: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class DirectReceptance(Receptance):
    """The full model's Z(w, Omega), batched solves (exact). prescribed: in the elastic subspace `elastic` (all
    elastic undamped modes, mass-normalised); the static line (w = 0) is always solved there (a balanced load;
    the rigid-body motion of a free train has no static part)."""

    def __init__(self, model, speed_rad_s: float, elastic: np.ndarray, prescribed: bool = False):
        self.full = None if prescribed else (model.K, model.M, model.C + speed_rad_s * model.G)
        T = elastic
        self.T = T
        self.elastic = (T.T @ model.K @ T, T.T @ model.M @ T, T.T @ (model.C + speed_rad_s * model.G) @ T)

    def _solve(self, w, rhs):
        out = np.empty(rhs.shape, dtype=complex)
        static = w == 0
        for part, sel in ((self.elastic, static if self.full is not None else np.ones(len(w), bool)),
                          (self.full, ~static if self.full is not None else np.zeros(len(w), bool))):
            idx = np.flatnonzero(sel)
            if not len(idx):
                continue
            K, M, D = part
            T = self.T if part is self.elastic else None
            for start in range(0, len(idx), 16):
                ii = idx[start:start + 16]
                ww = w[ii]
                Z = K[None] - (ww**2)[:, None, None] * M[None] + 1j * ww[:, None, None] * D[None]
                r = rhs[ii] if T is None else np.matmul(T.T, rhs[ii])
                x = np.linalg.solve(Z, r)
                out[ii] = x if T is None else np.matmul(T, x)
        return out

    def prepare(self, w, F, A):
        nm = A.shape[1]
        rhs = np.concatenate([np.broadcast_to(A, (len(w),) + A.shape), F[:, :, None]], axis=2)
        HA = self._solve(w, rhs)
        X0, HA = HA[:, :, nm], HA[:, :, :nm]
        return X0 @ A, np.matmul(A.T, HA), (X0, HA)

    def expand(self, state, dF):
        X0, HA = state
        return X0 - np.matmul(HA, dF[:, :, None])[:, :, 0]


class RitzReceptance(Receptance):
    """The Ritz basis with static correction (gear_rig.analysis.ritz) for the given load shapes up to
    max_frequency_rad_s, its response by the projected system's complex modes: one state-space eigen-solution per
    speed (2m states), then every line at O(m) (Z(w)^-1 = U diag(1 / (i w - s)) W, U the displacement rows of the
    right eigenvectors, W the force columns of their inverse). Rigid-body coordinates that no damping, stiffness or
    gyroscopic term couples respond as free inertias, -w^2 eta = f (nothing at w = 0: a balanced static load); if
    some term couples them the projected system is solved line by line instead."""

    def __init__(self, model, spec: ritz.ModalSpectrum, speed_rad_s: float, load_shapes: np.ndarray,
                 max_frequency_rad_s: float, prescribed: bool = False, second_order: bool = True,
                 cutoff_factor: float = 2.5):
        b = ritz.ritz_basis(model, spec, load_shapes, max_frequency_rad_s, prescribed, cutoff_factor, second_order)
        self.V, self.K, self.D = b.V, b.K, b.C + speed_rad_s * b.G
        r = 0 if prescribed else spec.rigid_body_modes      # the basis' first columns are the rigid modes
        scale = np.abs(self.D).max(initial=0.0) + np.abs(self.K).max(initial=0.0) + 1e-300
        coupled = r and (np.abs(self.D[:r]).max() + np.abs(self.D[:, :r]).max() + np.abs(self.K[:r]).max()
                         + np.abs(self.K[:, :r]).max()) > 1e-12 * scale
        self.rigid, self.modal = r, not coupled
        if self.modal:
            m = self.V.shape[1] - r
            A = np.zeros((2 * m, 2 * m))
            A[:m, m:] = np.eye(m)
            A[m:, :m] = -self.K[r:, r:]
            A[m:, m:] = -self.D[r:, r:]
            self.s, vec = np.linalg.eig(A)
            self.U, self.W = vec[:m], np.linalg.inv(vec)[:, m:]

    def _gain(self, w):
        """[L, 2m] 1 / (i w - s) and [L] the free rigid coordinates' 1 / (-w^2) (0 at w = 0)."""
        safe = np.where(w == 0, 1.0, w)
        return 1.0 / (1j * w[:, None] - self.s[None, :]), np.where(w == 0, 0.0, -1.0 / safe**2)

    def prepare(self, w, F, A):
        if not self.modal:
            return self._prepare_solve(w, F, A)
        r = self.rigid
        Ar, Fr = self.V.T @ A, F @ self.V                    # [m, nm], [L, m]
        d, inertia = self._gain(w)
        left, right = Ar[r:].T @ self.U, self.W @ Ar[r:]     # [nm, 2m], [2m, nm]
        q = Fr[:, r:] @ self.W.T                              # modal forces [L, 2m]
        R = np.matmul(left[None] * d[:, None, :], right)      # [L, nm, nm]
        P0 = (q * d) @ left.T
        if r:
            R = R + inertia[:, None, None] * (Ar[:r].T @ Ar[:r])[None]
            P0 = P0 + (inertia[:, None] * Fr[:, :r]) @ Ar[:r]
        return P0, R, (Fr, Ar, d, inertia, q, right)

    def expand(self, state, dF):
        if not self.modal:
            return self._expand_solve(state, dF)
        Fr, Ar, d, inertia, q, right = state
        r = self.rigid
        eta_e = ((q - dF @ right.T) * d) @ self.U.T           # [L, m]
        X = eta_e @ self.V[:, r:].T
        if r:
            X = X + (inertia[:, None] * (Fr[:, :r] - dF @ Ar[:r].T)) @ self.V[:, :r].T
        return X

    def _solve(self, w, rhs_r):
        m = self.V.shape[1]
        eye = np.eye(m)
        out = np.empty(rhs_r.shape, dtype=complex)
        for start in range(0, len(w), 64):
            ww = w[start:start + 64]
            Z = self.K[None] - (ww**2)[:, None, None] * eye[None] + 1j * ww[:, None, None] * self.D[None]
            rr = rhs_r[start:start + 64].copy()
            for i in np.flatnonzero(ww == 0):          # the static line in the elastic subspace (see Direct...)
                Z[i, :self.rigid, :] = 0.0
                Z[i, :, :self.rigid] = 0.0
                Z[i, np.arange(self.rigid), np.arange(self.rigid)] = 1.0
                rr[i, :self.rigid] = 0.0
            out[start:start + 64] = np.linalg.solve(Z, rr)
        return out

    def _prepare_solve(self, w, F, A):
        nm = A.shape[1]
        Ar = self.V.T @ A
        rhs = np.concatenate([np.broadcast_to(Ar, (len(w),) + Ar.shape), (F @ self.V)[:, :, None]], axis=2)
        eta = self._solve(w, rhs)
        e0, eA = eta[:, :, nm], eta[:, :, :nm]
        return e0 @ Ar, np.matmul(Ar.T, eA), (e0, eA)

    def _expand_solve(self, state, dF):
        e0, eA = state
        return (e0 - np.matmul(eA, dF[:, :, None])[:, :, 0]) @ self.V.T


def _convolution(lines: np.ndarray, w: np.ndarray, mod: MeshModulation) -> scipy.sparse.csr_matrix:
    """T [L, L]: (T y)_n = sum_j (kappa_{n-j} + i w_j gamma_{n-j}) y_j over the lines held (lines sorted)."""
    gamma = mod.damping_n_s_per_m / mod.stiffness_n_per_m
    rows, cols, vals = [], [], []
    j = np.arange(len(lines))
    for d, kap in zip(mod.orders, mod.stiffness, strict=True):
        if kap == 0:
            continue
        target = lines + int(d)
        i = np.searchsorted(lines, target)
        ok = (i < len(lines)) & (lines[np.minimum(i, len(lines) - 1)] == target)
        rows.append(i[ok])
        cols.append(j[ok])
        vals.append(kap * (1.0 + 1j * w[ok] * gamma))
    if not rows:
        return scipy.sparse.csr_matrix((len(lines), len(lines)), dtype=complex)
    return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(len(lines), len(lines)), dtype=complex)


def _at_lines(lines: np.ndarray, orders: np.ndarray, values: np.ndarray) -> np.ndarray:
    """values given at `orders`, placed on `lines` (0 where a line has none; orders outside the set dropped)."""
    out = np.zeros(len(lines), dtype=complex)
    where = {int(n): i for i, n in enumerate(lines)}
    for n, v in zip(orders, values, strict=True):
        i = where.get(int(n))
        if i is not None:
            out[i] += v
    return out


def _solve_sparse(system, b: np.ndarray) -> np.ndarray:
    """(I + R T) y = b: GMRES (the system is the identity plus the stiffness fluctuation's coupling, a few iterations
    for a helical pair), to 1e-13; a sparse LU when it stalls."""
    y, info = scipy.sparse.linalg.gmres(system, b, rtol=1e-13, atol=0.0, restart=60, maxiter=20)
    if info != 0 or np.linalg.norm(system @ y - b) > 1e-11 * np.linalg.norm(b):
        y = scipy.sparse.linalg.splu(system.tocsc()).solve(b)
    return y


def solve_periodic(receptance: Receptance, lines, w0_rad_s: float, forcing: np.ndarray, mesh_vectors: np.ndarray,
                   modulations: list[MeshModulation | None], delta: np.ndarray) -> PeriodicSolution:
    """The harmonic balance of the module docstring on the integer line set `lines` (both signs, each once).

    forcing [L, n_dof]: the structure's load at each line (N: external loads and the linear meshes' k delta + c
    delta'); mesh_vectors [n_mesh, n_dof]; modulations: one per mesh (None = a linear mesh, dF = 0);
    delta [L, n_mesh]: each mesh's displacement excitation at each line (m)."""
    lines = np.asarray(lines, dtype=np.int64)
    L, nm = len(lines), len(modulations)
    w = lines * w0_rad_s
    A = np.asarray(mesh_vectors).T                                         # [n_dof, n_mesh]
    P0, R, state = receptance.prepare(w, forcing, A)
    E = np.zeros((L, nm), dtype=complex)
    Ts = []
    for k, mod in enumerate(modulations):
        if mod is None:
            Ts.append(scipy.sparse.csr_matrix((L, L), dtype=complex))
            continue
        Ts.append(_convolution(lines, w, mod))
        E[:, k] = _at_lines(lines, mod.orders, mod.error_force)
    # unknowns y[k, l] at index k L + l: (I + R T) y = P0 - delta + R E
    RT = scipy.sparse.bmat([[scipy.sparse.diags(R[:, j, k]) @ Ts[k] for k in range(nm)] for j in range(nm)],
                           format="csc")
    system = scipy.sparse.identity(L * nm, dtype=complex, format="csc") + RT
    b = (P0 - delta + np.matmul(R, E[:, :, None])[:, :, 0]).T.reshape(-1)
    y = _solve_sparse(system, b).reshape(nm, L).T                          # [L, n_mesh]
    dF = np.column_stack([Ts[k] @ y[:, k] for k in range(nm)]) - E if nm else np.zeros((L, 0))
    X = receptance.expand(state, dF)
    km = np.array([m.stiffness_n_per_m if m is not None else np.nan for m in modulations])
    c = np.array([m.damping_n_s_per_m if m is not None else np.nan for m in modulations])
    force = (km[None] + 1j * w[:, None] * c[None]) * y + dF
    return PeriodicSolution(lines, w, X, y, force)

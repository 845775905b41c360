"""Steady-state forced response to unbalance and transmission error: direct and by modal superposition.

Every excitation harmonic h (see `gear_rig.model.excitation.harmonic_loads`) has frequency
w_h = r_h |Omega_in| and a force phasor F_h; at each input speed Omega_in (rad/s, signed) its response is
  (K(Omega_in) - w^2 M + i w (C + Omega_in G)) X_h = F_h,   q(t) = sum_h Re(X_h e^{i w_h t}),
K(Omega_in) = K + Omega_in^2 centripetal_K (planetary stages' centripetal terms, `Model.stiffness_at`).
Solvers (`method`):
- 'direct': that equation on the full model, batched over speeds (exact).
- 'reduced' (default, fast): per harmonic and chunk of speeds, a Ritz basis of the undamped modes below 2.5x the
  chunk's highest frequency plus the static-correction vectors of the harmonic's load shapes and of the
  non-proportional dampers, with their second-order (inertia, damping) continuation, M-orthonormal, K, C, G
  projected in full (`gear_rig.analysis.ritz`). Against 'direct' over 100-10000 rpm, every harmonic, mesh forces and
  gear and housing amplitudes in x, y, z, each relative to its curve's peak: <= 2e-6 (unbalance) and 4e-5 (TE) on
  the default rig, likewise on the motor rig (test_response.py, `scripts/bench_response.py`).
- 'modal': superposition of `n_modes` complex modes of the damped gyroscopic system at each speed (the
  seed's method, which superposes 20): state-space eigenproblem on `basis_size` undamped modes (all by
  default when n_modes is None, else 3 n_modes + 30 like QR damped), right and left (rows of V^-1)
  eigenvectors; rigid-body coordinates that no damping or gyroscopic term couples are solved exactly.
  With all modes it equals 'direct'.
Time-varying meshes (contact meshes with the potential-energy tooth stiffness): by default the equation above is
not the model; the parametrically excited steady state is solved by harmonic balance (gear_rig.analysis.periodic,
.harmonic_balance), whose lines are the harmonics (names of mesh harmonics, shaft orders or input orders), with
the load torque as a static line and, through the engine's tables (mesh_tables=), an instance's tooth errors;
parametric=False keeps the mean-stiffness solve with the loaded TE to first order (the only form of 'modal').
Amplitudes are 0-peak. Where harmonics of different frequencies add, the amplitude reported is the sum of
their magnitudes (the peak the signal reaches when their phases line up); harmonics of equal frequency are
merged into one before solving, so they interfere correctly.
Dynamic mesh force (compression positive) of mesh k: k (a.X - delta) + i w c (a.X - delta_c), the discrete
mesh spring and damper only (the Rayleigh part beta K of C is a damping model, not a tooth force). The planetary
stages' meshes follow the parallel ones in `mesh_names` ("<stage>.sun-planet1" ...); they have no displacement
excitation of their own here (delta = 0), so theirs is k a.X + i w c a.X. The static (residual) correction of the
dropped modes leaves out the centripetal term (its relative size is m w_c^2 / k, ~1e-5).
Rigid-body rotation (`rigid_body`): 'free' (default) keeps the gear train free in torsion, the equation above
on all DOFs: the torsional rigid-body mode phi_r responds as a free inertia, (-w^2 + i w phi_r^T (C + Omega G)
phi_r) eta_r = phi_r^T F - (coupling). 'prescribed' imposes the rigid-body rotation (an ideal speed-controlled
drive supplies whatever torque that takes, as the time-domain engine assumes): the response lies in the
elastic subspace, X = Phi_e (Phi_e^T Z Phi_e)^-1 Phi_e^T F with Phi_e all elastic undamped modes (M-orthogonal
to the rigid modes; 'reduced' and 'modal' drop the rigid modes from their bases). The two agree exactly when
the loads do no work on the rigid mode (phi_r^T F = 0) and C, G do not couple it to the elastic modes (true for
unbalance and mesh excitation with Rayleigh, bearing and mesh damping); they differ for, e.g., a torque
excitation or a torsional damper to ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from gear_rig.analysis import periodic, ritz
from gear_rig.analysis.modal import modal_analysis, undamped_basis
from gear_rig.model.assembly import Model
from gear_rig.model.excitation import HarmonicLoad, harmonic_loads, mesh_input_matrices
from gear_rig.model.rigid import elastic_modes, undamped_modes

_CHUNK = 32


@dataclass(frozen=True)
class ForcedResponse:
    """Phasors indexed [speed, harmonic, ...]: displacement [S, H, n_dof] (m or rad), mesh_force [S, H, n_mesh] (N).

    frequencies_rad_s[S, H] is each harmonic's excitation frequency; signals are Re(X e^{i w t}). parametric: the
    harmonics are the lines of the harmonic balance of the rig's time-varying meshes (gear_rig.analysis.periodic),
    convergence their largest change (relative to the largest mesh-force line) with a wider line set, if checked.
    """

    input_speeds_rad_s: np.ndarray
    harmonic_names: tuple[str, ...]
    harmonic_kinds: tuple[str, ...]
    frequency_ratios: np.ndarray
    displacement: np.ndarray
    mesh_force: np.ndarray
    mesh_names: tuple[str, ...]
    method: str
    parametric: bool = False
    convergence: float | None = None

    @property
    def frequencies_rad_s(self) -> np.ndarray:
        return np.abs(self.input_speeds_rad_s)[:, None] * self.frequency_ratios[None, :]

    @property
    def speeds_rpm(self) -> np.ndarray:
        return self.input_speeds_rad_s * 60.0 / (2.0 * np.pi)

    def dof_amplitude(self, dof: int) -> np.ndarray:
        """0-peak amplitude [speed] of one global DOF: sum over harmonics of |X| (m or rad)."""
        return np.sum(np.abs(self.displacement[:, :, dof]), axis=1)

    def dof_phase_rad(self, dof: int) -> np.ndarray:
        """Phase [speed, harmonic] of one DOF relative to each harmonic's excitation phasor reference."""
        return np.angle(self.displacement[:, :, dof])

    def mesh_force_amplitude_n(self) -> np.ndarray:
        """0-peak dynamic mesh force [speed, mesh] (N), summed over harmonics."""
        return np.sum(np.abs(self.mesh_force), axis=1)


@dataclass(frozen=True)
class Orbit:
    """Gear-centre orbit x(t), y(t) (m) over one period of the slowest harmonic, at one input speed."""

    body: str
    input_speed_rad_s: float
    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray


@dataclass(frozen=True)
class ResonancePeak:
    """A peak of a response curve and the mode the dominant harmonic excites there (0-based index in
    ascending damped frequency at that speed, from `gear_rig.analysis.modal`). `curve` is a mesh name (a dynamic
    mesh force, amplitude in N) or `<body>.<x|y|z>` (a gear or disk centre's 0-peak amplitude in m): see `unit`."""

    input_speed_rad_s: float
    curve: str
    harmonic: str
    excitation_hz: float
    mode_index: int
    frequency_hz: float
    amplitude: float
    unit: str = "N"

    @property
    def rpm(self) -> float:
        return self.input_speed_rad_s * 60.0 / (2.0 * math.pi)


def _loads_by_sign(model: Model, speeds: np.ndarray, excitation: str, load_torque_n_m: float,
                   mesh_eccentricity: bool) -> tuple[HarmonicLoad, ...]:
    if np.any(speeds == 0):
        raise ValueError("input speeds must be non-zero (a steady harmonic response needs rotation)")
    signs = np.unique(np.sign(speeds))
    if len(signs) > 1:
        raise ValueError("input speeds must all have the same sign (one rotation direction per sweep)")
    return harmonic_loads(model, excitation, load_torque_n_m, float(signs[0]), mesh_eccentricity)


def _force_phasors(model: Model, speeds: np.ndarray, loads: tuple[HarmonicLoad, ...]) -> np.ndarray:
    """F[S, H, n] complex (N)."""
    Bk, Bc = mesh_input_matrices(model)
    F = np.empty((len(speeds), len(loads), model.n_dof), dtype=complex)
    for h, load in enumerate(loads):
        w = load.frequency_ratio * np.abs(speeds)
        F[:, h] = (Bk @ load.delta)[None, :] + 1j * w[:, None] * (Bc @ load.delta_c)[None, :] \
            + (speeds**2)[:, None] * load.unbalance_shape[None, :]
    return F


def _elastic_basis(model: Model) -> np.ndarray:
    """All elastic undamped mode shapes (mass-normalised, M-orthogonal to the rigid-body modes)."""
    return elastic_modes(model)[1]


def _direct(model: Model, speeds: np.ndarray, ratios: np.ndarray, F: np.ndarray,
            prescribed: bool = False) -> np.ndarray:
    if prescribed:   # the same solve in the elastic subspace: Phi_e^T Z Phi_e eta = Phi_e^T F, X = Phi_e eta
        phi = _elastic_basis(model)
        eta = _direct(_projected(model, phi), speeds, ratios, F @ phi)
        return eta @ phi.T
    X = np.empty_like(F)
    K, M, C, G = model.K, model.M, model.C, model.G
    Kc = model.centripetal_K if model.centripetal_K is not None else np.zeros((0, 0))
    for h, r in enumerate(ratios):
        for start in range(0, len(speeds), _CHUNK):
            om = speeds[start:start + _CHUNK]
            w = r * np.abs(om)
            Z = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * (
                C[None] + om[:, None, None] * G[None])
            if Kc.size:
                Z = Z + (om**2)[:, None, None] * Kc[None]
            X[start:start + _CHUNK, h] = np.linalg.solve(Z, F[start:start + _CHUNK, h, :, None])[..., 0]
    return X


class _Projected:
    """K, M, C, G of a model projected on a basis (duck-types the `Model` fields `_direct` uses)."""

    def __init__(self, model: Model, phi: np.ndarray):
        self.K, self.M = phi.T @ model.K @ phi, phi.T @ model.M @ phi
        self.C, self.G = phi.T @ model.C @ phi, phi.T @ model.G @ phi
        self.centripetal_K = None if model.centripetal_K is None else phi.T @ model.centripetal_K @ phi


def _projected(model: Model, phi: np.ndarray) -> _Projected:
    return _Projected(model, phi)


def _load_shapes(model: Model, load: HarmonicLoad) -> np.ndarray:
    """[n_dof, 3] complex: the force phasor of `load` at any speed is a combination of these (module doc)."""
    Bk, Bc = mesh_input_matrices(model)
    return np.column_stack([Bk @ load.delta, Bc @ load.delta_c, load.unbalance_shape])


def _reduced(model: Model, speeds: np.ndarray, loads: tuple[HarmonicLoad, ...], F: np.ndarray,
             prescribed: bool = False) -> np.ndarray:
    """Per harmonic and per chunk of speeds (ascending |Omega|), the Ritz basis with static correction of the
    harmonic's load shapes up to the chunk's highest frequency (`gear_rig.analysis.ritz`), solved on it."""
    spec = ritz.spectrum(model)
    order = np.argsort(np.abs(speeds), kind="stable")
    X = np.empty_like(F)
    for h, load in enumerate(loads):
        shapes = _load_shapes(model, load)
        for start in range(0, len(speeds), _CHUNK):
            idx = order[start:start + _CHUNK]
            om = speeds[idx]
            w = load.frequency_ratio * np.abs(om)
            basis = ritz.ritz_basis(model, spec, shapes, float(np.max(w)), prescribed)
            m = basis.V.shape[1]
            Z = basis.K[None] - (w**2)[:, None, None] * np.eye(m)[None] + 1j * w[:, None, None] * (
                basis.C[None] + om[:, None, None] * basis.G[None])
            if model.centripetal_K is not None:
                Z = Z + (om**2)[:, None, None] * (basis.V.T @ model.centripetal_K @ basis.V)[None]
            eta = np.linalg.solve(Z, (F[idx, h] @ basis.V)[..., None])[..., 0]
            X[idx, h] = eta @ basis.V.T
    return X


def _select(s: np.ndarray, n_modes: int | None) -> np.ndarray:
    """Indices of the 2 n_modes eigenvalues of lowest |s| (conjugate pairs kept together)."""
    order = np.lexsort((s.imag, np.abs(s)))
    if n_modes is None or 2 * n_modes >= len(s):
        return order
    keep = list(order[:2 * n_modes])
    last = s[keep[-1]]
    if abs(last.imag) > 0:
        partner = order[np.argmin(np.abs(s[order] - np.conj(last)))]
        if partner not in keep:
            keep.append(partner)
    return np.array(keep)


def _modal(model: Model, speeds: np.ndarray, ratios: np.ndarray, F: np.ndarray, n_modes: int | None,
           basis_size: int | None, static_correction: bool, prescribed: bool = False) -> np.ndarray:
    n = model.n_dof
    if basis_size is None:
        basis_size = n if n_modes is None else min(n, 3 * n_modes + 30)
    basis = undamped_basis(model, basis_size)     # rigid-body modes first, with omega2 = 0 exactly
    phi, w2 = basis.shapes, basis.omega2
    n_basis = phi.shape[1]
    n_rigid = basis.rigid_body_modes
    if prescribed:
        phi, w2 = phi[:, n_rigid:], w2[n_rigid:]
        n_rigid = 0
    nb = phi.shape[1]
    Cr, Gr = phi.T @ model.C @ phi, phi.T @ model.G @ phi
    rigid = np.arange(n_rigid)
    coupled = np.abs(Cr[rigid]) + np.abs(Gr[rigid])
    coupled[np.arange(len(rigid)), rigid] = np.abs(Gr[rigid, rigid])
    scale = np.max(np.abs(Cr)) + np.max(np.abs(Gr)) + 1e-300
    free = rigid[np.max(coupled, axis=1, initial=0.0) <= 1e-12 * scale] if len(rigid) else rigid
    el = np.setdiff1d(np.arange(nb), free)
    m = len(el)
    correct = static_correction and len(free) == len(rigid)
    inv_lam = np.where(w2[el] > 0, 1.0 / np.where(w2[el] > 0, w2[el], 1.0), 0.0)
    residual = _dropped_flexibility(model, n_basis) if correct and n_basis < n else None
    X = np.empty_like(F)
    fr_all = F @ phi  # [S, H, nb]
    Kcr = None if model.centripetal_K is None else (phi.T @ model.centripetal_K @ phi)[np.ix_(el, el)]
    for i, om in enumerate(speeds):
        D = (Cr + om * Gr)[np.ix_(el, el)]
        A = np.zeros((2 * m, 2 * m))
        A[:m, m:] = np.eye(m)
        A[m:, :m] = -np.diag(w2[el]) - (0.0 if Kcr is None else om**2 * Kcr)
        A[m:, m:] = -D
        s, V = np.linalg.eig(A)
        keep = _select(s, n_modes)
        left = np.linalg.inv(V)[keep][:, m:]       # rows of V^-1 acting on [0; f]
        right = V[:m, keep]
        w = ratios * abs(om)
        eta = np.zeros((len(ratios), nb), dtype=complex)
        g = fr_all[i][:, el] @ left.T                 # [H, modes]
        eta[:, el] = (g / (1j * w[:, None] - s[keep][None, :])) @ right.T
        if correct and len(keep) < 2 * m:
            # static part of the dropped complex modes: K^-1 f minus what the kept modes give at w = 0
            eta[:, el] += fr_all[i][:, el] * inv_lam[None, :] - (g / -s[keep][None, :]) @ right.T
        if len(free):
            d = np.diag(Cr)[free]
            eta[:, free] = fr_all[i][:, free] / (-(w**2)[:, None] + 1j * w[:, None] * d[None, :])
        X[i] = eta @ phi.T
    if residual is not None:
        X += _residual_part(model, speeds, ratios, F, residual)
    return X


def _residual_part(model: Model, speeds, ratios, F, residual) -> np.ndarray:
    """Dropped high modes respond quasi-statically, but with their stiffness-proportional damping:
    1 / (lambda (1 + i w beta)) per mode (inertia and the other damping terms neglected)."""
    w = np.abs(speeds)[:, None] * ratios[None, :]
    return (F @ residual) / (1.0 + 1j * w * model.rayleigh_beta_s)[..., None]


def _dropped_flexibility(model: Model, nb: int) -> np.ndarray:
    """Static flexibility of the elastic undamped modes above the first nb (n_dof x n_dof)."""
    w2, phi, n_rigid = undamped_modes(model)
    keep = np.arange(len(w2)) >= max(nb, n_rigid)
    return (phi[:, keep] / w2[keep]) @ phi[:, keep].T


def forced_response(model: Model, input_speeds_rad_s, excitation: str = "both", method: str = "reduced",
                    n_modes: int | None = None, basis_size: int | None = None, load_torque_n_m: float = 0.0,
                    mesh_eccentricity: bool = True, static_correction: bool = True,
                    rigid_body: str = "free", parametric: bool | None = None, mesh_tables: list | None = None,
                    tooth_errors: bool = True, mesh_orders: int | None = None, convergence: bool = False
                    ) -> ForcedResponse:
    """Steady-state response at each input speed (rad/s, non-zero, one sign) to 'unbalance', 'te' or 'both'.

    load_torque_n_m: output load torque (N m) for the loaded TE. n_modes, basis_size, static_correction: for
    method 'modal' (static_correction adds the quasi-static part of the dropped modes; the seed has none).
    rigid_body: 'free' (default: the train is free in torsion) or 'prescribed' (the rigid-body rotation is
    imposed; the response lies in the elastic subspace, as in the time-domain engine): see the module doc.
    parametric: solve the rig's time-varying (contact, potential-energy) meshes by harmonic balance
    (gear_rig.analysis.periodic; None = whenever the rig has such meshes), with their tables `mesh_tables` (the
    engine's, for its tooth errors; None = the ideal pairs), tooth_errors (the tables' errors in the 'te' forcing),
    mesh_orders (lines up to this x the highest mesh frequency) and convergence (re-solve the fastest speed on a
    wider line set and report the change). False = each mesh at its mean stiffness with the loaded TE linearised
    (first order in the stiffness fluctuation; the only form 'modal' takes, and a planetary rig's).
    """
    if rigid_body not in ("free", "prescribed"):
        raise ValueError(f"rigid_body must be 'free' or 'prescribed', got {rigid_body!r}")
    if method not in ("direct", "reduced", "modal"):
        raise ValueError(f"method must be 'direct', 'reduced' or 'modal', got {method!r}")
    prescribed = rigid_body == "prescribed"
    speeds = np.atleast_1d(np.asarray(input_speeds_rad_s, dtype=float))
    if parametric is None:   # harmonic balance covers the parallel meshes; a planetary stage's take their mean
        parametric = bool(periodic.parametric_meshes(model)) and method != "modal" and not model.planetary
    if parametric and model.planetary:
        raise ValueError("parametric=True: harmonic balance covers parallel meshes only; a rig with planetary "
                         "stages takes parametric=False (every mesh at its mean stiffness, docs/planetary.md)")
    if parametric:
        if method == "modal":
            raise ValueError("method 'modal' superposes the modes of a time-invariant model; the time-varying "
                             "meshes take 'reduced' or 'direct' (or parametric=False: their mean stiffness)")
        _loads_by_sign(model, speeds, excitation, load_torque_n_m, mesh_eccentricity)     # checks the speeds
        orders, n_rev, names, _, X, Fm, change = periodic.periodic_response(
            model, speeds, excitation, load_torque_n_m, method, prescribed, mesh_eccentricity, mesh_tables,
            tooth_errors, mesh_orders or periodic.MESH_ORDERS, convergence=convergence)
        ratios = np.array([float(n / n_rev) for n in orders])
        return ForcedResponse(speeds, names, (excitation,) * len(names), ratios, X, Fm,
                              tuple(m.name for m in model.train.meshes), method, True, change)
    loads = _loads_by_sign(model, speeds, excitation, load_torque_n_m, mesh_eccentricity)
    ratios = np.array([h.frequency_ratio for h in loads])
    F = _force_phasors(model, speeds, loads)
    if not loads:
        X = np.zeros_like(F)
    elif method == "direct":
        X = _direct(model, speeds, ratios, F, prescribed)
    elif method == "reduced":
        X = _reduced(model, speeds, loads, F, prescribed)
    else:
        X = _modal(model, speeds, ratios, F, n_modes, basis_size, static_correction, prescribed)
    mesh_force = _mesh_forces(model, speeds, loads, ratios, X)
    if model.planetary:
        mesh_force = np.concatenate([mesh_force, _stage_mesh_forces(model, speeds, ratios, X)], axis=2)
    names = tuple(m.name for m in model.train.meshes) + tuple(m.name for st in model.planetary for m in st.meshes)
    return ForcedResponse(speeds, tuple(h.name for h in loads), tuple(h.kind for h in loads), ratios, X,
                          mesh_force, names, method)


def _mesh_forces(model: Model, speeds, loads, ratios, X) -> np.ndarray:
    k = np.array([m.stiffness_n_per_m for m in model.train.meshes])
    c = np.array([m.damping_n_s_per_m for m in model.train.meshes])
    p = X @ np.asarray(model.mesh_vectors).T                  # [S, H, n_mesh]
    if not loads:
        return p
    delta = np.array([h.delta for h in loads])[None]          # [1, H, n_mesh]
    delta_c = np.array([h.delta_c for h in loads])[None]
    w = np.abs(speeds)[:, None, None] * ratios[None, :, None]
    return k * (p - delta) + 1j * w * c * (p - delta_c)


def _stage_mesh_forces(model: Model, speeds, ratios, X) -> np.ndarray:
    """[S, H, 2N per stage]: k a.X + i w c a.X of every planetary mesh (no displacement excitation of their own)."""
    meshes = [m for st in model.planetary for m in st.meshes]
    k = np.array([m.stiffness_n_per_m for m in meshes])
    c = np.array([m.damping_n_s_per_m for m in meshes])
    p = X @ np.array([m.vector for m in meshes]).T
    w = np.abs(speeds)[:, None, None] * ratios[None, :, None]
    return (k + 1j * w * c) * p


def gear_amplitudes_m(model: Model, response: ForcedResponse, body: str) -> dict:
    """0-peak amplitude [speed] of a body's centre in x, y, z (m)."""
    d = model.gear_dofs(body)
    return {axis: response.dof_amplitude(int(d[i])) for i, axis in enumerate(("x", "y", "z"))}


def point_displacement(model: Model, response: ForcedResponse, name: str) -> np.ndarray:
    """Displacement phasors [speed, harmonic, 3] (m, x y z) of a place `Model.point_matrix` knows: a housing point,
    a bearing's housing point, a gear or disk centre, or 'shaft:node'."""
    return response.displacement @ model.point_matrix(name).T


def point_velocity_rms_m_s(model: Model, response: ForcedResponse, name: str) -> np.ndarray:
    """RMS velocity [speed, 3] (m/s, x y z) of `name` over all harmonics: sqrt(sum_h |w_h X_h|^2 / 2), the overall
    level of those lines (what ISO 20816-1 rates, restricted to the excited orders)."""
    v = response.frequencies_rad_s[:, :, None] * np.abs(point_displacement(model, response, name))
    return np.sqrt(np.sum(v**2, axis=1) / 2.0)


def orbit(model: Model, response: ForcedResponse, body: str, speed_index: int, samples: int | None = None) -> Orbit:
    """x(t), y(t) of a body's centre over one period of the slowest harmonic, summing all harmonics."""
    w = response.frequencies_rad_s[speed_index]
    if samples is None:
        samples = int(min(20000, max(400, 40 * np.max(w) / np.min(w))))
    t = np.linspace(0.0, 2.0 * np.pi / np.min(w), samples)
    d = model.gear_dofs(body)
    e = np.exp(1j * np.outer(t, w))                           # [t, H]
    X = response.displacement[speed_index]
    return Orbit(body, float(response.input_speeds_rad_s[speed_index]), t, np.real(e @ X[:, d[0]]),
                 np.real(e @ X[:, d[1]]))


def find_peaks(model: Model, response: ForcedResponse, curve: np.ndarray, contributions: np.ndarray, label: str,
               prominence_rel: float = 0.05, unit: str = "N", _modes: dict | None = None) -> tuple[ResonancePeak, ...]:
    """Peaks of `curve` [speed] (scipy.signal.find_peaks, prominence > prominence_rel x its maximum), each matched
    to the damped mode nearest the frequency of the harmonic contributing most there (contributions [S, H]).
    `_modes` caches the modal analysis per speed index across curves (filled here)."""
    if len(curve) < 3 or not np.any(curve > 0):
        return ()
    idx, _ = scipy.signal.find_peaks(curve, prominence=prominence_rel * float(np.max(curve)))
    cache = {} if _modes is None else _modes
    out = []
    for i in idx:
        h = int(np.argmax(contributions[i]))
        om = float(response.input_speeds_rad_s[i])
        f_exc = response.frequency_ratios[h] * abs(om) / (2.0 * np.pi)
        if int(i) not in cache:
            if "basis" not in cache:
                cache["basis"] = undamped_basis(model)
            cache[int(i)] = modal_analysis(model, om, None, "reduced", basis=cache["basis"])
        modes = cache[int(i)]
        m = int(np.argmin(np.abs(modes.frequencies_hz - f_exc)))
        out.append(ResonancePeak(om, label, response.harmonic_names[h], float(f_exc), m,
                                 float(modes.frequencies_hz[m]), float(curve[i]), unit))
    return tuple(out)


def mesh_force_peaks(model: Model, response: ForcedResponse, prominence_rel: float = 0.05,
                     _modes: dict | None = None) -> tuple[ResonancePeak, ...]:
    """Peaks of each mesh's dynamic mesh force (curve = the mesh name, N)."""
    amp = response.mesh_force_amplitude_n()
    out = []
    for k, name in enumerate(response.mesh_names):
        out.extend(find_peaks(model, response, amp[:, k], np.abs(response.mesh_force[:, :, k]), name,
                              prominence_rel, "N", _modes))
    return tuple(out)


_NEGLIGIBLE_REL = 1e-6


def amplitude_peaks(model: Model, response: ForcedResponse, prominence_rel: float = 0.05,
                    _modes: dict | None = None) -> tuple[ResonancePeak, ...]:
    """Peaks of every gear and disk centre's 0-peak amplitude in x, y and z (curve `<body>.<axis>`, m), so that a
    rotor without gears has resonance peaks too. Curves below 1e-6 of the largest body amplitude (round-off, such
    as the axial motion of a spur rotor) are skipped."""
    curves = []
    for body in model.config.rigid_bodies:
        d = model.gear_dofs(body.name)
        for i, axis in enumerate(("x", "y", "z")):
            curves.append((f"{body.name}.{axis}", int(d[i])))
    amps = {label: response.dof_amplitude(dof) for label, dof in curves}
    top = max((float(np.max(a)) for a in amps.values() if a.size), default=0.0)
    out = []
    for label, dof in curves:
        if top > 0 and np.max(amps[label], initial=0.0) >= _NEGLIGIBLE_REL * top:
            out.extend(find_peaks(model, response, amps[label], np.abs(response.displacement[:, :, dof]), label,
                                  prominence_rel, "m", _modes))
    return tuple(out)


def response_peaks(model: Model, response: ForcedResponse, prominence_rel: float = 0.05) -> tuple[ResonancePeak, ...]:
    """Peaks of the mesh forces (`mesh_force_peaks`) and of the gear and disk amplitudes (`amplitude_peaks`),
    each matched to a mode; the modal analysis at a speed is shared by every curve that peaks there."""
    cache: dict = {}
    return mesh_force_peaks(model, response, prominence_rel, cache) + amplitude_peaks(model, response,
                                                                                     prominence_rel, cache)

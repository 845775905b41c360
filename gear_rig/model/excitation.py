"""Excitation of the linear model M q'' + (C + Omega_in G) q' + K q = f(t), in the time and frequency domains.

Shared by `gear_rig.analysis.response` (steady state) and the time-domain engine, so both see the same forces.

Angles and speeds are signed, counter-clockwise (seen from +z) positive. Every shaft angle is its speed ratio
times the input-shaft angle (all shafts start at angle 0 together).

Unbalance (the seed's F_w, eq. 15). A body of mass m with eccentricity e at phase phi0 has its mass centre at
e (cos phi, sin phi) from its node, phi = shaft angle + phi0. The inertial force on the node is
  f_x = m e (Omega^2 cos phi + Omega_dot sin phi),   f_y = m e (Omega^2 sin phi - Omega_dot cos phi),
with Omega its shaft's signed speed: f = B u, `unbalance_input_matrix` gives B, `unbalance_signals` u.

Mesh displacement excitation. Mesh k's deflection along its line of action is p_k = a_k . q (compression
positive, a_k = model.mesh_vectors[k]). A mesh displacement excitation delta_k(t) is the relative approach
of the gear bodies at which the teeth carry no force (positive = the mesh deflection it forces: a rigid mesh
would hold p_k = delta_k). The dynamic tooth force (compression positive) is
  F_k = k_k (p_k - delta_k) + c_k (p_k' - delta_dot_k),
so the load on the structure is f = -a_k F_k + (the K, C terms already in the model) = Bk delta + Bc delta_dot,
with Bk[:, k] = k_k a_k and Bc[:, k] = c_k a_k (`mesh_input_matrices`). delta_k sums three parts:
- geometric TE: sum_n A_n cos(n phi_m + phase_n), phi_m = driving-gear teeth x its shaft angle (signed);
- eccentricity (the seed's F^1, eq. 13): a gear whose geometric (tooth) centre sits e (cos phi, sin phi) from
  its node strains the mesh by a_t . E, so delta_ecc = -(a_xi E_xi + a_yi E_yi + a_xj E_xj + a_yj E_yj) (tilt
  terms of e x theta, eq. 16, are second order and dropped, as eq. 17 does). The eccentricity is taken as
  one for mass and tooth centre (the seed's eccentric gear). The seed's F^s (eq. 14) multiplies the mesh force
  by e: its dynamic part is second order in small quantities and dropped; its mean-load part (moment arm of
  the mean mesh force F0 changing by e) equals an along-the-line force F0 e / r_b, a fraction p0 / r_b (< 1e-3,
  p0 = F0 / k the static mesh deflection) of F^1's k e, and is neglected too. (The seed instead inserts averaged
  p and p_dot taken from a transient run.)
- loaded TE: the mean mesh force F0 through a mesh whose stiffness fluctuates as k0 (1 + eps/2 cos phi_m)
  (eps = Mesh.stiffness_ratio_pp, peak to peak) deflects it by F0 / k(t); to first order the fluctuation is
  delta_load = -(F0 / k0) (eps / 2) cos phi_m (minus: a stiffer mesh deflects less). It is the linearised
  parametric force -a (k(t) - k0) p0 written as a displacement through Bk only: it has NO damping path, so
  delta_dot returned by `mesh_displacement_signals` excludes it (the tooth force above stays exact to first
  order: F_k = k0 p_dyn + c p_dyn' + (k(t) - k0) p0 - k0 delta_geo - c delta_geo').
(The frequency domain solves the time-varying contact meshes exactly, by harmonic balance: gear_rig.analysis.periodic;
this first-order form serves the linear meshes and `parametric=False`.)
F0 = torque on the driven gear's shaft / its torsional lever arm in the mesh vector, r_b cos(b) (b = beta_b for the
consistent element, beta for `paper`: gear_rig.model.elements.mesh); the load torque acts on
`load_shaft`, and a mesh carries torque only when its driven shaft lies on the path from input to load shaft
(torque ratio from the speed ratios: lossless gears, T_s |Omega_s| = T_load |Omega_load|).

Frequency domain: a signal is Re(X e^{i w t}) with w > 0. A signal cos(Omega t + phi0) of a shaft turning at
signed Omega has w = |Omega| and phasor e^{i s phi0}, s = sign(Omega); sin(Omega t + phi0) has -i s e^{i s phi0}.
So a shaft with negative speed whirls the other way and both domains agree (`harmonic_loads`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gear_rig.model.assembly import Model
from gear_rig.model.drive_coupling import default_load_shaft, shaft_tree

_SAME_FREQUENCY_REL = 1e-12


@dataclass(frozen=True)
class UnbalanceBody:
    """One unbalanced rigid body: m e (kg m) at phase (rad) on a shaft turning at speed_ratio x input speed."""

    name: str
    shaft: str
    speed_ratio: float
    mass_eccentricity_kg_m: float
    phase_rad: float
    dof_x: int
    dof_y: int


@dataclass(frozen=True)
class EccentricGear:
    """A gear's eccentricity as seen by one mesh: a_x, a_y are its x, y entries of the line-of-action vector."""

    name: str
    speed_ratio: float
    eccentricity_m: float
    phase_rad: float
    a_x: float
    a_y: float


@dataclass(frozen=True)
class MeshExcitation:
    """What drives mesh `index`'s displacement excitation (see the module docstring)."""

    name: str
    index: int
    stiffness_n_per_m: float
    driving_teeth: int
    driving_speed_ratio: float
    te_orders: tuple[int, ...]
    te_amplitudes_m: tuple[float, ...]
    te_phases_rad: tuple[float, ...]
    stiffness_ratio_pp: float
    force_per_load_torque_per_m: float   # mean mesh force F0 (N) per N m of load torque
    eccentric_gears: tuple[EccentricGear, ...]
    stiffness_harmonics: tuple[tuple[int, float, float], ...] = ()   # contact mesh: K/k - 1 = sum A_n cos(n phi + psi)


def load_shaft(model: Model) -> str:
    """The shaft the output load torque acts on: a motor drive's `drive.load.shaft` when it names one, else the
    deepest (in meshes) from the input; ties: first in config (`gear_rig.model.drive_coupling.default_load_shaft`).
    One rule for every user: the engine's torque input, the static mesh and bearing loads, the node's shaft
    torques."""
    load = model.config.drive.load
    if load is not None and load.shaft is not None:
        return load.shaft
    return default_load_shaft(model.config)


def mean_mesh_forces_n(model: Model, load_torque_n_m: float = 1.0) -> np.ndarray:
    """Mean tooth force F0 (N, along each line of action) that a load torque (N m) on `load_shaft` causes."""
    return np.array([m.force_per_load_torque_per_m for m in mesh_excitations(model)]) * load_torque_n_m


def unbalance_bodies(model: Model) -> tuple[UnbalanceBody, ...]:
    out = []
    for body in model.config.rigid_bodies:
        if body.eccentricity_m > 0:
            dofs = model.gear_dofs(body.name)
            out.append(UnbalanceBody(body.name, body.shaft, model.train.speed_ratio[body.shaft],
                                     body.mass_kg * body.eccentricity_m, body.eccentricity_phase_rad,
                                     int(dofs[0]), int(dofs[1])))
    return tuple(out)


def unbalance_input_matrix(model: Model) -> tuple[tuple[str, ...], np.ndarray]:
    """(body names, B): B is n_dof x 2m, columns [x, y] of each unbalanced body in turn (unit forces)."""
    bodies = unbalance_bodies(model)
    B = np.zeros((model.n_dof, 2 * len(bodies)))
    for k, b in enumerate(bodies):
        B[b.dof_x, 2 * k] = 1.0
        B[b.dof_y, 2 * k + 1] = 1.0
    return tuple(b.name for b in bodies), B


def unbalance_signals(bodies: tuple[UnbalanceBody, ...], input_angle_rad, input_speed_rad_s,
                      input_accel_rad_s2=0.0) -> np.ndarray:
    """Unbalance forces (N) u[sample, 2m] for f = B u, from input-shaft angle (rad), speed (rad/s), accel (rad/s^2).

    Arguments are arrays over samples (or scalars); each body's shaft turns at its speed ratio times them.
    """
    th, w, dw = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float))
                                      for v in (input_angle_rad, input_speed_rad_s, input_accel_rad_s2)))
    u = np.empty((th.shape[0], 2 * len(bodies)))
    for k, b in enumerate(bodies):
        phi = b.speed_ratio * th + b.phase_rad
        om, al = b.speed_ratio * w, b.speed_ratio * dw
        c, s = np.cos(phi), np.sin(phi)
        u[:, 2 * k] = b.mass_eccentricity_kg_m * (om**2 * c + al * s)
        u[:, 2 * k + 1] = b.mass_eccentricity_kg_m * (om**2 * s - al * c)
    return u


def unbalance_phasors(bodies: tuple[UnbalanceBody, ...], input_speed_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(w[m] rad/s > 0, X[m, 2] complex): body k's steady force is Re(X[k] e^{i w[k] t}) in x and y (N)."""
    w = np.array([abs(b.speed_ratio * input_speed_rad_s) for b in bodies])
    X = np.zeros((len(bodies), 2), dtype=complex)
    for k, b in enumerate(bodies):
        s = math.copysign(1.0, b.speed_ratio * input_speed_rad_s)
        z = b.mass_eccentricity_kg_m * w[k] ** 2 * np.exp(1j * s * b.phase_rad)
        X[k] = (z, -1j * s * z)
    return w, X


def mesh_input_matrices(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(Bk, Bc), each n_dof x n_mesh: column k is k_k a_k and c_k a_k; f = Bk delta + Bc delta_dot."""
    k = np.array([m.stiffness_n_per_m for m in model.train.meshes])
    c = np.array([m.damping_n_s_per_m for m in model.train.meshes])
    a = np.asarray(model.mesh_vectors)
    return (a * k[:, None]).T.copy(), (a * c[:, None]).T.copy()


def mesh_excitations(model: Model) -> tuple[MeshExcitation, ...]:
    cfg = model.config
    _, parent = shaft_tree(cfg)
    path, s = set(), load_shaft(model)
    while s is not None:
        path.add(s)
        s = parent[s]
    ratio = model.train.speed_ratio
    r_load = abs(ratio[load_shaft(model)])
    out = []
    for k, m in enumerate(model.train.meshes):
        gi, gj = cfg.gear(m.driving_gear), cfg.gear(m.driven_gear)
        mesh_cfg = cfg.meshes[m.index]
        carries = gi.shaft in path and gj.shaft in path
        lever = abs(float(model.mesh_vectors[k, model.gear_dofs(gj.name)[5]]))    # r_b cos(b): the element's arm
        f_per_t = r_load / abs(ratio[gj.shaft]) / lever if carries else 0.0
        ecc = []
        for g in (gi, gj):
            if g.eccentricity_m > 0:
                d = model.gear_dofs(g.name)
                ecc.append(EccentricGear(g.name, ratio[g.shaft], g.eccentricity_m, g.eccentricity_phase_rad,
                                         float(model.mesh_vectors[k, d[0]]), float(model.mesh_vectors[k, d[1]])))
        te = mesh_cfg.transmission_error
        harmonics = ()
        if mesh_cfg.mesh_model == "contact" and mesh_cfg.tooth_stiffness == "potential_energy":
            from gear_rig.model.gears.pair import mesh_stiffness_series
            harmonics = mesh_stiffness_series(model, k)
        out.append(MeshExcitation(
            m.name, k, m.stiffness_n_per_m, m.driving_teeth, ratio[gi.shaft], tuple(h.order for h in te),
            tuple(h.amplitude_m for h in te), tuple(h.phase_rad for h in te), mesh_cfg.stiffness_ratio_pp,
            f_per_t, tuple(ecc), harmonics))
    return tuple(out)


def mesh_displacement_signals(meshes: tuple[MeshExcitation, ...], input_angle_rad, input_speed_rad_s,
                              load_torque_n_m=0.0, geometric: bool = True, loaded: bool = True,
                              eccentricity: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(delta, delta_dot)[sample, mesh] in m and m/s, for f = Bk delta + Bc delta_dot.

    Inputs are arrays over samples (or scalars): input-shaft angle (rad), speed (rad/s), load torque (N m).
    The loaded TE is in delta only (no damping path, see the module docstring). Speed changes are taken as
    slow (delta_dot ignores the angular acceleration's effect on the loaded part, which has no rate term).
    """
    th, w, tq = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float))
                                      for v in (input_angle_rad, input_speed_rad_s, load_torque_n_m)))
    delta = np.zeros((th.shape[0], len(meshes)))
    delta_dot = np.zeros_like(delta)
    for k, m in enumerate(meshes):
        phase = m.driving_teeth * m.driving_speed_ratio * th
        rate = m.driving_teeth * m.driving_speed_ratio * w
        if geometric:
            for n, amp, ph in zip(m.te_orders, m.te_amplitudes_m, m.te_phases_rad, strict=True):
                delta[:, k] += amp * np.cos(n * phase + ph)
                delta_dot[:, k] -= amp * n * rate * np.sin(n * phase + ph)
        if loaded and m.stiffness_ratio_pp:
            f0 = m.force_per_load_torque_per_m * tq
            delta[:, k] -= f0 / m.stiffness_n_per_m * 0.5 * m.stiffness_ratio_pp * np.cos(phase)
        if loaded and m.stiffness_harmonics:
            p0 = m.force_per_load_torque_per_m * tq / m.stiffness_n_per_m
            for order, amp, psi in m.stiffness_harmonics:
                delta[:, k] -= p0 * amp * np.cos(order * phase + psi)
        if eccentricity:
            for g in m.eccentric_gears:
                phi = g.speed_ratio * th + g.phase_rad
                om = g.speed_ratio * w
                delta[:, k] -= g.eccentricity_m * (g.a_x * np.cos(phi) + g.a_y * np.sin(phi))
                delta_dot[:, k] -= g.eccentricity_m * om * (-g.a_x * np.sin(phi) + g.a_y * np.cos(phi))
    return delta, delta_dot


@dataclass(frozen=True)
class HarmonicLoad:
    """One steady excitation harmonic at w = frequency_ratio x |input speed| (rad/s).

    Force phasor on the DOFs: F = Bk @ delta + i w Bc @ delta_c + Omega_in^2 unbalance_shape (N), with
    delta (m) the mesh displacement phasors (all parts) and delta_c the part with a damping path
    (geometric TE and eccentricity, not the loaded TE). Phasors are for the input speed's sign given to
    `harmonic_loads`; they do not depend on its magnitude.
    """

    name: str
    kind: str                     # "unbalance" or "te"
    frequency_ratio: float
    unbalance_shape: np.ndarray   # complex [n_dof], N per (rad/s)^2 of input speed
    delta: np.ndarray             # complex [n_mesh]
    delta_c: np.ndarray           # complex [n_mesh]


def _phasor(s: float, phase_rad: float) -> complex:
    return complex(np.exp(1j * s * phase_rad))


def harmonic_loads(model: Model, excitation: str = "both", load_torque_n_m: float = 0.0,
                   input_direction: float = 1.0, mesh_eccentricity: bool = True,
                   parametric: frozenset = frozenset()) -> tuple[HarmonicLoad, ...]:
    """Steady harmonics of the chosen excitation ('unbalance', 'te' or 'both'); equal frequencies merged.

    'unbalance' = each shaft's 1x: F_w of its unbalanced bodies plus (mesh_eccentricity) the F^1 mesh terms
    of its eccentric gears. 'te' = each mesh's geometric TE orders and the loaded TE (order 1) at
    `load_torque_n_m`. input_direction: sign of the input speed (+1 counter-clockwise). parametric: indices of
    meshes whose stiffness fluctuation is solved as such (gear_rig.analysis.periodic): no linearised loaded TE.
    """
    if excitation not in ("unbalance", "te", "both"):
        raise ValueError(f"excitation must be 'unbalance', 'te' or 'both', got {excitation!r}")
    n, nm = model.n_dof, len(model.train.meshes)
    sgn_in = math.copysign(1.0, input_direction)
    loads: list[HarmonicLoad] = []
    meshes = mesh_excitations(model)
    if excitation in ("unbalance", "both"):
        for shaft, ratio in model.train.speed_ratio.items():
            s = math.copysign(1.0, ratio * sgn_in)
            shape = np.zeros(n, dtype=complex)
            delta = np.zeros(nm, dtype=complex)
            for b in unbalance_bodies(model):
                if b.shaft == shaft:
                    z = b.mass_eccentricity_kg_m * ratio**2 * _phasor(s, b.phase_rad)
                    shape[b.dof_x] += z
                    shape[b.dof_y] += -1j * s * z
            if mesh_eccentricity:
                for k, m in enumerate(meshes):
                    for g in m.eccentric_gears:
                        if model.config.gear(g.name).shaft == shaft:
                            delta[k] -= g.eccentricity_m * _phasor(s, g.phase_rad) * (g.a_x - 1j * s * g.a_y)
            if np.any(shape) or np.any(delta):
                loads.append(HarmonicLoad(f"{shaft} 1x", "unbalance", abs(ratio), shape, delta, delta.copy()))
    if excitation in ("te", "both"):
        for k, m in enumerate(meshes):
            s = math.copysign(1.0, m.driving_speed_ratio * sgn_in)
            orders = {}
            for order, amp, ph in zip(m.te_orders, m.te_amplitudes_m, m.te_phases_rad, strict=True):
                d = orders.setdefault(order, [0j, 0j])
                d[0] += amp * _phasor(s, ph)
                d[1] += amp * _phasor(s, ph)
            if m.stiffness_ratio_pp and load_torque_n_m and k not in parametric:
                f0 = m.force_per_load_torque_per_m * load_torque_n_m
                orders.setdefault(1, [0j, 0j])[0] += -f0 / m.stiffness_n_per_m * 0.5 * m.stiffness_ratio_pp
            if m.stiffness_harmonics and load_torque_n_m and k not in parametric:
                p0 = m.force_per_load_torque_per_m * load_torque_n_m / m.stiffness_n_per_m
                for order, amp, psi in m.stiffness_harmonics:
                    orders.setdefault(order, [0j, 0j])[0] += -p0 * amp * _phasor(s, psi)
            for order, (d_all, d_c) in sorted(orders.items()):
                if d_all == 0 and d_c == 0:
                    continue
                delta, delta_c = np.zeros(nm, dtype=complex), np.zeros(nm, dtype=complex)
                delta[k], delta_c[k] = d_all, d_c
                loads.append(HarmonicLoad(f"{m.name} x{order}", "te",
                                          order * m.driving_teeth * abs(m.driving_speed_ratio),
                                          np.zeros(n, dtype=complex), delta, delta_c))
    return _merge(loads)


def _merge(loads: list[HarmonicLoad]) -> tuple[HarmonicLoad, ...]:
    """Harmonics at the same frequency add as phasors (one solve, correct interference)."""
    merged: list[HarmonicLoad] = []
    for h in loads:
        for i, g in enumerate(merged):
            if math.isclose(g.frequency_ratio, h.frequency_ratio, rel_tol=_SAME_FREQUENCY_REL):
                kind = g.kind if g.kind == h.kind else "both"
                merged[i] = HarmonicLoad(f"{g.name}+{h.name}", kind, g.frequency_ratio,
                                         g.unbalance_shape + h.unbalance_shape, g.delta + h.delta,
                                         g.delta_c + h.delta_c)
                break
        else:
            merged.append(h)
    return tuple(merged)

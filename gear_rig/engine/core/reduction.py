"""Modal reduction of the linear model about the rigid-body rotation, with static correction, and its exact
first-order-hold discretisation in complex modal (diagonal) form, for the per-sample kernels.

Inputs u (columns of `ReducedModel.B`, physical loads f = B u on the DOFs), named groups of `InputLayout`:
  unbalance   fx, fy of every rigid body (N)
  delta       delta_k per mesh (m): mesh displacement excitation (see gear_rig.model.excitation)
  ddelta      delta_dot_k per mesh (m/s)
  torque      load torque x direction (N m): motor torque |r_load| T at the input shaft's motor node and
              -sign(r_load) T at the load shaft's load node (balanced: no rigid-body work)
  accel       input-shaft angular acceleration (rad/s^2): the inertial load -M u_rb of the prescribed rigid rotation
              plus the motor torque J that drives it
  bearing     fx, fy of each bearing with a localized defect (N; gear_rig/engine/bearings/defects.py): +f on the
              bearing's shaft node, -f on its housing point (nothing on rigid ground)
  mesh_force  dF_k per mesh (N): the tooth force minus what the linear mesh spring and damper already apply
              (the contact feedback of gear_rig.engine.mesh.kernels.contact_scan); the load on the structure is
              -a_k dF_k
  stage_mesh_force  dF_j of each planetary stage mesh (N), the same feedback through the stage mesh's vector
              (gear_rig/engine/mesh/stage_tables.py); an empty group for a rig without stages
  coupling    T, T cos 2 phi, T sin 2 phi per misaligned coupling (N m; T the torque it passes, phi its shaft's angle):
              its loads A0 + C cos 2 phi + S sin 2 phi per N m on the x, y, theta_x, theta_y of its shaft node
              (gear_rig.model.coupling_misalignment.load_patterns; only in a rig whose coupling is misaligned)
  friction    S_k (N) and M_k (N m) of each mesh with tooth friction (gear_rig/engine/mesh/friction.py): the
              sliding friction's force pair across the line of action on the gear centres and its torques
Which groups a run uses changes with the rig and the faults; a block only carries the columns in use.

Basis (rigid-body rotation prescribed: the torsional rigid mode is not a coordinate): the retained elastic
undamped modes below the cut-off, plus "static-correction" (modal truncation augmentation) vectors: the
residual-flexibility shapes R B of the inputs, R = sum over the DROPPED elastic modes of phi phi^T / w^2 (the
rigid mode excluded, the same dropped set as the truncation), M-orthonormalised and diagonalised on K. They
are extra high-frequency coordinates of the same Rayleigh-Ritz model, so at low frequency the response is the
exact static K^+ B u of the dropped modes, and their damping (beta K: the dropped modes lag by beta), their
velocity (mesh damper force c a.q_dot) and their inertia (accelerometers) are all included consistently.
Outputs y = Cx x + Du u, x = [eta, eta_dot] in that basis (mass-normalised); mesh force = k (a.q - delta)
+ c (a.q_dot - delta_dot) + dF, the discrete mesh spring and damper plus the contact correction (the Rayleigh
beta K part is not a tooth force, as in `gear_rig.analysis.response`).

Discretisation: first-order hold (inputs linear between samples; exact for such inputs, no half-sample delay,
which a zero-order hold would add: the mesh force is a small difference k (a.q - delta) of large terms, so a
delay of dt/2 on a.q but not on delta is a large error). Causal form: with s the eigenvalue, lam = e^{s dt},
g1 = (lam - 1 - s dt) / (s^2 dt), g0 = (lam - 1) / s - g1, the state z~_k = z_k - g1 b u_k obeys
  z~_{k+1} = lam z~_k + (lam g1 + g0) b u_k,   y_k = Re(c z~_k) + (D + Re(c g1 b)) u_k.
The D term is the hold's feedthrough: it is what lets the contact feedback be solved implicitly at each sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from gear_rig.model.assembly import Model, rigid_body_threshold_rad2_s2
from gear_rig.model.excitation import load_shaft, mesh_input_matrices

_CORRECTION_REL_TOL = 1e-8
INPUT_GROUPS = ("unbalance", "delta", "ddelta", "torque", "accel", "bearing", "mesh_force", "stage_mesh_force",
                "coupling", "friction")


@dataclass(frozen=True)
class OutputRow:
    """One physical output: kind 'disp' (m) / 'vel' (m/s) / 'acc' (m/s^2) of a DOF row vector, or 'mesh' force (N)
    of mesh k (the tooth force, including the contact correction dF_k); k >= the parallel meshes' count: the stage
    mesh k - n_parallel (gear_rig/engine/mesh/stage_tables.py)."""

    kind: str
    row: np.ndarray | None = None
    mesh: int = -1


class InputLayout:
    """Column slices of the named input groups (INPUT_GROUPS) of a model with nb rigid bodies and nm meshes."""

    def __init__(self, n_bodies: int, n_meshes: int, n_defect_bearings: int = 0, n_couplings: int = 0,
                 n_friction_meshes: int = 0, n_stage_meshes: int = 0):
        sizes = {"unbalance": 2 * n_bodies, "delta": n_meshes, "ddelta": n_meshes, "torque": 1, "accel": 1,
                 "bearing": 2 * n_defect_bearings, "mesh_force": n_meshes, "stage_mesh_force": n_stage_meshes,
                 "coupling": 3 * n_couplings, "friction": 2 * n_friction_meshes}
        self.slices, start = {}, 0
        for name in INPUT_GROUPS:
            self.slices[name] = slice(start, start + sizes[name])
            start += sizes[name]
        self.n_inputs = start

    def columns(self, groups) -> np.ndarray:
        """Column indices of the given groups, in layout order."""
        return np.concatenate([np.arange(self.n_inputs)[self.slices[g]] for g in INPUT_GROUPS if g in groups]
                              or [np.zeros(0, dtype=int)]).astype(np.intp)


def _correction_vectors(model: Model, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(shapes [n, r], w^2 [r]) of an M-orthonormal, K-diagonal basis of span(S) (columns of S M-orthogonal
    to the retained modes); directions below a relative tolerance (dependent or null columns) are dropped."""
    norms = np.sqrt(np.einsum("ij,ij->j", S, model.M @ S))
    S = S[:, norms > 0] / norms[norms > 0]
    if S.shape[1] == 0:
        return S, np.zeros(0)
    ev, U = np.linalg.eigh(S.T @ model.M @ S)
    ok = ev > _CORRECTION_REL_TOL * ev.max()
    T = S @ (U[:, ok] / np.sqrt(ev[ok]))
    w2, theta = np.linalg.eigh(T.T @ model.K @ T)
    return T @ theta, w2


def _planet_bearing_rows(model: Model, name: str) -> np.ndarray | None:
    """L [2, n_dof]: x, y of planet `<stage>.planet<n>` relative to its pin (carrier frame), None for another name."""
    for stage in model.planetary:
        for n, dofs in enumerate(stage.planet_dofs):
            if name == f"{stage.name}.planet{n + 1}":
                from gear_rig.model.planetary.elements import planet_bearing_relative
                L = np.zeros((2, model.n_dof))
                local = planet_bearing_relative(stage.config.planets.angles_rad[n], stage.config.carrier_radius_m)
                np.add.at(L, (slice(None), np.concatenate([dofs, stage.member_dofs["carrier"]])), local[:2])
                return L
    return None


def _drive_dof(model: Model, name: str) -> int | None:
    """The global index of the drive's 'motor' or 'load' DOF (drive kind motor), None without one."""
    return model.drive_dof(name)


def torque_dofs(model: Model, motor_node: int = 0, load_node: int | None = None) -> tuple[int, int]:
    """(DOF the motor torque acts on, DOF the load torque acts on): the drive's motor and load inertias when the rig
    has them (drive kind motor), else theta_z of the input shaft's `motor_node` and of the load shaft's `load_node`
    (None: its last node)."""
    dofs, s_load = model.dofs, load_shaft(model)
    in_dof = _drive_dof(model, "motor")
    if in_dof is None:
        in_dof = dofs.index(model.config.drive.shaft, motor_node, "theta_z")
    load_dof = _drive_dof(model, "load")
    if load_dof is None:
        nodes = dofs.shaft_nodes[dofs.shaft_names.index(s_load)]
        load_dof = dofs.index(s_load, nodes - 1 if load_node is None else load_node, "theta_z")
    return int(in_dof), int(load_dof)


def rigid_rotation(model: Model) -> np.ndarray:
    """u_rb [n_dof]: the train's rigid rotation per rad of the input shaft (each shaft's theta_z at its speed ratio,
    the drive's motor and load inertias with their shafts): `gear_rig.model.rigid.train_rotation`."""
    from gear_rig.model.rigid import train_rotation
    return train_rotation(model)


def rigid_inertia_kg_m2(model: Model) -> float:
    """J = u_rb^T M u_rb: the train's rigid inertia at the input shaft (kg m^2)."""
    u = rigid_rotation(model)
    return float(u @ model.M @ u)


class ReducedModel:
    """Retained elastic modes below cutoff_hz (at least one) plus static-correction vectors, input matrix and
    output map of a `Model`. omega2 / frequencies_hz: the retained natural modes only; basis / basis_omega2:
    all coordinates (modes, then correction vectors). Static correction covers every input group, so the
    basis does not change when a fault switches a group on (bearing-defect columns exist for `defect_bearings`
    only: the engine rebuilds the reduction when that set changes), except the healthy bearings' emission and the
    tooth friction: the bearing columns of bearings not in `corrected_bearings` (None: all are) and the friction
    columns excite the retained modes only (their quasi-static share of the dropped modes, a nm-level local
    deflection, is left out: it would cost a correction vector per column on every run)."""

    def __init__(self, model: Model, cutoff_hz: float, outputs: list[OutputRow], motor_node: int = 0,
                 load_node: int | None = None, defect_bearings: tuple[str, ...] = (),
                 couplings: tuple = (), friction_meshes: tuple[int, ...] = (),
                 corrected_bearings: tuple[str, ...] | None = None):
        self.model = model
        n, cfg = model.n_dof, model.config
        w2, phi = scipy.linalg.eigh(model.K, model.M)
        elastic = w2 > rigid_body_threshold_rad2_s2(model)
        self.n_rigid = int(np.sum(~elastic))
        keep = elastic & (w2 < (2 * math.pi * cutoff_hz) ** 2)
        if not keep.any():
            keep = elastic & (np.cumsum(elastic) == 1)
        drop = elastic & ~keep
        self.omega2, self.phi = w2[keep], phi[:, keep]
        self.frequencies_hz = np.sqrt(self.omega2) / (2 * math.pi)
        self.residual = (phi[:, drop] / w2[drop]) @ phi[:, drop].T
        bodies = cfg.rigid_bodies
        nb, nm = len(bodies), len(model.train.meshes)
        self.n_bodies, self.n_meshes = nb, nm
        self.defect_bearings = tuple(defect_bearings)
        self.couplings = tuple(couplings)
        self.friction_meshes = tuple(friction_meshes)
        stage_vectors = [m.vector for stage in model.planetary for m in stage.meshes]
        self.layout = lay = InputLayout(nb, nm, len(self.defect_bearings), len(self.couplings),
                                        len(self.friction_meshes), len(stage_vectors))
        B = np.zeros((n, lay.n_inputs))
        ub = lay.slices["unbalance"].start
        for i, b in enumerate(bodies):
            d = model.gear_dofs(b.name)
            B[d[0], ub + 2 * i], B[d[1], ub + 2 * i + 1] = 1.0, 1.0
        Bk, Bc = mesh_input_matrices(model)
        B[:, lay.slices["delta"]], B[:, lay.slices["ddelta"]] = Bk, Bc
        B[:, lay.slices["mesh_force"]] = -np.asarray(model.mesh_vectors).T
        if stage_vectors:
            B[:, lay.slices["stage_mesh_force"]] = -np.array(stage_vectors).T
        bc = lay.slices["bearing"].start
        for i, name in enumerate(self.defect_bearings):
            planet = _planet_bearing_rows(model, name)
            if planet is not None:      # a planet bearing: +f on the pin, -f on the planet (bearings/planet_defects.py)
                B[:, bc + 2 * i:bc + 2 * i + 2] = -planet.T
                continue
            S, H = model.bearing_point_matrix(name)
            B[:, bc + 2 * i:bc + 2 * i + 2] = (S[:2] - H[:2]).T
        cc = lay.slices["coupling"].start
        for i, (shaft, node, patterns) in enumerate(self.couplings):    # on x, y, theta_x, theta_y of the node
            d = model.dofs.node_dofs(shaft, node)
            for j, pattern in enumerate(patterns):
                B[[d[0], d[1], d[3], d[4]], cc + 3 * i + j] = pattern
        if self.friction_meshes:
            from gear_rig.engine.mesh.friction import friction_columns
            fc = lay.slices["friction"].start
            for i, k in enumerate(self.friction_meshes):
                B[:, fc + 2 * i], B[:, fc + 2 * i + 1] = friction_columns(model, k)
        ratio = model.train.speed_ratio
        s_load = load_shaft(model)
        in_dof, load_dof = torque_dofs(model, motor_node, load_node)
        tq, ac = lay.slices["torque"].start, lay.slices["accel"].start
        B[in_dof, tq] += abs(ratio[s_load])
        B[load_dof, tq] -= math.copysign(1.0, ratio[s_load])
        u_rb = rigid_rotation(model)
        B[:, ac] = -model.M @ u_rb
        B[in_dof, ac] += u_rb @ model.M @ u_rb
        self.B = B
        self.n_inputs = B.shape[1]
        corrected = np.ones(B.shape[1], dtype=bool)
        corrected[lay.slices["friction"]] = False
        if corrected_bearings is not None:
            for i, name in enumerate(self.defect_bearings):
                if name not in corrected_bearings:
                    corrected[bc + 2 * i:bc + 2 * i + 2] = False
        self.corrected_bearings = (self.defect_bearings if corrected_bearings is None
                                   else tuple(b for b in self.defect_bearings if b in corrected_bearings))
        if drop.any():
            psi, psi_w2 = _correction_vectors(model, self.residual @ B[:, corrected])
        else:
            psi, psi_w2 = np.zeros((n, 0)), np.zeros(0)
        self.n_correction = psi.shape[1]
        self.basis = np.hstack([self.phi, psi])
        self.basis_omega2 = np.concatenate([self.omega2, psi_w2])
        self.modal_B = self.basis.T @ B
        self.modal_C = self.basis.T @ model.C @ self.basis
        self.modal_G = self.basis.T @ model.G @ self.basis
        # planetary stages: the centripetal stiffness per unit input speed squared, scheduled with G (state_space)
        self.modal_Kc = None if model.centripetal_K is None else self.basis.T @ model.centripetal_K @ self.basis
        self.outputs = outputs
        self._build_output_parts(outputs)

    def _build_output_parts(self, outputs: list[OutputRow]) -> None:
        """Static parts: rows for eta, eta_dot, the acceleration rows' modal shapes, and Du without acc terms."""
        m, p, model = len(self.basis_omega2), len(outputs), self.model
        self.c_eta, self.c_deta = np.zeros((p, m)), np.zeros((p, m))
        self.acc_shape = np.zeros((p, m))
        self.Du_static = np.zeros((p, self.n_inputs))
        dl, ddl, mf = (self.layout.slices[g].start for g in ("delta", "ddelta", "mesh_force"))
        for i, o in enumerate(outputs):
            if o.kind == "disp":
                self.c_eta[i] = o.row @ self.basis
            elif o.kind == "vel":
                self.c_deta[i] = o.row @ self.basis
            elif o.kind == "acc":
                self.acc_shape[i] = o.row @ self.basis
            elif o.kind == "mesh" and o.mesh >= len(model.train.meshes):     # a planetary stage's mesh
                sm = [m for stage in model.planetary for m in stage.meshes][o.mesh - len(model.train.meshes)]
                self.c_eta[i] = sm.stiffness_n_per_m * (sm.vector @ self.basis)
                self.c_deta[i] = sm.damping_n_s_per_m * (sm.vector @ self.basis)
                self.Du_static[i, self.layout.slices["stage_mesh_force"].start + o.mesh - len(model.train.meshes)] \
                    += 1.0
            elif o.kind == "mesh":
                mesh = model.train.meshes[o.mesh]
                a = model.mesh_vectors[o.mesh]
                self.c_eta[i] = mesh.stiffness_n_per_m * (a @ self.basis)
                self.c_deta[i] = mesh.damping_n_s_per_m * (a @ self.basis)
                self.Du_static[i, dl + o.mesh] -= mesh.stiffness_n_per_m
                self.Du_static[i, ddl + o.mesh] -= mesh.damping_n_s_per_m
                self.Du_static[i, mf + o.mesh] += 1.0
            else:
                raise ValueError(f"output kind must be 'disp', 'vel', 'acc' or 'mesh', got {o.kind!r}")

    def state_space(self, input_speed_rad_s: float):
        """(A, Bx, Cx, Du) of x = [eta, eta_dot] at an input speed (rad/s): x' = A x + Bx u, y = Cx x + Du u."""
        m = len(self.basis_omega2)
        D = self.modal_C + input_speed_rad_s * self.modal_G
        A = np.zeros((2 * m, 2 * m))
        A[:m, m:] = np.eye(m)
        A[m:, :m] = -np.diag(self.basis_omega2)
        if self.modal_Kc is not None:
            A[m:, :m] -= input_speed_rad_s ** 2 * self.modal_Kc
        A[m:, m:] = -D
        Bx = np.vstack([np.zeros_like(self.modal_B), self.modal_B])
        Cx = np.hstack([self.c_eta, self.c_deta]) + self.acc_shape @ A[m:]
        Du = self.Du_static + self.acc_shape @ self.modal_B
        return A, Bx, Cx, Du

    def to_physical(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = len(self.basis_omega2)
        return self.basis @ x[:m], self.basis @ x[m:]

    def from_physical(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Modal state of physical displacement/velocity (mass-orthogonal projection on the basis)."""
        Mq = self.model.M
        return np.concatenate([self.basis.T @ (Mq @ q), self.basis.T @ (Mq @ dq)])


def split(c: np.ndarray) -> np.ndarray:
    """Complex [..., nz] -> real [..., 2 nz] as [real parts, imaginary parts] (the kernels' state layout)."""
    return np.concatenate([c.real, c.imag], axis=-1)


def unsplit(x: np.ndarray) -> np.ndarray:
    nz = x.shape[-1] // 2
    return x[..., :nz] + 1j * x[..., nz:]


class DiscreteSystem:
    """Exact first-order-hold discretisation at one input speed in complex modal form (see the module doc).

    z~_{k+1} = lam z~_k + g u_k, y_k = Re(c z~_k) + D u_k; one state per complex-conjugate pair (weight 2 in
    c) and one per real eigenvalue. `x_k = to_modal(z~_k + g1 u_k)` is the physical-modal state at sample k.
    Kernel forms (split layout [re, im]): lam_re, lam_im; Gs[input] = split(g[:, input]) (a row of W = u @ Gs);
    CZ[output] (y = CZ . z + D u).
    """

    def __init__(self, reduced: ReducedModel, input_speed_rad_s: float, sample_period_s: float):
        self.input_speed_rad_s = input_speed_rad_s
        A, Bx, Cx, Du = reduced.state_space(input_speed_rad_s)
        s, V = np.linalg.eig(A)
        scale = max(float(np.max(np.abs(s))), 1.0)
        pos, real = s.imag > 1e-9 * scale, np.abs(s.imag) <= 1e-9 * scale
        keep = np.flatnonzero(pos | real)
        weight = np.where(pos[keep], 2.0, 1.0)
        Vinv = np.linalg.inv(V)
        s = s[keep]
        self.s = s
        self.V_w = V[:, keep] * weight
        self.Vinv = Vinv[keep]
        dt = sample_period_s
        lam = np.exp(s * dt)
        self.lam = lam
        sd = s * dt
        small = np.abs(sd) < 1e-3
        sds = np.where(small, 1.0, sd)
        # g1 / dt = (e^x - 1 - x) / x^2, g0 / dt = (e^x - 1) / x - g1 / dt (series for small x)
        e1 = np.where(small, 1 + sd / 2 + sd**2 / 6, (lam - 1.0) / sds)
        e2 = np.where(small, 0.5 + sd / 6 + sd**2 / 24, (lam - 1.0 - sd) / sds**2)
        b = self.Vinv @ Bx
        g1 = b * (dt * e2)[:, None]
        g = b * (dt * (lam * e2 + e1 - e2))[:, None]
        c = Cx @ self.V_w
        self.c = c
        self.g, self.g1 = g, g1
        self.D = Du + (c @ g1).real
        self.n_states = len(keep)
        self.n_inputs, self.n_outputs = Bx.shape[1], Cx.shape[0]
        self.lam_re, self.lam_im = np.ascontiguousarray(lam.real), np.ascontiguousarray(lam.imag)
        self.Gs = np.ascontiguousarray(split(g.T))           # [input, 2 nz]
        self.G1s = np.ascontiguousarray(split(g1.T))
        self.CZ = np.ascontiguousarray(np.hstack([c.real, -c.imag]))   # [output, 2 nz]

    def to_modal(self, z: np.ndarray) -> np.ndarray:
        return (self.V_w @ unsplit(z)).real

    def from_modal(self, x: np.ndarray) -> np.ndarray:
        return split(self.Vinv @ x)

    def harmonic_response(self, mu: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Steady response to an input u_k = sum_h a_h mu_h^k (|mu_h| = 1, a[h, input] complex; the set closed
        under conjugation, so u is real; mu = 1 is a constant input): (z~ at k = 0, split layout; output
        coefficients Y[h, output] with y_k = sum_h Y_h mu_h^k). Exact for the discrete system."""
        mu = np.asarray(mu, dtype=complex)[:, None]
        w = (a @ self.g.T) / (mu - self.lam)                            # z~ coefficients
        w_conj = (a @ self.g.conj().T) / (mu - self.lam.conj())         # of conj(z~) (u real: a_-h = conj(a_h))
        y = 0.5 * (w @ self.c.T + w_conj @ self.c.conj().T) + a @ self.D.T
        return split(w.sum(axis=0)).real, y

    def state_at(self, z_tilde: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Physical-modal state x_k of the causal state z~_k (split layout) and the input u_k (all inputs)."""
        return self.to_modal(z_tilde + u @ self.G1s)

    def causal_state(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """z~_k (split layout) of x_k and u_k (inverse of state_at)."""
        return self.from_modal(x) - u @ self.G1s


def relayout_inputs(u: np.ndarray, new, old) -> np.ndarray:
    """An input vector in the layout of reduction `new` re-expressed in that of `old` (the groups are the same
    but for the defect bearings' columns, matched by bearing name, and the couplings' and friction meshes' (a
    coupling `old` lacks has no load yet); a bearing `old` lacks has no force yet)."""
    if (new.defect_bearings == old.defect_bearings and new.couplings == old.couplings
            and new.friction_meshes == old.friction_meshes):
        return u
    out = np.zeros(old.n_inputs)
    for group, sl in old.layout.slices.items():
        if group != "bearing" and (sl.stop - sl.start) == (new.layout.slices[group].stop
                                                             - new.layout.slices[group].start):
            out[sl] = u[new.layout.slices[group]]
    b_new, b_old = new.layout.slices["bearing"].start, old.layout.slices["bearing"].start
    for i, name in enumerate(old.defect_bearings):
        if name in new.defect_bearings:
            j = new.defect_bearings.index(name)
            out[b_old + 2 * i:b_old + 2 * i + 2] = u[b_new + 2 * j:b_new + 2 * j + 2]
    return out

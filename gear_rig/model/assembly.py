"""Assemble a `RigConfig` into global matrices: M q'' + (C + Omega_in G) q' + K q = f.

`G` is the gyroscopic matrix per unit input-shaft speed (rad/s): each shaft's own gyroscopic terms
are scaled by its signed speed ratio, so one matrix serves every operating speed.

Housing (docs/housing.md): with a rigid housing (or none in the file) the bearings tie shaft nodes to ground and
the matrices are exactly those of a rig without a housing. Otherwise the housing's DOFs follow the shaft DOFs
(`DofMap`), each bearing acts on the relative motion d = S q - T q of its shaft node (S) and its housing point (T,
rotations included, so tilt stiffness couples too), adding L^T k L and L^T c L with L = S - T, and the housing's own
M, K, C (bodies, springs, mounts; or the modal I, diag(w^2), diag(2 zeta w)) fill its block. Rayleigh damping
acts on the shaft part only (shafts, gears, meshes, bearings); the housing carries its own damping. Its meaning is
kept: beta K_s damps the same strains as before (a bearing's now relative to the housing), and alpha damps the
shafts' velocity relative to the housing (`_vibration_mass`), not their velocity in space, so a rotor riding on the
housing's mounts is not damped as if by dampers to ground. damping.modes counts the elastic modes of the rig with
its housing rigid, so a rig's alpha and beta do not change with its housing. Gyroscopic terms are the shafts' only.

The housing-point API the engine uses: `Model.housing_points`, `Model.point_matrix(name)` (3 x n_dof: the x, y, z
translation of a housing point, of the point a bearing sits in, of a gear or disk centre, or of 'shaft:node'),
`Model.bearing_point_matrix(bearing)` (shaft node rows, housing point rows: +F on the first and -F on the second
is a bearing force pair; their difference is the probe's relative displacement) and
`Model.bearing_relative_matrix(bearing)` (6 x n_dof, L above: a bearing's stiffness in global DOFs is L^T k L).

Drive (docs/drive.md, "The drive in the model"): a `drive.kind: motor` rig has one more torsional DOF for the motor
rotor and, with `drive.load`, one for the load, after the housing's DOFs (`gear_rig.model.drive_coupling`,
`Model.drive_couplings`, `Model.drive_dof`). The gearbox (shafts, gears, meshes, bearings, housing) is assembled
exactly as for `kind: ideal`; then each drive DOF adds its inertia J to M and its coupling k e e^T to K and c e e^T to
C, with e = unit(drive DOF) - unit(theta_z of the node it is coupled to); it has no gyroscopic term. Rayleigh damping
stays the gearbox's damping model: alpha and beta are those of the ideal twin (the same rig with `kind: ideal`; the
fit at damping.modes never sees the drive's low modes), beta K is the gearbox's K (the couplings are damped by their
own c).

Alpha acts on the gearbox's vibration only, for every drive kind: not on the drive inertias and not on the rigid-body
modes of the grounded rig (the train's free rotation; `_vibration_mass`). A rigid-body mode is a motion, not a
vibration: alpha M on it would be a viscous damper to ground (a drag torque alpha J Omega on the train's rotation,
which the speed controller or the ideal drive turns; ~250 1/s on the default rig, fitted at 0.8 and 1.3 kHz, would
also damp a 100 Hz drive mode at ~20 % of critical). On every elastic mode (M-orthogonal to the rigid ones) it acts
exactly as alpha M (or, with a housing, alpha times the relative mass) did, so modal damping ratios do not change;
only the rigid-body modes lose their damping (phi_r^T C phi_r = 0; issue 20).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gear_rig.errors import ConfigError
from gear_rig.model.config import RigConfig
from gear_rig.model.damping import rayleigh_coefficients
from gear_rig.model.dofmap import DIRECTIONS, DofMap
from gear_rig.model.drive_coupling import DriveCoupling, drive_couplings
from gear_rig.model.elements.bearing import bearing_damping, bearing_stiffness
from gear_rig.model.elements.disk import disk_gyroscopic, disk_mass
from gear_rig.model.elements.mesh import mesh_vector
from gear_rig.model.elements.shaft import ShaftElement
from gear_rig.model.geartrain import GearTrain, resolve_gear_train
from gear_rig.model.housing import points as housing_points
from gear_rig.model.housing.matrices import HousingMatrices, housing_matrices
from gear_rig.model.housing.spec import RigidHousing
from gear_rig.model.planetary.stage import StageModel, Targets, build_stage, stage_body_names, widened
from gear_rig.model.rigid import elastic_modes, rigid_body_modes, rigid_body_threshold_rad2_s2

__all__ = ["Model", "assemble", "elastic_frequencies_rad_s", "rigid_body_threshold_rad2_s2"]


@dataclass(frozen=True)
class Model:
    """Assembled linear model (SI). Arrays are indexed by global DOF (see `dofs`).

    mesh_vectors[k] is parallel mesh k's line-of-action vector in global DOFs (p_k = mesh_vectors[k] @ q);
    C = alpha M_v + beta K + C_discrete (bearing and mesh dampers), alpha and beta on the shaft part only when the
    rig has a housing (`housing`: its matrices and points, None for a rigid housing; see the module doc), M_v the
    mass of the gearbox's vibration (no rigid-body modes, no drive inertias, relative to the housing; module doc).
    drive_couplings: the drive's DOFs (motor, load) and their couplings, in DOF order; () for an ideal drive.
    planetary: the planetary stages (`gear_rig.model.planetary.stage.StageModel`: DOFs, mesh vectors, phases, planet
    angles; docs/planetary.md, "In the model"), () without. Their planets sit in the carrier frame, so G holds their
    Coriolis terms and centripetal_K (per unit input speed squared, None without stages) their centripetal ones:
    the equation of motion is M q'' + (C + Omega_in G) q' + (K + Omega_in^2 centripetal_K) q = f (`stiffness_at`).
    """

    config: RigConfig
    train: GearTrain
    dofs: DofMap
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    mesh_vectors: np.ndarray
    rayleigh_alpha_per_s: float
    rayleigh_beta_s: float
    housing: HousingMatrices | None = None
    drive_couplings: tuple[DriveCoupling, ...] = ()
    planetary: tuple[StageModel, ...] = ()
    centripetal_K: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return self.dofs.n_dof

    def stiffness_at(self, input_speed_rad_s: float) -> np.ndarray:
        """K + Omega_in^2 centripetal_K: the stiffness at an input speed (K itself without planetary stages)."""
        if self.centripetal_K is None:
            return self.K
        return self.K + input_speed_rad_s**2 * self.centripetal_K

    def stage(self, name: str) -> StageModel:
        return next(s for s in self.planetary if s.name == name)

    def drive_dof(self, name: str) -> int | None:
        """Global index of the drive DOF "motor" or "load" (a rotation theta_z, rad); None when the rig has none."""
        return self.dofs.drive_dof(name)

    @property
    def housing_points(self) -> tuple[str, ...]:
        """Names of the housing's points (empty for a rigid housing)."""
        return () if self.housing is None else self.housing.point_names

    def point_matrix(self, name: str) -> np.ndarray:
        """P [3, n_dof]: u = P q is the x, y, z translation (m) of `name`: a housing point, a bearing (the housing
        point it sits in: zeros for a rigid housing, which is ground), a gear or disk (its centre) or 'shaft:node'."""
        return housing_points.point_matrix(self, name)

    def bearing_point_matrix(self, bearing: str) -> tuple[np.ndarray, np.ndarray]:
        """(S [3, n_dof], H [3, n_dof]): translations of the bearing's shaft node and of its housing point (zeros for
        a rigid housing). A bearing force F acts as +F on the shaft (S^T F) and -F on the housing (-H^T F); (S - H) q
        is the shaft's displacement relative to the housing (a proximity probe)."""
        return housing_points.bearing_point_matrix(self, bearing)

    def bearing_relative_matrix(self, bearing: str) -> np.ndarray:
        """L [6, n_dof]: the bearing's relative motion, shaft node minus housing point (translations and rotations);
        the bearing's part of K is L^T k L with k its 6 x 6 stiffness (`elements.bearing.bearing_stiffness`)."""
        return housing_points.bearing_relative_matrix(self, bearing)

    def shaft_speeds_rad_s(self, input_speed_rad_s: float) -> dict:
        return {name: r * input_speed_rad_s for name, r in self.train.speed_ratio.items()}

    def mesh_frequency_hz(self, mesh_index: int, input_speed_rad_s: float) -> float:
        m = self.train.meshes[mesh_index]
        shaft = self.config.gear(m.driving_gear).shaft
        return m.driving_teeth * abs(self.train.speed_ratio[shaft] * input_speed_rad_s) / (2.0 * math.pi)

    def gear_dofs(self, name: str) -> np.ndarray:
        body = next(b for b in self.config.rigid_bodies if b.name == name)
        return self.dofs.node_dofs(body.shaft, body.node)


def _place(target: np.ndarray, dofs: np.ndarray, local: np.ndarray) -> None:
    target[np.ix_(dofs, dofs)] += local


def _couple(target: np.ndarray, idx: np.ndarray, hidx: np.ndarray, k: np.ndarray, T: np.ndarray) -> None:
    """The terms of L^T k L (L = S - T, S picking the node DOFs idx, T the point's rows over the housing DOFs hidx)
    beyond the node block S^T k S."""
    target[np.ix_(idx, hidx)] -= k @ T
    target[np.ix_(hidx, idx)] -= T.T @ k
    target[np.ix_(hidx, hidx)] += T.T @ k @ T


def _structural(cfg: RigConfig, train: GearTrain, dofs: DofMap, housing: HousingMatrices | None = None):
    n = dofs.n_dof
    M, K, C, G = (np.zeros((n, n)) for _ in range(4))
    for shaft in cfg.shafts:
        first = dofs.shaft_first_dof[dofs.shaft_names.index(shaft.name)]
        ratio = train.speed_ratio[shaft.name]
        e = 0
        for seg in shaft.segments:
            el = ShaftElement(seg.length_m / seg.elements, seg.outer_diameter_m, seg.inner_diameter_m,
                              shaft.material.youngs_modulus_pa, shaft.material.shear_modulus_pa,
                              shaft.material.density_kg_per_m3, shaft.shear, shaft.rotary_inertia)
            m_el, k_el, g_el = el.M(), el.K(), el.G() * ratio
            for _ in range(seg.elements):
                idx = np.arange(first + 6 * e, first + 6 * e + 12)
                _place(M, idx, m_el)
                _place(K, idx, k_el)
                _place(G, idx, g_el)
                e += 1
    for body in cfg.rigid_bodies:
        idx = dofs.node_dofs(body.shaft, body.node)
        _place(M, idx, disk_mass(body.mass_kg, body.polar_inertia_kg_m2, body.diametral_inertia_kg_m2))
        _place(G, idx, disk_gyroscopic(body.polar_inertia_kg_m2) * train.speed_ratio[body.shaft])
    hidx = dofs.housing_dofs()
    for b in cfg.bearings:
        idx = dofs.node_dofs(b.shaft, b.node)
        _place(K, idx, bearing_stiffness(b))
        _place(C, idx, bearing_damping(b))
        if housing is not None:
            T = housing.point_rows[b.housing_point]
            _couple(K, idx, hidx, bearing_stiffness(b), T)
            _couple(C, idx, hidx, bearing_damping(b), T)
    vectors = np.zeros((len(train.meshes), n))
    for k, mesh in enumerate(train.meshes):
        gi, gj = cfg.gear(mesh.driving_gear), cfg.gear(mesh.driven_gear)
        idx = np.concatenate([dofs.node_dofs(gi.shaft, gi.node), dofs.node_dofs(gj.shaft, gj.node)])
        a = mesh_vector(mesh)
        vectors[k, idx] = a
        _place(K, idx, mesh.stiffness_n_per_m * np.outer(a, a))
        _place(C, idx, mesh.damping_n_s_per_m * np.outer(a, a))
    stages, Kc = _planetary(cfg, train, dofs, housing, M, K, C, G)
    return M, K, C, G, vectors, stages, Kc


def _planetary(cfg: RigConfig, train: GearTrain, dofs: DofMap, housing, M, K, C, G):
    """The planetary stages' blocks added to M, K, C, G in place; (stage models, Kc or None without stages)."""
    if not cfg.planetary_stages:
        return (), None
    Kc = np.zeros_like(M)
    targets = Targets(M, K, C, G, Kc)
    stages = tuple(build_stage(targets, stage, i, train.stages[i], dofs, cfg.drive.direction, housing)
                   for i, stage in enumerate(cfg.planetary_stages))
    return stages, Kc


def _with_drive(M, K, C, G, vectors, dofs: DofMap, couplings: tuple[DriveCoupling, ...]):
    """The gearbox's matrices (the first n of `dofs`' DOFs) embedded in the DOFs of `dofs`, with each drive inertia and
    its torsional coupling to theta_z of its node added (a rotation about the spin axis: no gyroscopic term)."""
    n0, n = len(M), dofs.n_dof
    out = []
    for a in (M, K, C, G):
        big = np.zeros((n, n))
        big[:n0, :n0] = a
        out.append(big)
    M, K, C, G = out
    wide = np.zeros((len(vectors), n))
    wide[:, :n0] = vectors
    e = np.array([1.0, -1.0])
    for c in couplings:
        idx = np.array([dofs.drive_dof(c.name), dofs.index(c.shaft, c.node, "theta_z")])
        M[idx[0], idx[0]] += c.inertia_kg_m2
        _place(K, idx, c.stiffness_n_m_per_rad * np.outer(e, e))
        _place(C, idx, c.damping_n_m_s_per_rad * np.outer(e, e))
    return M, K, C, G, wide


def elastic_frequencies_rad_s(model: Model, count: int) -> np.ndarray:
    """The lowest `count` undamped elastic natural frequencies (rad/s); rigid-body modes are excluded by
    geometry (`gear_rig.model.rigid`), not by the size of their eigenvalue."""
    w2, _ = elastic_modes(model, count)
    return np.sqrt(np.clip(w2, 0.0, None))


def _eigenvalue_resolution_rad2_s2(M: np.ndarray, K: np.ndarray) -> float:
    """How far apart two omega^2 must be to be told apart: 100 x machine epsilon x the largest diagonal ratio
    K_ii / M_ii (the scale of the round-off of a dense eigen-solution; 1e16 N/m bearings split the two bending
    planes of an axisymmetric rotor by ~ 6e-5 of omega^2 this way)."""
    return 100.0 * np.finfo(float).eps * float(np.max(np.abs(np.diag(K)) / np.abs(np.diag(M))))


def _rayleigh_modes(model: Model, modes: tuple[int, int]) -> tuple[float, float]:
    """omega_1, omega_2 (rad/s) of the two elastic modes (1-based) named by damping.modes; ConfigError when the
    rig has fewer elastic modes or when the two have the same frequency (a degenerate pair, such as the two
    bending planes of an axisymmetric rotor), which cannot anchor a two-frequency fit."""
    w = elastic_frequencies_rad_s(model, max(modes))
    if len(w) < max(modes):
        raise ConfigError(f"damping.modes {list(modes)}: the rig has only {len(w)} elastic mode(s)")
    w1, w2 = w[modes[0] - 1], w[modes[1] - 1]
    resolution = _eigenvalue_resolution_rad2_s2(model.M, model.K)

    def same(wa: float, wb: float) -> bool:
        return wb**2 - wa**2 <= 1e-6 * wb**2 + resolution

    if same(w1, w2):
        w_more = elastic_frequencies_rad_s(model, max(modes) + 4)
        distinct = next((i + 1 for i in range(modes[0], len(w_more)) if not same(w1, w_more[i])), None)
        hint = f"e.g. [{modes[0]}, {distinct}], " if distinct else ""
        raise ConfigError(
            f"damping.modes {list(modes)}: elastic modes {modes[0]} and {modes[1]} have the same frequency "
            f"({w1 / (2 * math.pi):.6g} and {w2 / (2 * math.pi):.6g} Hz: a degenerate pair, such as the two "
            f"bending planes of an axisymmetric rotor), so they cannot anchor a two-frequency Rayleigh fit; "
            f"name modes of distinct frequency, {hint}or give frequencies_hz")
    return float(w1), float(w2)


def _shaft_dofmap(cfg: RigConfig, housing: HousingMatrices | None = None,
                  couplings: tuple[DriveCoupling, ...] = ()) -> DofMap:
    stage_labels = tuple((f"{stage.name}.{body}", d) for stage in cfg.planetary_stages
                         for body in stage_body_names(stage) for d in DIRECTIONS)
    return DofMap(tuple(s.name for s in cfg.shafts), tuple(s.n_nodes for s in cfg.shafts),
                  housing.labels if housing is not None else (), tuple((c.name, c.shaft) for c in couplings),
                  stage_labels)


def _rayleigh(cfg: RigConfig, train: GearTrain, grounded) -> tuple[float, float]:
    """(alpha, beta) of cfg.damping; `grounded()` gives the Model of the rig with its housing rigid, which the fit at
    damping.modes uses."""
    d = cfg.damping
    if d.alpha_per_s is not None or d.beta_s is not None:
        return d.alpha_per_s or 0.0, d.beta_s or 0.0
    if d.damping_ratio is None:
        return 0.0, 0.0
    if d.frequencies_hz is not None:
        w1, w2 = (2.0 * math.pi * f for f in d.frequencies_hz)
    else:
        w1, w2 = _rayleigh_modes(grounded(), d.modes)
    return rayleigh_coefficients(w1, w2, d.damping_ratio)


def _vibration_mass(M: np.ndarray, K: np.ndarray, dofs: DofMap, rigid: np.ndarray) -> np.ndarray:
    """The mass matrix of alpha (over the gearbox DOFs of `dofs`, shafts then housing): the shafts' mass acting on
    their velocity relative to the housing, less its part along the rigid-body modes `rigid` (the grounded rig's,
    M-orthonormal over the shaft DOFs): E^T (M_ss - M_ss N N^T M_ss) E (without a housing E = I).

    E q' = q_s' - A q_h', where q_s = A q_h is how the shafts follow a housing motion statically (K_ss A = -K_sh: the
    constraint modes of Craig & Bampton 1968, with the shaft part as the substructure and the housing DOFs as its
    interface). A is the solution M-orthogonal to N (K_ss's null space), so the term never couples those modes to the
    rest. With this, alpha damps the shafts' vibration on the housing and not a rotor riding rigidly on the housing's
    mounts (which a damper to ground would). On every elastic mode of the gearbox (M-orthogonal to N) it acts as
    alpha M did; on the rigid-body modes (the train's free rotation, which the drive turns) it does nothing."""
    s = np.arange(dofs.n_structure_dof)
    Mss = M[np.ix_(s, s)]
    MN = Mss @ rigid
    if dofs.n_housing_dof == 0:
        return Mss - MN @ MN.T
    E = np.hstack([np.eye(len(s)), -_housing_follow(M, K, dofs, rigid)])
    return E.T @ (Mss - MN @ MN.T) @ E


def _housing_follow(M: np.ndarray, K: np.ndarray, dofs: DofMap, rigid: np.ndarray) -> np.ndarray:
    """A (n_shaft_dof x n_housing_dof): q_s = A q_h is how the shafts follow a housing motion statically, M-orthogonal
    to the grounded rig's rigid-body modes `rigid` (see `_vibration_mass`)."""
    n_s = dofs.n_structure_dof
    s, h = np.arange(n_s), dofs.housing_dofs()
    Kss, Mss = K[np.ix_(s, s)], M[np.ix_(s, s)]
    MN = Mss @ rigid
    scale = float(np.max(np.diag(Kss)) / np.max(np.diag(Mss)))
    return np.linalg.solve(Kss + scale * (MN @ MN.T), -K[np.ix_(s, h)])


def assemble(cfg: RigConfig) -> Model:
    train = resolve_gear_train(cfg)
    housing = housing_matrices(cfg.housing)
    dofs = _shaft_dofmap(cfg, housing)
    M, K, C, G, vectors, stages, Kc = _structural(cfg, train, dofs, housing)

    def grounded() -> Model:
        if housing is None:
            return Model(cfg, train, dofs, M, K, C, G, vectors, 0.0, 0.0, None, (), stages, Kc)
        rigid = dataclasses.replace(cfg, housing=RigidHousing())
        rigid_dofs = _shaft_dofmap(rigid)
        Mg, Kg, Cg, Gg, vg, sg, kcg = _structural(rigid, train, rigid_dofs)
        return Model(rigid, train, rigid_dofs, Mg, Kg, Cg, Gg, vg, 0.0, 0.0, None, (), sg, kcg)

    alpha, beta = _rayleigh(cfg, train, grounded)
    couplings = drive_couplings(cfg)
    # Rayleigh damping of the shaft part, alpha on the gearbox's vibration only (module doc); then the housing's own
    C = C + alpha * _vibration_mass(M, K, dofs, rigid_body_modes(grounded())) + beta * K if alpha else C + beta * K
    if housing is not None:
        block = np.ix_(dofs.housing_dofs(), dofs.housing_dofs())
        M[block] += housing.M
        K[block] += housing.K
        C[block] += housing.C
    if couplings:
        dofs = _shaft_dofmap(cfg, housing, couplings)
        n0 = len(M)
        M, K, C, G, vectors = _with_drive(M, K, C, G, vectors, dofs, couplings)
        if Kc is not None:   # the drive DOFs have no centripetal term
            Kc = np.pad(Kc, ((0, dofs.n_dof - n0), (0, dofs.n_dof - n0)))
        stages = tuple(widened(s, dofs.n_dof) for s in stages)
    for arr in (M, K, C, G, vectors) + ((Kc,) if Kc is not None else ()):
        arr.setflags(write=False)
    return Model(cfg, train, dofs, M, K, C, G, vectors, alpha, beta, housing, couplings, stages, Kc)

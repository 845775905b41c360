"""Rigid-body modes of an assembled model, decided by geometry, and the elastic modes without them.

A rigid-body mode is a motion that strains nothing, K q = 0. K is the sum of the shaft elements, the meshes
(k a a^T) and the bearings, each positive semidefinite, so K q = 0 exactly when no part is strained:

1. every shaft moves as a rigid body: q = R c, where R holds each shaft's six rigid motions about its own
   axis (translations x, y, z; rotation theta_z; tilt theta_x with y = -theta_x z and tilt theta_y with
   x = theta_y z, the shaft element's convention theta_x = -dy/dz, theta_y = dx/dz) and c their amplitudes;
2. no mesh deflects: a_k . R c = 0 for every mesh. Conditions 1 and 2 give the rigid-body subspace of the
   unsupported structure (shafts, gears and meshes without bearings): the rigid motions of the whole
   assembly and the rotation of the gear train that the tooth ratios allow;
3. no bearing spring deflects: K_b R c = 0 at every bearing node.

A planetary stage's own bodies (its fixed member and planets, `gear_rig.model.planetary`) are rigid bodies of their
own: each adds its six motions as columns of R; its meshes add rows like the parallel meshes, and its planet bearings
and the fixed member's support add rows like the bearings (one per non-zero row of K_element R over the element's
DOFs).

A motor drive's DOFs (`gear_rig.model.drive_coupling`) each add one column to R (the drive inertia's own rotation)
and one row to the constraints: its coupling does not deflect, k (theta_drive - theta_node) = 0. So the train's
rigid torsional mode carries the motor with the input shaft (ratio 1) and the load with its shaft (that shaft's
speed ratio), and the count of rigid-body modes is that of the same rig with an ideal drive.

Conditions 2 and 3 (and the couplings) are a small constraint matrix (one row per mesh, per non-zero row of each
bearing's stiffness and per drive coupling; 6 columns per shaft and one per drive DOF). Each row is scaled to
unit length, so a 1e15 N/m bearing and a 1e3 N/m bearing restrain alike; rotation columns are scaled by a length of
the rig, so all columns are comparable. Its null space (SVD; singular values below `_NULL_REL_TOL` of the largest)
gives the rigid-body modes N = R c, M-orthonormalised. The decision is therefore geometric and dimensionless: it no
longer depends on the stiffest bearing. (The former test, omega^2 < 1e-10 max(diag K / diag M), counted real 45 Hz
and 180 Hz bending modes as rigid once bearings reached 1e15-1e16 N/m; issue 13.) A spring of any stiffness, however
soft, restrains: a rotor on 1 N/m bearings has low-frequency elastic modes, not rigid ones.

Elastic modes are solved in the M-orthogonal complement of N (deflation, q = T b with N^T M T = 0), so
round-off never mixes rigid and elastic modes: rigid modes have omega^2 = 0 exactly, and every elastic mode
is M-orthogonal to them.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from gear_rig.model.dofmap import DOF_PER_NODE
from gear_rig.model.elements.bearing import bearing_stiffness

_NULL_REL_TOL = 1e-9


def _shaft_rigid_motions(model) -> tuple[np.ndarray, float]:
    """R [n_dof, 6 n_shaft + n_stage_dof + n_drive]: each shaft's rigid motions (x, y, z, theta_x, theta_y, theta_z
    amplitudes), then each stage body's six motions, then each drive DOF's rotation, the rotations scaled by a length L
    of the rig (so 1 unit of a rotation column is 1/L rad); and L (m)."""
    cfg, dofs = model.config, model.dofs
    length = max([max(s.node_z_m()) for s in cfg.shafts] + [g.pitch_radius_m for g in cfg.gears]
                 + [st.pitch_radius_m(st.ring.teeth) for st in cfg.planetary_stages] + [1e-3])
    drive = dofs.drive_dofs()
    n_stage = dofs.n_stage_dof
    R = np.zeros((dofs.n_dof, 6 * len(cfg.shafts) + n_stage + len(drive)))
    for s, shaft in enumerate(cfg.shafts):
        first = dofs.shaft_first_dof[s]
        for node, z in enumerate(shaft.node_z_m()):
            d = first + DOF_PER_NODE * node
            c = 6 * s
            R[d + 0, c + 0] = R[d + 1, c + 1] = R[d + 2, c + 2] = 1.0
            R[d + 3, c + 3] = R[d + 4, c + 4] = R[d + 5, c + 5] = 1.0 / length
            R[d + 1, c + 3] = -z / length   # tilt about x: y = -theta_x z
            R[d + 0, c + 4] = z / length    # tilt about y: x = theta_y z
    c0 = 6 * len(cfg.shafts)
    scale = np.tile([1.0, 1.0, 1.0, 1.0 / length, 1.0 / length, 1.0 / length], n_stage // DOF_PER_NODE)
    R[dofs.stage_dofs(), c0 + np.arange(n_stage)] = scale
    R[drive, c0 + n_stage + np.arange(len(drive))] = 1.0 / length
    return R, length


def train_rotation(model) -> np.ndarray:
    """u [n_dof]: the gear train's rigid rotation per radian of the input shaft: theta_z of every node of a shaft is its
    signed speed ratio, a drive DOF turns with the shaft it is coupled to (the motor 1:1 with the input shaft, the
    load with its shaft's ratio), a planet turns at its absolute ratio and its centre moves with the carrier
    (r_c x the carrier's ratio, tangentially in the carrier frame), a fixed stage member stays, everything else is 0.
    It strains nothing (K u = 0) and lies in the span of `rigid_body_modes`."""
    dofs, ratio = model.dofs, model.train.speed_ratio
    u = np.zeros(dofs.n_dof)
    for name in dofs.shaft_names:
        u[dofs.shaft_dofs(name)[5::DOF_PER_NODE]] = ratio[name]
    for st in model.planetary:
        r_c = st.config.carrier_radius_m * st.train.speed_ratio["carrier"]
        for psi, idx in zip(st.planet_angles_rad, st.planet_dofs, strict=True):
            u[idx[0]], u[idx[1]] = -r_c * np.sin(psi), r_c * np.cos(psi)
            u[idx[5]] = st.train.speed_ratio["planet"]
    for c in model.drive_couplings:
        u[dofs.drive_dof(c.name)] = ratio[c.shaft]
    return u


def _unit_rows(rows: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(rows, axis=1)
    keep = norms > 0
    return rows[keep] / norms[keep, None]


def rigid_constraints(model, bearings: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(B, R): the unit-row constraint matrix B on the rigid-motion amplitudes c (meshes, drive couplings, and
    bearings unless bearings=False) and the rigid-motion matrix R (q = R c)."""
    R, _ = _shaft_rigid_motions(model)
    rows = [np.asarray(model.mesh_vectors) @ R]
    for st in model.planetary:
        rows.append(st.mesh_vectors @ R)
        for spring in st.springs:   # planet bearings; a fixed member's support (its housing side is ground here)
            if bearings or not spring.support:
                rows.append(spring.k @ R[spring.dofs])
    for c in model.drive_couplings:   # the coupling does not deflect: theta_drive - theta_node = 0
        rows.append((R[model.dofs.drive_dof(c.name)] - R[model.dofs.index(c.shaft, c.node, "theta_z")])[None, :])
    if bearings:
        for b in model.config.bearings:
            idx = model.dofs.node_dofs(b.shaft, b.node)
            rows.append(bearing_stiffness(b) @ R[idx])
    return _unit_rows(np.vstack(rows)), R


def rigid_body_modes(model, bearings: bool = True) -> np.ndarray:
    """The rigid-body modes [n_dof, r], M-orthonormal (N^T M N = I). bearings=False: those of the unsupported
    structure (shafts, gears and meshes only)."""
    B, R = rigid_constraints(model, bearings)
    if B.shape[0]:
        _, sv, vt = np.linalg.svd(B)
        rank = int(np.sum(sv > _NULL_REL_TOL * sv[0])) if len(sv) else 0
        null = vt[rank:].T
    else:
        null = np.eye(R.shape[1])
    N = R @ null
    if N.shape[1] == 0:
        return N
    ev, U = np.linalg.eigh(N.T @ model.M @ N)
    return N @ (U / np.sqrt(ev))


def _complement(model, N: np.ndarray) -> np.ndarray:
    """A basis T [n_dof, n_dof - r] of the q with N^T M q = 0: r pivot DOFs (QR with column pivoting of N^T M)
    are expressed by the others, which T keeps as unit columns. Most DOFs stay DOFs, so T^T K T keeps K's
    grading (an orthonormal complement from a QR of M N mixes every DOF and, with 1e18 N/m bearings, lost
    two digits of the lowest frequencies)."""
    r = N.shape[1]
    if r == 0:
        return np.eye(model.n_dof)
    A = N.T @ model.M
    _, _, piv = scipy.linalg.qr(A, mode="economic", pivoting=True)
    pivots, others = piv[:r], np.sort(piv[r:])
    T = np.zeros((model.n_dof, model.n_dof - r))
    T[others, np.arange(len(others))] = 1.0
    T[pivots] = -np.linalg.solve(A[:, pivots], A[:, others])
    return T


def elastic_modes(model, count: int | None = None, rigid: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(omega2 [m] rad^2/s^2 ascending, shapes [n_dof, m] mass-normalised): the lowest `count` (all when None)
    undamped elastic modes, solved in the M-orthogonal complement of the rigid-body modes (`rigid`, computed
    when None).

    The lowest `count` are solved inverted, M_e y = mu K_e y for the largest mu = 1 / omega^2 (shift-invert at 0):
    a symmetric eigen-solver's error is absolute, about machine epsilon times the largest eigenvalue, so the direct
    problem loses the lowest frequencies when the rig's stiffnesses span many decades (1e17 N/m bearings on a
    housing on 1.5e6 N/m mounts: omega^2 from 6.5e4 to 1e18, the 45 Hz mode 0.3 % off; issue 20), while the
    inverted one keeps them to ~eps relative (the largest mu is the lowest mode). All modes (count None) come from
    the direct problem, which keeps the high ones."""
    N = rigid_body_modes(model) if rigid is None else rigid
    T = _complement(model, N)
    size = T.shape[1]
    if size == 0:
        return np.zeros(0), np.zeros((model.n_dof, 0))
    k_e, m_e = T.T @ model.K @ T, T.T @ model.M @ T
    # the symmetric part: cross-coupled bearings (kxy != kyx) make K unsymmetric; eigh reads one triangle only
    k_e, m_e = (k_e + k_e.T) / 2, (m_e + m_e.T) / 2
    if count is not None and count < size:
        n = max(count, 1)
        try:
            mu, y = scipy.linalg.eigh(m_e, k_e, subset_by_index=[size - n, size - 1], driver="gvx")
        except (np.linalg.LinAlgError, ValueError):   # K_e not positive definite: a mechanism; solve it directly
            mu = None
        if mu is not None and np.all(mu > 0):
            mu, y = mu[::-1], y[:, ::-1]
            return 1.0 / mu, T @ (y / np.sqrt(mu))      # y^T K_e y = I, so y / sqrt(mu) is M-normalised
        w2, y = scipy.linalg.eigh(k_e, m_e, subset_by_index=[0, n - 1], driver="gvx")
        return w2, T @ y
    w2, y = scipy.linalg.eigh(k_e, m_e, driver="gvd")
    return w2, T @ y


def undamped_modes(model, count: int | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(omega2, shapes, r): the r rigid-body modes (omega2 = 0 exactly) followed by the lowest elastic modes, all
    mass-normalised and M-orthogonal; `count` (None = all) counts both kinds, like an eigen-solver's subset
    (r is the number of rigid modes returned)."""
    N = rigid_body_modes(model)
    n_el = None if count is None else max(count - N.shape[1], 0)
    w2, phi = elastic_modes(model, n_el, rigid=N) if n_el != 0 else (np.zeros(0), np.zeros((model.n_dof, 0)))
    if count is not None:
        N = N[:, :count]
    return np.concatenate([np.zeros(N.shape[1]), w2]), np.hstack([N, phi]), N.shape[1]


def rigid_body_threshold_rad2_s2(model) -> float:
    """An omega^2 that separates rigid-body from elastic modes in a plain eigen-solution of (K, M) of `model`:
    half its lowest elastic omega^2 (from `elastic_modes`). For code that solves scipy.linalg.eigh(K, M) itself
    (the engine's reduction); the split is right while the round-off of the rigid eigenvalues (~ 1e-16 x the
    largest omega^2) stays below it. Analysis code uses `undamped_modes`, which has no such proviso."""
    w2, _ = elastic_modes(model, 1)
    return 0.5 * float(w2[0]) if len(w2) else np.inf

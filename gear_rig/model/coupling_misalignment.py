"""Loads of a misaligned double-flex coupling on the shaft it drives: a static part and a part at twice the shaft speed
(2x), growing with the misalignment and the transmitted torque.

Geometry (rig axes; the driven shaft along z, its hub's flex plane at the coupling node). The driving (motor) shaft's
axis is offset by the parallel misalignment d (a vector in the x-y plane, at the coupling centre) and tilted by the
angular misalignment a (a small-angle vector: the motor axis' direction minus the driven axis' direction). The two
flex planes are L apart, the coupling centre midway; the spacer between them therefore points along
s = a / 2 - d / L, and the driven-side flex plane articulates by b_g = s, the driving-side one by b_m = s - a.

Each flex plane transmits the torque T through its articulation angle beta = |b| and, as a Hooke's joint does, puts a
secondary couple on the shaft (derived from the equilibrium of the joint's cross: the moment it passes is normal to
both pin axes; Seherr-Thoss, Schmelz & Aucktor, "Universal Joints and Driveshafts", 2nd ed., Springer 2006, ch. 1).
With the yoke at shaft angle phi and the articulation in direction psi (b = beta u(psi), u(x) = (cos x, sin x)), the
couple's component normal to the shaft is, in the fixed frame,
    M(phi) = (T tan(beta) / 2) [u(psi) - u(2 phi - psi)]
a static moment in the plane of the articulation plus a moment of the same size turning at 2 phi: the 2x. The spacer
carries the two planes' couples as a shear force F = z x (M_g + M_m) / L between its ends; the driven hub takes M_g
and F. A flexible disc or gear coupling is not a Hooke's joint, but it passes the torque through the same articulation,
so the secondary couple, and its 2x, is the part of its reaction that turns with the shaft (its bending stiffness adds
a static moment k_b beta, which is left out here; its anisotropy, which would add 2x too, is neglected). The 2x of
coupling misalignment, growing with parallel and angular misalignment, is the signature reported by Sekhar & Prabhu,
"Effects of coupling misalignment on vibrations of rotating machinery", J. Sound Vib. 185(4), 1995, and Patel & Darpe,
"Vibration response of misaligned rotors", J. Sound Vib. 325(3), 2009.

Assumptions: small angles (tan beta ~ beta, but tan is kept); the torque quasi-static (the input torque the load
needs, not the motor's instantaneous torque); no coupling runout or bore eccentricity (their 1x is like unbalance);
the reaction on the driving side goes to the motor's own bearings, outside the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Misalignment:
    """A coupling's misalignment: parallel offset (m) in direction parallel_dir_rad, angular misalignment (rad) in
    direction angular_dir_rad (rig axes, angles from +x towards +y), flex planes flex_plane_spacing_m apart."""

    parallel_m: float = 0.0
    parallel_dir_rad: float = 0.0
    angular_rad: float = 0.0
    angular_dir_rad: float = 0.0
    flex_plane_spacing_m: float = 0.1

    @property
    def articulations(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((beta, psi) of the driven-side flex plane, (beta, psi) of the driving-side one)."""
        d = self.parallel_m * np.array([math.cos(self.parallel_dir_rad), math.sin(self.parallel_dir_rad)])
        a = self.angular_rad * np.array([math.cos(self.angular_dir_rad), math.sin(self.angular_dir_rad)])
        s = a / 2.0 - d / self.flex_plane_spacing_m
        out = []
        for b in (s, s - a):
            out.append((float(np.hypot(*b)), float(math.atan2(b[1], b[0]))))
        return out[0], out[1]

    @property
    def is_zero(self) -> bool:
        return self.parallel_m == 0.0 and self.angular_rad == 0.0


def load_patterns(m: Misalignment) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """(A0, C, S): the loads (F_x, F_y (N), M_x, M_y (N m)) per N m of transmitted torque are
    A0 + C cos(2 phi) + S sin(2 phi) at shaft angle phi (the module's formulas: each flex plane's couple
    (tan(beta) / 2) [u(psi) - u(2 phi - psi)] expanded in cos 2 phi and sin 2 phi)."""
    parts = []
    for beta, psi in m.articulations:
        k = 0.5 * math.tan(beta)
        cp, sp = math.cos(psi), math.sin(psi)
        # static, cos 2phi and sin 2phi parts of (M_x, M_y)
        parts.append((np.array([k * cp, k * sp]), np.array([-k * cp, k * sp]), np.array([-k * sp, -k * cp])))
    L = m.flex_plane_spacing_m
    out = []
    for j in range(3):
        mg, mm = parts[0][j], parts[1][j]
        total = mg + mm
        out.append(tuple(float(x) for x in (-total[1] / L, total[0] / L, mg[0], mg[1])))   # F = z x (M_g + M_m) / L
    return out[0], out[1], out[2]


def coupling_loads(m: Misalignment, cos_phi: np.ndarray, sin_phi: np.ndarray, torque_n_m: np.ndarray) -> np.ndarray:
    """Loads [n, 4] = (F_x, F_y (N), M_x, M_y (N m)) on the driven shaft's coupling node at shaft angles phi (given by
    their cosine and sine) and transmitted torques T (N m, signed: the couple follows the torque's sign)."""
    a0, c, s = (np.asarray(p) for p in load_patterns(m))
    c2 = cos_phi * cos_phi - sin_phi * sin_phi         # cos 2 phi, sin 2 phi
    s2 = 2.0 * sin_phi * cos_phi
    t = np.asarray(torque_n_m, dtype=float)
    return t[:, None] * (a0[None, :] + c2[:, None] * c[None, :] + s2[:, None] * s[None, :])

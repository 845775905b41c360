"""The 12-DOF helical gear-mesh element: the consistent element (default) and the seed's eq. 17 (`paper`).

DOF vector: [x_i, y_i, z_i, theta_xi, theta_yi, theta_zi, x_j, y_j, z_j, theta_xj, theta_yj, theta_zj],
gear i driving, gear j driven. The mesh deflection along the line of action is p = a . X (compression
positive); K = k a^T a and C = c a^T a (the seed's eqs. 10, 12). Radii are transverse BASE radii r_b where
they are lever arms of the torque: the tooth force acts along the line of action, tangent to the base
circles (with pitch radii a rigid rotation of the whole pair about a gear centre would strain the mesh).

Geometry. Gear i's centre O_i, gear j's O_j = O_i + C e_c, with e_c = (cos alpha, sin alpha, 0) the centre
line (the seed's alpha_ij) and C = r_pi + r_pj. The two gears' mid-planes coincide (meshing gears' must; the
shaft nodes' own z coordinates play no part). The line-of-action direction (unit, the seed's eq. 17) is
  n = (-sin psi cos b, cos psi cos b, sgn sin b),
psi the seed's eq. 3 (alpha - alpha_t for sgn = +1, alpha + alpha_t - pi for sgn = -1), alpha_t the transverse
pressure angle, sgn gear i's rotation sign, and b a signed helix angle (> 0 when gear i is left-handed):
- the consistent element takes the BASE helix angle b = beta_b, tan(beta_b) = tan(beta) cos(alpha_t): the tooth
  force acts along the normal of the flanks in contact, and the normal of an involute helicoid makes the angle
  beta_b with the transverse plane (its contact lines lie on the plane of action, inclined at beta_b; e.g. Litvin &
  Fuentes, Gear Geometry and Applied Theory, 2004, ch. 15; ISO 21771). So the axial thrust is
  F_n sin(beta_b) = F_t,b tan(beta_b) = F_t tan(beta), F_t,b = T / r_b the transverse force at the base circle and
  F_t = T / r_p the one at the pitch circle (the textbook thrust), and the torque is F_n r_b cos(beta_b);
- the `paper` element keeps the seed's reference helix angle b = beta (its eq. 17 as printed), whose thrust is
  F_t,b tan(beta), 1 / cos(alpha_t) too high (7.2 % at 20 deg: 425 N against 397 N on mesh12 at 200 N m).

Consistent element (`element: consistent`, the default). The tooth contact is taken at ONE point, the pitch
point P = O_i + r_pi e_c = O_j - r_pj e_c, which lies on the line of action (r_p = r_b / cos alpha_t, the
pitch radius of the standard centre distance). Each gear's displacement at P is u(P) = u + theta x r_P,
r_Pi = r_pi e_c, r_Pj = -r_pj e_c, and
  p = n . (u_i(P) - u_j(P))  =>  a_i = [n, r_Pi x n],  a_j = [-n, -(r_Pj x n)] = [-n, r_pj e_c x n],
  e_c x n = (sgn sin b sin alpha, -sgn sin b cos alpha, sgn cos b cos alpha_t)
(cos(alpha - psi) = sgn cos alpha_t). So the torsional lever arms are sgn r_b cos b and the translations are the
seed's with b; the tilt lever arms are sgn r_p sin b (sin alpha, -cos alpha).
Any rigid motion of the pair, u(x) = v + w x (x - x0) and theta = w for both bodies, gives u_i(P) = u_j(P),
so p = 0 exactly: all three translations and all three rotations.
(Moving the point along n changes nothing, since n . (w x n) = 0; moving it across the face along the
transverse line of action would change the tilt terms, and the pitch point is the mid-mesh point of a
standard pair. A common contact point, not this particular one, is what makes rigid motions strain-free.)

Seed element (`element: paper`, its eq. 17 as printed). Each gear's lever arm is taken at its OWN base-circle
tangent point, T_i = O_i + sgn r_bi (cos psi, sin psi, 0) and T_j = O_j - sgn r_bj (cos psi, sin psi, 0): two
different points on the line of action, C sin(alpha_t) apart. Its tilt terms are r_b sin beta (sin psi,
-cos psi) on both gears. Under a rigid rotation w of the whole pair it reports p = w . ((T_i - T_j) x n),
|(T_i - T_j) x n| = C sin(alpha_t) sin(beta): a spurious deflection of C sin(alpha_t) sin(beta) per radian
about an axis in the transverse plane (none about z, and none for spur gears). For mesh12 of the default rig
that is 11.3 mm/rad (-10.6 mm/rad about x, +-4.1 mm/rad about y), so 1 mrad of common tilt reads as about
11 um of tooth compression, 3.5 kN at 3.1e8 N/m. How the two elements compare on the default rig and in the
seed's studies: docs/mesh-element.md.
"""

from __future__ import annotations

import math

import numpy as np

from gear_rig.model.geartrain import ResolvedMesh

ELEMENTS = ("consistent", "paper")


def line_of_action(helix_rad: float, psi_rad: float, sign: int, base_radius_i_m: float,
                   base_radius_j_m: float) -> np.ndarray:
    """The seed's vector a of eq. 17 (the `paper` element; eccentricity terms of eq. 16 dropped since r >> e,
    as in the seed): lever arms at each gear's own base-circle tangent point."""
    cb, sb = math.cos(helix_rad), math.sin(helix_rad)
    sp, cp = math.sin(psi_rad), math.cos(psi_rad)
    ri, rj = base_radius_i_m, base_radius_j_m
    return np.array([
        -sp * cb, cp * cb, sign * sb, ri * sp * sb, -ri * cp * sb, sign * ri * cb,
        sp * cb, -cp * cb, -sign * sb, rj * sp * sb, -rj * cp * sb, sign * rj * cb])


def direction(helix_rad: float, psi_rad: float, sign: int) -> np.ndarray:
    """The unit line-of-action direction n (see the module docstring)."""
    cb, sb = math.cos(helix_rad), math.sin(helix_rad)
    return np.array([-math.sin(psi_rad) * cb, math.cos(psi_rad) * cb, sign * sb])


def consistent_line_of_action(helix_rad: float, psi_rad: float, sign: int, azimuth_rad: float,
                              transverse_pressure_angle_rad: float, base_radius_i_m: float,
                              base_radius_j_m: float) -> np.ndarray:
    """The vector a with both gears' lever arms at the pitch point (the `consistent` element); helix_rad is the angle
    of the line of action, the base helix angle for that element (`mesh_vector` passes it)."""
    n = direction(helix_rad, psi_rad, sign)
    e_c = np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])
    cos_t = math.cos(transverse_pressure_angle_rad)
    r_pi, r_pj = base_radius_i_m / cos_t, base_radius_j_m / cos_t
    lever = np.cross(e_c, n)
    return np.concatenate([n, r_pi * lever, -n, r_pj * lever])


def mesh_vector(mesh: ResolvedMesh) -> np.ndarray:
    """The mesh's line-of-action vector a (p = a . X) for its element: `consistent` (base helix angle, lever arms at
    the pitch point) or `paper` (the seed's eq. 17 with the reference helix angle)."""
    if mesh.element == "paper":
        return line_of_action(mesh.helix_rad, mesh.psi_rad, mesh.sign, mesh.base_radius_driving_m,
                              mesh.base_radius_driven_m)
    if mesh.element == "consistent":
        return consistent_line_of_action(mesh.base_helix_rad, mesh.psi_rad, mesh.sign, mesh.azimuth_rad,
                                         mesh.transverse_pressure_angle_rad, mesh.base_radius_driving_m,
                                         mesh.base_radius_driven_m)
    raise ValueError(f"mesh {mesh.name!r}: element must be one of {', '.join(ELEMENTS)}, got {mesh.element!r}")


def mesh_stiffness(mesh: ResolvedMesh) -> np.ndarray:
    a = mesh_vector(mesh)
    return mesh.stiffness_n_per_m * np.outer(a, a)


def mesh_damping(mesh: ResolvedMesh) -> np.ndarray:
    a = mesh_vector(mesh)
    return mesh.damping_n_s_per_m * np.outer(a, a)

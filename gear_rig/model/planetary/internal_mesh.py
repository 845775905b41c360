"""Stiffness of one planet-ring tooth pair along the path of contact, and its separation from tooth errors and damage:
the internal pair's tables for the engine's contact meshes (the sun-planet pair uses the parallel meshes'
`gear_rig.model.gears.stiffness.pair_tables`).

Model: as `gear_rig.model.gears.stiffness` (potential energy with Hertzian contact and foundation compliance, thin
slices for helical teeth), with the planet's external tooth and the ring's internal tooth of `tooth_energy`. A slice
of width dw at the internal path position u (base pitches from A, where the ring's tip meets the line of action,
towards E on the planet's tip circle) has
  dk = dw / [c_planet(L_1) + c_ring(L_2) + c_h],   L_1 = T1A + u p_bt,   L_2 = L_1 + T1T2,
L_1, L_2 the contact's roll lengths on the planet's and the ring's base circle (both tangent points lie on one side
of the pitch point, T1T2 = a sin(alpha_t): `geometry.InternalPairGeometry`), c_h = 4 (1 - nu^2) / (pi E) (Yang &
Sun 1985, as for external pairs; the conformal contact of an internal pair is stiffer in Hertz's law, which this
linearised term does not resolve). Helical: the face strip at w sits at u(s - w tan(beta_b) / p_bt), each strip's
stiffness integrated exactly over its width.

Path coordinate s (the engine's): base pitches from the start of contact in the direction the contact moves. The
kinematic driver's flank is loaded from its root to its tip: a driving planet moves the contact from A to E (u = s),
a driving ring from E to A (u = eps_alpha - s). Profile positions (0 root, 1 tip; `FlankDeviation`, `ContactLoss`):
the planet's xi = u / eps_alpha, the ring's 1 - u / eps_alpha (its tip is at A).

Damage and errors as for the external pairs (`gear_rig.model.gears.stiffness`): a `RootCrack` on either tooth swaps
the cracked strips' tooth compliance ('tip' limiting line), a `ContactLoss` removes the strips it covers, a
`FlankDeviation` separates the flanks: e(s) = sum_j k_j d_j / sum_j k_j over the strips in contact.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.interpolate

from gear_rig.model.gears.stiffness import Tooth
from gear_rig.model.gears.tooth_compliance import STEEL, Material, RootCrack, hertz_compliance_per_width
from gear_rig.model.planetary.geometry import InternalPairGeometry
from gear_rig.model.planetary.tooth_energy import InvoluteTooth, crack_kink_roll_length_m, tooth_compliance_per_width

TABLE_NODES = 65
DEFAULT_SLICES = 40
_HEALTHY = Tooth()


def pair_teeth(pair: InternalPairGeometry, planet_bore_radius_m: float | None = None) -> tuple[InvoluteTooth,
                                                                                              InvoluteTooth]:
    """(the planet's external tooth, the ring's internal tooth) of the pair."""
    at = pair.transverse_pressure_angle_rad
    ha_ring = pair.addendum_coefficient if pair.ring_addendum_coefficient is None else pair.ring_addendum_coefficient
    planet = InvoluteTooth.standard(pair.teeth_1, pair.pitch_radius_m(1), at, pair.normal_module_m,
                                    pair.addendum_coefficient, pair.dedendum_coefficient, False, planet_bore_radius_m)
    ring = InvoluteTooth.standard(pair.teeth_2, pair.pitch_radius_m(2), at, pair.normal_module_m, ha_ring,
                                  pair.dedendum_coefficient, True)
    return planet, ring


def roll_lengths_m(pair: InternalPairGeometry, u) -> tuple[np.ndarray, np.ndarray]:
    """(L_1 planet, L_2 ring) at internal path positions u (base pitches from A)."""
    l1 = pair.start_of_contact_from_t1_m + np.asarray(u, dtype=float) * pair.transverse_base_pitch_m
    return l1, l1 + pair.line_of_action_m


def total_contact_ratio(pair: InternalPairGeometry) -> float:
    return pair.transverse_contact_ratio + pair.overlap_ratio


def slice_stiffness_per_width(pair: InternalPairGeometry, u, crack_planet: RootCrack | None = None,
                              crack_ring: RootCrack | None = None, *, material: Material = STEEL,
                              planet_bore_radius_m: float | None = None) -> np.ndarray:
    """k' (N/m per m of face width) of one slice at internal path positions u in [0, eps_alpha], evaluated
    directly (no table)."""
    planet, ring = pair_teeth(pair, planet_bore_radius_m)
    l1, l2 = roll_lengths_m(pair, u)
    c = (tooth_compliance_per_width(planet, l1, material, crack_planet)
         + tooth_compliance_per_width(ring, l2, material, crack_ring) + hertz_compliance_per_width(material))
    return 1.0 / c


def _kinks(pair: InternalPairGeometry, planet: InvoluteTooth, ring: InvoluteTooth, crack_planet, crack_ring):
    eps, out = pair.transverse_contact_ratio, []
    for tooth, crack, offset in ((planet, crack_planet, 0.0), (ring, crack_ring, pair.line_of_action_m)):
        roll = crack_kink_roll_length_m(tooth, crack)
        if roll is not None:
            u = (roll - offset - pair.start_of_contact_from_t1_m) / pair.transverse_base_pitch_m
            if 1e-9 < u < eps - 1e-9:
                out.append(u)
    return out


@lru_cache(maxsize=256)
def _slice_table(pair: InternalPairGeometry, crack_planet: RootCrack | None, crack_ring: RootCrack | None,
                 material: Material, planet_bore_radius_m: float | None):
    """(k'(u) piecewise cubic, its antiderivative): not-a-knot splines on Chebyshev nodes between the kinks."""
    planet, ring = pair_teeth(pair, planet_bore_radius_m)
    eps = pair.transverse_contact_ratio
    cuts = sorted(set([0.0, eps] + _kinks(pair, planet, ring, crack_planet, crack_ring)))
    splines = []
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        u = lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.pi * np.arange(TABLE_NODES) / (TABLE_NODES - 1)))
        k = slice_stiffness_per_width(pair, u, crack_planet, crack_ring, material=material,
                                      planet_bore_radius_m=planet_bore_radius_m)
        splines.append(scipy.interpolate.CubicSpline(u, k, bc_type="not-a-knot"))
    x = np.concatenate([splines[0].x] + [sp.x[1:] for sp in splines[1:]])
    poly = scipy.interpolate.PPoly(np.hstack([sp.c for sp in splines]), x, extrapolate=True)
    return poly, poly.antiderivative()


def _effective(crack: RootCrack | None) -> RootCrack | None:
    return crack if crack is not None and crack.depth_fraction > 0.0 else None


def _excluded(planet: Tooth, ring: Tooth, zeta: float, eps: float) -> list[tuple[float, float]]:
    """Internal path intervals (u) in which the strip at face position zeta carries nothing."""
    out = []
    for loss in planet.contact_loss:
        if loss.face_from <= zeta < loss.face_to:
            out.append((loss.path_from * eps, loss.path_to * eps))
    for loss in ring.contact_loss:
        if loss.face_from <= zeta < loss.face_to:
            out.append(((1.0 - loss.path_to) * eps, (1.0 - loss.path_from) * eps))
    return out


def internal_pair_tables(pair: InternalPairGeometry, s_grid, planet: Tooth | None = None, ring: Tooth | None = None,
                         planet_drives: bool = True, n_slices: int = DEFAULT_SLICES, *, material: Material = STEEL,
                         planet_bore_radius_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(k_n_per_m[s], e_m[s]): one planet-ring tooth pair's stiffness (transverse line of action, N/m) and separation
    (m, + = material missing; 0 out of contact) at path positions s_grid (base pitches in the direction the contact
    moves: module docstring)."""
    if isinstance(n_slices, bool) or not isinstance(n_slices, (int, np.integer)) or n_slices < 1:
        raise ValueError(f"n_slices must be an integer >= 1, got {n_slices!r}")
    tp, tr = planet or _HEALTHY, ring or _HEALTHY
    s = np.atleast_1d(np.asarray(s_grid, dtype=float))
    eps = pair.transverse_contact_ratio
    b = pair.face_width_m
    dw = b / n_slices
    shift = pair.slice_shift_per_m
    zeta = (np.arange(n_slices) + 0.5) / n_slices
    k_strip = np.zeros((s.size, n_slices))
    u_mid = np.zeros((s.size, n_slices))
    cp, cr = _effective(tp.crack), _effective(tr.crack)
    tables = {}
    for j, z in enumerate(zeta):
        crack_p = cp if cp is not None and z < cp.width_fraction else None
        crack_r = cr if cr is not None and z < cr.width_fraction else None
        key = (crack_p, crack_r)
        if key not in tables:
            tables[key] = _slice_table(pair, crack_p, crack_r, material, planet_bore_radius_m)
        spline, integral = tables[key]
        excluded = _excluded(tp, tr, z, eps)
        if shift == 0.0:
            inside = (s >= 0.0) & (s < eps)
            u = s if planet_drives else eps - s
            for lo, hi in excluded:
                inside &= ~((u >= lo) & (u < hi))
            uc = np.clip(u, 0.0, eps)
            k_strip[:, j] = np.where(inside, dw * spline(uc), 0.0)
            u_mid[:, j] = uc
            continue
        s_lo = np.clip(s - (j + 1) * dw * shift, 0.0, eps)
        s_hi = np.clip(s - j * dw * shift, 0.0, eps)
        lo, hi = (s_lo, s_hi) if planet_drives else (eps - s_hi, eps - s_lo)
        area = integral(hi) - integral(lo)
        for elo, ehi in excluded:
            a, c = np.maximum(lo, elo), np.minimum(hi, ehi)
            area = area - np.where(c > a, integral(c) - integral(a), 0.0)
        k_strip[:, j] = np.where(hi - lo > 1e-12 * eps, area / shift, 0.0)
        u_mid[:, j] = 0.5 * (lo + hi)
    k = k_strip.sum(axis=1)
    e = np.zeros_like(k)
    if tp.deviation is not None or tr.deviation is not None:
        d = np.zeros_like(k_strip)
        zz = np.broadcast_to(zeta, u_mid.shape)
        if tp.deviation is not None and not tp.deviation.is_zero:
            d += tp.deviation(u_mid / eps, zz)
        if tr.deviation is not None and not tr.deviation.is_zero:
            d += tr.deviation(1.0 - u_mid / eps, zz)
        on = k > 0.0
        e[on] = (k_strip[on] * d[on]).sum(axis=1) / k[on]
    return k, e


def mean_internal_mesh_stiffness_n_per_m(pair: InternalPairGeometry, *, material: Material = STEEL,
                                         planet_bore_radius_m: float | None = None) -> float:
    """Exact mean over a mesh cycle of the healthy internal mesh stiffness: b * integral_0^eps_alpha k'(u) du
    (transverse, N/m)."""
    _, integral = _slice_table(pair, None, None, material, planet_bore_radius_m)
    return float(pair.face_width_m * (integral(pair.transverse_contact_ratio) - integral(0.0)))

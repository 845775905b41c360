"""Stiffness of one tooth pair along the path of contact, the mesh stiffness of a pair of gears, and the
effective separation that tooth errors and damage give: the tables the engine's mesh contact uses.

Model: potential-energy tooth compliance with Hertzian contact and fillet-foundation compliance
(`tooth_compliance`, after Yang & Lin 1987, Tian 2004, Wu et al. 2008, Sainsot et al. 2004, Chen & Shao 2011).
A slice of the contact line of width dw at path position u (base pitches) has
  dk = dw / [c_1(u) + c_f1(u) + c_2(u) + c_f2(u) + c_h],
the compliances per unit width of both teeth (bending + shear + axial), both fillet foundations and the Hertzian
contact (Yang & Sun 1985). Spur: one slice of width b at u = s. Helical (thin-slice model, e.g. Wan et al.
2014; Feng et al. 2018): the face is cut into n_slices strips, the strip at face position w is at
u = s - w tan(beta_b) / p_bt and carries load only for 0 <= u < eps_alpha; each strip's stiffness is integrated
exactly over its own width (u runs linearly across the strip), so a healthy pair does not depend on the slice
count, and damage is resolved to the strip. The strips are independent springs in parallel (no coupling between
slices through the tooth). All quantities are in the transverse plane: the stiffness is the transverse
line-of-action force per transverse line-of-action deflection. `normal_stiffness_n_per_m` converts to the normal
of the flank (k_n = k / cos^2(beta_b), the slices deforming in the transverse plane).

Helical calibration (`helical_calibration`, a CALIBRATION against ISO 6336-1, not a derivation): every slice's
stiffness is multiplied by cos^2(beta). The transverse thin-slice model treats each slice as a spur tooth of the
transverse profile (module m_n / cos(beta)) and leaves out what a helical tooth has beyond it (the normal section
that carries the load, the inclined contact lines, the coupling of the slices); uncorrected its mean over a mesh
cycle stayed at about the spur pair's value while ISO 6336-1's c_gamma_alpha falls with the helix angle, and the
ratio of the two followed 1 / cos^2(beta) within +-2 % over 10-30 deg and 18-40 pinion teeth (mesh12 of the default
rig: 20.31 against ISO's 17.89 N/(mm um), 1.135 = 1 / cos^2(20 deg) x 1.002). With the factor, helical pairs agree
with ISO within the band spur pairs do (test_gear_stiffness, docs/mesh-physics.md). Spur pairs are unchanged
(cos 0 = 1). The factor is uniform along the path, so the shape of k(s) (what the engine uses, scaled to the rig's
mesh stiffness) does not change, only its level.

Damage acts only while that tooth is in contact: a `RootCrack` swaps the cracked strips' tooth compliance for the
cracked one; a `ContactLoss` (chip, spall) removes the load from the part of the flank it covers, a box, an ellipse
or a broken corner in (face, profile) coordinates; a `FlankDeviation` (pitch, profile, helix errors; see `errors`)
separates the flanks. A loss is resolved below the strip width: each strip is sampled by SUBLINES contact lines
across its width, each losing its own profile interval (weight 1 / SUBLINES), so a pit narrower than a strip removes
its share and a curved outline gives a gradual loss (no strip-centre rounding).

Separation: e(s) = sum_j k_j (d_1 + d_2)_j / sum_j k_j over the strips in contact (the stiffness-weighted mean
deviation over the contact line: the rigid approach of the pair at which a linear contact line carries no mean
force), with d at each strip's centre; e = 0 where the pair is out of contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.interpolate

from gear_rig.model.gears.errors import FlankDeviation
from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.iso6336 import IsoStiffness, iso6336_stiffness
from gear_rig.model.gears.tooth_compliance import (
    STEEL,
    Material,
    RootCrack,
    crack_kink_path_positions,
    hertz_compliance_per_width,
    tooth_compliance_per_width,
)

__all__ = ["ContactLoss", "IsoStiffness", "MeshStiffness", "RootCrack", "Tooth", "coupling_length_m",
           "helical_calibration", "iso6336_stiffness", "mean_mesh_stiffness_n_per_m", "mesh_stiffness_n_per_m",
           "normal_stiffness_n_per_m", "pair_stiffness_n_per_m", "pair_tables", "slice_stiffness_per_width"]

SUBLINES = 8              # contact lines sampled across each strip's width for a contact loss
TABLE_NODES = 65          # nodes per piece of the per-pair stiffness table along the path (cubic, Chebyshev)
QUADRATURE_NODES = 24     # Gauss-Legendre nodes per smooth piece of the tooth centre line
DEFAULT_SLICES = 40


LOSS_SHAPES = ("box", "ellipse", "corner")


@dataclass(frozen=True)
class ContactLoss:
    """Part of a tooth's flank that carries no load (a chip at the tip, a spall): face_from..face_to as fractions
    of the face width (0 at w = 0), path_from..path_to as positions on that tooth's active profile (0 root, 1 tip).
    shape: 'box' the whole rectangle; 'ellipse' the ellipse inscribed in it (a pit); 'corner' the quarter ellipse
    centred on its (face_from, path_to) corner with semi-axes (face_to - face_from, path_to - path_from) (a tip
    broken off at the face end along a curved fracture line)."""

    face_from: float
    face_to: float
    path_from: float
    path_to: float
    shape: str = "box"

    def __post_init__(self):
        for lo, hi in (("face_from", "face_to"), ("path_from", "path_to")):
            a, b = getattr(self, lo), getattr(self, hi)
            if not 0.0 <= a < b <= 1.0:
                raise ValueError(f"ContactLoss needs 0 <= {lo} < {hi} <= 1, got {lo}={a!r}, {hi}={b!r}")
        if self.shape not in LOSS_SHAPES:
            raise ValueError(f"ContactLoss.shape must be one of {LOSS_SHAPES}, got {self.shape!r}")

    def profile_interval(self, z: float) -> tuple[float, float] | None:
        """(from, to) on the profile that the loss covers at face position z (fraction), None where it covers none."""
        f0, f1 = self.face_from, self.face_to
        if not f0 <= z < f1:
            return None
        if self.shape == "box":
            return self.path_from, self.path_to
        if self.shape == "ellipse":
            x = (2.0 * z - f0 - f1) / (f1 - f0)
            half = 0.5 * (self.path_to - self.path_from) * math.sqrt(max(0.0, 1.0 - x * x))
            mid = 0.5 * (self.path_from + self.path_to)
            return (mid - half, mid + half) if half > 0.0 else None
        x = (z - f0) / (f1 - f0)
        depth = (self.path_to - self.path_from) * math.sqrt(max(0.0, 1.0 - x * x))
        return (self.path_to - depth, self.path_to) if depth > 0.0 else None


@dataclass(frozen=True)
class Tooth:
    """The state of one tooth: a root crack, lost contact areas, and its flank deviation (None = ideal)."""

    crack: RootCrack | None = None
    contact_loss: tuple[ContactLoss, ...] = ()
    deviation: FlankDeviation | None = None

    def __post_init__(self):
        object.__setattr__(self, "contact_loss", tuple(self.contact_loss))
        if self.crack is not None and not isinstance(self.crack, RootCrack):
            raise ValueError(f"Tooth.crack must be a RootCrack or None, got {self.crack!r}")
        for loss in self.contact_loss:
            if not isinstance(loss, ContactLoss):
                raise ValueError(f"Tooth.contact_loss entries must be ContactLoss, got {loss!r}")
        if self.deviation is not None and not isinstance(self.deviation, FlankDeviation):
            raise ValueError(f"Tooth.deviation must be a FlankDeviation or None, got {self.deviation!r}")

    @property
    def effective_crack(self) -> RootCrack | None:
        """The crack, or None for a zero-depth one (so that a zero crack is the healthy tooth exactly)."""
        return self.crack if self.crack is not None and self.crack.depth_fraction > 0.0 else None


HEALTHY = Tooth()


@dataclass(frozen=True, eq=False)
class MeshStiffness:
    """Mesh stiffness of an ideal pair of gears over one mesh cycle: indexed by phase (base pitches)."""

    phase: np.ndarray
    k_n_per_m: np.ndarray
    mean_n_per_m: float
    peak_to_peak_ratio: float = field(default=0.0)


def helical_calibration(pair: PairGeometry) -> float:
    """cos^2(beta): the factor on every slice's stiffness that brings the thin-slice model of a helical pair to
    ISO 6336-1's mesh stiffness (module docstring; 1 for spur pairs)."""
    return math.cos(pair.helix_angle_rad) ** 2


def _chebyshev_nodes(n: int, lo: float, hi: float) -> np.ndarray:
    return lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.pi * np.arange(n) / (n - 1)))


@lru_cache(maxsize=512)
def _tooth_table(pair: PairGeometry, gear: int, crack: RootCrack | None, material: Material,
                 bore_radius_m: float | None, u: tuple, n_quad: int) -> np.ndarray:
    """Compliance per unit width (tooth + foundation) of one gear's tooth at the path positions u."""
    return tooth_compliance_per_width(pair, gear, np.array(u), material, crack, bore_radius_m, n_quad).total


@lru_cache(maxsize=512)
def _pair_table(pair: PairGeometry, crack_1: RootCrack | None, crack_2: RootCrack | None, material: Material,
                bores: tuple, nodes: int, n_quad: int):
    """(k'(u) piecewise cubic, its antiderivative) of one slice's stiffness per unit width along the path: a
    not-a-knot cubic spline on Chebyshev nodes, in separate pieces between the cracks' kinks."""
    eps = pair.transverse_contact_ratio
    cuts = sorted(set([0.0, eps] + crack_kink_path_positions(pair, 1, crack_1)
                      + crack_kink_path_positions(pair, 2, crack_2)))
    pieces = [_chebyshev_nodes(nodes, lo, hi) for lo, hi in zip(cuts[:-1], cuts[1:], strict=True)]
    u = np.concatenate(pieces)
    c = (_tooth_table(pair, 1, crack_1, material, bores[0], tuple(u), n_quad)
         + _tooth_table(pair, 2, crack_2, material, bores[1], tuple(u), n_quad) + hertz_compliance_per_width(material))
    k = helical_calibration(pair) / c
    splines, start = [], 0
    for piece in pieces:
        splines.append(scipy.interpolate.CubicSpline(piece, k[start:start + piece.size], bc_type="not-a-knot"))
        start += piece.size
    x = np.concatenate([splines[0].x] + [sp.x[1:] for sp in splines[1:]])
    poly = scipy.interpolate.PPoly(np.hstack([sp.c for sp in splines]), x, extrapolate=True)
    return poly, poly.antiderivative()


def slice_stiffness_per_width(pair: PairGeometry, u, tooth_1: Tooth | None = None, tooth_2: Tooth | None = None, *,
                              material: Material = STEEL, bore_radius_1_m: float | None = None,
                              bore_radius_2_m: float | None = None, n_quad: int = QUADRATURE_NODES) -> np.ndarray:
    """k' = cos^2(beta) / (c_1 + c_f1 + c_2 + c_f2 + c_h) of one slice (N/m per m of face width; the helical
    calibration, module docstring) at path positions u in [0, eps_alpha], evaluated directly (no table); the cracks
    of the teeth apply, contact loss does not. Bores None: the pair's own (`PairGeometry.bore_radius_m`)."""
    t1, t2 = tooth_1 or HEALTHY, tooth_2 or HEALTHY
    u = np.asarray(u, dtype=float)
    c = (tooth_compliance_per_width(pair, 1, u, material, t1.effective_crack, bore_radius_1_m, n_quad).total
         + tooth_compliance_per_width(pair, 2, u, material, t2.effective_crack, bore_radius_2_m, n_quad).total
         + hertz_compliance_per_width(material))
    return helical_calibration(pair) / c


def _merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for lo, hi in sorted(intervals):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def _excluded(losses_1: tuple, losses_2: tuple, z: float, eps: float) -> list[tuple[float, float]]:
    """The merged path intervals (u) that the teeth's contact losses take out of the contact line at face position z."""
    excluded = []
    for loss in losses_1:
        iv = loss.profile_interval(z)
        if iv is not None:
            excluded.append((iv[0] * eps, iv[1] * eps))
    for loss in losses_2:
        iv = loss.profile_interval(z)
        if iv is not None:
            excluded.append(((1.0 - iv[1]) * eps, (1.0 - iv[0]) * eps))
    return _merge(excluded)


def _strips(pair: PairGeometry, t1: Tooth, t2: Tooth, n_slices: int):
    """Per strip: (cracked_1, cracked_2, excluded path intervals in u as (from, to, weight)): the contact losses at
    SUBLINES lines across the strip, each of weight 1 / SUBLINES (identical lines merged into one interval)."""
    c1, c2 = t1.effective_crack, t2.effective_crack
    return _strips_of(pair.transverse_contact_ratio, t1.contact_loss, t2.contact_loss,
                      None if c1 is None else c1.width_fraction, None if c2 is None else c2.width_fraction, n_slices)


@lru_cache(maxsize=4096)
def _strips_of(eps: float, losses_1: tuple, losses_2: tuple, crack_width_1: float | None,
               crack_width_2: float | None, n_slices: int):
    """`_strips` of what it depends on (a pure function of frozen values, so one tooth's damage met by every tooth
    of the mating gear is resolved once; zeta read-only)."""
    zeta = (np.arange(n_slices) + 0.5) / n_slices
    zeta.flags.writeable = False
    out = []
    for j, z in enumerate(zeta):
        weighted: dict[tuple[float, float], float] = {}
        if losses_1 or losses_2:
            for m in range(SUBLINES):
                for iv in _excluded(losses_1, losses_2, (j + (m + 0.5) / SUBLINES) / n_slices, eps):
                    weighted[iv] = weighted.get(iv, 0.0) + 1.0 / SUBLINES
        out.append((crack_width_1 is not None and z < crack_width_1, crack_width_2 is not None and z < crack_width_2,
                    tuple((lo, hi, w) for (lo, hi), w in weighted.items())))
    return zeta, tuple(out)


def _strip_stiffness(pair, s, t1, t2, n_slices, material, bores, n_quad, coupling_m=None):
    """(k_strip [n_s, n_slices] in N/m, u_mid [n_s, n_slices], zeta [n_slices]); contact losses with the slices'
    coupling over coupling_m (None: `coupling_length_m(pair)`, 0: independent slices)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    eps = pair.transverse_contact_ratio
    b = pair.face_width_m
    dw = b / n_slices
    shift = pair.slice_shift_per_m
    zeta, strips = _strips(pair, t1, t2, n_slices)
    k = np.zeros((s.size, n_slices))
    u_mid = np.zeros((s.size, n_slices))
    carried = np.ones((s.size, n_slices))      # the stiffness-weighted share of each strip that keeps its contact
    kprime = np.zeros((s.size, n_slices))      # k' at the strip's middle (for the coupling)
    groups: dict[tuple[bool, bool], list[int]] = {}     # the strips of each (cracked_1, cracked_2), one table each
    for j, (cr1, cr2, _) in enumerate(strips):
        groups.setdefault((cr1, cr2), []).append(j)
    tables = {key: _pair_table(pair, t1.effective_crack if key[0] else None, t2.effective_crack if key[1] else None,
                               material, bores, TABLE_NODES, n_quad) for key in groups}
    lossy = any(excluded for _, _, excluded in strips)
    if shift == 0.0:
        inside = (s >= 0.0) & (s < eps)
        uc = np.clip(s, 0.0, eps)
        for key, cols in groups.items():
            value = tables[key][0](uc)
            k[:, cols] = np.where(inside, dw * value, 0.0)[:, None]
            kprime[:, cols] = value[:, None]
        u_mid[:] = uc[:, None]
        for j, (_, _, excluded) in enumerate(strips):
            for lo, hi, w in excluded:
                carried[:, j] -= w * ((s >= lo) & (s < hi))
    else:
        # every strip at once, one evaluation of each table per group of strips (the arithmetic of a strip is the
        # same as strip by strip: the same operations on the same numbers, in the same order)
        steps = np.arange(n_slices + 1) * dw * shift
        lo = np.clip(s[:, None] - steps[None, 1:], 0.0, eps)
        hi = np.clip(s[:, None] - steps[None, :-1], 0.0, eps)
        area = np.empty_like(lo)
        lost = np.zeros_like(lo)
        u_mid[:] = 0.5 * (lo + hi)
        for key, cols in groups.items():
            spline, integral = tables[key]
            area[:, cols] = integral(hi[:, cols]) - integral(lo[:, cols])
            kprime[:, cols] = spline(u_mid[:, cols])
            # the excluded intervals of these strips, rank by rank (a strip's losses add up in their own order)
            for rank in range(max(len(strips[j][2]) for j in cols)):
                js = [j for j in cols if len(strips[j][2]) > rank]
                if not js:
                    continue
                elo = np.array([strips[j][2][rank][0] for j in js])
                ehi = np.array([strips[j][2][rank][1] for j in js])
                w = np.array([strips[j][2][rank][2] for j in js])
                a, c = np.maximum(lo[:, js], elo), np.minimum(hi[:, js], ehi)
                lost[:, js] = lost[:, js] + w * np.where(c > a, integral(c) - integral(a), 0.0)
        on = hi - lo > 1e-12 * eps
        k[:] = np.where(on, area / shift, 0.0)
        has = np.array([bool(excluded) for _, _, excluded in strips])
        share = np.where(on & (area > 0), 1.0 - lost / np.where(area > 0, area, 1.0), 1.0)
        carried[:, has] = share[:, has]
    if lossy:
        carried = np.clip(carried, 0.0, 1.0)
        length = coupling_length_m(pair) if coupling_m is None else float(coupling_m)
        k = k * (carried if length <= 0.0 else _coupled_share(pair, k, carried, kprime, zeta, length, material))
    return k, u_mid, zeta


def coupling_length_m(pair: PairGeometry) -> float:
    """The length along the contact line over which a tooth's bending is shared between neighbouring slices: the
    standard deviation of a Gaussian window, half the whole tooth depth (a tooth loaded at one point deflects over
    a width of the order of its depth: Wellauer & Seireg 1960, cantilever-plate theory)."""
    return 0.5 * (pair.addendum_coefficient + pair.dedendum_coefficient) * pair.normal_module_m


def _coupled_share(pair, k, carried, kprime, zeta, length_m, material) -> np.ndarray:
    """Factor on each strip's healthy stiffness for contact losses with coupled slices. Per strip, Hertzian contact
    compliance c_h (local) in series with the tooth's bending, shear and foundation compliance c_b = 1/k' - c_h
    (shared): the tooth plate's bending capacity over a window of the contact line (Gaussian, `length_m`) is carried
    by the part of the window still in contact, abar (weighted by the strips' bending stiffness), so a strip that
    keeps the share a of its contact carries a / (c_h + c_b abar) per unit width instead of 1 / (c_h + c_b). A gap
    much shorter than the window loses only its Hertzian part (a share c_h k' of the slice model's loss), a gap much
    longer than the window what the independent slices lose; strips out of contact take no part in the window, and
    the face beyond its ends counts as carried, so the lost capacity is never shared out more than once."""
    b = pair.face_width_m
    sigma = length_m * math.cos(pair.base_helix_angle_rad) / b      # along the face, as a fraction of it
    dz = zeta[:, None] - zeta[None, :]
    kernel = np.exp(-0.5 * (dz / sigma) ** 2)
    c_h = hertz_compliance_per_width(material)
    on = (k > 0.0) & (kprime > 0.0)
    c_b = np.where(on, 1.0 / np.where(on, kprime, 1.0) - c_h, 1.0)
    bending = np.where(on, k / np.where(on, c_b * kprime, 1.0), 0.0)     # each strip's bending spring (N/m)
    m = np.arange(-4 * len(zeta), 4 * len(zeta) + 1) / len(zeta)
    window = float(np.exp(-0.5 * (m / sigma) ** 2).sum())             # the window's weight on an endless face
    lost = ((1.0 - carried) * bending) @ kernel
    abar = 1.0 - lost / np.where(on, bending * window, 1.0)
    share = carried * (c_h + c_b) / (c_h + c_b * np.clip(abar, 1e-12, 1.0))
    return np.where(on, share, carried)


def _check(pair, n_slices):
    if not isinstance(pair, PairGeometry):
        raise ValueError(f"pair must be a PairGeometry, got {type(pair).__name__}")
    if isinstance(n_slices, bool) or not isinstance(n_slices, (int, np.integer)) or n_slices < 1:
        raise ValueError(f"n_slices must be an integer >= 1, got {n_slices!r}")


def pair_stiffness_n_per_m(pair: PairGeometry, s, tooth_1: Tooth | None = None, tooth_2: Tooth | None = None,
                           n_slices: int = DEFAULT_SLICES, *, material: Material = STEEL,
                           bore_radius_1_m: float | None = None, bore_radius_2_m: float | None = None,
                           n_quad: int = QUADRATURE_NODES, coupling_length_m: float | None = None) -> np.ndarray:
    """Stiffness (N/m, transverse line of action) of ONE tooth pair at path positions s (base pitches; zero
    outside [0, eps_alpha + eps_beta)). tooth_1 / tooth_2: the states of gear 1's and gear 2's tooth."""
    return pair_tables(pair, s, tooth_1, tooth_2, n_slices, material=material, bore_radius_1_m=bore_radius_1_m,
                       bore_radius_2_m=bore_radius_2_m, n_quad=n_quad, coupling_length_m=coupling_length_m)[0]


def pair_tables(pair: PairGeometry, s_grid, tooth_1: Tooth | None = None, tooth_2: Tooth | None = None,
                n_slices: int = DEFAULT_SLICES, *, material: Material = STEEL, bore_radius_1_m: float | None = None,
                bore_radius_2_m: float | None = None, n_quad: int = QUADRATURE_NODES,
                coupling_length_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(k_n_per_m[s], e_m[s]): the stiffness of one tooth pair and its separation along the transverse line of
    action (m, + = material missing, the pair touches later; 0 out of contact) at the path positions s_grid
    (base pitches). Tables of the healthy and cracked teeth are cached per pair, so repeated calls cost
    interpolation only. bore_radius_*_m: the gear bodies' bores for the foundation term (None = the pair's own,
    `PairGeometry.bore_radius_m`; None there too = cut on the shaft).
    coupling_length_m: how far a contact loss's missing load is shared along the contact line by the tooth's bending
    (None: `coupling_length_m(pair)`; 0: independent slices, the plain thin-slice model)."""
    _check(pair, n_slices)
    t1, t2 = tooth_1 or HEALTHY, tooth_2 or HEALTHY
    for name, t in (("tooth_1", t1), ("tooth_2", t2)):
        if not isinstance(t, Tooth):
            raise ValueError(f"{name} must be a Tooth or None, got {t!r}")
    k_strip, u_mid, zeta = _strip_stiffness(pair, s_grid, t1, t2, int(n_slices), material,
                                            (bore_radius_1_m, bore_radius_2_m), n_quad, coupling_length_m)
    k = k_strip.sum(axis=1)
    e = np.zeros_like(k)
    if t1.deviation is not None or t2.deviation is not None:
        d = np.zeros_like(k_strip)
        zz = np.broadcast_to(zeta, u_mid.shape)
        for gear, dev in ((1, t1.deviation), (2, t2.deviation)):
            if dev is not None and not dev.is_zero:
                d += dev(pair.profile_fraction(gear, u_mid), zz)
        on = k > 0.0
        e[on] = (k_strip[on] * d[on]).sum(axis=1) / k[on]
    return k, e


def mean_mesh_stiffness_n_per_m(pair: PairGeometry, *, material: Material = STEEL,
                                bore_radius_1_m: float | None = None, bore_radius_2_m: float | None = None,
                                n_quad: int = QUADRATURE_NODES) -> float:
    """Exact mean over a mesh cycle of the healthy mesh stiffness: b * integral_0^eps_alpha k'(u) du (every
    slice passes the whole path once per base pitch, for spur and helical pairs alike)."""
    _check(pair, 1)
    _, integral = _pair_table(pair, None, None, material, (bore_radius_1_m, bore_radius_2_m), TABLE_NODES, n_quad)
    return float(pair.face_width_m * (integral(pair.transverse_contact_ratio) - integral(0.0)))


def mesh_stiffness_n_per_m(pair: PairGeometry, phase=None, n_slices: int = DEFAULT_SLICES, *,
                           material: Material = STEEL, bore_radius_1_m: float | None = None,
                           bore_radius_2_m: float | None = None, n_quad: int = QUADRATURE_NODES) -> MeshStiffness:
    """Mesh stiffness of the ideal pair: sum over the tooth pairs in contact, k(phase) = sum_n k_pair(phase + n),
    at mesh phases in base pitches (default 1024 points over one cycle); mean (exact, see
    `mean_mesh_stiffness_n_per_m`) and peak-to-peak ratio (max - min) / mean over the phases given."""
    phase = np.linspace(0.0, 1.0, 1024, endpoint=False) if phase is None else np.asarray(phase, dtype=float)
    phase_mod = np.mod(phase, 1.0)
    pairs = int(math.ceil(pair.total_contact_ratio)) + 1
    opts = dict(material=material, bore_radius_1_m=bore_radius_1_m, bore_radius_2_m=bore_radius_2_m, n_quad=n_quad)
    s = (phase_mod[:, None] + np.arange(pairs)[None, :]).ravel()
    k = pair_stiffness_n_per_m(pair, s, None, None, n_slices, **opts).reshape(phase.size, pairs).sum(axis=1)
    mean = mean_mesh_stiffness_n_per_m(pair, **opts)
    return MeshStiffness(phase=phase, k_n_per_m=k, mean_n_per_m=mean,
                         peak_to_peak_ratio=float(np.ptp(k) / mean) if k.size else 0.0)


def normal_stiffness_n_per_m(pair: PairGeometry, k_transverse_n_per_m):
    """Stiffness along the flank normal from the transverse one: k_n = k / cos^2(beta_b) (the normal deflection is
    cos(beta_b) times the transverse one, the normal force 1 / cos(beta_b) times). Separations convert with
    e_n = e cos(beta_b)."""
    return np.asarray(k_transverse_n_per_m) / math.cos(pair.base_helix_angle_rad) ** 2

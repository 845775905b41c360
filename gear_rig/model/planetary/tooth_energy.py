"""Compliance of one involute tooth, external or internal, by the potential-energy method: the planet's and the ring's
teeth of a planet-ring (internal) mesh.

The tooth is a non-uniform cantilever along its centre line, as for the parallel meshes (`gear_rig.model.gears.
tooth_compliance`: Yang & Lin 1987; Tian 2004; Wu, Zuo & Parey 2008), written here in one coordinate for both kinds
of teeth: xi, the distance along the centre line from the root section towards the tip. A point of the flank with
pressure angle phi lies at radius r = r_b / cos(phi), at the angle psi from the centre line:
  external tooth  psi(phi) = psi_b - inv(phi)   (thinner towards the tip: psi_b = pi / 2z + inv(alpha_t)),
  internal tooth  psi(phi) = c + inv(phi)       (thicker towards the root at the larger radius; c = pi / 2z -
                  inv(alpha_t), so the tooth is half a pitch thick on the reference circle),
its centre-line coordinate X = r cos(psi) (from the gear's centre) and half thickness h = r sin(psi); xi = X - X_root
for an external tooth, X_root - X for an internal one (its root is on the outside). The tooth force F acts along the
line of action, tangent to the base circle at T; OT makes the angle theta_T with the centre line, and the force makes
the load angle alpha_m = |theta_T| with the perpendicular to it:
  external  alpha_m = phi_P - psi_P,   internal  alpha_m = phi_P + psi_P
(for the internal tooth T lies beyond the flank point, away from the centre line: the involute unwinds the other
way). In both cases F_b = F cos(alpha_m) bends the tooth towards its centre line, F_a = F sin(alpha_m) compresses it
towards the root, and the section at xi carries M = F_b (xi_P - xi) - F_a h_P, so (per unit face width)
  c_b = int_0^xi_P 12 [(xi_P - xi) cos(alpha_m) - h_P sin(alpha_m)]^2 / (E t^3) dxi,
  c_s = int 1.2 cos^2(alpha_m) / (G t) dxi,   c_a = int sin^2(alpha_m) / (E t) dxi,   t = 2 h,
the external module's integrals with its X_P - X replaced by xi_P - xi (a test checks that the two agree for the
planet's tooth). The external tooth's flank below the base circle (a root circle inside it) is a straight line
parallel to the centre line, as there; the internal tooth's root circle is always outside its base circle, and the
cantilever starts on the involute at the root circle (the fillet's compliance is in the foundation term).

Root crack: the straight crack of `RootCrack` (angle nu to the centre line, from the loaded flank's root corner, depth
depth_fraction x the root thickness) with the 'tip' limiting line (Mohammed, Rantatalo & Aidanpaa 2013): the loaded
side of each section is bounded by the crack line below its tip, by the straight line from the crack tip to the tip
corner above: t = h + min(h, y_limit(xi)). On both teeth the loaded flank's root is in tension, so the crack sits
there for either kind.

Foundation (gear body): Sainsot, Velex & Duverger 2004 for the external tooth (as the parallel meshes, h_f = r_f /
r_bore clamped to the fit, 1.4 for a gear cut on its shaft). For the internal tooth the same formula with its own
root arc S_f = 2 r_f theta_f, the distance u_f = r_f - r_b / cos(alpha_m) from where the load line crosses the
centre line out to the root circle, and h_f at the fit's low end (a thick rim): Sainsot et al. fitted external gears
only, so this is an approximation; the ring rim's bending between its supports (Chen & Shao 2013, Mech. Mach. Theory
69, 1-12) is not modelled. The internal pair's mean stiffness is compared with ISO 6336-1 in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from gear_rig.model.gears.geometry import involute
from gear_rig.model.gears.tooth_compliance import (
    SAINSOT_COEFFICIENTS,
    SAINSOT_HF_RANGE,
    STEEL,
    Material,
    RootCrack,
)

N_QUAD = 24


@dataclass(frozen=True)
class InvoluteTooth:
    """One gear's transverse tooth: base, root and tip radii, whether it is internal, and its half-angle constant
    (psi_b for an external tooth, c for an internal one; module docstring). bore_radius_m: an external gear's bore
    for the foundation term (None: cut on its shaft)."""

    teeth: int
    base_radius_m: float
    root_radius_m: float
    tip_radius_m: float
    internal: bool
    half_angle_rad: float
    bore_radius_m: float | None = None

    @classmethod
    def standard(cls, teeth: int, pitch_radius_m: float, transverse_pressure_angle_rad: float, normal_module_m: float,
                 addendum_coefficient: float, dedendum_coefficient: float, internal: bool,
                 bore_radius_m: float | None = None) -> InvoluteTooth:
        """A standard tooth (no profile shift) on the reference circle of radius pitch_radius_m."""
        rb = pitch_radius_m * math.cos(transverse_pressure_angle_rad)
        inv_t = float(involute(transverse_pressure_angle_rad))
        sign = -1.0 if internal else 1.0
        return cls(teeth, rb, pitch_radius_m - sign * dedendum_coefficient * normal_module_m,
                   pitch_radius_m + sign * addendum_coefficient * normal_module_m, internal,
                   math.pi / (2.0 * teeth) + sign * inv_t, bore_radius_m)

    # -- shape ------------------------------------------------------------------------------------------------
    def psi(self, phi):
        inv = np.tan(phi) - phi
        return self.half_angle_rad + inv if self.internal else self.half_angle_rad - inv

    def involute_point(self, phi):
        """(X, h, dX/dphi) of the flank point of pressure angle phi."""
        r = self.base_radius_m / np.cos(phi)
        psi = self.psi(phi)
        tp = np.tan(phi)
        dpsi = tp * tp if self.internal else -tp * tp
        x, h = r * np.cos(psi), r * np.sin(psi)
        return x, h, r * tp * np.cos(psi) - r * np.sin(psi) * dpsi

    @property
    def straight_root(self) -> bool:
        """An external tooth whose root circle lies inside its base circle (a straight flank below the base)."""
        return not self.internal and self.root_radius_m < self.base_radius_m

    @property
    def phi_root(self) -> float:
        return 0.0 if self.straight_root else math.acos(self.base_radius_m / self.root_radius_m)

    @property
    def phi_tip(self) -> float:
        return math.acos(self.base_radius_m / self.tip_radius_m)

    @property
    def root(self) -> tuple[float, float]:
        """(X_root, h_root) of the root section."""
        if self.straight_root:
            h = self.base_radius_m * math.sin(self.half_angle_rad)
            return math.sqrt(self.root_radius_m ** 2 - h * h), h
        x, h, _ = self.involute_point(np.array(self.phi_root))
        return float(x), float(h)

    def xi(self, x):
        x_root = self.root[0]
        return x_root - x if self.internal else x - x_root

    @property
    def tip(self) -> tuple[float, float]:
        """(xi_tip, h_tip)."""
        x, h, _ = self.involute_point(np.array(self.phi_tip))
        return float(self.xi(x)), float(h)

    @property
    def root_half_angle_rad(self) -> float:
        """theta_f: half the tooth's angle at the root circle (Sainsot et al.'s root arc S_f = 2 r_f theta_f)."""
        if self.straight_root:
            return math.asin(self.root[1] / self.root_radius_m)
        return float(self.psi(self.phi_root))

    def phi_at_xi(self, xi: float) -> float:
        """Pressure angle of the involute point at distance xi from the root section."""
        lo, hi = sorted((self.phi_root, self.phi_tip))
        return scipy.optimize.brentq(lambda p: float(self.xi(self.involute_point(np.array(p))[0])) - xi, lo, hi,
                                     xtol=1e-15)


@dataclass(frozen=True)
class _Crack:
    """y_limit(xi) of a cracked tooth's sections (module docstring; the 'tip' limiting line)."""

    xi_q: float
    h_root: float
    h_q: float
    tan_nu: float
    slope: float

    @classmethod
    def of(cls, tooth: InvoluteTooth, crack: RootCrack) -> _Crack:
        if crack.limiting_line != "tip":
            raise ValueError(f"the internal pair's tooth model takes the 'tip' limiting line, got "
                             f"{crack.limiting_line!r}")
        h_root = tooth.root[1]
        depth = 2.0 * crack.depth_fraction * h_root
        length = depth / math.sin(crack.angle_rad)
        xi_q, h_q = length * math.cos(crack.angle_rad), h_root - depth
        xi_tip, h_tip = tooth.tip
        if xi_q >= xi_tip:
            raise ValueError(f"RootCrack depth_fraction {crack.depth_fraction!r} reaches beyond the tooth tip")
        return cls(xi_q, h_root, h_q, math.tan(crack.angle_rad), (h_tip - h_q) / (xi_tip - xi_q))

    def __call__(self, xi):
        return np.where(xi < self.xi_q, self.h_root - xi * self.tan_nu, self.h_q + self.slope * (xi - self.xi_q))


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(n)
    return (t + 1.0) / 2.0, w / 2.0


def beam_compliance_per_width(tooth: InvoluteTooth, roll_length_m, material: Material = STEEL,
                              crack: RootCrack | None = None, n_quad: int = N_QUAD) -> np.ndarray:
    """Bending + shear + axial compliance per unit face width (m^2/N) of `tooth` loaded at the flank points of the
    given roll lengths (from its base tangent point; module docstring)."""
    roll = np.atleast_1d(np.asarray(roll_length_m, dtype=float))
    rb = tooth.base_radius_m
    phi_p = np.arctan(roll / rb)
    x_p, h_p, _ = tooth.involute_point(phi_p)
    psi_p = tooth.psi(phi_p)
    alpha = phi_p + psi_p if tooth.internal else phi_p - psi_p
    xi_p = tooth.xi(x_p)
    limit = None if crack is None or crack.depth_fraction == 0.0 else _Crack.of(tooth, crack)
    e, g = material.youngs_modulus_pa, material.shear_modulus_pa
    ca, sa = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
    u, w = _gauss(n_quad)
    total = np.zeros_like(roll)

    def add(xi, h, dxi):
        t = 2.0 * h if limit is None else h + np.minimum(h, limit(xi))
        moment = (xi_p[:, None] - xi) * ca - h_p[:, None] * sa
        f = 12.0 * moment ** 2 / (e * t ** 3) + 1.2 * ca ** 2 / (g * t) + sa ** 2 / (e * t)
        total[:] += (f * dxi).sum(axis=1)

    x_root, h_root = tooth.root
    if tooth.straight_root:     # the straight flank below the base circle: always fully below the contact
        cuts = [0.0, tooth.base_radius_m * math.cos(tooth.half_angle_rad) - x_root]
        if limit is not None and cuts[0] < limit.xi_q < cuts[1]:
            cuts.insert(1, limit.xi_q)
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            xi = np.broadcast_to(lo + (hi - lo) * u, (roll.size, u.size))
            add(xi, np.full_like(xi, h_root), np.broadcast_to((hi - lo) * w, xi.shape))
    # the involute from the root section to the contact point, in the pressure angle, split at the crack tip
    breaks = [tooth.phi_root]
    if limit is not None and limit.xi_q < tooth.tip[0]:
        xi_base = 0.0 if not tooth.straight_root else tooth.xi(tooth.involute_point(np.array(0.0))[0])
        if limit.xi_q > xi_base:
            breaks.append(tooth.phi_at_xi(limit.xi_q))
    sign = -1.0 if tooth.internal else 1.0          # phi decreases from the root towards the tip of an internal tooth
    breaks = sorted(breaks, key=lambda p: sign * p)
    for i, lo in enumerate(breaks):
        hi = breaks[i + 1] if i + 1 < len(breaks) else None
        top = phi_p if hi is None else (np.minimum(phi_p, hi) if sign > 0 else np.maximum(phi_p, hi))
        span = top - lo
        if not np.any(sign * span > 0):
            continue
        span = np.where(sign * span > 0, span, 0.0)
        phi = lo + span[:, None] * u
        x, h, dx = tooth.involute_point(phi)
        add(tooth.xi(x), h, np.abs(dx * span[:, None]) * w)
    return total


def foundation_compliance_per_width(tooth: InvoluteTooth, roll_length_m, material: Material = STEEL) -> np.ndarray:
    """Gear-body compliance per unit face width (m^2/N), Sainsot et al. 2004 (module docstring for the internal
    tooth)."""
    roll = np.asarray(roll_length_m, dtype=float)
    rb, rf = tooth.base_radius_m, tooth.root_radius_m
    if tooth.internal or tooth.bore_radius_m is None:
        hf = SAINSOT_HF_RANGE[0]
    else:
        hf = min(max(rf / tooth.bore_radius_m, SAINSOT_HF_RANGE[0]), SAINSOT_HF_RANGE[1])
    th = tooth.root_half_angle_rad
    basis = np.array([1.0 / th ** 2, hf ** 2, hf / th, 1.0 / th, hf, 1.0])
    l_, m_, p_, q_ = SAINSOT_COEFFICIENTS @ basis
    phi = np.arctan(roll / rb)
    psi = tooth.psi(phi)
    alpha = phi + psi if tooth.internal else phi - psi
    cross = rb / np.cos(alpha)
    uf = rf - cross if tooth.internal else cross - rf
    ratio = uf / (2.0 * rf * th)
    return np.cos(alpha) ** 2 / material.youngs_modulus_pa * (l_ * ratio ** 2 + m_ * ratio
                                                               + p_ * (1.0 + q_ * np.tan(alpha) ** 2))


def tooth_compliance_per_width(tooth: InvoluteTooth, roll_length_m, material: Material = STEEL,
                               crack: RootCrack | None = None, n_quad: int = N_QUAD) -> np.ndarray:
    """Tooth (bending, shear, axial) plus foundation compliance per unit face width (m^2/N)."""
    return (beam_compliance_per_width(tooth, roll_length_m, material, crack, n_quad)
            + foundation_compliance_per_width(tooth, roll_length_m, material))


def crack_kink_roll_length_m(tooth: InvoluteTooth, crack: RootCrack | None) -> float | None:
    """The roll length at which the cracked tooth's compliance has a kink (the contact passes the crack tip's
    section), None without one."""
    if crack is None or crack.depth_fraction == 0.0:
        return None
    limit = _Crack.of(tooth, crack)
    xi_base = 0.0 if not tooth.straight_root else tooth.xi(tooth.involute_point(np.array(0.0))[0])
    if not xi_base < limit.xi_q < tooth.tip[0]:
        return None
    return tooth.base_radius_m * math.tan(tooth.phi_at_xi(limit.xi_q))


def _sound(tooth: InvoluteTooth, crack: RootCrack) -> bool:
    """True if every section keeps material (2 % of the root half thickness) with this crack."""
    try:
        limit = _Crack.of(tooth, crack)
    except ValueError:
        return False
    lo, hi = sorted((tooth.phi_root, tooth.phi_tip))
    x, h, _ = tooth.involute_point(np.linspace(lo, hi, 400))
    xi = tooth.xi(x)
    return bool(np.all(h + np.minimum(h, limit(xi)) > 0.02 * tooth.root[1]))


def max_crack_depth_fraction(tooth: InvoluteTooth, angle_rad: float = math.radians(45.0)) -> float:
    """The deepest root crack (fraction of the root thickness) the tooth takes before the straight crack at angle_rad
    would leave through the opposite flank or beyond the tip ('tip' limiting line)."""
    lo, hi = 0.0, 0.999
    if _sound(tooth, RootCrack(hi, angle_rad)):
        return hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _sound(tooth, RootCrack(mid, angle_rad)) else (lo, mid)
    return lo

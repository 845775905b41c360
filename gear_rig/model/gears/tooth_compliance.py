"""Compliance of one involute tooth along the path of contact by the potential-energy method, per unit face width.

Model (Yang & Lin 1987; Tian 2004, Univ. of Alberta MSc thesis; Wu, Zuo & Parey 2008, JSV 313): the tooth is a
non-uniform cantilever along its centre line (coordinate X from the gear centre). The tooth force F acts along
the line of action at the contact point (X_P, h_P) and makes the load angle alpha_m with the perpendicular to
the centre line (alpha_m = roll angle - psi_b: the line of action crosses the centre line at r_b / cos(alpha_m)).
Its parts F_b = F cos(alpha_m) (bending, shear) and F_a = F sin(alpha_m) (compression) store
  U_b = int M^2 / (2 E I) dX,  M = F_b (X_P - X) - F_a h_P,   U_s = int 1.2 F_b^2 / (2 G A) dX,
  U_a = int F_a^2 / (2 E A) dX,
with A = t L, I = t^3 L / 12 for the section thickness t(X) and face width L, so (U = F^2 / (2 k)):
  1/k_b = int 12 [(X_P - X) cos(alpha_m) - h_P sin(alpha_m)]^2 / (E t^3 L) dX,
  1/k_s = int 1.2 cos^2(alpha_m) / (G t L) dX,   1/k_a = int sin^2(alpha_m) / (E t L) dX,
from the root section X_root to X_P. Plane stress (E, as the references); G = E / (2 (1 + nu)).

Tooth shape: the exact transverse involute (half thickness h = r sin(psi), X = r cos(psi), psi(r) = psi_b -
inv(alpha_r)) from the base circle or the root circle, whichever is larger, to the tip. When the root circle is
BELOW the base circle (few teeth) the flank continues from the base circle to the root circle as a straight line
parallel to the centre line (constant half thickness r_b sin(psi_b)), the treatment of Chen & Shao 2011 and Wan
et al. 2014; when it is ABOVE the base circle (many teeth) the cantilever starts at the root circle on the
involute (Wan et al. 2014). The trochoidal fillet itself is not modelled; its compliance is in the foundation term.

Fillet-foundation (gear body) compliance, Sainsot, Velex & Duverger 2004 (J. Mech. Des. 126, 748-752):
  1/k_f = cos^2(alpha_m) / (E L) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2(alpha_m))],
u_f = r_b / cos(alpha_m) - r_f (from the root circle to where the load line crosses the centre line),
S_f = 2 r_f theta_f (the tooth's root arc), and each of L*, M*, P*, Q* is
  X*(h_f, theta_f) = A / theta_f^2 + B h_f^2 + C h_f / theta_f + D / theta_f + E h_f + F,  h_f = r_f / r_int,
with their published coefficients (table below, also in Chaari et al. 2009 and Ma et al. 2014). The fit covers
1.4 <= h_f <= 7 and 0.01 <= theta_f <= 0.12 rad. In their finite-element basis the body is clamped at the bore,
so the B h_f^2 term is essentially the torsion of the web between bore and teeth: a small bore (large h_f) is
MORE compliant. h_f is clamped to the fitted range; the bore is the pair's (`PairGeometry.bore_radius_m`) unless
given; None means a pinion cut on its shaft (the shaft surface just under the teeth, h_f at the fit's lower end 1.4).

Root crack (Tian 2004; Wu et al. 2008; Chen & Shao 2011; Mohammed, Rantatalo & Aidanpaa 2013): a straight crack
from the loaded (tension) side of the root section, at the angle nu to the centre line, to the depth
depth_fraction x (root thickness), i.e. its tip is at half height h_q = h_root (1 - 2 depth_fraction). The part
of each section beyond the crack carries no stress: below the crack tip the crack line itself bounds the loaded
side; above it a limiting line does: 'tip' (default; Mohammed et al. 2013) a straight line from the crack tip to
the loaded-side tip corner, or 'parallel' (Tian; Wu et al.; Chen & Shao) a line parallel to the centre line at
h_q. So t(X) = h(X) + min(h(X), y_limit(X)). The crack leaves the Hertzian and foundation terms unchanged, the
neutral-axis shift of the reduced section is neglected (as in those references), and the depth is uniform over
the cracked part of the face width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from gear_rig.model.gears.geometry import PairGeometry, involute

# Sainsot, Velex & Duverger (2004), Table 1: rows L*, M*, P*, Q*; columns A, B, C, D, E, F.
SAINSOT_COEFFICIENTS = np.array([
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
])
SAINSOT_HF_RANGE = (1.4, 7.0)
CRACK_LIMITING_LINES = ("tip", "parallel")


@dataclass(frozen=True)
class Material:
    """Isotropic elastic material of both gears (the default is the rig's steel)."""

    youngs_modulus_pa: float = 2.07e11
    poisson_ratio: float = 0.3

    def __post_init__(self):
        if not (math.isfinite(self.youngs_modulus_pa) and self.youngs_modulus_pa > 0):
            raise ValueError(f"youngs_modulus_pa must be > 0, got {self.youngs_modulus_pa!r}")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"poisson_ratio must be in (-1, 0.5), got {self.poisson_ratio!r}")

    @property
    def shear_modulus_pa(self) -> float:
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))


STEEL = Material()


@dataclass(frozen=True)
class RootCrack:
    """A root crack on one tooth. depth_fraction: depth across the tooth as a fraction of the root thickness
    (0 = healthy, 0.5 = to the centre line, < 1); angle_rad: angle nu between crack and centre line;
    width_fraction: the cracked part of the face width, from the face end w = 0 (1 = through the whole face);
    limiting_line: 'tip' or 'parallel' (see the module docstring)."""

    depth_fraction: float
    angle_rad: float = math.radians(45.0)
    width_fraction: float = 1.0
    limiting_line: str = "tip"

    def __post_init__(self):
        if not 0.0 <= self.depth_fraction < 1.0:
            raise ValueError(f"RootCrack.depth_fraction must be in [0, 1), got {self.depth_fraction!r}")
        if not 0.0 < self.angle_rad < math.pi / 2:
            raise ValueError(f"RootCrack.angle_rad must be in (0, pi/2), got {self.angle_rad!r}")
        if not 0.0 < self.width_fraction <= 1.0:
            raise ValueError(f"RootCrack.width_fraction must be in (0, 1], got {self.width_fraction!r}")
        if self.limiting_line not in CRACK_LIMITING_LINES:
            raise ValueError(f"RootCrack.limiting_line must be one of {CRACK_LIMITING_LINES}, "
                             f"got {self.limiting_line!r}")
        if self.limiting_line == "parallel" and self.depth_fraction > 0.5:
            raise ValueError(f"RootCrack.depth_fraction {self.depth_fraction!r} > 0.5 passes the centre line, where "
                             f"the 'parallel' limiting line cuts the tooth tip off; use limiting_line='tip'")


@dataclass(frozen=True)
class ToothCompliance:
    """Compliances per unit face width (m^2/N: 1/k = value / L) of one tooth at the requested path positions."""

    bending: np.ndarray
    shear: np.ndarray
    axial: np.ndarray
    foundation: np.ndarray

    @property
    def tooth(self) -> np.ndarray:
        return self.bending + self.shear + self.axial

    @property
    def total(self) -> np.ndarray:
        return self.tooth + self.foundation


def hertz_compliance_per_width(material: Material = STEEL) -> float:
    """Yang & Sun 1985: 1/k_h = 4 (1 - nu^2) / (pi E L), both teeth of one material (m^2/N per unit width)."""
    return 4.0 * (1.0 - material.poisson_ratio ** 2) / (math.pi * material.youngs_modulus_pa)


class _ToothShape:
    """One gear's transverse tooth in centre-line coordinates (X from the gear centre, h the half thickness)."""

    def __init__(self, pair: PairGeometry, gear: int):
        self.rb = pair.base_radius_m(gear)
        self.rf = pair.root_radius_m(gear)
        self.ra = pair.tip_radius_m(gear)
        self.psi_b = pair.half_tooth_angle_at_base_rad(gear)
        self.z = pair.teeth_1 if gear == 1 else pair.teeth_2
        self.straight = self.rf < self.rb
        self.phi_low = 0.0 if self.straight else math.acos(self.rb / self.rf)
        self.phi_tip = math.acos(self.rb / self.ra)
        if self.straight:
            self.h_root = self.rb * math.sin(self.psi_b)
            self.x_root = math.sqrt(self.rf ** 2 - self.h_root ** 2)
            self.x_base = self.rb * math.cos(self.psi_b)
            self.theta_f = math.asin(self.h_root / self.rf)
        else:
            x, h, _ = self.involute(np.array(self.phi_low))
            self.x_root, self.h_root, self.x_base = float(x), float(h), float(x)
            self.theta_f = self.psi_b - float(involute(self.phi_low))
        x, h, _ = self.involute(np.array(self.phi_tip))
        self.x_tip, self.h_tip = float(x), float(h)

    def involute(self, phi):
        """(X, h, dX/dphi) of the flank point whose pressure angle is phi."""
        r = self.rb / np.cos(phi)
        psi = self.psi_b - (np.tan(phi) - phi)
        x, h = r * np.cos(psi), r * np.sin(psi)
        dx = self.rb / np.cos(phi) * np.tan(phi) * (np.cos(psi) + np.tan(phi) * np.sin(psi))
        return x, h, dx

    def phi_at_x(self, x_m: float) -> float:
        """Pressure angle of the involute point at centre-line coordinate X (X on the involute part)."""
        return scipy.optimize.brentq(lambda p: float(self.involute(np.array(p))[0]) - x_m,
                                     self.phi_low, self.phi_tip, xtol=1e-14)

    def phi_at_h(self, h_m: float) -> float:
        return scipy.optimize.brentq(lambda p: float(self.involute(np.array(p))[1]) - h_m,
                                     self.phi_low, self.phi_tip, xtol=1e-14)


class _CrackLimit:
    """The loaded-side boundary y_limit(X) of a cracked tooth's sections (module docstring)."""

    def __init__(self, shape: _ToothShape, crack: RootCrack, check: bool = True):
        depth = 2.0 * crack.depth_fraction * shape.h_root
        self.length_m = depth / math.sin(crack.angle_rad)
        self.tan_nu = math.tan(crack.angle_rad)
        self.x0, self.h0 = shape.x_root, shape.h_root
        self.xq = shape.x_root + self.length_m * math.cos(crack.angle_rad)
        self.hq = shape.h_root - depth
        self.kind = crack.limiting_line
        self.slope = (shape.h_tip - self.hq) / (shape.x_tip - self.xq) if shape.x_tip > self.xq else 0.0
        if check and not _sound(shape, self):
            raise ValueError(f"RootCrack depth_fraction {crack.depth_fraction!r} at "
                             f"{math.degrees(crack.angle_rad):.1f} deg cuts through this tooth (z = {shape.z}): "
                             f"the crack would leave through the opposite flank; see max_crack_depth_fraction")

    def __call__(self, x):
        line = self.h0 - (x - self.x0) * self.tan_nu
        above = self.hq + self.slope * (x - self.xq) if self.kind == "tip" else np.full_like(x, self.hq)
        return np.where(x < self.xq, line, above)


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(n)
    return (t + 1.0) / 2.0, w / 2.0


def _beam_terms(x, h_sec_thickness, dx, xp, hp, alpha, material):
    """Integrand values (per unit width) of bending, shear and axial compliance at nodes x (shape [..., n])."""
    e, g = material.youngs_modulus_pa, material.shear_modulus_pa
    ca, sa = np.cos(alpha)[..., None], np.sin(alpha)[..., None]
    t = h_sec_thickness
    moment = (xp[..., None] - x) * ca - hp[..., None] * sa
    bend = 12.0 * moment ** 2 / (e * t ** 3) * dx
    shear = 1.2 * ca ** 2 / (g * t) * dx
    axial = sa ** 2 / (e * t) * dx
    return bend.sum(-1), shear.sum(-1), axial.sum(-1)


def _thickness(shape, limit, x, h):
    if limit is None:
        return 2.0 * h
    return h + np.minimum(h, limit(x))


def _sound(shape: _ToothShape, limit: _CrackLimit) -> bool:
    """True if every section keeps material (the crack does not leave through the opposite flank or the top)."""
    if limit.xq >= shape.x_tip:
        return False
    phi = np.linspace(shape.phi_low, shape.phi_tip, 400)
    x, h, _ = shape.involute(phi)
    if shape.straight:
        xs = np.linspace(shape.x_root, shape.x_base, 50)
        x, h = np.r_[xs, x], np.r_[np.full(50, shape.h_root), h]
    return bool(np.all(_thickness(shape, limit, x, h) > 0.02 * shape.h_root))


def max_crack_depth_fraction(pair: PairGeometry, gear: int, angle_rad: float = math.radians(45.0),
                             limiting_line: str = "tip") -> float:
    """The deepest RootCrack this tooth takes before a straight crack at angle_rad would leave through the
    opposite flank (sections thinner than 2 % of the root half thickness count as cut through)."""
    shape = _ToothShape(pair, gear)
    lo, hi = 0.0, 0.5 if limiting_line == "parallel" else 0.999
    if _sound(shape, _CrackLimit(shape, RootCrack(hi, angle_rad, 1.0, limiting_line), check=False)):
        return hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        ok = _sound(shape, _CrackLimit(shape, RootCrack(mid, angle_rad, 1.0, limiting_line), check=False))
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


def tooth_compliance_per_width(pair: PairGeometry, gear: int, s, material: Material = STEEL,
                               crack: RootCrack | None = None, bore_radius_m: float | None = None,
                               n_quad: int = 24) -> ToothCompliance:
    """Bending, shear, axial and fillet-foundation compliance of one tooth of `gear` (1 or 2) per unit face width,
    at path positions s (base pitches, 0 <= s <= eps_alpha). n_quad Gauss-Legendre nodes per smooth piece of
    the centre line (the pieces are split where the section's shape changes)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    eps = pair.transverse_contact_ratio
    if np.any(s < -1e-9) or np.any(s > eps + 1e-9):
        raise ValueError(f"path positions must be within [0, eps_alpha = {eps:.4f}], got {s.min():.4g}..{s.max():.4g}")
    shape = _ToothShape(pair, gear)
    limit = None if crack is None or crack.depth_fraction == 0.0 else _CrackLimit(shape, crack)
    roll = pair.roll_length_m(gear, s)
    phi_p = np.arctan(roll / shape.rb)
    xp, hp, _ = shape.involute(phi_p)
    alpha = np.tan(phi_p) - shape.psi_b
    u, w = _gauss(n_quad)
    bend = np.zeros_like(s)
    shear = np.zeros_like(s)
    axial = np.zeros_like(s)

    def add(x, h, dx, weights):
        b, sh, a = _beam_terms(x, _thickness(shape, limit, x, h), dx * weights, xp, hp, alpha, material)
        bend[:] += b
        shear[:] += sh
        axial[:] += a

    # straight part below the base circle (always fully loaded: the contact is on the involute above it)
    if shape.straight:
        cuts = [shape.x_root, shape.x_base]
        if limit is not None and shape.x_root < limit.xq < shape.x_base:
            cuts.insert(1, limit.xq)
        for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
            x = np.broadcast_to(lo + (hi - lo) * u, s.shape + u.shape)
            add(x, np.full_like(x, shape.h_root), np.full_like(x, hi - lo), w)
    # involute part, split at the crack's break points
    breaks = [shape.phi_low]
    if limit is not None:
        if shape.x_base < limit.xq < shape.x_tip:
            breaks.append(shape.phi_at_x(limit.xq))
        if limit.kind == "parallel" and shape.h_tip < limit.hq < shape.h_root:
            breaks.append(shape.phi_at_h(limit.hq))
    breaks = sorted(breaks) + [np.inf]
    for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
        top = np.clip(phi_p, lo, hi)
        span = top - lo
        if not np.any(span > 0):
            continue
        phi = lo + span[:, None] * u
        x, h, dx = shape.involute(phi)
        add(x, h, dx * span[:, None], w)
    foundation = fillet_foundation_compliance_per_width(pair, gear, s, material, bore_radius_m)
    return ToothCompliance(bending=bend, shear=shear, axial=axial, foundation=foundation)


def crack_kink_path_positions(pair: PairGeometry, gear: int, crack: RootCrack | None) -> list[float]:
    """Path positions (base pitches, inside (0, eps_alpha)) where the cracked tooth's compliance has a kink: the
    contact passes a corner of the reduced section (the crack tip, or where 'parallel' meets the flank)."""
    if crack is None or crack.depth_fraction == 0.0:
        return []
    shape = _ToothShape(pair, gear)
    limit = _CrackLimit(shape, crack)
    phis = []
    if shape.x_base < limit.xq < shape.x_tip:
        phis.append(shape.phi_at_x(limit.xq))
    if limit.kind == "parallel" and shape.h_tip < limit.hq < shape.h_root:
        phis.append(shape.phi_at_h(limit.hq))
    eps = pair.transverse_contact_ratio
    lo = float(pair.roll_length_m(gear, 0.0 if gear == 1 else eps))
    out = []
    for phi in phis:
        s = (shape.rb * math.tan(phi) - lo) / pair.transverse_base_pitch_m
        s = s if gear == 1 else eps - s
        if 1e-9 < s < eps - 1e-9:
            out.append(s)
    return sorted(out)


def fillet_foundation_compliance_per_width(pair: PairGeometry, gear: int, s, material: Material = STEEL,
                                           bore_radius_m: float | None = None) -> np.ndarray:
    """Sainsot et al. 2004 gear-body compliance per unit face width (m^2/N) at path positions s; bore_radius_m None =
    the pair's own bore for that gear."""
    shape = _ToothShape(pair, gear)
    if bore_radius_m is None:
        bore_radius_m = pair.bore_radius_m(gear)
    if bore_radius_m is None:
        hf = SAINSOT_HF_RANGE[0]
    else:
        if not (math.isfinite(bore_radius_m) and 0.0 < bore_radius_m < shape.rf):
            raise ValueError(f"bore_radius_m of gear {gear} must be in (0, root radius {shape.rf:.6g} m), "
                             f"got {bore_radius_m!r}")
        hf = min(max(shape.rf / bore_radius_m, SAINSOT_HF_RANGE[0]), SAINSOT_HF_RANGE[1])
    th = shape.theta_f
    basis = np.array([1.0 / th ** 2, hf ** 2, hf / th, 1.0 / th, hf, 1.0])
    l_, m_, p_, q_ = SAINSOT_COEFFICIENTS @ basis
    roll = pair.roll_length_m(gear, np.asarray(s, dtype=float))
    alpha = roll / shape.rb - shape.psi_b
    uf = shape.rb / np.cos(alpha) - shape.rf
    ratio = uf / (2.0 * shape.rf * th)
    return np.cos(alpha) ** 2 / material.youngs_modulus_pa * (
        l_ * ratio ** 2 + m_ * ratio + p_ * (1.0 + q_ * np.tan(alpha) ** 2))

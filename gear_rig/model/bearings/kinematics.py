"""Rolling-element bearing geometry and the kinematic defect frequencies of a localized defect.

Rolling without slip, outer race fixed, inner race turning at the shaft rate f_r (Harris & Kotzalas, Rolling
Bearing Analysis, 5th ed., ch. 7; Randall & Antoni 2011, MSSP 25, 485-520, eqs. 1-4), with n elements of
diameter d on the pitch diameter D at contact angle phi, gamma = d cos(phi) / D:
  FTF  = f_r / 2 (1 - gamma)             cage (fundamental train) frequency
  BPFO = n f_r / 2 (1 - gamma)           an outer-race defect meets an element
  BPFI = n f_r / 2 (1 + gamma)           an inner-race defect meets an element
  BSF  = D f_r / (2 d) (1 - gamma^2)     ball (element) spin frequency relative to the cage
A defect on a rolling element touches the inner and the outer race once each per spin revolution, so it
impacts at 2 x BSF (Randall & Antoni: the spectrum often shows BSF's even harmonics strongest); it moves with
the cage through the load zone, so its impacts are modulated at FTF. An inner-race defect turns with the shaft
through the (fixed) load zone: its impacts are modulated at the shaft rate 1 x. An outer-race defect sits in
the load zone: no modulation. Real bearings slip 1-2 % (the engine adds that). All rates here are per unit shaft
rate (Hz per Hz of inner-race rotation). For a tapered-roller bearing use the mean roller diameter and the
contact angle of the rolling path (the cup angle), which these formulas take as the single contact angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

DEFECT_KINDS = ("outer", "inner", "ball", "cage")
ELEMENT_KINDS = ("ball", "roller")


@dataclass(frozen=True)
class BearingGeometry:
    """Geometry of a rolling-element bearing (SI). roller_length_m: effective roller length (rollers only);
    groove curvature factors f = groove radius / ball diameter (balls only; 0.52 is typical); quality_class: its
    ISO 492 tolerance class, which sets the waviness and roughness a healthy bearing emits
    (`gear_rig.model.bearings.quality`)."""

    n_elements: int
    element_diameter_m: float
    pitch_diameter_m: float
    contact_angle_rad: float = 0.0
    element_kind: str = "ball"
    radial_clearance_m: float = 0.0
    roller_length_m: float | None = None
    inner_groove_curvature: float = 0.52
    outer_groove_curvature: float = 0.52
    quality_class: str = "normal"

    def __post_init__(self):
        n = self.n_elements
        if isinstance(n, bool) or not isinstance(n, int) or n < 3:
            raise ValueError(f"n_elements must be an integer >= 3, got {n!r}")
        if not (math.isfinite(self.element_diameter_m) and self.element_diameter_m > 0):
            raise ValueError(f"element_diameter_m must be > 0, got {self.element_diameter_m!r}")
        if not (math.isfinite(self.pitch_diameter_m) and self.pitch_diameter_m > self.element_diameter_m):
            raise ValueError(f"pitch_diameter_m must exceed element_diameter_m ({self.element_diameter_m!r}), "
                             f"got {self.pitch_diameter_m!r}")
        if not 0.0 <= self.contact_angle_rad <= math.pi / 2:
            raise ValueError(f"contact_angle_rad must be in [0, pi/2], got {self.contact_angle_rad!r}")
        if self.element_kind not in ELEMENT_KINDS:
            raise ValueError(f"element_kind must be one of {ELEMENT_KINDS}, got {self.element_kind!r}")
        if not (math.isfinite(self.radial_clearance_m) and self.radial_clearance_m >= 0):
            raise ValueError(f"radial_clearance_m must be >= 0, got {self.radial_clearance_m!r}")
        if self.element_kind == "roller":
            if self.roller_length_m is None or not self.roller_length_m > 0:
                raise ValueError(f"roller_length_m must be > 0 for a roller bearing, got {self.roller_length_m!r}")
        for name in ("inner_groove_curvature", "outer_groove_curvature"):
            if not 0.5 < getattr(self, name) < 1.0:
                raise ValueError(f"{name} must be in (0.5, 1) (groove radius / ball diameter), "
                                 f"got {getattr(self, name)!r}")
        from gear_rig.model.bearings.quality import QUALITY_CLASSES
        if self.quality_class not in QUALITY_CLASSES:
            raise ValueError(f"quality_class must be one of {', '.join(QUALITY_CLASSES)}, got {self.quality_class!r}")
        if n * self.element_diameter_m > math.pi * self.pitch_diameter_m:
            raise ValueError(f"{n} elements of diameter {self.element_diameter_m!r} m do not fit on the pitch circle "
                             f"of diameter {self.pitch_diameter_m!r} m")

    @property
    def gamma(self) -> float:
        """d cos(phi) / D."""
        return self.element_diameter_m * math.cos(self.contact_angle_rad) / self.pitch_diameter_m


@dataclass(frozen=True)
class DefectFrequencies:
    """Kinematic frequencies per unit shaft rate (outer race fixed)."""

    ftf: float
    bpfo: float
    bpfi: float
    bsf: float

    @property
    def ball_defect_rate(self) -> float:
        """A rolling-element defect impacts both races once per spin revolution: 2 x BSF."""
        return 2.0 * self.bsf


@dataclass(frozen=True)
class DefectRate:
    """Impact rate and amplitude-modulation rate of one defect kind, per unit shaft rate (0 = no modulation)."""

    kind: str
    impact_rate: float
    modulation_rate: float


def defect_frequencies(geometry: BearingGeometry) -> DefectFrequencies:
    g = geometry.gamma
    n = geometry.n_elements
    ratio = geometry.pitch_diameter_m / geometry.element_diameter_m
    return DefectFrequencies(ftf=0.5 * (1.0 - g), bpfo=0.5 * n * (1.0 - g), bpfi=0.5 * n * (1.0 + g),
                             bsf=0.5 * ratio * (1.0 - g * g))


def defect_rates(kind: str, geometry: BearingGeometry) -> DefectRate:
    """Impacts per shaft revolution of a localized defect of `kind` ('outer', 'inner', 'ball', 'cage'), and the
    rate of the load-zone modulation of their amplitude. A cage defect (a broken cage) gives FTF, unmodulated."""
    if kind not in DEFECT_KINDS:
        raise ValueError(f"defect kind must be one of {DEFECT_KINDS}, got {kind!r}")
    f = defect_frequencies(geometry)
    return {"outer": DefectRate("outer", f.bpfo, 0.0), "inner": DefectRate("inner", f.bpfi, 1.0),
            "ball": DefectRate("ball", f.ball_defect_rate, f.ftf), "cage": DefectRate("cage", f.ftf, 0.0)}[kind]

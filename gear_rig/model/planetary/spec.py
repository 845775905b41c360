"""Typed, frozen description of a planetary stage (one item of the rig file's `planetary_stages:`), in SI units.

A stage is a sun, N planets on a carrier, and a ring (docs/planetary.md). Each central member (sun, ring, carrier)
either rides on a shaft node (it turns with that shaft; its DOFs are the node's) or is fixed to the housing (its own
six DOFs on a support spring to a housing point, or to ground when the housing is rigid). Exactly one member is
fixed; which of the other two is the input follows from the drive (the one nearer the input shaft).

Every 6-vector here is ordered [x, y, z, theta_x, theta_y, theta_z] (N/m, N m/rad; N s/m, N m s/rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ROLES = ("sun", "ring", "carrier")
MESH_KINDS = ("sun", "ring")   # a planet mesh is with the sun or with the ring


@dataclass(frozen=True)
class Support:
    """Stiffness and damping of a fixed member to its housing point (or ground), diagonal, in the rig axes."""

    stiffness: tuple[float, float, float, float, float, float]
    damping: tuple[float, float, float, float, float, float] = (0.0,) * 6


@dataclass(frozen=True)
class CentralMember:
    """Sun, ring or carrier. `shaft`/`node` when it turns with a shaft; `support` (and `housing_point`) when fixed.

    mass_kg, polar and diametral inertia: of the member alone (a gear body, a ring rim, a carrier with its pins).
    teeth: the sun's or the ring's tooth count (0 for the carrier)."""

    role: str
    teeth: int
    mass_kg: float
    polar_inertia_kg_m2: float
    diametral_inertia_kg_m2: float
    shaft: str | None = None
    node: int | None = None
    support: Support | None = None
    housing_point: str | None = None

    @property
    def fixed(self) -> bool:
        return self.shaft is None


@dataclass(frozen=True)
class PlanetBearing:
    """The bearing of each planet on its carrier pin (Lin & Parker's k_p, with the axial and tilt stiffness of
    Eritenel & Parker's three-dimensional model): isotropic in the transverse plane, no torsional restraint."""

    radial_n_per_m: float
    axial_n_per_m: float
    tilt_n_m_per_rad: float
    radial_damping_n_s_per_m: float = 0.0
    axial_damping_n_s_per_m: float = 0.0
    tilt_damping_n_m_s_per_rad: float = 0.0
    rolling_elements: object | None = None   # gear_rig.model.bearings.kinematics.BearingGeometry (defects), or None


@dataclass(frozen=True)
class StageMeshSpec:
    """Mean stiffness (model units: along the element's line of action, as a parallel mesh) and damping of every
    sun-planet or every ring-planet mesh. from_geometry: the stiffness was computed from the tooth geometry.
    In the engine (as a parallel mesh's keys): mesh_model 'contact' (tooth contact per sample) or 'linear' (the mean
    stiffness only); tooth_stiffness 'potential_energy' (the pair's stiffness along the path) or 'constant';
    backlash_m along the line of action, None = the recommended minimum for the centre distance and module."""

    stiffness_n_per_m: float
    damping_n_s_per_m: float = 0.0
    from_geometry: bool = False
    mesh_model: str = "contact"
    tooth_stiffness: str = "potential_energy"
    backlash_m: float | None = None


@dataclass(frozen=True)
class Planets:
    count: int
    teeth: int
    angles_rad: tuple[float, ...]          # planet n's centre at angle psi_n in the carrier frame, from x
    mass_kg: float
    polar_inertia_kg_m2: float
    diametral_inertia_kg_m2: float
    bearing: PlanetBearing
    bore_diameter_m: float | None = None   # the planet body's bore (None: mass and inertias given)

    @property
    def equally_spaced(self) -> bool:
        step = 2.0 * math.pi / self.count
        return all(abs(math.remainder(a - self.angles_rad[0] - k * step, 2.0 * math.pi)) < 1e-9
                   for k, a in enumerate(self.angles_rad))


WINDOWS = ("hann", "rectangular", "tukey")


@dataclass(frozen=True)
class RingSensor:
    """An accelerometer position on a fixed ring's outside (docs/planetary.md, "The transfer path"): `name` (a sensor
    location), its angle about the stage axis in the rig axes (rad, from x) and the housing point whose motion it
    shares (None: the ring body's own translation)."""

    name: str
    angle_rad: float
    housing_point: str | None = None


@dataclass(frozen=True)
class TransferPath:
    """How a ring sensor sees each ring-planet mesh (McFadden & Smith 1985; Inalpolat & Kahraman 2009): the mesh's
    dynamic force through the window w(angular distance of the planet from the sensor) of shape `window` and full
    width width_rad, divided by local_mass_kg (None: the mass of the ring's arc under the window), along the sensor's
    radial direction."""

    window: str = "hann"
    width_rad: float = math.pi
    local_mass_kg: float | None = None


@dataclass(frozen=True)
class PlanetaryStage:
    """A planetary (epicyclic) stage. Tooth geometry (ISO 53 basic rack, standard teeth: no profile shift, so the
    ring has Z_s + 2 Z_p teeth and both meshes work at the reference pitch circles) is common to the three gears:
    normal module, normal pressure angle, reference helix angle; sun_hand is the sun's hand ('left', 'right', or
    'spur' exactly when the helix angle is 0); the planets have the other hand and the ring the planets' hand."""

    name: str
    sun: CentralMember
    ring: CentralMember
    carrier: CentralMember
    planets: Planets
    normal_module_m: float
    normal_pressure_angle_rad: float
    helix_angle_rad: float
    sun_hand: str
    face_width_m: float
    sun_planet: StageMeshSpec
    ring_planet: StageMeshSpec
    addendum_coefficient: float = 1.0
    dedendum_coefficient: float = 1.25
    root_radius_coefficient: float = 0.38
    accuracy_grade: int | None = None
    ring_addendum_coefficient: float | None = None   # None: addendum_coefficient (a shortened ring tip is common)
    material: object | None = None                   # the rig file's material of the gears (tooth stiffness)
    ring_sensors: tuple[RingSensor, ...] = ()
    transfer_path: TransferPath = TransferPath()

    @property
    def ring_addendum(self) -> float:
        return self.addendum_coefficient if self.ring_addendum_coefficient is None else self.ring_addendum_coefficient

    def member(self, role: str) -> CentralMember:
        return {"sun": self.sun, "ring": self.ring, "carrier": self.carrier}[role]

    @property
    def members(self) -> tuple[CentralMember, CentralMember, CentralMember]:
        return self.sun, self.ring, self.carrier

    @property
    def fixed_member(self) -> str:
        return next(m.role for m in self.members if m.fixed)

    @property
    def transverse_module_m(self) -> float:
        return self.normal_module_m / math.cos(self.helix_angle_rad)

    @property
    def transverse_pressure_angle_rad(self) -> float:
        return math.atan(math.tan(self.normal_pressure_angle_rad) / math.cos(self.helix_angle_rad))

    def pitch_radius_m(self, teeth: int) -> float:
        return teeth * self.transverse_module_m / 2.0

    def base_radius_m(self, teeth: int) -> float:
        return self.pitch_radius_m(teeth) * math.cos(self.transverse_pressure_angle_rad)

    @property
    def carrier_radius_m(self) -> float:
        """Centre distance of sun and planet (= ring and planet): the planets' pin circle radius."""
        return self.pitch_radius_m(self.sun.teeth) + self.pitch_radius_m(self.planets.teeth)

    @property
    def planet_hand(self) -> str:
        return {"left": "right", "right": "left"}.get(self.sun_hand, "spur")

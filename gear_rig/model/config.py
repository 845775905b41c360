"""Typed, frozen description of a rig (what a rig YAML file holds), in SI units.

Angles are radians here (the YAML gives degrees, keys ending in ``_deg``). The YAML layout is documented
in ``config/three_shaft_rig.yaml``; `gear_rig.model.config_load` turns a file into a `RigConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from gear_rig.model.bearings.kinematics import BearingGeometry
from gear_rig.model.housing.spec import Housing, RigidHousing
from gear_rig.model.planetary.spec import PlanetaryStage


@dataclass(frozen=True)
class Material:
    name: str
    youngs_modulus_pa: float
    shear_modulus_pa: float
    density_kg_per_m3: float


@dataclass(frozen=True)
class ShaftSegment:
    """A uniform stretch of shaft, split into `elements` equal Timoshenko elements."""

    length_m: float
    outer_diameter_m: float
    inner_diameter_m: float
    elements: int


@dataclass(frozen=True)
class Shaft:
    """A straight shaft along its local z axis; nodes are numbered 0..n_nodes-1 from z = 0."""

    name: str
    material: Material
    segments: tuple[ShaftSegment, ...]
    shear: bool = True
    rotary_inertia: bool = True

    @property
    def n_elements(self) -> int:
        return sum(s.elements for s in self.segments)

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    def node_z_m(self) -> tuple[float, ...]:
        z = [0.0]
        for seg in self.segments:
            start, step = z[-1], seg.length_m / seg.elements
            z.extend(start + step * (k + 1) for k in range(seg.elements))
        return tuple(z)

    def outer_diameter_at_node_m(self, node: int) -> float:
        """The larger outer diameter of the elements meeting at `node`."""
        diameters, first = [], 0
        for seg in self.segments:
            if first <= node <= first + seg.elements:
                diameters.append(seg.outer_diameter_m)
            first += seg.elements
        return max(diameters)


@dataclass(frozen=True)
class Disk:
    """A rigid body on a shaft node: mass, inertias and mass eccentricity (unbalance)."""

    name: str
    shaft: str
    node: int
    mass_kg: float
    polar_inertia_kg_m2: float
    diametral_inertia_kg_m2: float
    eccentricity_m: float = 0.0
    eccentricity_phase_rad: float = 0.0


@dataclass(frozen=True)
class TEHarmonic:
    """One harmonic of the static transmission error: amplitude (0-peak) along the line of action."""

    order: int
    amplitude_m: float
    phase_rad: float


@dataclass(frozen=True)
class Gear(Disk):
    """A rigid helical (or spur) gear. `hand` is 'left', 'right' (or 'spur' when the helix angle is 0).
    `face_width_m` is None when the file gives mass and inertias instead.

    Tooth geometry (ISO 21771 / ISO 53 basic rack, as multiples of the normal module): addendum, dedendum and root
    radius coefficients, profile shift. accuracy_grade: ISO 1328-1:2013 flank tolerance class (1 finest .. 11) from
    which the engine draws this gear's tooth errors; None = geometrically perfect teeth. bore_diameter_m: the gear
    body's bore (the shaft's diameter at its node unless the file gives one): its mass and the fillet-foundation term
    of the tooth stiffness (gear_rig.model.gears.pair.body_options)."""

    teeth: int = 1
    normal_module_m: float = 0.0
    face_width_m: float | None = None
    normal_pressure_angle_rad: float = math.radians(20.0)
    helix_angle_rad: float = 0.0
    hand: str = "spur"
    addendum_coefficient: float = 1.0
    dedendum_coefficient: float = 1.25
    root_radius_coefficient: float = 0.38
    profile_shift: float = 0.0
    accuracy_grade: int | None = None
    bore_diameter_m: float | None = None

    @property
    def transverse_pressure_angle_rad(self) -> float:
        return math.atan(math.tan(self.normal_pressure_angle_rad) / math.cos(self.helix_angle_rad))

    @property
    def pitch_radius_m(self) -> float:
        return self.teeth * self.normal_module_m / (2.0 * math.cos(self.helix_angle_rad))

    @property
    def base_radius_m(self) -> float:
        """Transverse base radius: the tooth force acts tangent to the base circle."""
        return self.pitch_radius_m * math.cos(self.transverse_pressure_angle_rad)


@dataclass(frozen=True)
class Bearing:
    """Linear bearing between a shaft node and the ground or, in a rig with a housing, the housing point
    `housing_point` (N/m, N m/rad, N s/m); see docs/housing.md.

    rolling_elements: the rolling-element geometry (element count, element and pitch diameters, contact angle,
    element kind, radial clearance; `gear_rig.model.bearings.kinematics.BearingGeometry`), or None for a plain linear
    bearing. The geometry gives the defect frequencies and the load zone (docs/bearing-defects.md); the linear
    stiffness above stays the bearing's mean stiffness either way."""

    name: str
    shaft: str
    node: int
    kxx_n_per_m: float
    kyy_n_per_m: float
    kzz_n_per_m: float = 0.0
    kxy_n_per_m: float = 0.0
    kyx_n_per_m: float = 0.0
    ktx_n_m_per_rad: float = 0.0
    kty_n_m_per_rad: float = 0.0
    cxx_n_s_per_m: float = 0.0
    cyy_n_s_per_m: float = 0.0
    czz_n_s_per_m: float = 0.0
    cxy_n_s_per_m: float = 0.0
    cyx_n_s_per_m: float = 0.0
    rolling_elements: BearingGeometry | None = None
    housing_point: str | None = None


@dataclass(frozen=True)
class Mesh:
    """A helical gear mesh between two gears on different shafts.

    `azimuth_rad` is the angle, counter-clockwise from the x axis, of the centre line from gear_a's
    centre to gear_b's. `stiffness_ratio_pp` is the peak-to-peak mesh-stiffness fluctuation as a
    fraction of the mean; it makes the loaded transmission error (mean mesh force x compliance change) of a
    linear mesh. `element` selects the mesh element: 'consistent' (default: lever arms at the pitch point, so rigid
    motions strain nothing) or 'paper' (the seed's eq. 17; see `gear_rig.model.elements.mesh`).

    Contact (gear_rig/engine/mesh/contact.py): mesh_model 'contact' solves the tooth contact per sample (time-varying
    mesh stiffness from the tooth geometry, tooth errors, damage, separation and back-flank contact across the
    backlash); 'linear' is the constant-stiffness mesh with displacement excitation (the seed's model).
    tooth_stiffness: the single-pair stiffness model along the path of contact, 'potential_energy' or 'constant'
    (no fluctuation). stiffness_from_geometry: the mesh stiffness (modal analysis, and the mean of the
    time-varying stiffness) is the potential-energy model's own mean instead of stiffness_n_per_m.
    backlash_m: normal backlash along the line of action (m); None = the recommended minimum for the centre
    distance and module. hunting_tooth: the tooth counts must have no common factor (checked when read), so every
    tooth of one gear meets every tooth of the other (`gear_rig.model.geartrain.tooth_pairing`)."""

    name: str
    gear_a: str
    gear_b: str
    stiffness_n_per_m: float
    damping_n_s_per_m: float
    azimuth_rad: float
    transmission_error: tuple[TEHarmonic, ...] = ()
    stiffness_ratio_pp: float = 0.0
    element: str = "consistent"
    mesh_model: str = "contact"
    tooth_stiffness: str = "potential_energy"
    stiffness_from_geometry: bool = False
    backlash_m: float | None = None
    hunting_tooth: bool = False


@dataclass(frozen=True)
class TorqueHarmonic:
    """One periodic torque term A cos(order x angle + phase): `order` (an integer) per revolution of the shaft it
    refers to (the motor rotor for ripple, the load shaft for load terms), amplitude 0-peak (N m)."""

    order: int
    amplitude_n_m: float
    phase_rad: float = 0.0


@dataclass(frozen=True)
class Motor:
    """The motor of a `kind: motor` drive: a rotor inertia on a torsional coupling to node `node` of the input shaft
    (None: the engine's motor node), and its torque ripple over the rotor angle (gear_rig/engine/drive/signals.py)."""

    rotor_inertia_kg_m2: float
    coupling_stiffness_n_m_per_rad: float
    coupling_damping_n_m_s_per_rad: float = 0.0
    node: int | None = None
    ripple: tuple[TorqueHarmonic, ...] = ()


@dataclass(frozen=True)
class Load:
    """The load of a `kind: motor` drive: an inertia on a torsional coupling to `shaft` at `node` (None: the engine's
    load shaft and node). Its torque is the load command plus a seeded band-limited random fluctuation
    (fluctuation_rms_n_m over fluctuation_bandwidth_hz) plus `harmonics` at orders of the load shaft."""

    inertia_kg_m2: float
    coupling_stiffness_n_m_per_rad: float
    coupling_damping_n_m_s_per_rad: float = 0.0
    shaft: str | None = None
    node: int | None = None
    fluctuation_rms_n_m: float = 0.0
    fluctuation_bandwidth_hz: float | None = None
    harmonics: tuple[TorqueHarmonic, ...] = ()


@dataclass(frozen=True)
class SpeedController:
    """The digital PI speed controller (gear_rig/engine/drive/controller.py). Gains given directly, or (when they are
    None) from bandwidth_hz and damping_ratio for the rigid loop J s^2 + Kp s + Ki: Kp = 2 zeta w_n J,
    Ki = w_n^2 J with w_n = 2 pi bandwidth_hz and J the train's total inertia at the input shaft.
    rate_limit_rad_s2 None: the set-point follows the command without a rate limit. sample_divisor: the controller
    runs every that many engine samples. encoder: the encoder whose speed estimate it reads (None: the motor rotor's
    speed, exactly)."""

    torque_limit_n_m: float
    proportional_gain_n_m_s_per_rad: float | None = None
    integral_gain_n_m_per_rad: float | None = None
    bandwidth_hz: float | None = None
    damping_ratio: float | None = None
    speed_filter_time_constant_s: float = 0.0
    rate_limit_rad_s2: float | None = None
    sample_divisor: int = 1
    encoder: str | None = None


@dataclass(frozen=True)
class Encoder:
    """An incremental encoder (gear_rig/engine/sensors/encoders.py). location: 'motor' or 'load' (the drive's rotor or
    load inertia), or a shaft node given as 'shaft:node', a bearing or a rigid-body name; `shaft` and `node` hold the
    resolved shaft node (None for 'motor' / 'load'). lines_per_rev 1 is a once-per-revolution tachometer.
    Errors: line_error_rms_rad (seeded, per line), eccentric mounting eccentricity_m on radius_m at
    eccentricity_phase_rad, edge time jitter jitter_rms_s; time stamps quantised at counter_clock_hz (None: exact).
    rise_time_s: of the pulse channels' edges (None: two sample periods). speed_window_s: the M/T speed estimate's
    window (0: the last edge interval)."""

    name: str
    location: str
    lines_per_rev: int
    shaft: str | None = None
    node: int | None = None
    index: bool = True
    line_error_rms_rad: float = 0.0
    eccentricity_m: float = 0.0
    radius_m: float | None = None
    eccentricity_phase_rad: float = 0.0
    jitter_rms_s: float = 0.0
    counter_clock_hz: float | None = None
    rise_time_s: float | None = None
    speed_window_s: float = 0.0


DRIVE_KINDS = ("ideal", "motor")


@dataclass(frozen=True)
class Drive:
    """The input shaft and its rotation direction (+1 counter-clockwise seen from +z, -1 clockwise).

    `mesh_sign_convention`: 'physical' gives each mesh the rotation sign of its own driving gear;
    'paper' gives every mesh the input shaft's sign, as the seed's Table 2 does.

    `kind`: 'ideal' prescribes the rigid rotation (the speed follows the command through a lag and a rate limit,
    gear_rig/engine/drive/ideal.py); 'motor' makes it a state driven by a motor under a speed controller, with `motor`,
    `load` and `controller` (see docs/drive.md). `encoders` work with either kind.
    """

    shaft: str
    direction: int = 1
    mesh_sign_convention: str = "physical"
    kind: str = "ideal"
    motor: Motor | None = None
    load: Load | None = None
    controller: SpeedController | None = None
    encoders: tuple[Encoder, ...] = ()

    def encoder(self, name: str) -> Encoder:
        return next(e for e in self.encoders if e.name == name)


@dataclass(frozen=True)
class Damping:
    """Rayleigh damping C = alpha M + beta K, given directly or by a ratio at two frequencies/modes."""

    alpha_per_s: float | None = None
    beta_s: float | None = None
    damping_ratio: float | None = None
    frequencies_hz: tuple[float, float] | None = None
    modes: tuple[int, int] | None = None


@dataclass(frozen=True)
class RigConfig:
    name: str
    shafts: tuple[Shaft, ...]
    disks: tuple[Disk, ...]
    gears: tuple[Gear, ...]
    bearings: tuple[Bearing, ...]
    meshes: tuple[Mesh, ...]
    drive: Drive
    damping: Damping = field(default_factory=Damping)
    materials: tuple[Material, ...] = ()
    source_yaml: str = ""
    housing: Housing = field(default_factory=RigidHousing)
    planetary_stages: tuple[PlanetaryStage, ...] = ()
    variability: object | None = None    # gear_rig.model.variability.Variability (the `variability:` section)

    def shaft(self, name: str) -> Shaft:
        return next(s for s in self.shafts if s.name == name)

    def gear(self, name: str) -> Gear:
        return next(g for g in self.gears if g.name == name)

    def stage(self, name: str) -> PlanetaryStage:
        return next(s for s in self.planetary_stages if s.name == name)

    @property
    def rigid_bodies(self) -> tuple[Disk, ...]:
        """Disks and gears together."""
        return tuple(self.disks) + tuple(self.gears)

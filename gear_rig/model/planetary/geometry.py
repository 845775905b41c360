"""Tooth geometry of a planetary stage: the external sun-planet pair, the internal planet-ring pair, and the mean
mesh stiffness of each from geometry.

Standard teeth (ISO 53 basic rack, no profile shift), so both pairs work at their reference pitch circles and the
three gears are coaxial exactly when Z_r = Z_s + 2 Z_p (checked by the config reader). Transverse quantities as in
`gear_rig.model.gears.geometry` (ISO 21771): m_t = m_n / cos(beta), tan(alpha_t) = tan(alpha_n) / cos(beta),
r = z m_t / 2, r_b = r cos(alpha_t), p_bt = pi m_t cos(alpha_t).

Internal pair (planet 1 external, ring 2 internal; ISO 21771, the internal gear's tip circle inside its pitch circle):
  r_a2 = r_2 - h_a2* m_n (the ring's own addendum coefficient, often shortened),  r_f2 = r_2 + h_f* m_n,
  centre distance a = r_2 - r_1,
  both base tangent points T1, T2 on the same side of the pitch point C, T1T2 = a sin(alpha_t), and
  g_alpha = sqrt(r_a1^2 - r_b1^2) - sqrt(r_a2^2 - r_b2^2) + a sin(alpha_t),   eps_alpha = g_alpha / p_bt
  (the external pair's formula with the internal gear's roll length subtracted). Contact runs from A, where the
  ring's tip circle meets the line of action (T1A = sqrt(r_a2^2 - r_b2^2) - a sin(alpha_t)), to E on the planet's tip
  circle (T1E = sqrt(r_a1^2 - r_b1^2)). Refused: the ring's tip reaching the planet's base tangent point or its root
  form circle (involute interference, T1A not beyond the planet's form roll length), a transverse contact ratio
  below 1. Not checked: tip (trochoid) interference outside the line of action, which needs Z_r - Z_p well above
  10 for 20 deg teeth; the example's difference is 60.

Path coordinate (as `PairGeometry`'s, which the engine's contact meshes use): s in transverse base pitches from the
start of contact in the direction the contact moves. The kinematic driver's flank is loaded from its root to its
tip, so the start is the driven gear's tip: `pitch_point_path` gives the pitch point's s for either driver.

Mean mesh stiffness from geometry (`stiffness_n_per_m: geometry`, in model units: the transverse stiffness /
cos^2(beta), as `gear_rig.model.gears.pair.model_units`):
- sun-planet: the potential-energy model's exact mean (`gear_rig.model.gears.stiffness`, the parallel meshes'
  model), planet bore in the foundation term;
- ring-planet: ISO 6336-1 method B, c_gamma_alpha b, with the internal gear's virtual tooth count taken as infinite
  (the regression's 1/z_n2 and x_2/z_n2 terms vanish: a rack-like mate) and the internal pair's eps_alpha above. The
  potential-energy model is written for external teeth only; for external steel spur pairs the two agree within 5 %
  (docs/gear_bearing_physics.md). Reading a negative z_n2 instead (as some codes do) would give a ring mesh about
  5 % stiffer for the example's 39/99 pair.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from gear_rig.model.gears.geometry import HelicalPairBasics, PairGeometry
from gear_rig.model.gears.iso6336 import ISO6336_C, ISO6336_C_M, ISO6336_E_STEEL_PA
from gear_rig.model.gears.tooth_compliance import Material


@dataclass(frozen=True)
class InternalPairGeometry(HelicalPairBasics):
    """A standard external (planet, gear 1) and internal (ring, gear 2) involute pair; see the module docstring. The
    transverse module, pressure angle, base helix angle, base pitch and contact ratios are `HelicalPairBasics`'."""

    teeth_1: int
    teeth_2: int
    normal_module_m: float
    normal_pressure_angle_rad: float
    helix_angle_rad: float
    face_width_m: float
    addendum_coefficient: float = 1.0
    dedendum_coefficient: float = 1.25
    root_radius_coefficient: float = 0.38
    ring_addendum_coefficient: float | None = None   # None: addendum_coefficient

    def __post_init__(self):
        if self.teeth_2 <= self.teeth_1:
            raise ValueError(f"the ring needs more teeth than the planet, got {self.teeth_2} and {self.teeth_1}")
        if self.tip_radius_m(2) <= self.base_radius_m(2):
            raise ValueError(f"the ring's tip circle ({self.tip_radius_m(2):.5g} m) lies inside its base circle "
                             f"({self.base_radius_m(2):.5g} m): too few ring teeth for this addendum")
        t1a = self.start_of_contact_from_t1_m
        form = math.sqrt(max(self._root_form_radius_1_m() ** 2 - self.base_radius_m(1) ** 2, 0.0))
        if t1a <= 0.0 or t1a < form * (1 - 1e-9):
            raise ValueError(f"involute interference: the ring's tip reaches the planet below its root form circle "
                             f"(roll length {t1a:.4g} m < {form:.4g} m), teeth {self.teeth_1}/{self.teeth_2}; a "
                             "shorter ring addendum (ring.addendum_coefficient) avoids it")
        e_on_ring = math.hypot(self.base_radius_m(2), self.line_of_action_m + self._tip_roll_m(1))
        if e_on_ring > self.root_radius_m(2):
            raise ValueError(f"the planet's tip meets the ring beyond its root circle ({e_on_ring:.5g} m > "
                             f"{self.root_radius_m(2):.5g} m)")
        if self.transverse_contact_ratio < 1.0:
            raise ValueError(f"ring-planet transverse contact ratio {self.transverse_contact_ratio:.4f} < 1")

    def _teeth(self, gear: int) -> int:
        if gear not in (1, 2):
            raise ValueError(f"gear must be 1 or 2, got {gear!r}")
        return self.teeth_1 if gear == 1 else self.teeth_2

    def pitch_radius_m(self, gear: int) -> float:
        return self._teeth(gear) * self.transverse_module_m / 2.0

    def base_radius_m(self, gear: int) -> float:
        return self.pitch_radius_m(gear) * math.cos(self.transverse_pressure_angle_rad)

    def tip_radius_m(self, gear: int) -> float:
        if gear == 1:
            return self.pitch_radius_m(1) + self.addendum_coefficient * self.normal_module_m
        ha = self.addendum_coefficient if self.ring_addendum_coefficient is None else self.ring_addendum_coefficient
        return self.pitch_radius_m(2) - ha * self.normal_module_m

    def root_radius_m(self, gear: int) -> float:
        sign = 1.0 if gear == 1 else -1.0
        return self.pitch_radius_m(gear) - sign * self.dedendum_coefficient * self.normal_module_m

    def _root_form_radius_1_m(self) -> float:
        h_ffp = (self.dedendum_coefficient - self.root_radius_coefficient
                 * (1.0 - math.sin(self.normal_pressure_angle_rad))) * self.normal_module_m
        at = self.transverse_pressure_angle_rad
        leg = self.pitch_radius_m(1) * math.sin(at) - h_ffp / math.sin(at)
        return math.sqrt(self.base_radius_m(1) ** 2 + max(leg, 0.0) ** 2)

    @property
    def centre_distance_m(self) -> float:
        return self.pitch_radius_m(2) - self.pitch_radius_m(1)

    @property
    def line_of_action_m(self) -> float:
        """T1T2 = a sin(alpha_t)."""
        return self.centre_distance_m * math.sin(self.transverse_pressure_angle_rad)

    def _tip_roll_m(self, gear: int) -> float:
        return math.sqrt(self.tip_radius_m(gear) ** 2 - self.base_radius_m(gear) ** 2)

    @cached_property
    def start_of_contact_from_t1_m(self) -> float:
        """T1A: from the planet's base tangent point to A, where the ring's tip circle meets the line of action."""
        return self._tip_roll_m(2) - self.line_of_action_m

    @property
    def length_of_path_of_contact_m(self) -> float:
        return self._tip_roll_m(1) - self._tip_roll_m(2) + self.line_of_action_m

    @property
    def pitch_point_from_t1_m(self) -> float:
        return self.base_radius_m(1) * math.tan(self.transverse_pressure_angle_rad)


def pitch_point_path(pair, planet_drives: bool, planet_gear: int) -> float:
    """Path coordinate (base pitches from the start of contact) of the pitch point, for a pair whose kinematic driver
    is the planet (`planet_drives`) or its mate. `planet_gear` is the planet's number in `pair` (1 or 2).

    Distances along the line of action from the planet's base tangent point T1 increase from A (the mate's tip)
    to E (the planet's tip): a driving planet moves its contact from A to E, a driven one from E to A."""
    if isinstance(pair, InternalPairGeometry):
        t_a, t_e, t_c = pair.start_of_contact_from_t1_m, pair.start_of_contact_from_t1_m + \
            pair.length_of_path_of_contact_m, pair.pitch_point_from_t1_m
    else:   # PairGeometry, gear 1 at T1
        t1_a = pair.start_of_contact_from_t1_m
        t1_c = pair.base_radius_m(1) * math.tan(pair.working_transverse_pressure_angle_rad)
        t1_e = t1_a + pair.length_of_path_of_contact_m
        if planet_gear == 1:
            t_a, t_e, t_c = t1_a, t1_e, t1_c
        else:   # measure from the planet (gear 2): distances from T2 = T1T2 - distance from T1
            t12 = pair.working_centre_distance_m * math.sin(pair.working_transverse_pressure_angle_rad)
            t_a, t_e, t_c = t12 - t1_e, t12 - t1_a, t12 - t1_c
    along = (t_c - t_a) if planet_drives else (t_e - t_c)
    return along / pair.transverse_base_pitch_m


@dataclass(frozen=True)
class IsoInternalStiffness:
    """ISO 6336-1 method B for an internal pair (z_n2 infinite), N/(mm um)."""

    q_prime: float
    c_prime: float
    c_gamma_alpha: float


def iso6336_internal(pair: InternalPairGeometry, material: Material) -> IsoInternalStiffness:
    """c', c_gamma_alpha of the internal pair, the external gear (planet) as ISO's gear 1 (module docstring)."""
    c = ISO6336_C
    zn1 = pair.teeth_1 / math.cos(pair.helix_angle_rad) ** 3
    q = c[0] + c[1] / zn1   # C3/zn2, C5 x1/zn1 (x1 = 0), C7 x2/zn2 vanish; no profile shift
    c_b = ((1.0 + 0.5 * (1.2 - pair.dedendum_coefficient))
           * (1.0 - 0.02 * (20.0 - math.degrees(pair.normal_pressure_angle_rad))))
    c_prime = (1.0 / q) * ISO6336_C_M * c_b * math.cos(pair.helix_angle_rad) * material.youngs_modulus_pa \
        / ISO6336_E_STEEL_PA
    return IsoInternalStiffness(q, c_prime, c_prime * (0.75 * pair.transverse_contact_ratio + 0.25))


def stage_pairs(stage) -> tuple[PairGeometry, InternalPairGeometry]:
    """(sun-planet with the sun as gear 1, planet-ring) of a `PlanetaryStage` (ValueError on bad geometry)."""
    common = dict(normal_module_m=stage.normal_module_m, normal_pressure_angle_rad=stage.normal_pressure_angle_rad,
                  helix_angle_rad=stage.helix_angle_rad, face_width_m=stage.face_width_m,
                  addendum_coefficient=stage.addendum_coefficient, dedendum_coefficient=stage.dedendum_coefficient,
                  root_radius_coefficient=stage.root_radius_coefficient)
    external = PairGeometry(teeth_1=stage.sun.teeth, teeth_2=stage.planets.teeth, **common)
    internal = InternalPairGeometry(teeth_1=stage.planets.teeth, teeth_2=stage.ring.teeth, **common,
                                    ring_addendum_coefficient=stage.ring_addendum_coefficient)
    return external, internal


def mean_stiffness_n_per_m(stage, material: Material, planet_bore_m: float | None) -> tuple[float, float]:
    """(sun-planet, ring-planet) mean mesh stiffness from geometry, in model units (module docstring)."""
    from gear_rig.model.gears.stiffness import mean_mesh_stiffness_n_per_m
    external, internal = stage_pairs(stage)
    to_model = 1.0 / math.cos(stage.helix_angle_rad) ** 2
    bore = None if planet_bore_m is None else planet_bore_m / 2.0
    k_sp = mean_mesh_stiffness_n_per_m(external, material=material, bore_radius_2_m=bore)
    k_rp = iso6336_internal(internal, material).c_gamma_alpha * stage.face_width_m * 1e9   # N/(mm um) x mm -> N/m
    return to_model * k_sp, to_model * k_rp

"""Localized defects of a planet bearing (a planet on its carrier pin): the single-point defect model of
`gear_rig.engine.bearings.defects` (McFadden & Smith 1984; slip and pulse after Randall & Antoni 2011 and Sawalhi &
Randall 2008) with the races' roles exchanged.

A planet bearing's inner race is the pin, fixed on the carrier; its outer race is the planet's bore, turning with
the planet at theta_p (its rotation relative to the carrier); the load comes from the planet's two meshes and keeps
its direction in the carrier frame. So in the carrier frame it is a bearing with a stationary INNER race and a
rotating OUTER race: the cage turns at (1 + gamma) / 2 per unit theta_p (gamma = d cos(alpha) / D), and per planet
revolution relative to the carrier
  a defect on the pin (stationary, `kind: inner`)        meets Z (1 + gamma) / 2 elements, at a fixed place in
                                                         the load zone (unmodulated: angle_deg from its centre),
  a defect on the planet's bore (turning, `kind: outer`) meets Z (1 - gamma) / 2, carried round through the load zone,
  a defect on an element (`ball`)                         2 BSF = (D / d)(1 - gamma^2) (as in a fixed-outer bearing),
  a worn cage pocket (`cage`)                             (1 + gamma) / 2,
the textbook kinematics of a bearing whose outer race turns (e.g. Harris & Kotzalas, Rolling Bearing Analysis), the
fixed-outer-race relations with the races exchanged. The defect kernel is written for a stationary race and a
turning one; it is given the stationary race's defect as its 'outer' kind and the turning race's as its 'inner'
kind, with the cage rate (1 + gamma) / 2 and each race's own curvature for the defect's depth (the pin's 1 / R = 2 /
d + 2 / D_i for a pin defect, the bore's 2 / d - 2 / D_o for a bore defect). Angles are in the carrier frame (the
planet's DOFs' axes).
The load zone's centre is the direction in which the pin presses on the elements: opposite to the planet's static
force on its pin (the planet's race moves away from the pin on the side it is pushed to), the load from the stage's
static load path (`gear_rig.model.planetary.loads`); the centrifugal preload m w_c^2 r_c (300 N on the example at
1500 rpm, against 4.4 kN from the meshes at 4 kN m) and the planet's weight, which turns with the carrier, are not
in it. An impact pushes the pin with +dQ e(beta) and the planet with -dQ e(beta).
"""

from __future__ import annotations

import math
import re

from gear_rig.engine.faults.bearing import BearingDefect
from gear_rig.model.bearings.hertz import element_stiffness_constant, load_deflection_exponent

KERNEL_KIND = {"inner": "outer", "outer": "inner", "ball": "ball", "cage": "cage"}   # pin = the stationary race
_PLANET = re.compile(r"(.+)\.planet([1-9][0-9]*)$")


def planet_bearing(model, name: str):
    """(StageModel, planet index 0-based) of a planet bearing named `<stage>.planet<n>`, None if none."""
    match = _PLANET.match(name) if isinstance(name, str) else None
    if match is None:
        return None
    for stage in getattr(model, "planetary", ()):
        n = int(match.group(2)) - 1
        if stage.name == match.group(1) and n < stage.config.planets.count:
            return stage, n
    return None


def rates_per_planet_rev(kind: str, geometry) -> float:
    """Impacts per revolution of the planet relative to the carrier (module docstring)."""
    g, z = geometry.gamma, geometry.n_elements
    cage = 0.5 * (1.0 + g)
    return {"inner": z * cage, "outer": z * (1.0 - cage),
            "ball": geometry.pitch_diameter_m / geometry.element_diameter_m * (1.0 - g * g), "cage": cage}[kind]


TWO_PI = 2.0 * math.pi


def _depths_m(size_m: float, geometry) -> tuple[float, float]:
    """The sagitta w^2 / (8 R) on the outer race (1/R = 2/d - 2/D_o) and the inner race (2/d + 2/D_i), as
    `defects.defect_depths_m`."""
    d, ca = geometry.element_diameter_m, math.cos(geometry.contact_angle_rad)
    w2 = size_m * size_m / 8.0
    return (w2 * (2.0 / d - 2.0 / (geometry.pitch_diameter_m + d * ca)),
            w2 * (2.0 / d + 2.0 / (geometry.pitch_diameter_m - d * ca)))


def planet_defect_model(defect: BearingDefect, geometry) -> dict:
    """The defect kernel's numbers for a planet-bearing defect (module docstring): the fields of
    `defects.DefectModel`."""
    size = defect.size_mm * 1e-3
    h_outer_race, h_inner_race = _depths_m(size, geometry)    # the bore's and the pin's curvature
    return dict(kind=KERNEL_KIND[defect.kind], size_m=size,
                       rate_per_rad=rates_per_planet_rev(defect.kind, geometry) / TWO_PI,
                       ftf=0.5 * (1.0 + geometry.gamma), angle_rad=math.radians(defect.angle_deg),
                       depth_outer_m=h_inner_race, depth_inner_m=h_outer_race,
                       transit_m=4.0 * size / (geometry.pitch_diameter_m * (1.0 - geometry.gamma ** 2)),
                       stiffness_constant=element_stiffness_constant(geometry),
                       exponent=load_deflection_exponent(geometry), slip_std=defect.slip_std)


class PlanetAngle:
    """The planet's rotation relative to the carrier, per sample, from the input shaft's angle increments (wrapped
    differences of the engine's shaft angles times the planet's relative speed ratio), carried between blocks."""

    def __init__(self, ratio: float, input_shaft: int):
        self.ratio, self.input_shaft = float(ratio), int(input_shaft)
        self.angle = None
        self.last = None

    def step(self, angles_rad, speeds_rad_s):
        import numpy as np
        phi = angles_rad[:, self.input_shaft]
        if self.last is None:
            self.last, self.angle = float(phi[0]), 0.0
        d = np.diff(np.concatenate(([self.last], phi)))
        d -= TWO_PI * np.floor((d + math.pi) / TWO_PI)
        out = np.mod(self.angle + np.cumsum(self.ratio * d), TWO_PI)
        self.last, self.angle = float(phi[-1]), float(out[-1])
        return out, self.ratio * speeds_rad_s[:, self.input_shaft]

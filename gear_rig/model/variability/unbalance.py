"""Residual unbalance of a balanced rotor, ISO 21940-11:2016 (formerly ISO 1940-1).

A rotor of mass m balanced to grade G (mm/s) for its maximum service speed Omega_max (rad/s) may keep the permissible
residual unbalance U_per = G m / Omega_max (kg m, G in m/s here; in the standard's units U_per [g mm] = 9549 G m / n
with m in kg and n in rpm), i.e. a mass-centre eccentricity e_per = G / Omega_max. A balanced rotor keeps some fraction
of it: here a uniform fraction in [fraction_low, fraction_high] of U_per, at a uniform random angle (a balancing
machine's residual has no preferred angle). ISO 21940-11 allocates U_per to the correction planes; this model puts a
rotor's whole residual, as a static unbalance, on its heaviest rigid body (the gear or disk nearest its mass centre,
where the engine has unbalance inputs; one body per rotor keeps the engine's input columns at one pair per shaft). A
short, stiff gear rotor's couple residual adds little to its 1x on the housing beside the static one. The rotor mass
is its shaft's plus its bodies'. Each rotor (shaft) is one balanced assembly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ResidualUnbalance:
    """One body's residual unbalance: m e (kg m) at phase_rad from the body's angle 0."""

    body: str
    unbalance_kg_m: float
    phase_rad: float


def shaft_mass_kg(shaft) -> float:
    return sum(shaft.material.density_kg_per_m3 * math.pi / 4 * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2)
               * s.length_m for s in shaft.segments)


def permissible_unbalance_kg_m(grade_mm_s: float, rotor_mass_kg: float, max_speed_rad_s: float) -> float:
    """U_per = G m / Omega_max (ISO 21940-11), G in mm/s."""
    return grade_mm_s * 1e-3 * rotor_mass_kg / abs(max_speed_rad_s)


def draw_residual_unbalance(config, speed_ratio: dict, spec, rng: np.random.Generator) -> tuple[ResidualUnbalance, ...]:
    """The residual unbalance of every rotor of `config` balanced per `spec` (`BalanceSpec`); speed_ratio: each
    shaft's speed over the input shaft's. Draws in a fixed order (shafts, then their bodies, as in the config)."""
    out = []
    omega_in = spec.speed_rpm * 2.0 * math.pi / 60.0
    bodies = config.rigid_bodies
    for shaft in config.shafts:
        own = [b for b in bodies if b.shaft == shaft.name]
        fraction = rng.uniform(spec.fraction_low, spec.fraction_high)
        if not own:
            continue
        mass = shaft_mass_kg(shaft) + sum(b.mass_kg for b in own)
        u_res = fraction * permissible_unbalance_kg_m(spec.grade_mm_s, mass, omega_in * abs(speed_ratio[shaft.name]))
        heaviest = max(own, key=lambda b: b.mass_kg)       # (the first of equals, in config order)
        out.append(ResidualUnbalance(heaviest.name, u_res, float(rng.uniform(0.0, 2.0 * math.pi))))
    return tuple(out)

"""What the oil temperature does to a gearbox: the lubricant's viscosity, and through it and the thermal expansion
of steel and housing, the mesh damping, the mesh stiffness, the backlash and the bearings' clearance (stated models,
each with its source; docs/variability.md lists the assumptions).

Viscosity-temperature (ASTM D341, the Walther equation): log10(log10(nu + 0.7)) = A - B log10(T), nu in cSt, T in K,
A and B from the oil's viscosities at 40 and 100 C (an ISO VG 220 mineral gear oil: 220 and 19.4 cSt, VI ~ 97).

Mesh damping: c(T) = c_ref (nu(T) / nu(T_ref))^n. The lubricant film damps the mesh more when it is more viscous
(the elastohydrodynamic mesh damping of Li & Kahraman, "A spur gear mesh interface damping model based on
elastohydrodynamic contact behaviour", Int. J. Powertrains 1(1), 2011, rises with the lubricant viscosity); the
exponent n (default 0.3) is an assumption: it makes the mesh damping of a VG 220 oil 1.5 x higher at 20 C than at
60 C, within the spread of the damping ratios reported for gear meshes (0.03-0.17, Kasuba & Evans 1981).

Mesh stiffness: k(T) = k_ref E(T) / E(T_ref), the steel's Young's modulus falling by 3.3e-4 per K (ASME Boiler and
Pressure Vessel Code, Section II Part D, Table TM-1: carbon steels, 203 GPa at 21 C, 198 GPa at 93 C). The
lubricant film's own compliance is neglected (it is stiff beside the teeth at working loads).

Backlash: the centre distance a grows with the housing (cast iron, 10.5e-6 /K) and the teeth thicken with the gears
(steel, 11.5e-6 /K): dj_n = 2 a sin(alpha_n) (alpha_housing - alpha_gear) (T - T_ref) (ISO/TR 10064-2:1996, the
normal backlash change of a centre-distance change, 2 da sin(alpha_n); the gears taken at the oil temperature).

Bearing clearance: the inner ring runs warmer than the outer ring by dT_ring (SKF, Rolling bearings catalogue 2018,
"Bearing internal clearance": 5-10 K in operation), which takes the radial clearance down by
alpha_steel dT_ring d_inner / 2 (d_inner the inner raceway diameter); the stiffness follows the operating clearance
through the load-zone model (`gear_rig.model.bearings.load_zone`, at a reference radial load).
"""

from __future__ import annotations

import functools
import math

import numpy as np

KELVIN = 273.15
STEEL_MODULUS_PER_K = -3.3e-4       # dE/dT / E of carbon steel near room temperature (ASME II-D TM-1)
STEEL_EXPANSION_PER_K = 11.5e-6     # gear and bearing steel
HOUSING_EXPANSION_PER_K = 10.5e-6   # grey cast iron housing


def walther_constants(nu_40_cst: float, nu_100_cst: float) -> tuple[float, float]:
    """(A, B) of ASTM D341's log10(log10(nu + 0.7)) = A - B log10(T [K]) through the two viscosities."""
    y40 = math.log10(math.log10(nu_40_cst + 0.7))
    y100 = math.log10(math.log10(nu_100_cst + 0.7))
    x40, x100 = math.log10(40.0 + KELVIN), math.log10(100.0 + KELVIN)
    b = (y40 - y100) / (x100 - x40)
    return y40 + b * x40, b


def kinematic_viscosity_cst(temperature_c, nu_40_cst: float = 220.0, nu_100_cst: float = 19.4):
    """Kinematic viscosity (cSt = mm^2/s) at temperature_c (C) by ASTM D341."""
    a, b = walther_constants(nu_40_cst, nu_100_cst)
    t = np.asarray(temperature_c, dtype=float) + KELVIN
    return 10.0 ** (10.0 ** (a - b * np.log10(t))) - 0.7


def mesh_damping_factor(temperature_c, oil) -> np.ndarray:
    """c(T) / c(T_ref) = (nu(T) / nu(T_ref))^n for an `OilSpec`."""
    nu = kinematic_viscosity_cst(temperature_c, oil.viscosity_40_cst, oil.viscosity_100_cst)
    ref = kinematic_viscosity_cst(oil.reference_c, oil.viscosity_40_cst, oil.viscosity_100_cst)
    return (nu / ref) ** oil.mesh_damping_exponent


def mesh_stiffness_factor(temperature_c, reference_c: float) -> np.ndarray:
    """k(T) / k(T_ref) = E(T) / E(T_ref) (the gear steel's modulus; the gears at the oil temperature)."""
    return 1.0 + STEEL_MODULUS_PER_K * (np.asarray(temperature_c, dtype=float) - reference_c)


def backlash_change_m(temperature_c, reference_c: float, centre_distance_m: float,
                      normal_pressure_angle_rad: float) -> np.ndarray:
    """The change of the normal backlash (m) from T_ref to T: 2 a sin(alpha_n) (alpha_h - alpha_g) (T - T_ref)."""
    dt = np.asarray(temperature_c, dtype=float) - reference_c
    return (2.0 * centre_distance_m * math.sin(normal_pressure_angle_rad)
            * (HOUSING_EXPANSION_PER_K - STEEL_EXPANSION_PER_K) * dt)


def clearance_reduction_m(ring_temperature_difference_k: float, inner_raceway_diameter_m: float) -> float:
    """The radial clearance lost when the inner ring is dT warmer than the outer: alpha dT d_inner / 2."""
    return STEEL_EXPANSION_PER_K * ring_temperature_difference_k * inner_raceway_diameter_m / 2.0


@functools.lru_cache(maxsize=256)
def radial_stiffness_n_per_m(geometry, clearance_m: float, load_n: float, cage_angles: int = 2) -> float:
    """Mean radial stiffness of a bearing at a radial load over `cage_angles` cage positions within one element
    pitch (load-zone model, `gear_rig.model.bearings.load_zone`), at the given radial clearance."""
    import dataclasses

    from gear_rig.model.bearings.load_zone import load_distribution
    g = dataclasses.replace(geometry, radial_clearance_m=max(0.0, clearance_m))
    pitch = 2.0 * math.pi / geometry.n_elements
    return float(np.mean([load_distribution(g, load_n, pitch * i / cage_angles).radial_stiffness_n_per_m
                          for i in range(cage_angles)]))


def bearing_stiffness_factor(geometry, clearance_m: float, reference_load_n: float) -> float:
    """k_r(clearance) / k_r(the geometry's own clearance) of a rolling-element bearing at a radial load."""
    return (radial_stiffness_n_per_m(geometry, float(clearance_m), float(reference_load_n))
            / radial_stiffness_n_per_m(geometry, float(geometry.radial_clearance_m), float(reference_load_n)))

"""What a rolling-element bearing's quality class makes it emit when healthy: the distributed geometry errors of its
raceways and elements, drawn per bearing of an instance (a physical gearbox), and its surface roughness.

Quality classes (ISO 492:2014 tolerance classes Normal, 6, 5, 4 of radial bearings; the balls' grade after ISO
3290-1:2014, the grade a bearing of that class is usually assembled from):

  class   raceway waviness (RMS, each race)   balls (ISO 3290-1 grade, lot diameter variation V_DwL)   roughness
  normal  0.20 um                             G10, 0.50 um                                             0.050 um
  P6      0.15 um                             G10, 0.50 um                                             0.040 um
  P5      0.08 um                             G5,  0.25 um                                             0.025 um
  P4      0.05 um                             G3,  0.13 um                                             0.015 um

ISO 492 bounds runout and size, not waviness, and ISO 15242 measures the vibration of a bearing on its own test
spindle, not the surfaces: the waviness and roughness amplitudes above are ASSUMED typical values of ground and
honed raceways of those classes (the order of the measured waviness of Yhland 1992, "A linear theory of vibrations
caused by ball bearings with form errors operating at moderate speed", J. Tribology 114, 348-359, and of Tallian &
Gustafsson 1965, ASLE Trans. 8, 195-207: tenths of a micrometre at the low orders, falling with the order), so
that the bearings' broadband floor stands above the accelerometers' noise and below a gear mesh's lines; they are
the knobs to calibrate against a real rig's measured spectra.

The drawn geometry (`draw_bearing_surfaces`):
- raceway waviness of each race: w(phi) = sum_{n=2..N} A_n cos(n phi + phi_n), random phases, Gaussian amplitudes of
  spectrum A_n ~ 1/n (Aktuerk 1999, "The effect of waviness on vibrations associated with ball bearings", J.
  Tribology 121, 667-677, uses such decaying spectra; Wardle 1988, "Vibration forces produced by waviness of the
  rolling surfaces of thrust loaded ball bearings", Proc. IMechE C 202, gives which orders excite which lines),
  scaled to the class's RMS, orders up to WAVINESS_ORDERS (shorter waves are averaged out by the contact width);
  order 1 is a ring's eccentricity (runout), which is the shaft's 1x and left to the rotor model;
- each element's diameter deviation, uniform within the balls' lot diameter variation V_DwL.
Roughness (`roughness_rms_m`) is not drawn here: it is random in time, the run seed's (gear_rig.engine.bearings.
emission), as Sawalhi & Randall 2008 (MSSP 22, 1924-1951) add it to the contact of their bearing model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.errors import ConfigError

WAVINESS_ORDERS = 60          # highest waviness order drawn
PROFILE_POINTS = 2048         # points of the tabulated race profiles around the circumference


@dataclass(frozen=True)
class QualityClass:
    """The surface and element errors of one quality class (m)."""

    name: str
    race_waviness_rms_m: float
    ball_grade: str
    ball_lot_diameter_variation_m: float
    roughness_rms_m: float


QUALITY_CLASSES = {
    "normal": QualityClass("normal", 0.20e-6, "G10", 0.50e-6, 0.050e-6),
    "P6": QualityClass("P6", 0.15e-6, "G10", 0.50e-6, 0.040e-6),
    "P5": QualityClass("P5", 0.08e-6, "G5", 0.25e-6, 0.025e-6),
    "P4": QualityClass("P4", 0.05e-6, "G3", 0.13e-6, 0.015e-6),
}


def quality_class(name: str) -> QualityClass:
    """The QualityClass of a name (ConfigError listing the classes otherwise)."""
    try:
        return QUALITY_CLASSES[name]
    except (KeyError, TypeError):
        raise ConfigError(f"bearing quality class must be one of {', '.join(QUALITY_CLASSES)}, got {name!r}") from None


@dataclass(frozen=True, eq=False)
class BearingSurfaces:
    """One bearing's drawn geometry: outer[PROFILE_POINTS] and inner[PROFILE_POINTS], each race's radial deviation
    (m, + = material added, the element is squeezed more) at angle 2 pi i / PROFILE_POINTS of that race (the outer's
    in the housing frame, the inner's in the shaft's); element_m[Z]: each element's diameter deviation (m)."""

    outer: np.ndarray
    inner: np.ndarray
    element_m: np.ndarray


def waviness_profile(rms_m: float, rng: np.random.Generator, orders: int = WAVINESS_ORDERS,
                     points: int = PROFILE_POINTS) -> np.ndarray:
    """A race's waviness over one circumference [points]: orders 2..orders, amplitudes ~ 1/n with Gaussian
    coefficients, scaled to the RMS rms_m exactly (module docstring)."""
    n = np.arange(2, orders + 1)
    coef = (rng.standard_normal(n.size) + 1j * rng.standard_normal(n.size)) / n
    spec = np.zeros(points // 2 + 1, dtype=complex)
    spec[n] = coef
    w = np.fft.irfft(spec, n=points)
    r = float(np.sqrt(np.mean(w * w)))
    return w * (rms_m / r) if r > 0 else w


def draw_bearing_surfaces(n_elements: int, quality: QualityClass, rng: np.random.Generator) -> BearingSurfaces:
    """The drawn waviness of both races and the elements' diameter deviations (module docstring)."""
    outer = waviness_profile(quality.race_waviness_rms_m, rng)
    inner = waviness_profile(quality.race_waviness_rms_m, rng)
    element = (rng.random(n_elements) - 0.5) * quality.ball_lot_diameter_variation_m
    for a in (outer, inner, element):
        a.flags.writeable = False
    return BearingSurfaces(outer, inner, element)

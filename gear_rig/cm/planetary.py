"""Planetary stages: the planet and sun time-synchronous averages from a fixed sensor, and the stage's fault
frequencies.

A sensor on a fixed ring sees each planet's meshes mostly while that planet passes it (McFadden & Smith 1985), and a
planet or the sun turns relative to the carrier at a non-integer ratio, so the carrier's TSA smears them. McFadden
(1991, J. Sound Vib. 144, 163-172) windows the signal at each planet pass and files the windowed piece under the
angle of the gear at that moment; McFadden (1994, J. Vib. Acoust. 116, 179-187) gives the windowed (weighted)
form used here. On a signal sampled uniformly in the carrier angle theta_c (`gear_rig.cm.order.angular_resample` on
the carrier; samples i at theta_c = theta0 + 2 pi i / S), with a fixed ring:
- planet n is at phi_n = psi_n + theta_c; its weight is w(phi_n - phi_s), phi_s the sensor's angle, w a window of
  full width W in the angular distance (rectangular of width 2 pi / N by default: each moment belongs to the planet
  nearest the sensor, McFadden 1991);
- planet TSA: its angle relative to the carrier is theta_p = -(Z_r / Z_p) theta_c; each sample is filed at
  theta_p mod 2 pi on a grid of M points per planet revolution (split linearly between the two nearest points) and
  the TSA is sum(w x) / sum(w) per point. The planet's mesh is order Z_p of it; a local fault on that planet shows
  at its tooth, the other planets' faults only through their windows' overlap;
- sun TSA: the sun turns at theta_s = (Z_r / Z_s) theta_c relative to the carrier, and the tooth that meshes with
  planet n is at beta_n = theta_s - psi_n on the sun; every planet's windowed samples are filed at beta_n, so the
  average collects each sun tooth's meshing with every planet in turn (its mesh order Z_s).
Points that no weighted sample reached are NaN (`coverage` says how much weight each point got): a record needs
enough carrier revolutions for every planet tooth to pass the sensor (the planet's tooth at the ring advances by
Z_r mod Z_p teeth per carrier revolution).

Angles are in the sense of the carrier's rotation (a clockwise carrier: give angles measured clockwise). The fault
frequencies (Feng & Zuo 2012, J. Sound Vib. 331) are the model's (`gear_rig.model.planetary.kinematics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gear_rig.model.planetary.kinematics import StageFrequencies, stage_frequencies, stage_speeds

WINDOWS = ("rectangular", "hann", "tukey")


@dataclass(frozen=True)
class GearAverage:
    """A gear's windowed time-synchronous average: `samples` [M] over one revolution of the gear relative to the
    carrier (NaN where `coverage` is 0), `coverage` [M] the summed weights filed at each point."""

    samples: np.ndarray
    coverage: np.ndarray

    @property
    def complete(self) -> bool:
        return bool(np.all(self.coverage > 0))


def window(d, kind: str = "rectangular", width_rad: float = 2.0 * math.pi / 3.0) -> np.ndarray:
    """w(d) of angular distances d (rad): 'rectangular' 1 for |d| < W / 2, 'hann' (1 + cos(2 pi d / W)) / 2 there,
    'tukey' flat over the middle half and half-cosine tapers (the windows of McFadden 1994)."""
    if kind not in WINDOWS:
        raise ValueError(f"window must be one of {WINDOWS}, got {kind!r}")
    if not 0.0 < width_rad <= 2.0 * math.pi:
        raise ValueError(f"width_rad must be in (0, 2 pi], got {width_rad!r}")
    d = np.mod(np.asarray(d, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    x = np.abs(d) / (0.5 * width_rad)
    inside = x < 1.0
    if kind == "rectangular":
        return inside.astype(float)
    if kind == "hann":
        return np.where(inside, 0.5 * (1.0 + np.cos(math.pi * x)), 0.0)
    return np.where(x <= 0.5, 1.0, np.where(inside, 0.5 * (1.0 + np.cos(math.pi * (2.0 * x - 1.0))), 0.0))


def _carrier_angles(n: int, samples_per_carrier_rev: int, carrier_angle0_rad: float) -> np.ndarray:
    if samples_per_carrier_rev < 4:
        raise ValueError(f"samples_per_carrier_rev must be >= 4, got {samples_per_carrier_rev!r}")
    return carrier_angle0_rad + 2.0 * math.pi * np.arange(n) / samples_per_carrier_rev


def _file(position_rad: np.ndarray, weight: np.ndarray, x: np.ndarray, points: int) -> tuple[np.ndarray, np.ndarray]:
    """(sum w x, sum w) per point of a grid of `points` over one revolution, each sample split linearly between the
    two points around its angle."""
    pos = np.mod(position_rad, 2.0 * math.pi) * (points / (2.0 * math.pi))
    i0 = np.floor(pos).astype(np.int64)
    f = pos - i0
    i0 %= points
    i1 = (i0 + 1) % points
    num = np.bincount(i0, weight * (1 - f) * x, points) + np.bincount(i1, weight * f * x, points)
    den = np.bincount(i0, weight * (1 - f), points) + np.bincount(i1, weight * f, points)
    return num, den


def _average(num: np.ndarray, den: np.ndarray) -> GearAverage:
    with np.errstate(invalid="ignore", divide="ignore"):
        samples = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
    return GearAverage(samples, den)


def _check(x, points: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or len(x) < 4:
        raise ValueError(f"x must be 1-D with >= 4 samples, got shape {x.shape}")
    if points < 4:
        raise ValueError(f"samples_per_rev must be >= 4, got {points!r}")
    return x


def planet_tsa(x, samples_per_carrier_rev: int, *, ring_teeth: int, planet_teeth: int, planet_angle_rad: float,
               sensor_angle_rad: float, samples_per_rev: int = 1024, window_kind: str = "rectangular",
               width_rad: float = 2.0 * math.pi / 3.0, carrier_angle0_rad: float = 0.0) -> GearAverage:
    """The windowed TSA of one planet (module docstring) from `x` sampled at `samples_per_carrier_rev` points per
    carrier revolution (from the carrier angle carrier_angle0_rad), the planet at planet_angle_rad (psi_n, in the
    carrier frame from the carrier's angle 0) and the sensor at sensor_angle_rad; `samples_per_rev` points per
    planet revolution."""
    x = _check(x, samples_per_rev)
    theta_c = _carrier_angles(len(x), samples_per_carrier_rev, carrier_angle0_rad)
    w = window(planet_angle_rad + theta_c - sensor_angle_rad, window_kind, width_rad)
    theta_p = -(ring_teeth / planet_teeth) * theta_c
    return _average(*_file(theta_p, w, x, samples_per_rev))


def sun_tsa(x, samples_per_carrier_rev: int, *, sun_teeth: int, ring_teeth: int, planet_angles_rad,
            sensor_angle_rad: float, samples_per_rev: int = 1024, window_kind: str = "rectangular",
            width_rad: float | None = None, carrier_angle0_rad: float = 0.0) -> GearAverage:
    """The windowed TSA of the sun (module docstring): every planet's windowed samples filed at the sun tooth it
    meshes with. width_rad None: 2 pi / N."""
    x = _check(x, samples_per_rev)
    psi = np.asarray(planet_angles_rad, dtype=float)
    width = 2.0 * math.pi / len(psi) if width_rad is None else width_rad
    theta_c = _carrier_angles(len(x), samples_per_carrier_rev, carrier_angle0_rad)
    theta_s = (ring_teeth / sun_teeth) * theta_c
    num, den = np.zeros(samples_per_rev), np.zeros(samples_per_rev)
    for p in psi:
        a, b = _file(theta_s - p, window(p + theta_c - sensor_angle_rad, window_kind, width), x, samples_per_rev)
        num += a
        den += b
    return _average(num, den)


def fault_frequencies(sun_teeth: int, ring_teeth: int, planet_teeth: int, planets: int, fixed: str, role: str,
                      speed_rad_s: float) -> StageFrequencies:
    """The stage's frequencies (Hz): carrier, planets, mesh, planet pass and the local and distributed fault
    frequencies of sun, planet and ring (Feng & Zuo 2012), with member `role` turning at speed_rad_s and `fixed`
    held; the model's formulas (`gear_rig.model.planetary.kinematics`)."""
    return stage_frequencies(sun_teeth, ring_teeth, planet_teeth, planets,
                             stage_speeds(sun_teeth, ring_teeth, planet_teeth, fixed, role, speed_rad_s))

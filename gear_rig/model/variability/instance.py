"""One gearbox of a drawing (the instance): what the instance seed fixes besides the tooth errors (those are drawn by
`gear_rig.model.gears.errors` from their own streams). Each mechanism draws from its own stream,
SeedSequence(instance_seed, spawn_key=(21, k)), so adding one never changes another's draws:
  k = 1  residual unbalance of every rotor (ISO 21940-11, `unbalance`)
  k = 2  the motor coupling's installed misalignment (parallel and angular, within the alignment tolerance)
  k = 3  every probe track's runout (mechanical and electrical, API 670)
  k = 4  every rolling-element bearing's radial clearance within its class
  k = 5  a stream per bearing for the bearings' own surface quality (`bearing_quality_seed`)

Probe runout. A proximity probe reads the gap to a track on the journal; a track that is not a perfect circle about
the rotation axis, or whose electrical conductivity and magnetic permeability vary around it, reads as motion that
turns with the shaft (API 670, 5th ed., 2014, and the shaft-preparation clauses of API 612/617: the combined total
electrical and mechanical runout of a probe track shall not exceed 25 % of the allowed peak-to-peak vibration or 6 um,
whichever is greater). Model: the track's apparent radius r(theta) (theta the angle on the track, in the shaft's
frame) = mechanical part (1x: the track's eccentricity; 2x, 3x: ovality and lobing, amplitudes ~ 1/order) plus
electrical part (orders 1..8, amplitudes ~ 1/order: a smooth random pattern), random phases, scaled so that the
total peak-to-peak of r is a uniform fraction in [0.3, 1] of the limit and the electrical part's share of it is the
spec's. A probe looking along direction psi (x: 0, y: pi/2) at a shaft turned by phi (counter-clockwise) faces the
track angle psi - phi and reads r(psi - phi) as displacement towards it: a 1x eccentricity e at track angle beta reads
as the forward orbit (e cos(phi + beta), e sin(phi + beta)).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from gear_rig.model.coupling_misalignment import Misalignment
from gear_rig.model.variability.unbalance import ResidualUnbalance, draw_residual_unbalance

MECHANICAL_ORDERS = (1, 2, 3)
ELECTRICAL_ORDERS = tuple(range(1, 9))
STREAM = 21


@dataclass(frozen=True)
class TrackRunout:
    """A probe track's apparent radius r(theta) = sum_k a_k cos(k theta) + b_k sin(k theta) (m), orders 1..len."""

    cos_m: tuple[float, ...]
    sin_m: tuple[float, ...]

    def radius_m(self, theta) -> np.ndarray:
        theta = np.asarray(theta, dtype=float)
        out = np.zeros(theta.shape)
        for k, (a, b) in enumerate(zip(self.cos_m, self.sin_m, strict=True), start=1):
            out += a * np.cos(k * theta) + b * np.sin(k * theta)
        return out

    def peak_to_peak_m(self, points: int = 1024) -> float:
        return float(np.ptp(self.radius_m(2 * math.pi * np.arange(points) / points)))


@dataclass(frozen=True)
class Instance:
    """What one instance seed fixes (module docstring); empty parts where the rig's variability has none."""

    unbalance: tuple[ResidualUnbalance, ...] = ()
    misalignment: Misalignment | None = None
    runout: dict | None = None               # bearing name -> TrackRunout (the probe track at that bearing)
    clearance_m: dict | None = None          # bearing name -> radial clearance (m)


def stream(seed: int, k: int, *more: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STREAM, k, *more)))


def bearing_quality_seed(instance_seed: int, bearing_index: int) -> np.random.SeedSequence:
    """The seed of bearing `bearing_index`'s own surface quality (waviness, roughness) in this instance."""
    return np.random.SeedSequence(int(instance_seed), spawn_key=(STREAM, 5, int(bearing_index)))


def _harmonics(rng, orders, scale):
    amp = rng.standard_normal(len(orders)) / np.asarray(orders, dtype=float)
    phase = rng.uniform(0.0, 2 * math.pi, len(orders))
    return amp * np.cos(phase) * scale, amp * np.sin(phase) * scale


def draw_runout(spec, rng: np.random.Generator) -> TrackRunout:
    """One probe track's runout (module docstring) for a `RunoutSpec`."""
    total = rng.uniform(0.3, 1.0) * spec.max_total_m
    mech = _harmonics(rng, MECHANICAL_ORDERS, 1.0)
    elec = _harmonics(rng, ELECTRICAL_ORDERS, 1.0)
    n = len(ELECTRICAL_ORDERS)
    pad = lambda a: np.pad(a, (0, n - len(a)))  # noqa: E731
    mech_t = TrackRunout(tuple(pad(mech[0])), tuple(pad(mech[1])))
    elec_t = TrackRunout(tuple(elec[0]), tuple(elec[1]))
    share = spec.electrical_share
    pm, pe = mech_t.peak_to_peak_m(), elec_t.peak_to_peak_m()
    a = (1.0 - share) / pm if pm > 0 else 0.0
    b = share / pe if pe > 0 else 0.0
    combined = TrackRunout(tuple(a * np.asarray(mech_t.cos_m) + b * np.asarray(elec_t.cos_m)),
                           tuple(a * np.asarray(mech_t.sin_m) + b * np.asarray(elec_t.sin_m)))
    scale = total / combined.peak_to_peak_m()
    return TrackRunout(tuple(float(scale * c) for c in combined.cos_m), tuple(float(scale * s) for s in combined.sin_m))


def draw_instance(config, speed_ratio: dict, instance_seed: int) -> Instance:
    """The instance `instance_seed` of the rig `config` (its `variability` section; speed_ratio: each shaft's).
    Memoised (a pure function of the frozen config; the runout's spectra took 7 ms of each fleet run): treat the
    result as read-only."""
    return _draw_instance(config, tuple(sorted(speed_ratio.items())), int(instance_seed))


@functools.lru_cache(maxsize=64)
def _draw_instance(config, speed_ratio: tuple, instance_seed: int) -> Instance:
    speed_ratio = dict(speed_ratio)
    v = config.variability
    if v is None:
        return Instance()
    unbalance = draw_residual_unbalance(config, speed_ratio, v.balance, stream(instance_seed, 1)) \
        if v.balance is not None else ()
    misalignment = None
    if v.coupling is not None:
        rng = stream(instance_seed, 2)
        c = v.coupling
        misalignment = Misalignment(rng.uniform(0.2, 1.0) * c.parallel_tolerance_m, rng.uniform(0.0, 2 * math.pi),
                                    rng.uniform(0.2, 1.0) * c.angular_tolerance_rad, rng.uniform(0.0, 2 * math.pi),
                                    c.flex_plane_spacing_m)
    runout = None
    if v.runout is not None:
        runout = {b.name: draw_runout(v.runout, stream(instance_seed, 3, i)) for i, b in enumerate(config.bearings)}
    clearance = None
    if v.bearings is not None:
        rng = stream(instance_seed, 4)
        s = v.bearings.clearance_spread
        clearance = {}
        for b in config.bearings:       # one draw per bearing in order, with or without rolling elements
            u = rng.uniform(1.0 - s, 1.0 + s)
            if b.rolling_elements is not None:
                clearance[b.name] = u * b.rolling_elements.radial_clearance_m
    return Instance(unbalance, misalignment, runout, clearance)

"""One run of an instance (its day): the conditions the run seed fixes, as functions of the run's time t (s from its
first sample). Each part draws from its own stream, SeedSequence(run_seed, spawn_key=(21, 100 + k)):
  k = 0  oil temperature: start, equilibrium, wander
  k = 1  speed set point: offset and wander
  k = 2  load set point: offset and wander
  k = 3  the bearings' inner-to-outer ring temperature difference

Oil temperature: T(t) = T_eq - (T_eq - T_0) exp(-t / tau) + w(t): a first-order warm-up from the start temperature
T_0 ~ N(start_mean, start_sd) towards the equilibrium T_eq ~ N(eq_mean, eq_sd) (the gearbox's thermal time constant
tau: a lumped heat balance of oil, gears and casing), plus a slow wander w of the spec's RMS.
Set points: the speed and load a run holds are the commanded ones times (1 + offset + w(t)), offset ~ N(0, rms) per
run (the drive's reference and the dynamometer's torque control are calibrated only so well), w a slow wander.

Slow wanders are Gaussian processes by the spectral representation method (Shinozuka & Deodatis, "Simulation of
stochastic processes by spectral representation", Appl. Mech. Rev. 44(4), 1991): w(t) = sum_j A cos(2 pi f_j t +
phi_j) with WANDER_TERMS frequencies log-uniform between 1 / max_period and 1 / min_period (so each octave holds the
same variance: a 1/f spectrum there), phases uniform, A = rms sqrt(2 / WANDER_TERMS). A pure function of t, so a run
gives the same values however it is cut into blocks. Over a run much shorter than the periods, a wander is nearly a
constant plus a slow drift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STREAM = 21
WANDER_TERMS = 8
WANDER_GRID_S = 0.01              # the wander is linear between its values at multiples of this time
RING_DT_RANGE_K = (2.0, 8.0)      # inner minus outer ring temperature (K), uniform per run (SKF: 5-10 K at speed)


@dataclass(frozen=True)
class Wander:
    """A slow Gaussian wander w(t) = amplitude sum_j cos(omega_j t + phase_j) (module docstring), taken at
    multiples of WANDER_GRID_S and linear between them (the fastest term's period is seconds: the interpolation
    moves it by less than 1e-6 of its amplitude, and a block of samples costs a few cosines)."""

    amplitude: float
    omega_rad_s: tuple[float, ...]
    phase_rad: tuple[float, ...]

    def exact(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        out = np.zeros(t.shape)
        for w, p in zip(self.omega_rad_s, self.phase_rad, strict=True):
            out += np.cos(w * t + p)
        return self.amplitude * out

    def __call__(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        if t.size == 0:
            return np.zeros(t.shape)
        g0, g1 = math.floor(float(t.min()) / WANDER_GRID_S), math.floor(float(t.max()) / WANDER_GRID_S) + 1
        grid = np.arange(g0, g1 + 1) * WANDER_GRID_S
        return np.interp(t, grid, self.exact(grid))


def draw_wander(rng: np.random.Generator, rms: float, min_period_s: float, max_period_s: float) -> Wander:
    f = np.exp(rng.uniform(math.log(1.0 / max_period_s), math.log(1.0 / min_period_s), WANDER_TERMS))
    phase = rng.uniform(0.0, 2 * math.pi, WANDER_TERMS)
    return Wander(rms * math.sqrt(2.0 / WANDER_TERMS), tuple(float(x) for x in 2 * math.pi * f),
                  tuple(float(x) for x in phase))


@dataclass(frozen=True)
class RunConditions:
    """What one run seed fixes (module docstring). None parts: that mechanism is off."""

    oil_start_c: float | None = None
    oil_equilibrium_c: float | None = None
    oil_time_constant_s: float = 1.0
    oil_wander: Wander | None = None
    speed_offset: float = 0.0
    speed_wander: Wander | None = None
    load_offset: float = 0.0
    load_wander: Wander | None = None
    ring_temperature_difference_k: float = 0.0

    def oil_temperature_c(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        if self.oil_start_c is None:
            return np.full(t.shape, np.nan)
        warm = self.oil_equilibrium_c - (self.oil_equilibrium_c - self.oil_start_c) * np.exp(
            -t / self.oil_time_constant_s)
        return warm + (self.oil_wander(t) if self.oil_wander is not None else 0.0)

    def speed_factor(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        return 1.0 + self.speed_offset + (self.speed_wander(t) if self.speed_wander is not None else 0.0)

    def load_factor(self, t_s) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        return 1.0 + self.load_offset + (self.load_wander(t) if self.load_wander is not None else 0.0)


def _stream(seed: int, k: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STREAM, 100 + k)))


def draw_run(variability, run_seed: int) -> RunConditions:
    """The conditions of run `run_seed` under a rig's `Variability` (None: none)."""
    if variability is None:
        return RunConditions()
    kw = {}
    oil = variability.oil
    if oil is not None:
        rng = _stream(run_seed, 0)
        kw.update(oil_start_c=float(oil.start_mean_c + oil.start_sd_c * rng.standard_normal()),
                  oil_equilibrium_c=float(oil.equilibrium_mean_c + oil.equilibrium_sd_c * rng.standard_normal()),
                  oil_time_constant_s=oil.warm_time_constant_s,
                  oil_wander=draw_wander(rng, oil.wander_rms_k, 30.0, 1800.0) if oil.wander_rms_k > 0 else None)
    sp = variability.set_points
    if sp is not None:
        for k, name in ((1, "speed"), (2, "load")):
            rng = _stream(run_seed, k)
            kw[f"{name}_offset"] = float(getattr(sp, f"{name}_offset_rms") * rng.standard_normal())
            rms = getattr(sp, f"{name}_wander_rms")
            if rms > 0:
                kw[f"{name}_wander"] = draw_wander(rng, rms, sp.wander_min_period_s, sp.wander_max_period_s)
    if variability.bearings is not None:
        kw["ring_temperature_difference_k"] = float(_stream(run_seed, 3).uniform(*RING_DT_RANGE_K))
    return RunConditions(**kw)

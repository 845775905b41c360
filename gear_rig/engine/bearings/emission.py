"""What a healthy rolling-element bearing emits: the varying-compliance force of its elements passing through the
load zone, the lines its raceways' waviness and its elements' size spread add, and the broadband force of its
surface roughness; as a force pair on the shaft node (+F) and the housing point (-F), like a localized defect's
(gear_rig/engine/bearings/defects.py), in the same input columns.

Model (quasi-static element loads, rigid rings; the engine's linear bearing spring carries the mean load):
- Element j sits at psi_j = c + 2 pi j / Z (c the cage angle: FTF x (1 - s) times the shaft angle, from a random
  start; s the cage's slip, drawn per run in [0, MAX_CAGE_SLIP]). Its contact approach is
    delta_j = (delta_r e_L . e(psi_j) - c_r) cos(alpha) + w_o(psi_j) + w_i(psi_j - phi) + dD_j
  (delta_r: the rings' static radial approach along the load direction e_L, from the discrete Stribeck equilibrium
  of the static load, `gear_rig.model.bearings.load_zone`; c_r the radial clearance; w_o, w_i the outer and inner
  races' waviness, the inner one turning with the shaft angle phi; dD_j the element's diameter deviation;
  `gear_rig.model.bearings.quality` draws them from the bearing's quality class and the instance seed) and it carries
  Q_j = K_n max(delta_j, 0)^n (Hertz, `gear_rig.model.bearings.hertz`). The force of the elements on the shaft is
  -sum_j Q_j e(psi_j); what the linear spring does not already apply is
    F = F_ref - sum_j Q_j e(psi_j),   F_ref = that sum's mean over a ball pass of the ideal bearing
  (so F has no mean). With ideal surfaces F is Sunnersjoe's varying-compliance force (Sunnersjoe 1978, "Varying
  compliance vibrations of rolling bearings", JSV 58(3), 363-373): lines at the ball-pass frequency Z x FTF and its
  harmonics, both across and along the load. Waviness of order n adds the lines of Wardle 1988 and Aktuerk 1999
  (outer race: Z x FTF harmonics for n = kZ +- 1; inner race: k Z (1 - FTF) +- 1 orders of the shaft), the elements'
  size spread lines at FTF's harmonics.
- Roughness: each contact's approach also carries a random roughness r_j (RMS sigma_r of the class), rolled over at
  the contacts' surface speed v = |omega| D (1 - gamma^2) / 4: an exponential-autocorrelation profile (correlation
  length ROUGHNESS_CORRELATION_M; Whitehouse & Archard 1970, Proc. R. Soc. A 316, 97-121, for ground surfaces), so
  a first-order process of corner v / (2 pi l) in time, then averaged by the contact (a low-pass at v / (4 b), b =
  CONTACT_SEMI_WIDTH_M the contact's semi-width in the rolling direction). Independent per contact, its force
  sum_j k_j r_j e(psi_j) (k_j = n Q_j / delta_j the contact's stiffness) is drawn as a Gaussian pair with that
  covariance, sigma_r^2 sum_j k_j^2 e e^T: a broadband floor that grows with the load and the speed, modulated by
  the load zone, and the run seed's (Sawalhi & Randall 2008, MSSP 22, 1924-1951, add roughness the same way).

Assumptions: the static load of the commanded torque and gravity (gear_rig/engine/bearings/loads.py) sets delta_r
(updated with it, at the engine's LOAD_ZONE_SAMPLES); the dynamic response does not move the elements' loads (no
feedback into the contact: the linear spring is the bearing's stiffness in the structure); no element inertia,
centrifugal load or gyroscopic moment; waviness orders 2..WAVINESS_ORDERS (order 1 is runout, the rotor's 1x); the
blocked force is taken with the geometry's Hertzian stiffness, whatever linear stiffness the rig file gives the
bearing; the element sums are exact every round(fs / ANCHOR_RATE_HZ)-th sample and interpolated between
(emission_kernel.py), so the deterministic part is band-limited to about ANCHOR_RATE_HZ / 4 at high sample rates
(its lines above are weak), the roughness is drawn at every sample. Random numbers come in chunks of NOISE_CHUNK
draws, so any cut of a run into blocks gives the same samples.
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from gear_rig.engine.bearings.emission_kernel import (
    E_CLEAR,
    E_CONTACT,
    E_CORR,
    E_COS_A,
    E_COS_L,
    E_DELTA,
    E_EXP,
    E_FREF_X,
    E_FREF_Y,
    E_FS,
    E_FTF,
    E_KN,
    E_SIGMA,
    E_SIN_L,
    E_STRIDE,
    E_SURFACE,
    E_WMAX,
    E_Z,
    ES_ANGLE,
    ES_CAGE,
    N_ESTATE,
    N_PARAMS,
    emission_scan_all,
)
from gear_rig.model.bearings.hertz import element_stiffness_constant, load_deflection_exponent
from gear_rig.model.bearings.kinematics import BearingGeometry, defect_frequencies
from gear_rig.model.bearings.load_zone import load_distribution
from gear_rig.model.bearings.quality import draw_bearing_surfaces, quality_class

SEED_TAG = 0xE3155            # spawn-key tag of the emission's streams
MAX_CAGE_SLIP = 0.01          # the cage's mean slip behind its kinematic speed, drawn per run in [0, this]
ROUGHNESS_CORRELATION_M = 0.25e-3
CONTACT_SEMI_WIDTH_M = 0.15e-3
NOISE_CHUNK = 4096
ANCHOR_RATE_HZ = 12_500.0     # the element sums' rate (emission_kernel.py): every round(fs / this)-th sample
REFERENCE_POSITIONS = 64      # cage positions over one ball pass for the force's mean


def _generator(seq: np.random.SeedSequence) -> np.random.Generator:
    return np.random.Generator(np.random.SFC64(seq))


def approach_m(geometry: BearingGeometry, radial_load_n: float, stiffness_constant: float) -> float:
    """The rings' static radial approach delta_r (m) under a radial load (0 for none)."""
    if not radial_load_n > 0:
        return 0.0
    return load_distribution(geometry, radial_load_n, stiffness_constant=stiffness_constant).radial_deflection_m


def ideal_force_n(geometry: BearingGeometry, delta_r_m: float, load_direction_rad: float, cage_rad,
                  stiffness_constant: float) -> np.ndarray:
    """sum_j Q_j e(psi_j) [len(cage), 2] of the ideal bearing (no waviness) at cage angles cage_rad (numpy)."""
    cage = np.atleast_1d(np.asarray(cage_rad, dtype=float))
    z = geometry.n_elements
    psi = cage[:, None] + 2.0 * np.pi * np.arange(z)[None, :] / z
    ex = load_deflection_exponent(geometry)
    a = (delta_r_m * np.cos(psi - load_direction_rad) - geometry.radial_clearance_m) * math.cos(
        geometry.contact_angle_rad)
    q = stiffness_constant * np.maximum(a, 0.0) ** ex
    return np.stack([(q * np.cos(psi)).sum(axis=1), (q * np.sin(psi)).sum(axis=1)], axis=1)


class HealthyBearing:
    """One bearing's drawn geometry, parameters and load (module docstring); `BearingEmission` runs the kernel on
    all of them at once. params: its row of the kernel's parameters (may be a view the set owns)."""

    def __init__(self, name: str, geometry: BearingGeometry, sample_rate_hz: float, instance_seed: int,
                 run_seed: int, params: np.ndarray | None = None):
        self.name, self.geometry = name, geometry
        tag = zlib.crc32(name.encode())
        quality = quality_class(geometry.quality_class)
        self.surfaces = draw_bearing_surfaces(geometry.n_elements, quality,
                                              np.random.default_rng(np.random.SeedSequence(
                                                  int(instance_seed), spawn_key=(SEED_TAG, tag))))
        run = _generator(np.random.SeedSequence(int(run_seed), spawn_key=(SEED_TAG, tag, 1)))
        self.cage_slip = float(run.uniform(0.0, MAX_CAGE_SLIP))
        self.cage0_rad = float(run.uniform(0.0, 2.0 * math.pi))
        self.stiffness_constant = element_stiffness_constant(geometry)
        p = np.zeros(N_PARAMS) if params is None else params
        p[E_Z] = geometry.n_elements
        p[E_FTF] = defect_frequencies(geometry).ftf * (1.0 - self.cage_slip)
        p[E_KN] = self.stiffness_constant
        p[E_EXP] = load_deflection_exponent(geometry)
        p[E_CLEAR] = geometry.radial_clearance_m
        p[E_SIGMA] = quality.roughness_rms_m
        p[E_CORR] = ROUGHNESS_CORRELATION_M
        p[E_CONTACT] = CONTACT_SEMI_WIDTH_M
        p[E_SURFACE] = geometry.pitch_diameter_m * (1.0 - geometry.gamma ** 2) / 4.0
        p[E_FS] = float(sample_rate_hz)
        p[E_COS_A] = math.cos(geometry.contact_angle_rad)
        p[E_WMAX] = float(np.abs(self.surfaces.outer).max() + np.abs(self.surfaces.inner).max()) * (1 + 1e-9)
        p[E_STRIDE] = max(1, round(float(sample_rate_hz) / ANCHOR_RATE_HZ))
        self.params = p
        self._load = None

    def set_load(self, radial_load_n: float, direction_rad: float) -> None:
        """The static radial load (N) and the direction in which the shaft presses on the bearing (rad)."""
        key = (float(radial_load_n), float(direction_rad))
        if key == self._load:
            return
        self._load = key
        g, p = self.geometry, self.params
        delta = approach_m(g, key[0], self.stiffness_constant)
        cage = (np.arange(REFERENCE_POSITIONS) + 0.5) / REFERENCE_POSITIONS * 2.0 * np.pi / g.n_elements
        ref = ideal_force_n(g, delta, key[1], cage, self.stiffness_constant).mean(axis=0) if delta > 0 else (0, 0)
        p[E_DELTA], p[E_COS_L], p[E_SIN_L] = delta, math.cos(key[1]), math.sin(key[1])
        p[E_FREF_X], p[E_FREF_Y] = float(ref[0]), float(ref[1])


class BearingEmission:
    """The healthy emission of the bearings `bearings` (rig names, all with rolling-element geometry) of a model:
    `step(angles, speeds, out)` -> the force on each one's shaft node out[n, 2 x len(bearings)] (N, x and y per
    bearing); shaft_names: the engine's shaft order (columns of angles and speeds)."""

    def __init__(self, model, bearings: tuple[str, ...], sample_rate_hz: float, instance_seed: int, run_seed: int,
                 shaft_names):
        by_name = {b.name: b for b in model.config.bearings}
        self.bearings = tuple(bearings)
        nb = len(self.bearings)
        self.shaft_index = np.array([list(shaft_names).index(by_name[b].shaft) for b in self.bearings],
                                    dtype=np.int64)
        self._P = np.zeros((nb, N_PARAMS))
        self.sources = [HealthyBearing(b, by_name[b].rolling_elements, sample_rate_hz, instance_seed, run_seed,
                                       self._P[i]) for i, b in enumerate(self.bearings)]
        zmax = max([src.geometry.n_elements for src in self.sources] + [1])
        self._CZ, self._SZ, self._EL = (np.zeros((nb, zmax)) for _ in range(3))
        nt = max([src.surfaces.outer.size for src in self.sources] + [1])
        self._OUTER, self._INNER = np.zeros((nb, nt)), np.zeros((nb, nt))
        for i, src in enumerate(self.sources):
            z = src.geometry.n_elements
            self._CZ[i, :z] = np.cos(2.0 * np.pi * np.arange(z) / z)
            self._SZ[i, :z] = np.sin(2.0 * np.pi * np.arange(z) / z)
            self._EL[i, :z] = src.surfaces.element_m
            self._OUTER[i], self._INNER[i] = src.surfaces.outer, src.surfaces.inner
        self._state = np.zeros((nb, N_ESTATE))
        self._work = np.zeros(5)
        self._rng = _generator(np.random.SeedSequence(int(run_seed), spawn_key=(SEED_TAG, 2)))
        self._noise = np.zeros((0, 2 * nb))
        self._started = False

    def set_loads(self, loads: dict) -> None:
        """loads[bearing] = (static radial load in N, direction in which the shaft presses on the bearing, rad)."""
        for src in self.sources:
            src.set_load(*loads[src.name])

    def _draws(self, n: int) -> np.ndarray:
        while self._noise.shape[0] < n:
            self._noise = np.concatenate((self._noise, self._rng.standard_normal((NOISE_CHUNK, self._noise.shape[1]))))
        out, self._noise = self._noise[:n], self._noise[n:]
        return out

    def step(self, angles_rad: np.ndarray, speeds_rad_s: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The forces [n, 2 x bearings] for the shafts' angles and speeds [n, shafts] of one block (into out)."""
        n = angles_rad.shape[0]
        out = np.zeros((n, 2 * len(self.bearings))) if out is None else out
        if n == 0:
            return out
        if not self._started:
            for i, src in enumerate(self.sources):
                a0 = float(angles_rad[0, self.shaft_index[i]])
                self._state[i, ES_ANGLE] = a0
                self._state[i, ES_CAGE] = (src.cage0_rad + src.params[E_FTF] * a0) % (2.0 * math.pi)
            self._started = True
        emission_scan_all(np.ascontiguousarray(angles_rad, dtype=float),
                          np.ascontiguousarray(speeds_rad_s, dtype=float), self.shaft_index, self._P, self._CZ,
                          self._SZ, self._OUTER, self._INNER, self._EL, self._draws(n), self._state, self._work, out)
        return out

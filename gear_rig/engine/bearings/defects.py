"""Localized rolling-element-bearing defects as impact trains: the force pair on the shaft node (+F) and the housing
point (-F) of one bearing, per sample.

Model (McFadden & Smith 1984, "Model for the vibration produced by a single point defect in a rolling element
bearing", JSV 96(1); slip and pulse after Randall & Antoni 2011, MSSP 25, 485-520, and Sawalhi & Randall 2008,
MSSP 22, 1924-1951). Shaft angle phi (rad, signed), outer race fixed in the housing, kinematics of
`gear_rig.model.bearings.kinematics` (per unit shaft rate: FTF, BPFO, BPFI, BSF; gamma = d cos(alpha) / D):

- Carrier angles: the cage (element 0) at c = FTF x phi (FTF x the shaft's angle at the first sample, then
  integrated); element j at c + 2 pi j / Z. Angles are absolute (counter-clockwise from the rig's x axis), the load
  direction beta_L is the direction in which the shaft presses on the bearing (the centre of the load zone).
- Impacts: each kind has an impact phase that grows by one per impact (all at impact_rate per shaft revolution):
    outer  Z (c - beta_d) / 2 pi, defect fixed at beta_d = beta_L + angle (beta_L at onset)  -> BPFO
    inner  Z (phi + angle - c) / 2 pi, the defect turns with the shaft                        -> BPFI
    ball   2 x BSF x phi / 2 pi: the defect meets the outer and the inner race once each per spin -> 2 BSF
    cage   (c + angle - beta_L) / 2 pi: the damaged pocket passes the load direction           -> FTF
  Slip: the phase travelled between impacts is 1 + s e_i with e_i standard normal (clipped to +-4), s = slip_std
  (default 0.75 %), a jitter of every interval (Randall & Antoni 2011, sec. 2.2: 1-2 % random slip), so the impact
  times random-walk about the kinematic ones and the higher harmonics of the envelope spectrum smear. The e_i are
  drawn in impact order from a seeded SFC64 generator (in chunks of JITTER_CHUNK): any cut into blocks gives the
  same impacts. The carrier and defect positions follow the kinematic angles (the slip is not fed back into them).
- Amplitude: the element at the defect's position beta carries Q = Q_max [1 - (1 - cos psi) / (2 eps)]^n
  (psi = beta - beta_L; Stribeck/Harris load zone from `gear_rig.model.bearings.load_zone`: eps from the discrete
  load distribution with the radial clearance, Q_max = F_r / (Z J_r(eps) cos alpha); n = 3/2 balls, 10/9 rollers).
  Crossing a defect of width w, the element cannot follow the surface into it: its contact approach drops by the
  sagitta h = w^2 / (8 R) of the defect's chord, R the relative radius of curvature in the rolling direction,
  1/R = 2/d - 2/D_o on the outer race (D_o = D + d cos alpha), 2/d + 2/D_i on the inner one (D_i = D - d cos alpha)
  (w^2 / (4 d) on a flat race; Sawalhi & Randall 2008, sec. 3.3: the element does not reach the bottom of a
  narrow spall). With Hertz's Q = K_n delta^n (K_n from `gear_rig.model.bearings.hertz`) the element's load drops by
    dQ = Q - K_n max(delta_Q - h, 0)^n,   delta_Q = (Q / K_n)^(1/n)
  (all of Q when h >= delta_Q: the element unloads completely). A rolling-element defect alternates races: its
  outer-race impacts (even ones) take D_o, its inner-race impacts (odd ones) D_i, so BSF itself shows as well.
  A rolling-element defect meets the races only while it lies on the element's rolling track: the spin axis of a
  ball wanders (Randall & Antoni 2011, sec. 2.2: a ball fault need not contact a race at every ball revolution,
  which is why ball faults are the hardest of the CWRU set to diagnose: Smith & Randall 2015, MSSP 64-65, 100-131),
  so the defect's offset from the track is a first-order random sequence over the impacts (stationary standard
  deviation BALL_WANDER x the element diameter, correlation exp(-1 / BALL_WANDER_IMPACTS) from one impact to the
  next), and an impact carries the share max(0, 1 - |offset| / band) of its load loss, band = BALL_BAND x the
  element diameter (the contact ellipse's half length across the track) plus half the defect's size: about half
  of the impacts land, most of them weakened.
  Cage (a modelling choice; no standard model of a localized cage fault exists, and Randall & Antoni note that
  cage faults show mainly as FTF modulation): the element in a pocket worn open by w runs loose; once per cage
  revolution, as the pocket passes the load direction where that element carries Q_max, it is knocked against the
  outer race like an element crossing an outer-race defect of width w (the same dQ and pulse).
- Direction: the element at beta pushes the inner race with -Q e(beta) and the outer race with +Q e(beta),
  e(beta) = (cos beta, sin beta); losing dQ adds +dQ e(beta) on the shaft and -dQ e(beta) on the housing, with beta
  taken at the impact (an inner-race defect turns by 4 w / (D (1 - gamma^2)) rad over its pulse, 3 deg for 1 mm on
  a 77.5 mm pitch circle at any speed; neglected).
- Pulse: the load loss lasts the transit time over the defect, T = w / v, v = |omega| D (1 - gamma^2) / 4 (the
  rolling contact's surface speed, the same on both races and the element without slip), with peak dQ and impulse
  dQ T / 2, and the entry / exit shape of Sawalhi & Randall (2011, "Vibration response of spalled rolling element
  bearings", MSSP 25, 846-870): entering, the element de-stresses gradually (a half-cosine rise over T - T_x, low
  frequency), leaving, it is re-stressed abruptly at the exit edge (a half-cosine fall over T_x = EXIT_S = 20 us,
  about a Hertz contact time, at least one sample, at most T / 2), which is the impulsive event; so the
  high-frequency content grows with the load drop dQ whatever the spall's length, and a longer spall adds the
  lower-frequency entry. Rendered at the sample rate fs: a pulse shorter than
  MIN_PULSE_SAMPLES samples is stretched to that length with the same impulse (a 4-sample pulse has its first
  spectral zero near Nyquist; with the box average below, it keeps ~95 % of a shorter pulse's content up to fs / 16),
  one longer than MAX_PULSE_S (below ~100 rpm for a 1 mm defect) is cut to MAX_PULSE_S with the same peak. Each
  sample holds the pulse's mean
  over the sample interval that ends at it (a causal box average, half a sample of delay): the samples' sum times
  1/fs is the impulse exactly, at any sample rate and sub-sample impact time. Impact times are interpolated between
  samples from the shaft angle; pulses that run past a block's end are carried into the next (overlap-add).

Assumptions: rigid rings on a rigid housing seat (the engine's linear bearing stiffness carries the mean load);
the static radial load and its direction per block come from the engine's static solution (no load from the
impacts themselves, no change of the load zone by the dynamic response); one element at a time in a defect
(size <= half the element diameter, `bearing_faults.max_size_mm`); no element inertia or contact damping in the
pulse (the structure's response supplies the ringing); zero load gives no impacts.

`defect_scan` is the per-sample kernel (numba via `gear_rig.engine.base.jit`, plain loops, state carried between calls);
`BearingDefectSource` drives it block by block; `reference_force` computes the same model over a whole record with
numpy (vectorised crossing search, independent of the kernel's incremental bookkeeping); `BearingDefectSet` holds
all defects of a model for the engine.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from gear_rig.engine.bearings.impact_kernel import (
    E_TIME,
    N_PARAMS,
    N_STATE,
    P_ANGLE,
    P_BAND,
    P_EXIT,
    P_EXP,
    P_FS,
    P_FTF,
    P_H_IN,
    P_H_OUT,
    P_KIND,
    P_KN,
    P_MAX_T,
    P_MIN_W,
    P_RATE,
    P_SLIP,
    P_TRANSIT,
    P_WANDER,
    P_WANDER_RHO,
    S_ANGLE,
    S_CAGE,
    S_DIR,
    S_EVENTS,
    S_REMAINING,
    S_SHORT,
    S_SPEED,
    S_USED,
    defect_scan,
)
from gear_rig.engine.faults.bearing import BearingDefect, validate_bearing_defects
from gear_rig.model.bearings.hertz import element_stiffness_constant, load_deflection_exponent
from gear_rig.model.bearings.kinematics import BearingGeometry, defect_frequencies, defect_rates
from gear_rig.model.bearings.load_zone import load_distribution, stribeck_max_load_n

KIND_CODE = {"outer": 0, "inner": 1, "ball": 2, "cage": 3}
MIN_PULSE_SAMPLES = 4.0
MAX_PULSE_S = 5e-3
EXIT_S = 2e-5               # the re-stressing at a spall's exit edge (Sawalhi & Randall 2011): ~ a Hertz contact time
JITTER_CLIP = 4.0
BALL_WANDER = 0.15           # stationary std of a ball defect's offset from the rolling track, x element diameter
BALL_WANDER_IMPACTS = 20.0   # impacts over which that offset decorrelates (1/e)
BALL_BAND = 0.1              # half length of the contact ellipse across the track, x element diameter
JITTER_CHUNK = 256
SEED_TAG = 0xBEA51           # spawn-key tag of the defect streams (the sensor chain uses the seed's first spawn)
TWO_PI = 2.0 * math.pi



@dataclass(frozen=True)
class DefectModel:
    """The numbers of one defect that the kernel uses (SI). rate_per_rad: impacts per radian of shaft rotation;
    transit_m: T = transit_m / |omega| (s) is the transit time over the defect."""

    kind: str
    size_m: float
    rate_per_rad: float
    ftf: float
    angle_rad: float
    depth_outer_m: float
    depth_inner_m: float
    transit_m: float
    stiffness_constant: float
    exponent: float
    slip_std: float
    wander_m: float = 0.0
    wander_rho: float = 0.0
    band_m: float = 1.0

    def params(self, sample_rate_hz: float) -> np.ndarray:
        p = np.zeros(N_PARAMS)
        p[P_WANDER], p[P_WANDER_RHO], p[P_BAND] = self.wander_m, self.wander_rho, self.band_m
        p[P_KIND], p[P_RATE], p[P_FTF], p[P_ANGLE] = KIND_CODE[self.kind], self.rate_per_rad, self.ftf, self.angle_rad
        p[P_H_OUT], p[P_H_IN], p[P_TRANSIT] = self.depth_outer_m, self.depth_inner_m, self.transit_m
        p[P_KN], p[P_EXP], p[P_SLIP] = self.stiffness_constant, self.exponent, self.slip_std
        p[P_FS], p[P_MIN_W], p[P_MAX_T] = sample_rate_hz, MIN_PULSE_SAMPLES, MAX_PULSE_S
        p[P_EXIT] = exit_samples(sample_rate_hz)
        return p


def exit_samples(sample_rate_hz: float) -> float:
    """The exit (re-stressing) edge of a pulse in samples: EXIT_S, at least one sample."""
    return max(EXIT_S * sample_rate_hz, 1.0)


def defect_depths_m(size_m: float, geometry: BearingGeometry) -> tuple[float, float]:
    """Approach lost by an element crossing a defect of width size_m on the outer and on the inner race (m): the
    sagitta w^2 / (8 R) with 1/R = 2/d -+ 2/D_(o,i) (module docstring)."""
    d, ca = geometry.element_diameter_m, math.cos(geometry.contact_angle_rad)
    d_outer = geometry.pitch_diameter_m + d * ca
    d_inner = geometry.pitch_diameter_m - d * ca
    w2 = size_m * size_m / 8.0
    return w2 * (2.0 / d - 2.0 / d_outer), w2 * (2.0 / d + 2.0 / d_inner)


def surface_speed_m_s(speed_rad_s: float, geometry: BearingGeometry) -> float:
    """Speed of the rolling contact over both races and the element: |omega| D (1 - gamma^2) / 4."""
    return abs(speed_rad_s) * geometry.pitch_diameter_m * (1.0 - geometry.gamma ** 2) / 4.0


def defect_model(defect: BearingDefect, geometry: BearingGeometry, stiffness_constant: float | None = None
                 ) -> DefectModel:
    """The kernel's numbers for `defect` on a bearing of `geometry`; stiffness_constant: K_n (N/m^n), None = from the
    Hertzian contact of the geometry."""
    size = defect.size_mm * 1e-3
    h_out, h_in = defect_depths_m(size, geometry)
    k_n = element_stiffness_constant(geometry) if stiffness_constant is None else float(stiffness_constant)
    return DefectModel(kind=defect.kind, size_m=size,
                       rate_per_rad=defect_rates(defect.kind, geometry).impact_rate / TWO_PI,
                       ftf=defect_frequencies(geometry).ftf, angle_rad=math.radians(defect.angle_deg),
                       depth_outer_m=h_out, depth_inner_m=h_in,
                       transit_m=4.0 * size / (geometry.pitch_diameter_m * (1.0 - geometry.gamma ** 2)),
                       stiffness_constant=k_n, exponent=load_deflection_exponent(geometry), slip_std=defect.slip_std,
                       **ball_wander(defect.kind, size, geometry))


def ball_wander(kind: str, size_m: float, geometry: BearingGeometry) -> dict:
    """The track-offset model of a rolling-element defect (module docstring; none for the other kinds)."""
    if kind != "ball":
        return {}
    d = geometry.element_diameter_m
    return {"wander_m": BALL_WANDER * d, "wander_rho": math.exp(-1.0 / BALL_WANDER_IMPACTS),
            "band_m": BALL_BAND * d + 0.5 * size_m}


def load_zone(geometry: BearingGeometry, radial_load_n: float, stiffness_constant: float | None = None
              ) -> tuple[float, float]:
    """(Q_max in N, load-zone parameter eps) of a static radial load: eps from the discrete equilibrium with the
    bearing's radial clearance, Q_max = F_r / (Z J_r(eps) cos alpha). (0, 0.5) for no load."""
    if not radial_load_n > 0:
        return 0.0, 0.5
    ld = load_distribution(geometry, radial_load_n, stiffness_constant=stiffness_constant)
    eps = ld.load_zone_parameter
    return stribeck_max_load_n(radial_load_n, geometry, eps), eps


def load_loss_n(q_n, depth_m, stiffness_constant: float, exponent: float):
    """dQ = Q - K_n max(delta_Q - h, 0)^n, delta_Q = (Q / K_n)^(1/n) (numpy, elementwise)."""
    q = np.asarray(q_n, dtype=float)
    delta = np.where(q > 0, np.maximum(q, 0.0) / stiffness_constant, 0.0) ** (1.0 / exponent)
    rest = np.maximum(delta - depth_m, 0.0)
    return np.where(q > 0, q - stiffness_constant * rest ** exponent, 0.0)


def initial_state(model: DefectModel, angle_rad: float, speed_rad_s: float, load_direction_rad: float,
                  defect_direction_rad: float) -> tuple[float, float]:
    """(phase to the first impact in (0, 1], cage angle) at a defect's first sample (module docstring)."""
    cage = model.ftf * angle_rad
    if model.kind == "outer":                       # Z (c - beta_d) / 2 pi, Z / 2 pi = rate / FTF
        x = model.rate_per_rad / model.ftf * (cage - defect_direction_rad)
    elif model.kind == "inner":                     # Z (phi + angle - c) / 2 pi, Z / 2 pi = rate / (1 - FTF)
        x = model.rate_per_rad / (1.0 - model.ftf) * (angle_rad + model.angle_rad - cage)
    elif model.kind == "ball":
        x = model.rate_per_rad * angle_rad
    else:
        x = (cage + model.angle_rad - load_direction_rad) / TWO_PI
    rem = (math.ceil(x) - x) if speed_rad_s >= 0 else (x - math.floor(x))
    if rem <= 1e-12:
        rem = 1.0
    return rem, cage


def defect_seed(seed: int, defect: BearingDefect) -> np.random.SeedSequence:
    """The slip stream of a defect: from the engine's noise seed and the defect's identity (bearing, kind), so adding
    or removing another defect does not change this one's impacts."""
    return np.random.SeedSequence(int(seed), spawn_key=(SEED_TAG, zlib.crc32(defect.bearing.encode()),
                                                        KIND_CODE[defect.kind]))


def _generator(seed) -> np.random.Generator:
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return np.random.Generator(np.random.SFC64(seq))


def _wrapped_steps(angle: np.ndarray, previous: float) -> np.ndarray:
    d = np.diff(np.concatenate(([previous], angle)))
    return d - TWO_PI * np.floor((d + math.pi) / TWO_PI)


def _jitter_bound(model: DefectModel, steps: np.ndarray) -> int:
    """Slip draws enough for the impacts over these angle steps: the travel over the shortest interval, plus one
    per reversal (each may bring the impact just passed back)."""
    travel = model.rate_per_rad * float(np.abs(steps).sum())
    s = np.sign(steps[steps != 0])
    reversals = int(np.count_nonzero(s[1:] != s[:-1])) + 1
    impacts = int(travel / (1.0 - JITTER_CLIP * model.slip_std)) + 2 + reversals
    return 2 * impacts if model.wander_m > 0 else impacts


class BearingDefectSource:
    """One defect's force on the shaft node, block by block (module docstring). seed: an int (the engine's noise
    seed; the stream is `defect_seed(seed, defect)`) or a SeedSequence used as is. Call `set_load` before `step`
    (and again when the static load changes); `step(angle, speed)` returns the force [n, 2] (x, y) in N on the
    shaft; the housing point takes its negative. record_events: keep every impact's record in `events`."""

    def __init__(self, defect: BearingDefect, geometry: BearingGeometry, sample_rate_hz: float, seed=0, *,
                 stiffness_constant: float | None = None, record_events: bool = False,
                 model: DefectModel | None = None):
        self.defect, self.geometry = defect, geometry
        self.sample_rate_hz = float(sample_rate_hz)
        # model: the kernel's numbers given directly (a planet bearing's, gear_rig/engine/bearings/planet_defects.py)
        self.model = defect_model(defect, geometry, stiffness_constant) if model is None else model
        self._p = self.model.params(self.sample_rate_hz)
        self._state = np.zeros(N_STATE)
        self._tail = np.zeros((int(math.ceil(MAX_PULSE_S * self.sample_rate_hz + MIN_PULSE_SAMPLES)) + 4, 2))
        self._rng = _generator(defect_seed(seed, defect) if not isinstance(seed, np.random.SeedSequence) else seed)
        self._jitter = np.zeros(0)
        self._started = False
        self.radial_load_n, self.q_max_n, self.epsilon, self.load_direction_rad = 0.0, 0.0, 0.5, 0.0
        self.defect_direction_rad = 0.0
        self.sample_index = 0
        self.record_events = record_events
        self.events: list[np.ndarray] = []

    def set_load(self, radial_load_n: float, direction_rad: float) -> None:
        """The bearing's static radial load (N, >= 0) and the direction in which the shaft presses on it (rad)."""
        load, direction = float(radial_load_n), float(direction_rad)
        if not (math.isfinite(load) and load >= 0 and math.isfinite(direction)):
            raise ValueError(f"bearing {self.defect.bearing!r}: static load must be finite and >= 0 with a finite "
                             f"direction, got {radial_load_n!r} N at {direction_rad!r} rad")
        if load != self.radial_load_n:
            self.q_max_n, self.epsilon = load_zone(self.geometry, load, self.model.stiffness_constant)
            self.radial_load_n = load
        self.load_direction_rad = direction

    def step(self, angle_rad, speed_rad_s, out: np.ndarray | None = None) -> np.ndarray:
        angle = np.ascontiguousarray(angle_rad, dtype=float)
        speed = np.ascontiguousarray(speed_rad_s, dtype=float)
        n = angle.shape[0]
        if angle.ndim != 1 or speed.shape != angle.shape:
            raise ValueError(f"angle and speed must be 1-D arrays of one length, got shapes {angle.shape} and "
                             f"{speed.shape}")
        out = np.empty((n, 2)) if out is None else out
        if n == 0:
            return out
        st = self._state
        if not self._started:
            if self.model.kind == "outer":     # (the stationary race's defect: a planet bearing's pin has it too)
                self.defect_direction_rad = self.load_direction_rad + self.model.angle_rad
            rem, cage = initial_state(self.model, float(angle[0]), float(speed[0]), self.load_direction_rad,
                                      self.defect_direction_rad)
            st[S_ANGLE], st[S_SPEED], st[S_REMAINING], st[S_CAGE] = angle[0], speed[0], rem, cage
            st[S_DIR] = 1.0 if speed[0] >= 0 else -1.0      # as initial_state counts the first impact
            self._started = True
        need = _jitter_bound(self.model, _wrapped_steps(angle, st[S_ANGLE]))
        while self._jitter.size < need:
            self._jitter = np.concatenate((self._jitter, self._rng.standard_normal(JITTER_CHUNK)))
        st[S_USED] = 0.0
        st[S_EVENTS] = 0.0
        ev = np.zeros((need if self.record_events else 0, 5))
        defect_scan(angle, speed, self._p, self.q_max_n, self.epsilon, self.load_direction_rad,
                    self.defect_direction_rad, self._jitter, st, self._tail, out, ev)
        if st[S_SHORT]:
            raise RuntimeError(f"bearing defect {self.defect}: ran out of slip draws (a bug: the bound was {need})")
        used = int(st[S_USED])
        self._jitter = self._jitter[used:]
        if self.record_events and st[S_EVENTS]:
            ev = ev[:int(st[S_EVENTS])].copy()
            ev[:, E_TIME] += self.sample_index
            self.events.append(ev)
        self.sample_index += n
        return out

    def event_table(self) -> np.ndarray:
        """All recorded impacts [m, 5] (E_* columns; E_TIME in samples from the first sample)."""
        return np.concatenate(self.events) if self.events else np.zeros((0, 5))


def reference_force(defect: BearingDefect, geometry: BearingGeometry, sample_rate_hz: float, seed, angle_rad,
                    speed_rad_s, radial_load_n: float, load_direction_rad: float, *,
                    stiffness_constant: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The same model over a whole record with numpy: (force [n, 2] on the shaft, events [m, 5] with E_TIME in
    samples). Impact phases by cumulative sums and a sorted search over each stretch of one rotation direction,
    instead of the kernel's per-sample bookkeeping."""
    angle = np.asarray(angle_rad, dtype=float)
    speed = np.asarray(speed_rad_s, dtype=float)
    n, fs = angle.size, float(sample_rate_hz)
    m = defect_model(defect, geometry, stiffness_constant)
    q_max, eps = load_zone(geometry, radial_load_n, m.stiffness_constant)
    defect_dir = load_direction_rad + m.angle_rad if defect.kind == "outer" else 0.0
    first, cage0 = initial_state(m, angle[0], speed[0], load_direction_rad, defect_dir)
    steps = _wrapped_steps(angle, angle[0])                      # steps[0] = 0
    unwrapped = angle[0] + np.cumsum(steps)
    rng = _generator(defect_seed(seed, defect) if not isinstance(seed, np.random.SeedSequence) else seed)
    count = _jitter_bound(m, steps)
    e = np.concatenate([rng.standard_normal(JITTER_CHUNK) for _ in range(-(-count // JITTER_CHUNK))])
    e_track, e = (e[0::2], e[1::2]) if m.wander_m > 0 else (None, e)     # per impact: [track offset, slip]
    intervals = 1.0 + m.slip_std * np.clip(e, -JITTER_CLIP, JITTER_CLIP)
    # monotone stretches between reversals: the impact phase runs on within one; at a reversal the next impact is
    # the one just passed, (1 - remaining) back (the kernel's rule)
    sign = np.sign(steps)
    sign[0] = 1.0 if speed[0] >= 0 else -1.0
    for i in range(1, n):
        if sign[i] == 0.0:
            sign[i] = sign[i - 1]
    cuts = np.concatenate(([1], np.flatnonzero(sign[1:] != sign[:-1]) + 1, [n])) if n > 1 else np.array([1, 1])
    ks, fs_, used, rem = [], [], 0, first
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b <= a:
            continue
        if a > 1 and sign[a] != sign[a - 1]:
            rem = max(1.0 - rem, 1e-12)
        travel = np.concatenate(([0.0], np.cumsum(m.rate_per_rad * np.abs(steps[a:b]))))
        th = rem + np.concatenate(([0.0], np.cumsum(
            intervals[used:used + int(travel[-1] / (1.0 - JITTER_CLIP * m.slip_std)) + 4])))
        hit = th[th <= travel[-1]]
        j = np.searchsorted(travel, hit, side="left")
        ks.append(a - 1 + j)
        fs_.append((hit - travel[j - 1]) / (travel[j] - travel[j - 1]))
        used += len(hit)
        rem = th[len(hit)] - travel[-1]
    k = np.concatenate(ks).astype(np.intp) if ks else np.zeros(0, dtype=np.intp)
    f = np.concatenate(fs_) if fs_ else np.zeros(0)
    phi = unwrapped[k - 1] + f * steps[k]
    w = np.abs(speed[k - 1] + f * (speed[k] - speed[k - 1]))
    idx = np.arange(k.size)
    beta = {"outer": np.full(idx.size, defect_dir), "inner": phi + m.angle_rad,
            "ball": cage0 + m.ftf * (phi - angle[0]) + m.angle_rad,
            "cage": np.full(idx.size, float(load_direction_rad))}[defect.kind]
    base = 1.0 - (1.0 - np.cos(beta - load_direction_rad)) / (2.0 * eps)
    q = q_max * np.where(base > 0, np.maximum(base, 0.0) ** m.exponent, 0.0)
    inner_hit = (defect.kind == "inner") | ((defect.kind == "ball") & (idx % 2 == 1))
    dq = load_loss_n(q, np.where(inner_hit, m.depth_inner_m, m.depth_outer_m), m.stiffness_constant, m.exponent)
    if m.wander_m > 0 and idx.size:
        offset = np.empty(idx.size)
        offset[0] = m.wander_m * e_track[0]
        innovation = math.sqrt(1.0 - m.wander_rho ** 2) * m.wander_m
        for i in range(1, idx.size):
            offset[i] = m.wander_rho * offset[i - 1] + innovation * e_track[i]
        dq = dq * np.maximum(0.0, 1.0 - np.abs(offset) / m.band_m)
    big_t = np.where(w * MAX_PULSE_S <= m.transit_m, MAX_PULSE_S, m.transit_m / np.maximum(w, 1e-300))
    width = big_t * fs
    tr = np.maximum(width, MIN_PULSE_SAMPLES)
    amp = dq * width / tr
    tau = k - 1.0 + f
    force = np.zeros((n, 2))
    span = int(np.ceil(tr.max())) + 2 if tr.size else 0
    tx = np.minimum(exit_samples(fs), 0.5 * tr)
    te = tr - tx

    def integral(u, i):       # the pulse's integral from its start to u (samples), as the kernel's pulse_integral
        v = np.clip(u - te[i], 0.0, None)
        rise = 0.5 * (np.minimum(u, te[i]) - te[i] / np.pi * np.sin(np.pi * np.minimum(u, te[i]) / te[i]))
        return rise + np.where(v > 0, 0.5 * (v + tx[i] / np.pi * np.sin(np.pi * v / tx[i])), 0.0)

    for i in np.flatnonzero(amp > 0):
        j = np.floor(tau[i]) + 1 + np.arange(span)
        lo = np.clip(j - 1.0 - tau[i], 0.0, tr[i])
        hi = np.clip(j - tau[i], 0.0, tr[i])
        g = integral(hi, i) - integral(lo, i)
        keep = j < n
        ji = j[keep].astype(np.intp)
        force[ji, 0] += amp[i] * np.cos(beta[i]) * g[keep]
        force[ji, 1] += amp[i] * np.sin(beta[i]) * g[keep]
    events = np.column_stack([tau, dq, beta, q, big_t])
    return force, events


class BearingDefectSet:
    """All bearing defects of a model: one `BearingDefectSource` per defect, forces summed per bearing.

    shaft_names: the engine's shaft order (columns of the angle and speed arrays passed to `step`). `bearings` lists
    the defective bearings in rig order; `step` returns the force on each one's shaft node [n, len(bearings), 2] (N);
    its housing point takes the negative."""

    def __init__(self, model, defects: tuple[BearingDefect, ...], sample_rate_hz: float, seed: int,
                 shaft_names, *, record_events: bool = False, previous: BearingDefectSet | None = None):
        from gear_rig.engine.bearings.planet_defects import PlanetAngle, planet_bearing, planet_defect_model
        from gear_rig.engine.faults.bearing import defect_bearing_names
        validate_bearing_defects(tuple(defects), model)
        by_name = {b.name: b for b in model.config.bearings}
        self.bearings = defect_bearing_names(model, defects)     # the rig's bearings, then planet bearings
        self.shaft_index = np.array([list(shaft_names).index(by_name[b].shaft) if b in by_name else -1
                                     for b in self.bearings], dtype=int)
        # a planet bearing's rotating race is its planet (relative to the carrier): its angle from the input's
        self.planet_angles = {}
        for b in self.bearings:
            if b not in by_name:
                stage, _ = planet_bearing(model, b)
                self.planet_angles[b] = (previous.planet_angles.get(b) if previous is not None else None) or \
                    PlanetAngle(stage.train.speed_ratio["planet_relative"], list(shaft_names).index(
                        model.config.drive.shaft))
        # a defect that `previous` already has keeps its source (state, slip stream, pulses in flight): changing
        # the other defects does not change its impacts
        kept = {src.defect: src for _, src in (previous.sources if previous is not None else ())}

        def source(d):
            if d.bearing in by_name:
                return BearingDefectSource(d, by_name[d.bearing].rolling_elements, sample_rate_hz, seed,
                                           record_events=record_events)
            geometry = planet_bearing(model, d.bearing)[0].config.planets.bearing.rolling_elements
            return BearingDefectSource(d, geometry, sample_rate_hz, seed, record_events=record_events,
                                       model=DefectModel(**planet_defect_model(d, geometry)))
        self.sources = [(self.bearings.index(d.bearing), kept.get(d) or source(d)) for d in defects]

    def set_loads(self, loads: dict) -> None:
        """loads[bearing] = (static radial load in N, direction in which the shaft presses on the bearing, rad)."""
        for b, src in self.sources:
            src.set_load(*loads[self.bearings[b]])

    def step(self, angles_rad: np.ndarray, speeds_rad_s: np.ndarray) -> np.ndarray:
        n = angles_rad.shape[0]
        out = np.zeros((n, len(self.bearings), 2))
        buf = np.empty((n, 2))
        planets = {name: p.step(angles_rad, speeds_rad_s) for name, p in self.planet_angles.items()}
        for b, src in self.sources:
            s = self.shaft_index[b]
            if s < 0:           # a planet bearing: the planet's angle and speed relative to the carrier
                angle, speed = planets[self.bearings[b]]
                out[:, b] += src.step(angle, speed, buf)
                continue
            out[:, b] += src.step(angles_rad[:, s], speeds_rad_s[:, s], buf)
        return out

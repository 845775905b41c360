"""Virtual sensor chain applied to the ideal sensor signals: the sensor's mechanical response (an accelerometer's
mounted resonance, `gear_rig.engine.sensors.mounted_resonance`), seeded white noise, sensitivity, a cascade of
second-order sections (anti-alias Butterworth filter; state carried between blocks), range clipping and ADC
quantisation. The per-sample work is one compiled kernel (`_chain`, transposed direct form II sections as
scipy.signal.sosfilt) over groups of up to 8 channels with the same chain: each section runs over a whole block for
the 8 channels at once, their recursions interleaved (one channel's recursion waits on its own previous sample; 8
independent ones keep the floating-point units busy). It reads and writes the block's sample-major layout and is
compiled without fast-math, so a channel's samples do not depend on which channels are computed with it (the engine
computes only the channels asked for: `keep`).

Noise: white with the spec's density D (units/sqrt(Hz)), i.e. sigma = D sqrt(fs / 2) per sample, drawn in
sample order, so a run's noise does not depend on block sizes. Channels with an anti-alias filter get uniform
white noise of that variance: 16-bit draws (the raw 64-bit outputs of an SFC64 generator seeded with `seed`,
four per output, unused ones carried to the next block), mapped to the 65536 half-integers -32767.5 .. 32767.5
(zero mean, variance (65536^2 - 1) / 12, a step of 5e-5 sigma), ~10x cheaper than normal draws; the same flat
spectrum, and after the band-limiting filter, which sums many samples, Gaussian to within a kurtosis of a few
percent. Unfiltered channels get normal noise from a second generator (SFC64 of the seed's first spawned
SeedSequence), so the two kinds of noise do not share a stream.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.signal

from gear_rig.engine.base.jit import njit
from gear_rig.engine.base.types import SensorSpec
from gear_rig.engine.sensors.mounted_resonance import mounted_resonance_sos
from gear_rig.errors import ConfigError

MAX_SECTIONS = 4
MAX_MECHANICAL_SECTIONS = 2
MAX_RESONANCE_ERROR = 0.25      # largest magnitude error of the mounted resonance's digital form up to the band
LANES = 8                       # channels filtered at once (`_sections8`; a remainder of <= 4 in `_sections4`)


@njit(refcount=False, exact=True)
def _sections8(w, n, coef, st, j0, count):
    """`count` biquad sections over the 8 lanes w[:n, 0:8] (kept channels j0 .. j0 + 7) at once: their
    recursions are independent, so they interleave instead of each waiting on its own. coef [section, coefficient,
    lane] (b0 b1 b2 1 a1 a2, here b c d - e f), st [section, state, lane] (here p q)."""
    for i in range(count):
        b0, b1, b2, b3 = coef[i, 0, j0], coef[i, 0, j0 + 1], coef[i, 0, j0 + 2], coef[i, 0, j0 + 3]
        b4, b5, b6, b7 = coef[i, 0, j0 + 4], coef[i, 0, j0 + 5], coef[i, 0, j0 + 6], coef[i, 0, j0 + 7]
        c0, c1, c2, c3 = coef[i, 1, j0], coef[i, 1, j0 + 1], coef[i, 1, j0 + 2], coef[i, 1, j0 + 3]
        c4, c5, c6, c7 = coef[i, 1, j0 + 4], coef[i, 1, j0 + 5], coef[i, 1, j0 + 6], coef[i, 1, j0 + 7]
        d0, d1, d2, d3 = coef[i, 2, j0], coef[i, 2, j0 + 1], coef[i, 2, j0 + 2], coef[i, 2, j0 + 3]
        d4, d5, d6, d7 = coef[i, 2, j0 + 4], coef[i, 2, j0 + 5], coef[i, 2, j0 + 6], coef[i, 2, j0 + 7]
        e0, e1, e2, e3 = coef[i, 4, j0], coef[i, 4, j0 + 1], coef[i, 4, j0 + 2], coef[i, 4, j0 + 3]
        e4, e5, e6, e7 = coef[i, 4, j0 + 4], coef[i, 4, j0 + 5], coef[i, 4, j0 + 6], coef[i, 4, j0 + 7]
        f0, f1, f2, f3 = coef[i, 5, j0], coef[i, 5, j0 + 1], coef[i, 5, j0 + 2], coef[i, 5, j0 + 3]
        f4, f5, f6, f7 = coef[i, 5, j0 + 4], coef[i, 5, j0 + 5], coef[i, 5, j0 + 6], coef[i, 5, j0 + 7]
        p0, p1, p2, p3 = st[i, 0, j0], st[i, 0, j0 + 1], st[i, 0, j0 + 2], st[i, 0, j0 + 3]
        p4, p5, p6, p7 = st[i, 0, j0 + 4], st[i, 0, j0 + 5], st[i, 0, j0 + 6], st[i, 0, j0 + 7]
        q0, q1, q2, q3 = st[i, 1, j0], st[i, 1, j0 + 1], st[i, 1, j0 + 2], st[i, 1, j0 + 3]
        q4, q5, q6, q7 = st[i, 1, j0 + 4], st[i, 1, j0 + 5], st[i, 1, j0 + 6], st[i, 1, j0 + 7]
        for k in range(n):
            x0, x1, x2, x3 = w[k, 0], w[k, 1], w[k, 2], w[k, 3]
            y0, y1, y2, y3 = b0 * x0 + p0, b1 * x1 + p1, b2 * x2 + p2, b3 * x3 + p3
            p0, p1 = c0 * x0 - e0 * y0 + q0, c1 * x1 - e1 * y1 + q1
            p2, p3 = c2 * x2 - e2 * y2 + q2, c3 * x3 - e3 * y3 + q3
            q0, q1, q2, q3 = d0 * x0 - f0 * y0, d1 * x1 - f1 * y1, d2 * x2 - f2 * y2, d3 * x3 - f3 * y3
            w[k, 0], w[k, 1], w[k, 2], w[k, 3] = y0, y1, y2, y3
            x4, x5, x6, x7 = w[k, 4], w[k, 5], w[k, 6], w[k, 7]
            y4, y5, y6, y7 = b4 * x4 + p4, b5 * x5 + p5, b6 * x6 + p6, b7 * x7 + p7
            p4, p5 = c4 * x4 - e4 * y4 + q4, c5 * x5 - e5 * y5 + q5
            p6, p7 = c6 * x6 - e6 * y6 + q6, c7 * x7 - e7 * y7 + q7
            q4, q5, q6, q7 = d4 * x4 - f4 * y4, d5 * x5 - f5 * y5, d6 * x6 - f6 * y6, d7 * x7 - f7 * y7
            w[k, 4], w[k, 5], w[k, 6], w[k, 7] = y4, y5, y6, y7
        st[i, 0, j0], st[i, 0, j0 + 1], st[i, 0, j0 + 2], st[i, 0, j0 + 3] = p0, p1, p2, p3
        st[i, 0, j0 + 4], st[i, 0, j0 + 5], st[i, 0, j0 + 6], st[i, 0, j0 + 7] = p4, p5, p6, p7
        st[i, 1, j0], st[i, 1, j0 + 1], st[i, 1, j0 + 2], st[i, 1, j0 + 3] = q0, q1, q2, q3
        st[i, 1, j0 + 4], st[i, 1, j0 + 5], st[i, 1, j0 + 6], st[i, 1, j0 + 7] = q4, q5, q6, q7


@njit(refcount=False, exact=True)
def _sections4(w, n, coef, st, j0, count):
    """`count` biquad sections over the 4 lanes w[:n, 0:4] (kept channels j0 .. j0 + 3) at once: their
    recursions are independent, so they interleave instead of each waiting on its own. coef [section, coefficient,
    lane] (b0 b1 b2 1 a1 a2, here b c d - e f), st [section, state, lane] (here p q)."""
    for i in range(count):
        b0, b1, b2, b3 = coef[i, 0, j0], coef[i, 0, j0 + 1], coef[i, 0, j0 + 2], coef[i, 0, j0 + 3]
        c0, c1, c2, c3 = coef[i, 1, j0], coef[i, 1, j0 + 1], coef[i, 1, j0 + 2], coef[i, 1, j0 + 3]
        d0, d1, d2, d3 = coef[i, 2, j0], coef[i, 2, j0 + 1], coef[i, 2, j0 + 2], coef[i, 2, j0 + 3]
        e0, e1, e2, e3 = coef[i, 4, j0], coef[i, 4, j0 + 1], coef[i, 4, j0 + 2], coef[i, 4, j0 + 3]
        f0, f1, f2, f3 = coef[i, 5, j0], coef[i, 5, j0 + 1], coef[i, 5, j0 + 2], coef[i, 5, j0 + 3]
        p0, p1, p2, p3 = st[i, 0, j0], st[i, 0, j0 + 1], st[i, 0, j0 + 2], st[i, 0, j0 + 3]
        q0, q1, q2, q3 = st[i, 1, j0], st[i, 1, j0 + 1], st[i, 1, j0 + 2], st[i, 1, j0 + 3]
        for k in range(n):
            x0, x1, x2, x3 = w[k, 0], w[k, 1], w[k, 2], w[k, 3]
            y0, y1, y2, y3 = b0 * x0 + p0, b1 * x1 + p1, b2 * x2 + p2, b3 * x3 + p3
            p0, p1 = c0 * x0 - e0 * y0 + q0, c1 * x1 - e1 * y1 + q1
            p2, p3 = c2 * x2 - e2 * y2 + q2, c3 * x3 - e3 * y3 + q3
            q0, q1, q2, q3 = d0 * x0 - f0 * y0, d1 * x1 - f1 * y1, d2 * x2 - f2 * y2, d3 * x3 - f3 * y3
            w[k, 0], w[k, 1], w[k, 2], w[k, 3] = y0, y1, y2, y3
        st[i, 0, j0], st[i, 0, j0 + 1], st[i, 0, j0 + 2], st[i, 0, j0 + 3] = p0, p1, p2, p3
        st[i, 1, j0], st[i, 1, j0 + 1], st[i, 1, j0 + 2], st[i, 1, j0 + 3] = q0, q1, q2, q3



@njit(refcount=False, exact=True)
def _chain(Y, y0, out, o0, groups, lane_col, pre, pre_zi, sos, zi, noise_u, noise_n, ncol, u_scale, u_offset, sigma,
           gain, lo, hi, lsb, inv_lsb, qmax, w):
    """Kept channels Y[k, y0 + c] (physical units) into out[k, o0 + c], in lane groups:
    groups[g] = (first lane, lanes 8 or 4, mechanical sections, filter sections, limiter mode, noise kind, channels)
    of channels with the same chain; lane j reads channel lane_col[j] (a group's spare lanes repeat its last channel,
    which they do not write). Each stage runs over a whole block for a group before the next: the channel's
    mechanical sections pre (states pre_zi), noise (kind 1: uniform counts noise_u[k, ncol[j]] x u_scale + u_offset,
    2: normal noise_n[k, ncol[j]] x sigma), gain, filter sections sos (states zi; layouts [section, coefficient,
    lane]), then mode 0 = none, 1 = clip to [lo, hi], 2 = quantise to lsb, 3 = quantise and clip at +-qmax counts.
    w [n, 8]: work array. Compiled exact (no fast-math): every lane computes the same IEEE operations in the same
    order, so a channel's samples are the same bits whichever lane or group it is in (and in the Python fallback)."""
    n = Y.shape[0]
    for g in range(groups.shape[0]):
        j0, lanes, npre, nsec, md, kind, real = (groups[g, 0], groups[g, 1], groups[g, 2], groups[g, 3], groups[g, 4],
                                                 groups[g, 5], groups[g, 6])
        for lane in range(lanes):
            c = y0 + lane_col[j0 + lane]
            for k in range(n):
                w[k, lane] = Y[k, c]
        if lanes == 8:
            _sections8(w, n, pre, pre_zi, j0, npre)
        else:
            _sections4(w, n, pre, pre_zi, j0, npre)
        for lane in range(lanes):
            j = j0 + lane
            gj = gain[j]
            if kind == 1:
                col, scale, offset = ncol[j], u_scale[j], u_offset[j]
                for k in range(n):
                    w[k, lane] = (noise_u[k, col] * scale + offset + w[k, lane]) * gj
            elif kind == 2:
                col, sg = ncol[j], sigma[j]
                for k in range(n):
                    w[k, lane] = (w[k, lane] + noise_n[k, col] * sg) * gj
            else:
                for k in range(n):
                    w[k, lane] = w[k, lane] * gj
        if lanes == 8:
            _sections8(w, n, sos, zi, j0, nsec)
        else:
            _sections4(w, n, sos, zi, j0, nsec)
        for lane in range(real):
            j = j0 + lane
            c = o0 + lane_col[j]
            lo_j, hi_j, ls, il, qm = lo[j], hi[j], lsb[j], inv_lsb[j], qmax[j]
            if md == 0:
                for k in range(n):
                    out[k, c] = w[k, lane]
            elif md == 1:
                for k in range(n):
                    out[k, c] = min(max(w[k, lane], lo_j), hi_j)
            elif md == 2:
                for k in range(n):
                    out[k, c] = np.rint(w[k, lane] * il) * ls
            else:
                for k in range(n):
                    out[k, c] = min(max(np.rint(w[k, lane] * il), -qm), qm) * ls


class SensorChain:
    """Processes blocks of the channels listed in `specs_per_channel` (physical units in, sensor units out).

    keep: the indices of the channels computed (default all, in order); the others are not filtered, but their noise
    is still drawn, so a kept channel's samples are the same bits as in a chain that computes every channel."""

    def __init__(self, specs_per_channel: list[SensorSpec], sample_rate_hz: float, seed: int, keep=None):
        n_all = len(specs_per_channel)
        keep = np.arange(n_all) if keep is None else np.asarray(keep, dtype=np.intp).reshape(-1)
        if len(keep) and (np.any(np.diff(keep) <= 0) or keep[0] < 0 or keep[-1] >= n_all):
            raise ValueError(f"keep must be increasing channel indices below {n_all}, got {keep.tolist()}")
        self.keep = keep
        self.n = n = len(keep)
        gain = np.array([s.sensitivity for s in specs_per_channel], dtype=float)
        sigma = np.array([s.noise_density * np.sqrt(sample_rate_hz / 2) for s in specs_per_channel])
        self.bits = np.random.SFC64(seed)
        self.rng = np.random.Generator(np.random.SFC64(np.random.SeedSequence(seed).spawn(1)[0]))
        sos = np.zeros((max(n_all, 1), MAX_SECTIONS, 6))
        nsec = np.zeros(max(n_all, 1), dtype=np.int64)
        for i, s in enumerate(specs_per_channel):
            sections = self.sections_of(s, sample_rate_hz)
            if len(sections) > MAX_SECTIONS:
                raise ConfigError(f"sensor {s.name!r}: at most {MAX_SECTIONS} filter sections, got {len(sections)}")
            sos[i, :len(sections)] = sections
            nsec[i] = len(sections)
        pre = np.zeros((max(n_all, 1), MAX_MECHANICAL_SECTIONS, 6))
        npre = np.zeros(max(n_all, 1), dtype=np.int64)
        self.resonance_error = np.zeros(n_all)     # largest relative magnitude error of the mounted resonance
        for i, s in enumerate(specs_per_channel):
            if s.mounted_resonance_hz is not None:
                sections, self.resonance_error[i] = mounted_resonance_sos(
                    s.mounted_resonance_hz, s.mounted_q, sample_rate_hz, s.bandwidth_hz)
                if self.resonance_error[i] > MAX_RESONANCE_ERROR:
                    band = f"{s.bandwidth_hz:g} Hz" if s.bandwidth_hz is not None else "0.45 x the sample rate"
                    raise ConfigError(
                        f"sensor {s.name!r}: its mounted resonance ({s.mounted_resonance_hz:g} Hz, Q {s.mounted_q:g}) "
                        f"cannot be represented at {sample_rate_hz:g} Hz up to {band}: the digital filter is "
                        f"{100 * self.resonance_error[i]:.0f} % off (at most {100 * MAX_RESONANCE_ERROR:.0f} %); "
                        "raise sample_rate_hz, lower bandwidth_hz or drop mounted_resonance_hz")
                pre[i, :len(sections)] = sections
                npre[i] = len(sections)
        # the noise streams cover every channel (drawn in sample order, columns in channel order)
        filtered = nsec[:n_all] > 0
        noisy = sigma > 0
        uniform_all = np.flatnonzero(noisy & filtered)
        normal_all = np.flatnonzero(noisy & ~filtered)
        self.n_uniform, self.n_normal = len(uniform_all), len(normal_all)
        col_all = np.zeros(max(n_all, 1), dtype=np.int64)
        col_all[uniform_all] = np.arange(len(uniform_all))
        col_all[normal_all] = np.arange(len(normal_all))
        kind_all = np.zeros(max(n_all, 1), dtype=np.int64)
        kind_all[uniform_all] = 1
        kind_all[normal_all] = 2
        # the kept channels' chains (arrays over kept channels; at least one entry for the kernel's typing)
        k1 = keep if n else np.zeros(1, dtype=np.intp)
        specs = [specs_per_channel[i] for i in keep]
        self.specs = specs
        self.sos, self.nsec, self.pre, self.npre = sos[k1], nsec[k1], pre[k1], npre[k1]
        self.gain, self.sigma = gain[k1] if n_all else np.ones(1), sigma[k1] if n_all else np.zeros(1)
        self.kind = kind_all[k1]
        self.ncol = col_all[k1]
        # int16 k -> (k + 0.5) a, uniform on 65536 half-integer steps, has variance a^2 (65536^2 - 1) / 12
        self.u_scale = self.sigma * np.sqrt(12.0 / (65536.0**2 - 1.0))
        self.u_offset = 0.5 * self.u_scale
        self._left = np.zeros(0, dtype=np.int16)
        rng = [s.range for s in specs]
        bits = [s.resolution_bits for s in specs]
        self.lo = np.array([-r if r is not None else -np.inf for r in rng] or [0.0])
        self.hi = -self.lo
        self.lsb = np.array([2 * r / 2**b if b else 0.0 for r, b in zip(rng, bits, strict=True)] or [0.0])
        self.inv_lsb = np.where(self.lsb > 0, 1.0 / np.where(self.lsb > 0, self.lsb, 1.0), 0.0)
        self.mode = np.array([(3 if r is not None else 2) if b else (1 if r is not None else 0)
                              for r, b in zip(rng, bits, strict=True)] or [0], dtype=np.int64)
        self.hi_q = np.where(np.isfinite(self.hi), self.hi, 0.0)
        self.qmax = np.rint(self.hi_q * self.inv_lsb)
        self._make_lanes()

    def _make_lanes(self) -> None:
        """The kernel's lane layout: maximal runs of consecutive kept channels with the same chain (mechanical and
        filter sections, limiter mode, noise kind 0 none / 1 uniform / 2 normal), cut into groups of 8 lanes (a
        remainder of up to 4 channels in a group of 4), spare lanes repeating the group's last channel."""
        key = [(int(self.npre[c]), int(self.nsec[c]), int(self.mode[c]), int(self.kind[c])) for c in range(self.n)]
        runs = []
        for c in range(self.n):
            if runs and key[c] == key[c - 1]:
                runs[-1][1] = c + 1
            else:
                runs.append([c, c + 1])
        lanes, groups, self.lane_of = [], [], np.zeros(max(self.n, 1), dtype=np.intp)
        for c0, c1 in runs:
            for g0 in range(c0, c1, LANES):
                chans = list(range(g0, min(c1, g0 + LANES)))
                width = LANES if len(chans) > LANES // 2 else LANES // 2
                self.lane_of[chans] = len(lanes) + np.arange(len(chans))
                groups.append([len(lanes), width, *key[g0], len(chans)])
                lanes += chans + [chans[-1]] * (width - len(chans))
        lane = np.array(lanes or [0], dtype=np.intp)
        self._groups = np.array(groups, dtype=np.int64).reshape(-1, 7)
        self.lane_col = lane.astype(np.int64)
        # per-lane arrays; the section layouts [section, coefficient or state, lane]
        self.sosT = np.ascontiguousarray(self.sos[lane].transpose(1, 2, 0))
        self.preT = np.ascontiguousarray(self.pre[lane].transpose(1, 2, 0))
        self.ziT = np.zeros((MAX_SECTIONS, 2, len(lane)))
        self.pre_ziT = np.zeros((MAX_MECHANICAL_SECTIONS, 2, len(lane)))
        self._lane = {name: np.ascontiguousarray(getattr(self, name)[lane])
                      for name in ("ncol", "u_scale", "u_offset", "sigma", "gain", "lo", "hi_q", "lsb", "inv_lsb",
                                   "qmax")}
        self._w = np.zeros((0, LANES))

    @staticmethod
    def sections_of(spec: SensorSpec, sample_rate_hz: float) -> np.ndarray:
        """The spec's second-order sections [n, 6] (scipy sos layout): its anti-alias Butterworth low-pass."""
        if spec.bandwidth_hz is None:
            return np.zeros((0, 6))
        if not 0 < spec.bandwidth_hz < 0.5 * sample_rate_hz:
            raise ConfigError(f"sensor {spec.name!r}: bandwidth_hz must be in (0, {0.5 * sample_rate_hz:g}) "
                              f"(below Nyquist), got {spec.bandwidth_hz}")
        return _butter_sos(int(spec.filter_order), float(spec.bandwidth_hz), float(sample_rate_hz)).copy()

    def start_filters_steady(self, mu: np.ndarray, level: np.ndarray) -> None:
        """Set each section's state to its steady state for the physical input x_k = sum_h level_h mu_h^k
        (level[h, kept channel], |mu_h| = 1, conjugate-closed; mu = 1: a constant). No filter start transient."""
        mu = np.asarray(mu, dtype=complex)
        level = np.asarray(level, dtype=complex)
        for c in range(self.n):
            x = level[:, c]
            j = self.lane_of[c]
            for sos, zi, count in ((self.pre, self.pre_ziT, self.npre[c]), (self.sos, self.ziT, self.nsec[c])):
                for i in range(count):       # transposed direct form II, as sosfilt
                    b0, b1, b2, _, a1, a2 = sos[c, i]
                    h = (b0 + b1 / mu + b2 / mu**2) / (1.0 + a1 / mu + a2 / mu**2)
                    zi[i, 0, j] = ((h - b0) * x).sum().real
                    zi[i, 1, j] = ((b2 - a2 * h) * x / mu).sum().real
                    x = h * x
                x = x * self.gain[c] if sos is self.pre else x

    def _int16(self, count: int) -> np.ndarray:
        """The next `count` 16-bit draws of the stream (four per raw 64-bit output; leftovers carried)."""
        left = self._left
        need = count - len(left)
        if need <= 0:
            self._left = left[count:]
            return left[:count]
        raw = self.bits.random_raw(-(-need // 4)).view(np.int16)
        k = np.concatenate([left, raw]) if len(left) else raw
        self._left = k[count:].copy()
        return k[:count]

    def process_rows(self, Y: np.ndarray, y0: int, out: np.ndarray, out_col0: int = 0) -> np.ndarray:
        """Sensor outputs of the physical signals Y[n, y0 + kept channel] (sample-major, C-contiguous rows) into
        out[n, out_col0 + kept channel]; returns out."""
        n = Y.shape[0]
        nu, nn = self.n_uniform, self.n_normal
        noise_u = (self._int16(n * nu).reshape(n, nu) if nu else np.zeros((n, 1), dtype=np.int16))
        noise_n = self.rng.standard_normal((n, nn)) if nn else np.zeros((n, 1))
        if self.n:
            if self._w.shape[0] < n:
                self._w = np.zeros((n, LANES))
            a = self._lane
            _chain(Y, y0, out, out_col0, self._groups, self.lane_col, self.preT, self.pre_ziT, self.sosT, self.ziT,
                   noise_u, noise_n, a["ncol"], a["u_scale"], a["u_offset"], a["sigma"], a["gain"], a["lo"], a["hi_q"],
                   a["lsb"], a["inv_lsb"], a["qmax"], self._w)
        return out

    def process(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Sensor outputs for physical signals x[n, kept channels] into out[n, kept channels] (None: a new array),
        which is returned."""
        if out is None:
            out = np.empty((x.shape[0], self.n))
        return self.process_rows(np.ascontiguousarray(x, dtype=float), 0, out)


@functools.lru_cache(maxsize=256)
def _butter_sos(order: int, corner_hz: float, sample_rate_hz: float) -> np.ndarray:
    """The anti-alias Butterworth low-pass as sections (memoized: a fleet worker sets up an engine per run)."""
    return scipy.signal.butter(order, corner_hz, fs=sample_rate_hz, output="sos")

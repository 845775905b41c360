"""Gyroscopic scheduling: discrete systems on a speed grid whose spacing follows from how fast the modes move.

The reduced model's damping matrix is C + Omega G (G: gyroscopics per unit input speed), so its eigenvalues move
with the speed. The engine uses the system built at the grid speed nearest the current speed (checked at fixed
sample indices). The grid spacing is chosen from the rig itself (error control): the eigenvalues are computed at
0 and at a probe speed, matched, and each mode's drift rate |ds/dOmega| estimated (doubled, to cover a drift that
grows with speed, as the second-order shift of an isolated mode does). The engine switches to the grid system
nearest the speed once the speed is more than one spacing from the system in use (hysteresis: a speed that
fluctuates about a grid point does not switch back and forth), so the spacing keeps every retained mode's
eigenvalue within `fraction` of its half-power bandwidth |Re s| of the exact value:
  spacing = fraction min_i(|Re s_i| / rate_i).
A mode's response error near its resonance is about that fraction of the peak, and much less elsewhere (the
default is 0.5 %). A rig with weak gyroscopics (the default rig: 0.08 % frequency
change over 0-6000 rpm) then needs one or two systems for a whole run-up; a rig with a large overhung disk gets a
fine grid. `EngineSettings.speed_tolerance_rad_s` overrides the automatic spacing.

The grid is anchored at the run's initial speed (a steady run uses the exact system), at origin + j x spacing.
Systems are kept in a bounded least-recently-used cache (`max_systems`), and shared by the engines of one reduction
(gear_rig/engine/core/shared.py: a fleet worker's run-ups build each grid system once). When a ramp is commanded the
engine asks for every grid system on its way (`prefetch_path`), and during a run-up for the next one (`prefetch`):
they are built on a background thread (LAPACK releases the GIL, so on a multi-core machine the build overlaps the
simulation) and are the same systems a synchronous build gives, so the samples do not depend on the timing.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import scipy.optimize

from gear_rig.engine.core import shared
from gear_rig.engine.core.reduction import DiscreteSystem, ReducedModel

MIN_SPACING_RAD_S = 0.5
MAX_SPACING_RAD_S = 2000.0


def _eigenvalues(reduced: ReducedModel, speed: float) -> np.ndarray:
    A = reduced.state_space(speed)[0]
    s = np.linalg.eigvals(A)
    return s[s.imag >= 0]


def auto_spacing_rad_s(reduced: ReducedModel, probe_speed_rad_s: float, fraction: float = 0.005) -> float:
    """The grid spacing (rad/s) that keeps every mode within `fraction` of its bandwidth (module docstring)."""
    if not np.any(reduced.modal_G):
        return MAX_SPACING_RAD_S
    s0, s1 = _eigenvalues(reduced, 0.0), _eigenvalues(reduced, probe_speed_rad_s)
    n = min(len(s0), len(s1))
    s0, s1 = s0[np.argsort(s0.imag)][:n], s1[np.argsort(s1.imag)][:n]
    cost = np.abs(s0[:, None] - s1[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    rate = 2.0 * cost[rows, cols] / probe_speed_rad_s
    bandwidth = np.abs(s0[rows].real)
    ok = rate > 0
    if not ok.any():
        return MAX_SPACING_RAD_S
    spacing = fraction * float(np.min(bandwidth[ok] / rate[ok]))
    return float(min(MAX_SPACING_RAD_S, max(MIN_SPACING_RAD_S, spacing)))


class SystemCache:
    """`DiscreteSystem`s of one reduced model at grid speeds key x spacing, least recently used dropped first."""

    def __init__(self, reduced: ReducedModel, sample_period_s: float, spacing_rad_s: float, max_systems: int = 32,
                 origin_rad_s: float = 0.0):
        if not (spacing_rad_s > 0 and math.isfinite(spacing_rad_s)):
            raise ValueError(f"speed grid spacing must be finite and > 0, got {spacing_rad_s!r}")
        self.reduced, self.dt, self.spacing = reduced, sample_period_s, float(spacing_rad_s)
        self.origin = float(origin_rad_s)
        self.max_systems = max(1, int(max_systems))
        self._systems: OrderedDict[int, DiscreteSystem] = OrderedDict()
        self._pending: dict[int, Future] = {}
        self._pool: ThreadPoolExecutor | None = None
        self._lock = threading.Lock()
        self.built = 0
        self.prefetched = 0

    def key(self, speed_rad_s: float) -> int:
        return round((speed_rad_s - self.origin) / self.spacing)

    def _build(self, key: int) -> DiscreteSystem:
        return shared.system(self.reduced, self.origin + key * self.spacing, self.dt)   # shared by its engines

    def get(self, speed_rad_s: float) -> DiscreteSystem:
        key = self.key(speed_rad_s)
        sys = self._systems.get(key)
        if sys is not None:
            self._systems.move_to_end(key)
            return sys
        with self._lock:
            future = self._pending.pop(key, None)
        sys = future.result() if future is not None else self._build(key)
        self.built += 1
        self._systems[key] = sys
        while len(self._systems) > self.max_systems:
            self._systems.popitem(last=False)
        return sys

    def prefetch(self, speed_rad_s: float) -> None:
        """Start building the grid system of this speed in the background (no-op if it is there or on its way)."""
        key = self.key(speed_rad_s)
        with self._lock:
            if key in self._systems or key in self._pending or len(self._pending) >= 2:
                return
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="gear_rig_schedule")
            self._pending[key] = self._pool.submit(self._build, key)
            self.prefetched += 1

    def prefetch_path(self, from_rad_s: float, to_rad_s: float, limit: int = 16) -> None:
        """Start building, in the order a ramp meets them, the grid systems a ramp from the system at from_rad_s to
        to_rad_s switches to (at most `limit`): the engine leaves a system when the speed is more than one spacing
        from it, so the last one is the first within a spacing of the target. They are then ready, or on their way,
        before the speed gets there."""
        k0 = self.key(from_rad_s)
        step = 1 if to_rad_s >= self.origin + k0 * self.spacing else -1
        gap = abs(to_rad_s - (self.origin + k0 * self.spacing)) - self.spacing
        if gap <= 0:
            return
        last = k0 + step * math.ceil(gap / self.spacing)
        keys = [k for k in range(k0 + step, last + step, step) if k not in self._systems][:limit]
        with self._lock:
            keys = [k for k in keys if k not in self._pending]
            if not keys:
                return
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="gear_rig_schedule")
            for k in keys:
                self._pending[k] = self._pool.submit(self._build, k)
                self.prefetched += 1

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

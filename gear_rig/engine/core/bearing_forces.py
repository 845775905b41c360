"""The bearings' forces of a block (a part of `Engine`, gear_rig/engine/core/engine.py): the healthy bearings'
emission (gear_rig/engine/bearings/emission.py) plus the localized defects' impacts
(gear_rig/engine/bearings/defects.py), under the load zone of the commanded load (gear_rig/engine/bearings/loads.py).
Computed on the output thread while the main thread builds the block's other inputs (disjoint columns of u).
"""

from __future__ import annotations

import numpy as np

LOAD_ZONE_SAMPLES = 512     # the bearing defects' load zone follows the commanded load at these sample indices


class BearingForceStage:
    """The bearing-force method of `Engine` (this module's docstring); the engine holds the sources and the state."""

    def _bearing_defect_forces(self, phi: np.ndarray, speed: np.ndarray, direction: np.ndarray,
                               out: np.ndarray) -> None:
        """The bearings' forces of this block into out[n, 2 x force bearings] (on the shaft; the input matrix puts
        the reaction on the housing): the healthy bearings' emission plus the localized defects' impacts. The load
        zone follows the static load of the commanded load torque (gear_rig/engine/bearings/loads.py), updated at
        fixed sample indices (multiples of LOAD_ZONE_SAMPLES), so a run gives the same forces however it is cut into
        blocks."""
        k0, n = self.sample_index, len(speed)
        speeds = speed[:, None] * self.drive.ratios[None, :]
        pos = 0
        while pos < n:
            interval = (k0 + pos) // LOAD_ZONE_SAMPLES
            end = min(n, (interval + 1) * LOAD_ZONE_SAMPLES - k0)
            if interval != self._load_interval:     # this interval's first sample: blocks are consecutive
                self._load_interval = interval
                load = float(self._torque_at(interval * LOAD_ZONE_SAMPLES, 1)[0] * direction[pos])
                if load != self._load_key:
                    loads = self.bearing_loads.load(load)
                    for source in (self.bearing_emission, self.bearing_defects):
                        if source is not None:
                            source.set_loads(loads)
                    self._load_key = load
            if self.bearing_emission is not None:       # the emitting bearings are the first (all, in rig order)
                self.bearing_emission.step(phi[pos:end], speeds[pos:end], out[pos:end, :2 * len(self._emitting)])
            else:
                out[pos:end] = 0.0
            if self.bearing_defects is not None:
                at = [self._defect_bearings.index(b) for b in self.bearing_defects.bearings]
                cols = np.ravel(np.column_stack([2 * np.array(at), 2 * np.array(at) + 1]))
                out[pos:end, cols] += self.bearing_defects.step(phi[pos:end], speeds[pos:end]).reshape(end - pos, -1)
            pos = end

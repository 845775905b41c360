"""The day's conditions of the contact meshes: what the oil temperature of a run does to each mesh's tooth stiffness,
tooth damping and backlash (the models and their sources: gear_rig/model/variability/oil.py), updated every
UPDATE_INTERVAL_S of simulated time at sample indices fixed from the run's first sample (so a run is the same however
it is cut into blocks). Between updates the conditions hold; the oil temperature changes over minutes, so the steps
are far below anything a sensor sees. A planetary stage's meshes take the stiffness and damping factors; their
backlash change is left at zero (its thermal growth of the centre distance is not modelled).
"""

from __future__ import annotations

import numpy as np

from gear_rig.model.variability.oil import backlash_change_m, mesh_damping_factor, mesh_stiffness_factor

UPDATE_INTERVAL_S = 0.05


class MeshConditions:
    """Per contact mesh (in `mesh_indices` order): stiffness factor, damping factor, backlash change at a time."""

    def __init__(self, model, mesh_indices, oil, run, sample_rate_hz: float):
        self.oil, self.run = oil, run
        self.interval = max(1, round(UPDATE_INTERVAL_S * sample_rate_hz))
        self.fs = float(sample_rate_hz)
        cfg = model.config
        self.centre_m, self.alpha_n = [], []
        for k in mesh_indices:
            if int(k) >= len(model.train.meshes):   # a planetary stage's mesh: the oil's stiffness and damping only
                self.centre_m.append(None)
                self.alpha_n.append(None)
                continue
            m = model.train.meshes[int(k)]
            ga, gb = cfg.gear(m.driving_gear), cfg.gear(m.driven_gear)
            self.centre_m.append(ga.pitch_radius_m + gb.pitch_radius_m)
            self.alpha_n.append(ga.normal_pressure_angle_rad)
        self.n = len(self.centre_m)

    def next_update(self, sample_index: int) -> int:
        """The first update index after `sample_index`."""
        return (sample_index // self.interval + 1) * self.interval

    def due(self, sample_index: int) -> bool:
        return sample_index % self.interval == 0

    def at(self, sample_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(stiffness factors, damping factors, backlash changes m) for the interval holding `sample_index` (taken at
        the interval's first sample)."""
        t = (sample_index // self.interval) * self.interval / self.fs
        temp = float(self.run.oil_temperature_c(t))
        ref = self.oil.reference_c
        sf = np.full(self.n, float(mesh_stiffness_factor(temp, ref)))
        df = np.full(self.n, float(mesh_damping_factor(temp, self.oil)))
        db = np.array([0.0 if a is None else float(backlash_change_m(temp, ref, a, al))
                       for a, al in zip(self.centre_m, self.alpha_n, strict=True)])
        return sf, df, db

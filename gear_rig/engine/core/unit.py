"""The unit and its day in the engine (docs/variability.md): a run is (instance seed, run seed). From the rig's
`variability` section, `EngineSettings.instance_seed` and the engine's run seed this draws the instance
(gear_rig/model/variability/instance.py: residual unbalance, the coupling's misalignment, probe-track runout, bearing
clearances) and the run (gear_rig/model/variability/run.py: oil temperature over the run, set-point offsets and
wander), and gives each mechanism its part:
  the model         the bearings' stiffness at their operating clearance (gear_rig/model/variability/apply.py)
  the inputs        the residual unbalance on the bodies; the coupling's loads (core/inputs.py; `coupling_for`:
                    the instance's alignment, or a coupling_misalignment fault's)
  the drive         the speed and load set points the run holds (`speed_factor`, `load_factor`)
  the meshes        tooth stiffness, damping and backlash of the oil temperature (engine/mesh/conditions.py)
  the probes        the track runout (engine/sensors/runout.py)
A rig without the section, or `EngineSettings(variability=False)`, is a nominal unit on a nominal day: nothing here
changes a sample.
"""

from __future__ import annotations

import numpy as np

from gear_rig.engine.core import shared
from gear_rig.model.variability import Instance, RunConditions, draw_instance, draw_run
from gear_rig.model.variability.apply import bearing_factors, with_bearing_factors


class UnitDay:
    """The instance and the run of one engine (module docstring)."""

    def __init__(self, model, settings, seed: int):
        cfg = model.config
        self.motor_node = settings.motor_node
        self.variability = cfg.variability if getattr(settings, "variability", True) else None
        v = self.variability
        self.fs = float(settings.sample_rate_hz)
        if v is None:
            self.instance, self.run = Instance(), RunConditions()
            self.model = model
        else:
            self.instance = draw_instance(cfg, dict(model.train.speed_ratio), settings.instance_seed)
            self.run = draw_run(v, seed)
            factors = bearing_factors(cfg, self.instance, self.run)
            self.model = (shared.variant(model, ("bearing factors", tuple(sorted(factors.items()))),
                                         lambda: with_bearing_factors(model, factors)) if factors else model)
        self.varies_speed = v is not None and v.set_points is not None
        self.varies_load = self.varies_speed
        self.varies_oil = v is not None and v.oil is not None

    def _t(self, start: int, n: int) -> np.ndarray:
        return (start + np.arange(n)) / self.fs

    def speed_factor(self, start: int, n: int) -> np.ndarray:
        """The speed set point over the command at samples start .. start + n - 1."""
        return self.run.speed_factor(self._t(start, n))

    def load_factor(self, start: int, n: int) -> np.ndarray:
        """The load set point over the command at samples start .. start + n - 1."""
        return self.run.load_factor(self._t(start, n))

    def speed_offset(self) -> float:
        """The speed set point's factor at sample 0 (an ideal drive holds the run's offset, without wander)."""
        return float(self.run.speed_factor(0.0)) if self.varies_speed else 1.0

    def mesh_conditions(self, model, contact_meshes):
        """The contact meshes' oil-temperature conditions (None without an oil section)."""
        if not self.varies_oil or len(contact_meshes) == 0:
            return None
        from gear_rig.engine.mesh.conditions import MeshConditions
        return MeshConditions(model, contact_meshes, self.variability.oil, self.run, self.fs)

    def probe_runout(self, model, sensor_channel_specs, shaft_names):
        if self.instance.runout is None:
            return None
        from gear_rig.engine.sensors.runout import ProbeRunout
        runout = ProbeRunout(model, sensor_channel_specs, shaft_names, self.instance.runout)
        return runout if runout.active else None

    def coupling_for(self, model, faults, shaft_names):
        """(InputBuilder's coupling spec or None, the reduction's coupling entries) of the drive coupling's
        misalignment: a `coupling_misalignment` fault's, else the instance's healthy one (None: aligned)."""
        cfg = model.config
        if faults.coupling_misalignment:
            m = faults.coupling_misalignment[0].misalignment(cfg)
        else:
            m = self.instance.misalignment
        if m is None or m.is_zero:
            return None, ()
        from gear_rig.model.coupling_misalignment import load_patterns
        from gear_rig.model.excitation import load_shaft
        motor = cfg.drive.motor
        node = motor.node if motor is not None and motor.node is not None else self.motor_node
        per_load = abs(model.train.speed_ratio[load_shaft(model)])
        return (shaft_names.index(cfg.drive.shaft), m, per_load), ((cfg.drive.shaft, int(node), load_patterns(m)),)

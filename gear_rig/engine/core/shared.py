"""What engines on one model share in a process: reductions, discrete systems, start states, worn models.

A fleet worker sets up an engine per run on one memoised model (gear_rig/dataset/runner.py), and most of a short run's
cost was set-up that does not change between runs of one rig: the modal reduction (an eigen-solve of the full model),
the discrete system at the operating speed (an eigen-solve of the reduced state matrix), the steady start state at
the operating point, the worn model of a bearing-stiffness fault. Each is a deterministic function of its inputs, so
a shared one gives the samples a fresh one gives, bit for bit; they are read-only once built. Kept per model (dropped
with it) in bounded least-recently-used tables:

  reduction    key: cut-off, the output rows (their bytes), motor and load node, force bearings, couplings,
               friction meshes, corrected bearings
  system       key: the reduction, speed, sample period         (gear_rig/engine/core/schedule.py builds them)
  grid spacing key: the reduction, probe speed                  (its error-controlled speed grid)
  start state  key: the system, the first sample's inputs, faults, mesh switches, the unit and its day
               (gear_rig/engine/core/start_state.py)
  worn model   key: the bearing-stiffness losses
  variant      key: what derives it (the unit's bearing stiffness factors: gear_rig/engine/core/unit.py), so that
               the runs of one unit on one day share one model and with it every table above
  bearing loads key: the reduction, the force bearings (the load zones' static solve, engine/bearings/loads.py)

The model must not change after its first engine (gear_rig's models are frozen dataclasses with read-only arrays).
"""

from __future__ import annotations

import hashlib
import threading
import weakref
from collections import OrderedDict

import numpy as np

MAX_REDUCTIONS = 8
MAX_SYSTEMS = 64
MAX_STARTS = 256
MAX_WORN = 16
MAX_VARIANTS = 16

_LOCK = threading.RLock()
_BY_MODEL: dict[int, tuple[weakref.ref, dict]] = {}


class _Lru(OrderedDict):
    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def get_or(self, key, build):
        with _LOCK:
            hit = self.get(key)
            if hit is not None:
                self.move_to_end(key)
                return hit
        value = build()           # outside the lock: a build may take a while (a prefetch thread may race: same value)
        with _LOCK:
            hit = self.get(key)
            if hit is not None:
                return hit
            self[key] = value
            while len(self) > self.size:
                self.popitem(last=False)
            return value


def tables(model) -> dict:
    """The shared tables of `model` (created on first use, dropped with the model)."""
    with _LOCK:
        entry = _BY_MODEL.get(id(model))
        if entry is not None and entry[0]() is model:
            return entry[1]
        t = {"reduction": _Lru(MAX_REDUCTIONS), "system": _Lru(MAX_SYSTEMS), "start": _Lru(MAX_STARTS),
             "worn": _Lru(MAX_WORN), "spacing": _Lru(MAX_REDUCTIONS), "variant": _Lru(MAX_VARIANTS),
             "loads": _Lru(MAX_REDUCTIONS)}
        _BY_MODEL[id(model)] = (weakref.ref(model), t)
        weakref.finalize(model, _BY_MODEL.pop, id(model), None)
        return t


def rows_key(rows) -> str:
    """A digest of output rows (kind, mesh, coefficients)."""
    h = hashlib.blake2b(digest_size=16)
    for r in rows:
        h.update(f"{r.kind}|{r.mesh}|".encode())
        if r.row is not None:
            h.update(np.ascontiguousarray(r.row, dtype=np.float64).tobytes())
    return h.hexdigest()


def reduction(model, cutoff_hz: float, rows, motor_node: int, load_node, defect_bearings: tuple,
              couplings: tuple = (), friction_meshes: tuple = (), corrected_bearings: tuple | None = None):
    """The ReducedModel of these arguments (gear_rig/engine/core/reduction.py), shared."""
    from gear_rig.engine.core.reduction import ReducedModel
    key = (float(cutoff_hz), rows_key(rows), motor_node, load_node, tuple(defect_bearings), repr(couplings),
           tuple(friction_meshes), None if corrected_bearings is None else tuple(corrected_bearings))
    return tables(model)["reduction"].get_or(
        key, lambda: ReducedModel(model, cutoff_hz, rows, motor_node, load_node, defect_bearings, couplings,
                                  friction_meshes, corrected_bearings))


def system(reduced, speed_rad_s: float, sample_period_s: float):
    """The DiscreteSystem of a reduction at a speed, shared (the key holds the reduction itself, not its id)."""
    from gear_rig.engine.core.reduction import DiscreteSystem
    key = (reduced, float(speed_rad_s), float(sample_period_s))
    return tables(reduced.model)["system"].get_or(
        key, lambda: DiscreteSystem(reduced, speed_rad_s, sample_period_s))


def spacing(reduced, probe_speed_rad_s: float, compute) -> float:
    """compute(reduced, probe_speed_rad_s): the speed grid's spacing of a reduction (gear_rig/engine/core/schedule.py
    `auto_spacing_rad_s`: two eigen-solves), shared."""
    key = (reduced, float(probe_speed_rad_s))
    return tables(reduced.model)["spacing"].get_or(key, lambda: compute(reduced, probe_speed_rad_s))


def worn_model(base_model, faults):
    """`with_bearing_loss(base_model, faults)` (gear_rig/engine/bearings/wear.py), shared per loss."""
    from gear_rig.engine.bearings.wear import with_bearing_loss
    key = repr(sorted((x.bearing, float(x.fraction)) for x in faults.bearing_stiffness_loss))
    return tables(base_model)["worn"].get_or(key, lambda: with_bearing_loss(base_model, faults))


def variant(model, key: tuple, build):
    """build() -> a model derived from `model` (frozen, read-only arrays), shared under `key`."""
    return tables(model)["variant"].get_or(key, build)


def bearing_loads(reduced, defect_bearings: tuple, build):
    """build() -> the BearingLoads of a reduction and its force bearings, shared (read-only once built)."""
    return tables(reduced.model)["loads"].get_or((reduced, tuple(defect_bearings)), build)


def start_state(model, key: tuple, build):
    """The steady start (z, dF, mu, y) under `key`, shared; the caller gets its own copies of z and dF."""
    z, dF, mu, y = tables(model)["start"].get_or(key, build)
    return z.copy(), dF.copy(), mu, y

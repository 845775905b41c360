"""The instance and the run applied to the structural model: each rolling-element bearing's stiffness follows its
operating clearance (the instance's clearance within its class, less the run's thermal reduction), through the
load-zone model at the spec's reference load (`gear_rig.model.variability.oil.bearing_stiffness_factor`). The rig
file's stiffness holds at the nominal clearance less the thermal reduction of a typical ring temperature difference
(the middle of `run.RING_DT_RANGE_K`), so an average instance on an average day keeps the rig's stiffness.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gear_rig.model.elements.bearing import bearing_stiffness
from gear_rig.model.variability.oil import bearing_stiffness_factor, clearance_reduction_m
from gear_rig.model.variability.run import RING_DT_RANGE_K


def inner_raceway_diameter_m(geometry) -> float:
    import math
    return geometry.pitch_diameter_m - geometry.element_diameter_m * math.cos(geometry.contact_angle_rad)


def bearing_factors(config, instance, run) -> dict[str, float]:
    """Each rolling-element bearing's stiffness over the rig file's (1 where the variability has no bearing part)."""
    v = config.variability
    if v is None or v.bearings is None or not instance.clearance_m:
        return {}
    typical_dt = 0.5 * sum(RING_DT_RANGE_K)
    out = {}
    for b in config.bearings:
        g = b.rolling_elements
        if g is None or b.name not in instance.clearance_m:
            continue
        d_in = inner_raceway_diameter_m(g)
        ref = max(0.0, g.radial_clearance_m - clearance_reduction_m(typical_dt, d_in))
        op = max(0.0, instance.clearance_m[b.name] - clearance_reduction_m(run.ring_temperature_difference_k, d_in))
        ref_geometry = dataclasses.replace(g, radial_clearance_m=ref)
        out[b.name] = bearing_stiffness_factor(ref_geometry, op, v.bearings.reference_load_n)
    return out


def with_bearing_factors(model, factors: dict[str, float]):
    """The model with each named bearing's stiffness (its part L^T k L of K) scaled by its factor."""
    if not factors:
        return model
    K = np.array(model.K)
    for name, f in factors.items():
        b = next(b for b in model.config.bearings if b.name == name)
        L = model.bearing_relative_matrix(name)
        K += (f - 1.0) * (L.T @ bearing_stiffness(b) @ L)
    K.setflags(write=False)
    return dataclasses.replace(model, K=K)

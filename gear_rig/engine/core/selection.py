"""Outputs on demand: which of an engine's channels a consumer asked for (`EngineSettings.channels`), and what that
leaves to compute.

The full layout (gear_rig/engine/core/outputs.py) is built as always; the selection keeps the channels named, in the
layout's order, with "time" always first. What nobody reads is not computed: rows of the output product (ideal
channels, the sensors' physical signals, the encoders' twist rows), sensor chains, encoders, the drive's torque and the
kinematic columns. A kept channel's samples are the same bits as in a run that computes every channel: the noise
streams are drawn for every sensor (gear_rig/engine/sensors/chain.py), the product of a row does not depend on the
other rows (gear_rig/engine/core/products.py), and each encoder has its own seed.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np

from gear_rig.engine.sensors.encoders import CHANNELS as ENCODER_CHANNELS
from gear_rig.errors import ConfigError


@dataclass(frozen=True)
class ChannelSelection:
    """The kept channels and where each lands in a block (block columns, in the kept channels' order).

    speed_shafts / speed_cols, angle_shafts / angle_cols: the shafts whose speed / angle is kept; tacho_col (-1: not
    kept); ideal_rows / ideal_cols: the kept ideal rows computed by the output product (gear centres, linear meshes'
    forces); force_meshes / force_cols: the kept force channels of contact meshes (position among the contact
    meshes; the contact law's force, not a product row); sensor_rows: the kept sensor rows (indices into the layout's
    sensor rows), in block columns sensor_col0 onwards; torque_cols: the motor's and the load's torque (-1: not kept);
    encoders: (encoder index, kernel columns, block columns) of each encoder with a kept channel; all_speeds /
    all_angles: every shaft's speed / angle kept (then in consecutive columns)."""

    channels: tuple
    index: np.ndarray
    speed_shafts: np.ndarray
    speed_cols: np.ndarray
    angle_shafts: np.ndarray
    angle_cols: np.ndarray
    tacho_col: int
    ideal_rows: np.ndarray
    ideal_cols: np.ndarray
    force_meshes: np.ndarray
    force_cols: np.ndarray
    sensor_rows: np.ndarray
    sensor_col0: int
    torque_cols: tuple[int, int]
    encoders: tuple
    all_speeds: bool = False
    all_angles: bool = False


def check_names(names, all_names: tuple[str, ...]) -> tuple[str, ...]:
    """The asked-for channel names, checked against the engine's (ConfigError naming unknown or repeated ones)."""
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"channels must be a list of channel names, got {names!r}")
    names = tuple(names)
    seen, twice = set(), []
    for n in names:
        if n in seen:
            twice.append(n)
        seen.add(n)
    if twice:
        raise ConfigError(f"channels lists {sorted(set(twice))[:5]} more than once")
    have = set(all_names)
    unknown = [n for n in names if n not in have]
    if unknown:
        hints = []
        for n in unknown[:5]:
            close = difflib.get_close_matches(n, all_names, 1)
            hints.append(f"{n!r} (did you mean {close[0]!r}?)" if close else repr(n))
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        verb = "is not a channel" if len(unknown) == 1 else "are not channels"
        raise ConfigError(f"channels: {', '.join(hints)}{more} {verb} of this rig and engine "
                          f"(they are {', '.join(all_names[1:4])}, ...: docs/engine.md)")
    return names


def select(layout, names, n_shafts: int, controlled: bool) -> ChannelSelection:
    """The selection of `names` (None: every channel) from an OutputLayout (gear_rig/engine/core/outputs.py)."""
    all_names = tuple(c.name for c in layout.channels)
    if names is None:
        keep = np.arange(len(all_names))
    else:
        wanted = set(check_names(names, all_names)) | {"time"}
        keep = np.array([i for i, n in enumerate(all_names) if n in wanted], dtype=np.intp)
    col = np.full(len(all_names), -1, dtype=np.intp)
    col[keep] = np.arange(len(keep))
    ns = n_shafts
    speed = np.arange(1, 1 + ns)
    angle = np.arange(1 + ns, 1 + 2 * ns)
    f = layout.first_dynamic
    ideal = np.arange(layout.n_ideal)
    contact_rows = {int(r): j for j, r in enumerate(layout.mesh_force_rows)}
    kept_ideal = [i for i in ideal if col[f + i] >= 0]
    product = np.array([i for i in kept_ideal if i not in contact_rows], dtype=np.intp)
    forces = [(contact_rows[i], col[f + i]) for i in kept_ideal if i in contact_rows]
    s0 = f + layout.n_ideal
    sensors = np.array([s for s in range(layout.n_sensor_rows) if col[s0 + s] >= 0], dtype=np.intp)
    c = layout.extra_first
    torque = (-1, -1)
    if controlled:
        torque = (int(col[c]), int(col[c + 1]))
        c += 2
    encoders = []
    for i, (enc, _shaft) in enumerate(layout.encoders):
        kernel = [j for j, (q, _) in enumerate(ENCODER_CHANNELS) if q != "index" or enc.spec.index]
        full = np.arange(c, c + len(kernel))
        kept = [(kj, int(col[fj])) for kj, fj in zip(kernel, full, strict=True) if col[fj] >= 0]
        if kept:
            encoders.append((i, np.array([k for k, _ in kept], dtype=np.intp),
                             np.array([b for _, b in kept], dtype=np.intp)))
        c += len(kernel)
    kept_speed = speed[col[speed] >= 0]
    kept_angle = angle[col[angle] >= 0]
    tacho = 1 + 2 * ns
    return ChannelSelection(
        channels=tuple(layout.channels[i] for i in keep), index=keep,
        speed_shafts=kept_speed - 1, speed_cols=col[kept_speed], angle_shafts=kept_angle - 1 - ns,
        angle_cols=col[kept_angle], tacho_col=int(col[tacho]), ideal_rows=product, ideal_cols=col[f + product],
        force_meshes=np.array([j for j, _ in forces], dtype=np.intp),
        force_cols=np.array([b for _, b in forces], dtype=np.intp), sensor_rows=sensors,
        sensor_col0=int(col[s0 + sensors[0]]) if len(sensors) else -1, torque_cols=torque, encoders=tuple(encoders),
        all_speeds=len(kept_speed) == ns, all_angles=len(kept_angle) == ns)

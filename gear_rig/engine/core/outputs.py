"""The engine's output rows and channels: what each published channel is as a linear function of the model's DOFs
(`OutputRow`s of the reduction), and the rows observed but not published (each contact mesh's deflection and rate
along its line of action, each encoder's elastic twist and its rate).

Channel order (docs/engine.md, "Channels"): time, shaft speeds, shaft angles, tacho (the drive's kinematics, not
rows); gear centres x/y/z and mesh forces (the ideal rows); the sensors' rows in their order; the drive's torques
(kind motor) and the encoders' channels (computed from the rigid angle plus the twist rows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.engine.base.types import Channel
from gear_rig.engine.core.reduction import OutputRow, torque_dofs
from gear_rig.engine.mesh.stage_tables import mesh_vector, stage_meshes
from gear_rig.engine.sensors.encoders import IncrementalEncoder
from gear_rig.engine.sensors.transfer_path import ring_sensor
from gear_rig.errors import ConfigError


def sensor_rows(model, spec) -> np.ndarray:
    """Rows [len(directions), n_dof]: the sensor's physical signal per direction as a linear function of the DOFs
    (the location rules are SensorSpec's: docs/sensors.md)."""
    cfg = model.config
    where = spec.location
    axes = ["xyz".index(d) for d in spec.directions]
    bearings = {b.name: b for b in cfg.bearings}
    with_housing = model.housing is not None
    ring = ring_sensor(model, where)
    if ring is not None:            # a planetary stage's ring sensor (gear_rig/engine/sensors/transfer_path.py)
        if spec.kind == "proximity":
            raise ConfigError(f"sensor {spec.name!r}: a ring sensor takes an accelerometer, not a proximity probe")
        stage, sensor = ring
        point = sensor.housing_point if sensor.housing_point is not None and with_housing else f"{stage.name}.ring"
        return np.asarray(model.point_matrix(point))[axes]
    if where in bearings:
        S, H = model.bearing_point_matrix(where)
        if spec.kind == "proximity":
            P = S - H
        else:
            P = H if with_housing else S
    elif where in model.housing_points:
        if spec.kind == "proximity":
            raise ConfigError(f"sensor {spec.name!r}: a proximity probe measures a shaft; give a bearing, body or "
                              f"'shaft:node' as location, not the housing point {where!r}")
        P = model.point_matrix(where)
    elif any(b.name == where for b in cfg.rigid_bodies) or (
            ":" in where and where.split(":", 1)[0] in model.dofs.shaft_names
            and where.split(":", 1)[1].isdigit()):
        try:
            P = model.point_matrix(where)
        except (ConfigError, KeyError, ValueError, IndexError):
            raise ConfigError(f"sensor {spec.name!r}: location {where!r} is not a node of that shaft") from None
    else:
        points = f", housing point ({', '.join(model.housing_points)})" if with_housing else ""
        raise ConfigError(f"sensor {spec.name!r}: location {where!r} is not a bearing, disk, gear{points} or "
                          "'shaft:node'")
    return np.asarray(P)[axes]


@dataclass
class OutputLayout:
    """The rows the reduction computes and the channels they fill.

    rows: published rows [n_ideal ideal | n_sensor_rows sensors | n_encoder_rows encoder twist] then the contact
    meshes' observed rows (2 per contact mesh); channels: every published channel, in block order; first_dynamic:
    the block column of the first row channel; sensor_channel_specs: the SensorSpec of each sensor row; encoders:
    (IncrementalEncoder, shaft index) pairs; extra_first: the block column of the drive's and encoders' channels;
    mesh_force_rows: the rows of the contact meshes' force channels (replaced by the contact law's force)."""

    rows: list
    channels: tuple
    n_ideal: int
    n_sensor_rows: int
    n_encoder_rows: int
    n_published: int
    first_dynamic: int
    sensor_channel_specs: list
    encoders: list
    extra_first: int
    mesh_force_rows: np.ndarray


def build_outputs(model, settings, sensors, shaft_names: list[str], contact_meshes, controlled: bool,
                  seed: int) -> OutputLayout:
    """The output layout of an engine on `model` with `sensors` (encoders seeded by the instance seed for their
    line errors and by the run `seed` for their jitter)."""
    chans = [Channel("time", "s")]
    chans += [Channel(f"{s}.speed", "rad/s") for s in shaft_names]
    chans += [Channel(f"{s}.angle", "rad") for s in shaft_names]
    chans.append(Channel("tacho", "1"))
    rows, n = [], model.n_dof
    for g in model.config.gears:
        for i, d in enumerate("xyz"):
            r = np.zeros(n)
            r[model.gear_dofs(g.name)[i]] = 1.0
            rows.append(OutputRow("disp", r))
            chans.append(Channel(f"{g.name}.{d}", "m"))
    for k, m in enumerate(model.train.meshes):
        rows.append(OutputRow("mesh", mesh=k))
        chans.append(Channel(f"{m.name}.force", "N"))
    for ref in stage_meshes(model):         # planetary stages: "<stage>.sun-planet<n>.force", ...
        rows.append(OutputRow("mesh", mesh=ref.index))
        chans.append(Channel(f"{ref.mesh.name}.force", "N"))
    n_ideal = len(rows)
    sensor_specs = []
    for s in sensors:
        for d, r in zip(s.directions, sensor_rows(model, s), strict=True):
            rows.append(OutputRow("acc" if s.kind == "accelerometer" else "disp", np.array(r)))
            chans.append(Channel(f"{s.name}.{d}", s.output_unit))
            sensor_specs.append(s)
    n_sensor_rows = len(rows) - n_ideal
    extra_first = len(chans)
    encoders = _encoder_rows(model, settings, rows, chans, controlled, shaft_names, seed)
    n_published = len(rows)
    first_mesh_row = 3 * len(model.config.gears)
    mesh_force_rows = np.array([first_mesh_row + k for k in contact_meshes], dtype=np.intp)
    for k in contact_meshes:       # observed by the contact kernel, not published
        a = mesh_vector(model, k)
        rows += [OutputRow("disp", a), OutputRow("vel", a)]
    return OutputLayout(rows, tuple(chans), n_ideal, n_sensor_rows, 2 * len(encoders), n_published,
                        2 + 2 * len(shaft_names), sensor_specs, encoders, extra_first, mesh_force_rows)


def _encoder_rows(model, settings, rows: list, chans: list, controlled: bool, shaft_names: list[str],
                  seed: int) -> list:
    """The drive's channels (motor and load torque, kind motor) and the encoders': each reads the rigid angle
    of its shaft plus the elastic twist (theta_z) at its place, whose displacement and velocity rows follow
    the sensors' (computed with the outputs, not published). Returns the (encoder, shaft index) pairs."""
    cfg, n = model.config, model.n_dof
    if controlled:
        chans += [Channel("motor.torque", "N m"), Channel("load.torque", "N m")]
    encoders = []
    motor_dof, load_dof = torque_dofs(model, settings.motor_node, settings.load_node)
    for i, e in enumerate(cfg.drive.encoders):
        if e.location == "motor":
            shaft, dof = cfg.drive.shaft, motor_dof
        elif e.location == "load":
            from gear_rig.model.excitation import load_shaft
            shaft = cfg.drive.load.shaft if cfg.drive.load is not None and cfg.drive.load.shaft \
                else load_shaft(model)
            dof = load_dof
        else:
            shaft, dof = e.shaft, model.dofs.index(e.shaft, e.node, "theta_z")
        r = np.zeros(n)
        r[dof] = 1.0
        rows += [OutputRow("disp", r), OutputRow("vel", r)]
        enc = IncrementalEncoder(e, settings.sample_rate_hz,
                                 line_seed=np.random.SeedSequence(settings.instance_seed, spawn_key=(12, 1 + i)),
                                 jitter_seed=np.random.SeedSequence(seed, spawn_key=(12, 1 + i)))
        encoders.append((enc, shaft_names.index(shaft)))
        chans += [Channel(f"{e.name}.{q}", unit) for q, unit in enc.channels]
    return encoders

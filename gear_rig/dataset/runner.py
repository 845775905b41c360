"""The ONE adapter between dataset runs and the engine: run spec -> model, EngineSettings, faults, scenario ->
a data file. Everything else in gear_rig.dataset is engine-agnostic; when the engine changes (instance seeds,
new fault kinds, encoders) this module and `gear_rig.dataset.faults` are what change.

A run is what `gear-rig simulate` does with the same inputs: the scenario's un-ramped commands at time 0 are
the initial state (no spin-up), the load torque is applied from t = 0, the fault (from `FAULT_KINDS`) is set
at the onset sample exactly, and the file is the same recording (`.mcap`: `gear_rig.recording` through
`gear-rig simulate`'s writer, with the applied-commands topic, so `gear-rig simulate --from` re-runs it; `.npz`:
`simulate`'s keys, written with fixed zip timestamps so the file is a function of its inputs only).

The instance seed is the engine's `EngineSettings.instance_seed`: it draws the tooth errors of every gear that
has an ISO 1328 accuracy grade (gear_rig/engine/mesh_tables.py), so two instances are two physical gearboxes of
the same drawing; the noise seed draws the sensor noise (and other run-to-run randomness). Both are in the index
and in the file's metadata.
"""

from __future__ import annotations

import functools
import json
import types
import zipfile

import numpy as np

from gear_rig.dataset.faults import FAULT_KINDS, HEALTHY
from gear_rig.errors import ConfigError

ENGINE_BLOCK_SAMPLES = 8192     # as `gear-rig simulate`: the step size is recorded, so --from re-runs bit for bit
MESSAGE_DURATION_S = 0.01       # simulated time per MCAP vibration message, as the sim node
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


@functools.lru_cache(maxsize=8)
def model_of(rig_yaml: str, source: str = "<rig>"):
    """The assembled model of a rig's YAML text. Memoised per process: parsing and assembling cost about 70 ms,
    a third of a short run, and every run of a fleet names the same few rigs. The model is immutable (frozen
    dataclasses, read-only arrays), so a cached one gives the same samples as a fresh one."""
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import parse_config
    return assemble(parse_config(rig_yaml, source))


def instance_model(model, instance_seed: int):
    """The model of gearbox instance `instance_seed`: the rig's model (the instance's manufacturing errors are
    drawn by the engine from EngineSettings.instance_seed, see `engine_settings`)."""
    return model


def faults_dict(kind: str, target: str, tooth: int | None, size: float | None) -> dict:
    """The `Faults.from_dict` mapping of a dataset fault ({} for healthy)."""
    if kind == HEALTHY:
        return {}
    return FAULT_KINDS[kind].to_faults(target, float(size), int(tooth or 0))


def check_fault(config, kind: str, target: str, tooth: int | None, size: float) -> str | None:
    """None if the engine accepts this fault on the rig `config`, else the engine's reason."""
    from gear_rig.engine import Faults
    try:
        Faults.from_dict(faults_dict(kind, target, tooth, size)).validate_for(types.SimpleNamespace(config=config))
    except ConfigError as exc:
        return str(exc)
    return None


def engine_settings(run, scenario):
    from gear_rig.engine import EngineSettings
    speed0, torque0 = scenario.initial_state(0.0, run.load_n_m)
    return EngineSettings(sample_rate_hz=run.sample_rate_hz, initial_speed_rad_s=speed0, initial_torque_n_m=torque0,
                          instance_seed=int(run.instance_seed))


def channel_names(rig_yaml: str, sample_rate_hz: float) -> tuple[str, ...]:
    """The engine's channel names for a rig at a sample rate (what `channels:` may name)."""
    from gear_rig.engine import Engine, EngineSettings
    engine = Engine(model_of(rig_yaml), EngineSettings(sample_rate_hz=sample_rate_hz))
    return tuple(c.name for c in engine.channels)


def scenario_of(run):
    """The run's timetable: its speed events, the load at t = 0, and the fault at the onset."""
    from gear_rig.engine import parse_scenario
    events = [dict(e) for e in run.speed_events]
    events.insert(0, {"time_s": 0.0, "torque_n_m": run.load_n_m})
    if run.fault_kind != HEALTHY:
        events.append({"time_s": run.onset_s, "faults": faults_dict(run.fault_kind, run.fault_target,
                                                                     run.fault_tooth, run.fault_size)})
    return parse_scenario({"name": f"dataset run {run.run_id}", "events": events}, f"run {run.run_id}"), events


def parameters_of(run, engine, speed0: float, torque0: float, events: list) -> dict:
    """The `parameters_json` of the file's gear_rig metadata record (no paths, no wall-clock times)."""
    return {"sample_rate_hz": run.sample_rate_hz, "duration_s": run.n_samples / run.sample_rate_hz,
            "seed": run.noise_seed, "instance_seed": run.instance_seed, "version": run.version,
            "initial_speed_rad_s": speed0, "initial_torque_n_m": torque0, "config": "", "scenario": "",
            "scenario_name": f"dataset run {run.run_id}", "scenario_yaml": json.dumps({"events": events}),
            "n_modes": engine.n_modes, "max_mode_frequency_hz": engine.settings.cutoff_hz,
            "motor_time_constant_s": engine.settings.motor_time_constant_s,
            "max_accel_rad_s2": engine.settings.max_accel_rad_s2, "source": "gear-rig dataset",
            "engine_block_samples": ENGINE_BLOCK_SAMPLES, "dataset_labels": run.labels()}


@functools.lru_cache(maxsize=1)
def _typestore():
    """rosbags' ROS 2 Jazzy type store; kept per process, since it compiles its (de)serializers on first use
    (25 ms a run otherwise). It holds message definitions only, no run state."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


class _CanonicalCdr:
    """Wraps a McapRecorder so every message is written as canonical CDR: rclpy's serializer leaves the alignment
    padding bytes uninitialised (the same message gave different bytes in two processes), so each message is
    re-encoded by `rosbags`' serializer, which zeroes them. Only then is a file a function of its inputs."""

    def __init__(self, recorder):
        self._rec = recorder
        self._store = _typestore()

    def __getattr__(self, name):
        return getattr(self._rec, name)

    def write(self, topic: str, msg, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        from rclpy.serialization import serialize_message

        from gear_rig.recording.msgdefs import type_name_of
        type_name = type_name_of(msg)
        raw = self._store.deserialize_cdr(serialize_message(msg), type_name)
        self._rec.write_cdr(topic, type_name, bytes(self._store.serialize_cdr(raw, type_name)), log_time_ns,
                            publish_time_ns)


def write_run(run, path) -> dict:
    """Simulate `run` and write its data file to `path` (not atomic: the caller writes to a temporary name).
    Returns {"n_samples", "channel_names", "channel_units"}."""
    from gear_rig.cli.simulate import _CommandLog, _McapSink
    from gear_rig.engine import Engine, run_scenario
    from gear_rig.engine.actions import ActionLog, settings_to_dict

    model = instance_model(model_of(run.rig_yaml, f"rig {run.rig_name}"), run.instance_seed)
    assert not model.K.flags.writeable and not model.M.flags.writeable, "the cached model must be read-only"
    scenario, events = scenario_of(run)
    settings = engine_settings(run, scenario)
    engine = Engine(model, settings, seed=run.noise_seed)
    engine.output_thread = False    # the fleet's workers already share the cores, one run each (same samples)
    names = [c.name for c in engine.channels]
    units = [c.unit for c in engine.channels]
    cols = [0] + ([names.index(c) for c in run.channels] if run.channels is not None else list(range(1, len(names))))
    names, units = [names[i] for i in cols], [units[i] for i in cols]
    parameters = parameters_of(run, engine, settings.initial_speed_rad_s, settings.initial_torque_n_m, events)
    applied = ActionLog(engine)
    log = _CommandLog(applied, settings.initial_speed_rad_s, settings.initial_torque_n_m)
    n_total = run.n_samples
    blocks = run_scenario(log, scenario, n_total / run.sample_rate_hz, ENGINE_BLOCK_SAMPLES)
    if run.fmt == "mcap":
        sink = _McapSink(path, names, units, run.sample_rate_hz, MESSAGE_DURATION_S, model.config.source_yaml,
                         parameters, run.noise_seed, json.dumps(settings_to_dict(engine.settings, engine.sensors),
                                                                sort_keys=True), applied)
        sink.rec = _CanonicalCdr(sink.rec)
        try:
            for block in blocks:
                sink.add(block.start_index, block.data[:, cols], log)
            sink.finish(log)
        except BaseException:
            sink.abort()
            raise
    else:
        data = np.empty((n_total, len(cols)))
        for block in blocks:
            data[block.start_index:block.start_index + block.n_samples] = block.data[:, cols]
        _write_npz(path, data, names, units, model.config.source_yaml, parameters, log, run.sample_rate_hz)
    return {"n_samples": n_total, "channel_names": names, "channel_units": units}


def _write_npz(path, data, names, units, config_yaml, parameters, log, fs) -> None:
    """`gear-rig simulate`'s .npz keys, with fixed member timestamps (np.savez stamps the wall clock)."""
    from gear_rig.cli.simulate import _fault_timeline, _timeline
    arrays = {"data": data, "names": np.array(names), "units": np.array(units), "config_yaml": np.array(config_yaml),
              "parameters_json": np.array(json.dumps(parameters, sort_keys=True)), "sample_rate_hz": np.array(fs),
              "seed": np.array(parameters["seed"]), "version": np.array(parameters["version"]),
              "cmd_speed": _timeline(log.speed, fs), "cmd_torque": _timeline(log.torque, fs),
              "fault_timeline_json": np.array(json.dumps([[t, f] for t, f in _fault_timeline(log.faults, fs)]))}
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=ZIP_DATE)
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)

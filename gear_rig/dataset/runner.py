"""The ONE adapter between dataset runs and the engine: run spec -> model, EngineSettings, faults, scenario ->
a data file. Everything else in gear_rig.dataset is engine-agnostic; when the engine changes (instance seeds,
new fault kinds, encoders) this module and `gear_rig.dataset.faults` are what change.

A run is what `gear-rig simulate` does with the same inputs: the scenario's un-ramped commands at time 0 are
the initial state (no spin-up), the load torque is applied from t = 0, the fault (from `FAULT_KINDS`) is set
at the onset sample exactly, and the file is the same recording (`.mcap`: `gear_rig.recording` through
`gear-rig simulate`'s writer, with the applied-commands topic, so `gear-rig simulate --from` re-runs it; `.npz`:
`simulate`'s keys, streamed in bounded memory with fixed zip timestamps so the file is a function of its inputs
only).

The instance seed is the engine's `EngineSettings.instance_seed`: it draws the tooth errors of every gear that
has an ISO 1328 accuracy grade (gear_rig/engine/mesh/tables.py), so two instances are two physical gearboxes of
the same drawing; the noise seed draws the sensor noise (and other run-to-run randomness). Both are in the index
and in the file's metadata.
"""

from __future__ import annotations

import functools
import json
import types

from gear_rig.dataset.faults import FAULT_KINDS, HEALTHY
from gear_rig.errors import ConfigError

ENGINE_BLOCK_SAMPLES = 8192     # as `gear-rig simulate`: the step size is recorded, so --from re-runs bit for bit
MESSAGE_DURATION_S = 0.01       # simulated time per MCAP vibration message, as the sim node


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
    """The run's engine settings: its operating point, instance seed and the spec's `channels` (the engine computes
    only those: gear_rig/engine/core/selection.py)."""
    from gear_rig.engine import EngineSettings
    speed0, torque0 = scenario.initial_state(0.0, run.load_n_m)
    return EngineSettings(sample_rate_hz=run.sample_rate_hz, initial_speed_rad_s=speed0, initial_torque_n_m=torque0,
                          instance_seed=int(run.instance_seed), channels=run.channels)


@functools.lru_cache(maxsize=32)
def channel_names(rig_yaml: str, sample_rate_hz: float) -> tuple[str, ...]:
    """The engine's channel names for a rig at a sample rate (what `channels:` may name; memoised)."""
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


def write_run(run, path, min_free_bytes: int | None = None) -> dict:
    """Simulate `run` and write its data file to `path` (not atomic: the caller writes to a temporary name; its
    writer stops at `min_free_bytes` free, default `gear_rig.recording.diskspace.DEFAULT_MIN_FREE_BYTES`).
    Returns {"n_samples", "channel_names", "channel_units"}."""
    from gear_rig.engine import Engine, run_scenario
    from gear_rig.engine.scenario.actions import settings_to_dict
    from gear_rig.recording.offline import write_run_file

    model = instance_model(model_of(run.rig_yaml, f"rig {run.rig_name}"), run.instance_seed)
    assert not model.K.flags.writeable and not model.M.flags.writeable, "the cached model must be read-only"
    scenario, events = scenario_of(run)
    settings = engine_settings(run, scenario)
    engine = Engine(model, settings, seed=run.noise_seed)   # shares its set-up with the worker's earlier runs
    engine.output_thread = False    # the fleet's workers already share the cores, one run each (same samples)
    names = [c.name for c in engine.channels]      # time, then the kept channels in the engine's order
    cols = [0] + ([names.index(c) for c in run.channels] if run.channels is not None else list(range(1, len(names))))
    parameters = parameters_of(run, engine, settings.initial_speed_rad_s, settings.initial_torque_n_m, events)
    n_total = run.n_samples
    info = write_run_file(path, engine,
                          lambda log: run_scenario(log, scenario, n_total / run.sample_rate_hz, ENGINE_BLOCK_SAMPLES),
                          n_total, config_yaml=model.config.source_yaml, parameters=parameters, seed=run.noise_seed,
                          settings_json=json.dumps(settings_to_dict(engine.settings, engine.sensors), sort_keys=True),
                          message_duration_s=MESSAGE_DURATION_S, columns=cols, canonical=True,
                          **({} if min_free_bytes is None else {"min_free_bytes": min_free_bytes}))
    return {"n_samples": n_total, "channel_names": list(info.channel_names),
            "channel_units": list(info.channel_units)}

"""The sim node's ROS parameters: declaration, reading into `SimParams`, bounds, validation of live changes.

Start-up parameters are declared read-only (a set is refused by rclpy with the reason "read-only").
Live parameters (``faults``, ``max_speed_rad_s``, ``max_torque_n_m``) are checked by
``check_live_parameter``, which the node calls from its set-parameters callback. Every number has a physical
bound (``PARAMETERS``); a value outside, a wrong type or an unknown parameter name stops the start with one
line naming the parameter (docs/ros.md, "Parameters").
"""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass
from pathlib import Path

from gear_rig import limits, resources
from gear_rig.errors import ConfigError
from gear_rig.model.config_load import load_yaml, read_document
from gear_rig.model.schema import one_line, quote


@dataclass(frozen=True)
class SimParams:
    """Everything the node reads at start-up (SI units; see docs/ros.md for each parameter)."""

    config: str
    scenario: str
    duration_s: float
    sample_rate_hz: float
    block_duration_s: float
    typed_rate_hz: float
    realtime: bool
    seed: int
    instance_seed: int
    start_transient: bool
    initial_speed_rad_s: float
    initial_torque_n_m: float
    max_mode_frequency_hz: float
    motor_time_constant_s: float
    max_accel_rad_s2: float
    sensors: str
    faults: str
    max_speed_rad_s: float
    max_torque_n_m: float
    max_lag_s: float
    diagnostics_period_s: float
    wait_for_subscribers: int
    blas_threads: int
    record: str
    record_compression: str

    @property
    def block_samples(self) -> int:
        return max(1, round(self.block_duration_s * self.sample_rate_hz))


@dataclass(frozen=True)
class Spec:
    """One parameter: default (its type is the parameter's), description, live or read-only, and the closed
    range [lo, hi] of a number (``lo_open``: lo itself excluded). ``hi`` may be a callable (evaluated at start)."""

    default: object
    text: str
    live: bool = False
    lo: float | None = None
    hi: object = None
    lo_open: bool = False

    def upper(self) -> float | None:
        return self.hi() if callable(self.hi) else self.hi


def cpu_count() -> int:
    """CPUs this process may run on (the bound of blas_threads: more BLAS threads than CPUs never help)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


# Defaults are shared with config/sim_params.yaml (a test compares them).
PARAMETERS: dict[str, Spec] = {
    "config": Spec("", "rig YAML file; empty = the installed condition-monitoring gearbox (cm_rig.yaml)"),
    "scenario": Spec("", "scenario YAML (timetable of speed/torque/fault changes); empty = none"),
    "duration_s": Spec(0.0, "stop after this much simulated time; 0 = run until shut down", lo=0.0,
                       hi=limits.MAX_EVENT_TIME_S),
    "sample_rate_hz": Spec(50_000.0, "engine sample rate (Hz)", lo=1_000.0, hi=1_000_000.0),
    "block_duration_s": Spec(0.01, "simulated time per vibration message (s); a block must stay < 512 KB",
                             lo=1e-4, hi=1.0),
    "typed_rate_hz": Spec(50.0, "rate of the typed sensor topics (Hz of simulated time)", lo=0.0, hi=10_000.0,
                          lo_open=True),
    "realtime": Spec(True, "true: paced by the wall clock; false: as fast as possible, publishing /clock"),
    "seed": Spec(0, "random seed of the engine's noise", lo=0, hi=2**63 - 1),
    "instance_seed": Spec(0, "which gearbox of the drawing: seeds its tooth errors, unbalance, alignment, runout and "
                             "bearing clearances (independent of seed)", lo=0,
                          hi=2**63 - 1),
    "start_transient": Spec(False, "true: start from rest (the start transient); false: in the run's steady state"),
    "initial_speed_rad_s": Spec(0.0, "input-shaft speed command at start (rad/s, signed)",
                                lo=-limits.MAX_SPEED_RAD_S, hi=limits.MAX_SPEED_RAD_S),
    "initial_torque_n_m": Spec(0.0, "load torque command at start (N m)", lo=-limits.MAX_TORQUE_N_M,
                               hi=limits.MAX_TORQUE_N_M),
    "max_mode_frequency_hz": Spec(0.0, "modal cut-off of the engine (Hz); 0 = automatic", lo=0.0, hi=1_000_000.0),
    "motor_time_constant_s": Spec(0.05, "first-order lag of the speed behind its command (s)", lo=0.0, hi=100.0,
                                  lo_open=True),
    "max_accel_rad_s2": Spec(2000.0, "speed ramp-rate limit (rad/s^2)", lo=0.0, hi=1e7, lo_open=True),
    "sensors": Spec("", "sensor list as YAML/JSON (list of SensorSpec fields); empty = engine default"),
    "faults": Spec("", "faults as YAML/JSON per Faults.from_dict; empty = none; settable while running", live=True),
    "max_speed_rad_s": Spec(1000.0, "speed commands with |value| above this are refused (rad/s)", live=True,
                            lo=0.0, hi=limits.MAX_SPEED_RAD_S, lo_open=True),
    "max_torque_n_m": Spec(2000.0, "torque commands with |value| above this are refused (N m)", live=True,
                           lo=0.0, hi=limits.MAX_TORQUE_N_M, lo_open=True),
    "max_lag_s": Spec(1.0, "real time: a lag beyond this re-anchors the schedule instead of bursting (s)",
                      lo=0.0, hi=3600.0, lo_open=True),
    "diagnostics_period_s": Spec(1.0, "wall-clock period of /diagnostics (s)", lo=0.01, hi=3600.0),
    "wait_for_subscribers": Spec(0, "start simulating once this many subscribers match on vibration", lo=0,
                                 hi=1000),
    "blas_threads": Spec(1, "threads of numpy's OpenBLAS (1 keeps block times steady); 0 = leave as is", lo=0,
                         hi=cpu_count),
    "record": Spec("", "MCAP file (or directory: a file named by date) to record every published message and "
                       "command to; empty = none"),
    "record_compression": Spec("lz4", "chunk compression of the recording: lz4 (keeps up at 100 kHz), zstd, none"),
}
LIVE = frozenset(name for name, spec in PARAMETERS.items() if spec.live)
COMPRESSIONS = ("lz4", "zstd", "none")


def declare(node) -> SimParams:
    """Declare every parameter on ``node`` and read them; ConfigError names a bad value or an unknown name."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.exceptions import ParameterException

    values = {}
    for name, spec in PARAMETERS.items():
        # Start-up parameters take any type here so that a wrong one gets our message (and integers are accepted
        # for floats: `-p sample_rate_hz:=20000`); live ones keep their type, except floats.
        dynamic = not spec.live or isinstance(spec.default, float)
        descriptor = ParameterDescriptor(description=spec.text, read_only=not spec.live, dynamic_typing=dynamic)
        try:
            value = node.declare_parameter(name, spec.default, descriptor).value
        except (ParameterException, TypeError, ValueError) as exc:
            raise ConfigError(f"parameter {name}: {' '.join(str(exc).split())[:200]}") from None
        values[name] = coerce(name, spec.default, value)
    check_unknown(node)
    params = SimParams(**values)
    check_startup(params)
    return params


def check_unknown(node) -> None:
    """Refuse parameters given to the node (``-p``, a params file) that it does not have: a misspelt name would
    otherwise be ignored without a word."""
    given = getattr(node, "_parameter_overrides", {}) or {}
    unknown = sorted(name for name in given if not node.has_parameter(name))
    if unknown:
        hints = [f"{quote(name)} (did you mean {close[0]}?)" if (close := difflib.get_close_matches(name, PARAMETERS,
                                                                                                     1))
                 else quote(name) for name in unknown[:5]]
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise ConfigError(f"unknown parameter(s) for {node.get_fully_qualified_name()}: {', '.join(hints)}{more}; "
                          f"the parameters are listed in docs/ros.md")


def coerce(name: str, default, value):
    """``value`` as the type of ``default``: integers become floats; anything else of the wrong type is refused."""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        raise ConfigError(f"parameter {name} must be true or false, got {quote(value)}")
    if not isinstance(value, bool):
        if isinstance(default, float) and isinstance(value, int):
            return float(value)
        if type(value) is type(default):
            return value
    kind = {float: "a number", int: "an integer", str: "a string"}[type(default)]
    raise ConfigError(f"parameter {name} must be {kind}, got {quote(value)}")


def bound_problem(name: str, value) -> str:
    """'' if a number is inside parameter ``name``'s physical range, else the reason (naming the range)."""
    spec = PARAMETERS[name]
    hi = spec.upper()
    if isinstance(value, bool) or not isinstance(value, float | int):
        return f"parameter {name} must be a number, got {quote(value)}"
    try:
        ok = math.isfinite(value)
    except OverflowError:
        ok = False
    if ok and spec.lo is not None:
        ok = value > spec.lo if spec.lo_open else value >= spec.lo
    if ok and hi is not None:
        ok = value <= hi
    if ok:
        return ""
    def text(x) -> str:
        return str(x) if isinstance(x, int) else f"{x:g}"

    low = f"({text(spec.lo)}" if spec.lo_open else f"[{text(spec.lo)}"
    return f"parameter {name} must be a finite number in {low}, {text(hi)}], got {quote(value)}"


def check_startup(p: SimParams) -> None:
    """Range checks of the start-up parameters (the engine checks its own settings again)."""
    for name, spec in PARAMETERS.items():
        if spec.lo is not None or spec.hi is not None:
            reason = bound_problem(name, getattr(p, name))
            if reason:
                if name == "blas_threads":
                    reason += f" (this process may run on {cpu_count()} CPU(s))"
                raise ConfigError(reason)
    if p.record_compression not in COMPRESSIONS:
        raise ConfigError(f"parameter record_compression must be lz4, zstd or none, got {quote(p.record_compression)}")
    if p.typed_rate_hz > p.sample_rate_hz:
        raise ConfigError(f"parameter typed_rate_hz ({p.typed_rate_hz:g}) must not exceed sample_rate_hz "
                          f"({p.sample_rate_hz:g})")
    for name in LIVE:
        reason = check_live_parameter(name, getattr(p, name))
        if reason:
            raise ConfigError(reason)
    if abs(p.initial_speed_rad_s) > p.max_speed_rad_s:
        raise ConfigError(f"parameter initial_speed_rad_s must be finite with |value| <= max_speed_rad_s "
                          f"({p.max_speed_rad_s:g}), got {p.initial_speed_rad_s!r}")
    if abs(p.initial_torque_n_m) > p.max_torque_n_m:
        raise ConfigError(f"parameter initial_torque_n_m must be finite with |value| <= max_torque_n_m "
                          f"({p.max_torque_n_m:g}), got {p.initial_torque_n_m!r}")


def parse_structured(name: str, text: str, default):
    """A YAML/JSON string parameter as Python data (bounded, see load_yaml); ``default`` when empty;
    ConfigError if unparsable."""
    if not text.strip():
        return default
    data = load_yaml(text, f"parameter {name}")
    return default if data is None else data


def faults_data(text: str) -> dict:
    """The ``faults`` parameter as a dict (empty text = no faults); ConfigError if it is not a mapping."""
    data = parse_structured("faults", text, {})
    if not isinstance(data, dict):
        raise ConfigError(f"parameter faults must be a mapping (tooth_defects, added_unbalance, "
                          f"bearing_stiffness_loss), got {type(data).__name__}")
    return data


def parse_faults(engine_api, text: str, model=None):
    """The ``faults`` parameter as an engine ``Faults``, checked against ``model`` (its gears, bearings)
    when given; ConfigError naming the bad key path."""
    data = faults_data(text)
    try:
        faults = engine_api.Faults.from_dict(data)
        if model is not None and hasattr(faults, "validate_for"):
            faults.validate_for(model)
        return faults
    except (ValueError, TypeError, KeyError, OverflowError) as exc:  # ConfigError is a ValueError
        raise ConfigError(f"parameter faults: {exc}") from None


def check_live_parameter(name: str, value, engine_api=None) -> str:
    """'' if ``value`` is acceptable for live parameter ``name``, else the reason it is refused."""
    if name == "faults":
        if not isinstance(value, str):
            return f"parameter faults must be a string (YAML/JSON), got {type(value).__name__}"
        try:
            if engine_api is None:
                faults_data(value)
            else:
                parse_faults(engine_api, value)
        except ConfigError as exc:
            return str(exc)
        return ""
    if name in ("max_speed_rad_s", "max_torque_n_m"):
        return bound_problem(name, value)
    return f"parameter {name} cannot be changed while running"


def params_file_arguments(argv: list[str]) -> list[str]:
    """The files named by ``--params-file`` among the ROS arguments of ``argv``."""
    files, in_ros_args = [], False
    for i, arg in enumerate(argv):
        if arg == "--ros-args":
            in_ros_args = True
        elif arg == "--":
            in_ros_args = False
        elif in_ros_args and arg == "--params-file" and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def check_params_files(argv: list[str]) -> None:
    """Read every ``--params-file`` through the bounded loader before rcl parses it: a FIFO, a binary, non-UTF-8,
    huge, deeply nested or malformed file gets one line naming it (rcl's own parser would block or give a
    multi-line error). The layout must be ``<node or /**>: {ros__parameters: {name: value}}``."""
    for path in params_file_arguments(argv):
        data = load_yaml(read_document(path, "params file"), f"params file {path}")
        if not isinstance(data, dict) or not data:
            raise ConfigError(f"params file {path} must map node names (or /**) to {{ros__parameters: ...}}")
        for node_name, body in data.items():
            if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict):
                raise ConfigError(f"params file {path}: {quote(node_name)} must hold a mapping "
                                  f"'ros__parameters' of parameter names to values")


def default_config_path() -> Path:
    """The built-in condition-monitoring gearbox (see gear_rig.resources: source tree, ament prefixes, sys.prefix)."""
    try:
        return resources.default_config_path()
    except FileNotFoundError as exc:
        raise ConfigError(str(exc)) from None


LIMIT_OF = {"speed": "max_speed_rad_s", "torque": "max_torque_n_m"}


def check_scenario(scenario, model, p: SimParams) -> None:
    """Refuse at start a scenario whose faults name parts the rig does not have, or whose commands exceed
    the node's limits (the engine would otherwise meet them only when they are due)."""
    scenario.check_faults(model, p.scenario)
    for i, event in enumerate(scenario.events):
        where = f"{p.scenario}: events[{i}] (time_s {event.time_s:g})"
        for kind, value in (("speed", event.speed_rad_s), ("torque", event.torque_n_m)):
            limit_name = LIMIT_OF[kind]
            if value is not None and abs(value) > getattr(p, limit_name):
                unit = "rad/s" if kind == "speed" else "N m"
                raise ConfigError(f"{where}: {kind} {value:g} {unit} exceeds {limit_name} "
                                  f"({getattr(p, limit_name):g}); raise the parameter or change the scenario")

def engine_settings(api, p: SimParams, scenario):
    """The engine's settings from the node's parameters (a scenario's un-ramped commands at time 0 are the initial
    state, as in `gear-rig simulate`); `api` is the gear_rig.engine module (tests pass a fake)."""
    speed, torque = p.initial_speed_rad_s, p.initial_torque_n_m
    if scenario is not None:  # as `gear-rig simulate`: un-ramped commands at time 0 are the initial state
        speed, torque = scenario.initial_state(speed, torque)
    kwargs = dict(sample_rate_hz=p.sample_rate_hz, max_mode_frequency_hz=p.max_mode_frequency_hz or None,
                  motor_time_constant_s=p.motor_time_constant_s, max_accel_rad_s2=p.max_accel_rad_s2,
                  initial_speed_rad_s=speed, initial_torque_n_m=torque, instance_seed=p.instance_seed,
                  start_at_equilibrium=not p.start_transient)
    sensors = parse_structured("sensors", p.sensors, None)
    if sensors is not None:
        if not isinstance(sensors, list) or not all(isinstance(s, dict) for s in sensors):
            raise ConfigError("parameter sensors must be a list of mappings (SensorSpec fields)")
        try:
            kwargs["sensors"] = tuple(api.SensorSpec(**s) for s in sensors)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"parameter sensors: {one_line(exc)}") from None
    try:
        return api.EngineSettings(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"engine settings: {one_line(exc)}") from None

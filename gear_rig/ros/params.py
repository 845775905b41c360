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
import re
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
    channels: str
    faults: str
    max_speed_rad_s: float
    max_torque_n_m: float
    max_lag_s: float
    diagnostics_period_s: float
    wait_for_subscribers: int
    blas_threads: int
    record: str
    record_compression: str
    record_topics: str
    cm_period_s: float
    cm_bands_hz: str
    # issue 24 (disks): rotation and free-space floor of the recording (mechanism: gear_rig.recording.split/diskspace)
    record_max_file_mb: float
    record_max_file_s: float
    record_min_free_mb: float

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
    "channels": Spec("", "comma-separated channel names the engine computes and publishes (time is always first); "
                         "empty = every channel"),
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
    "record_topics": Spec("", "more topics to record, comma-separated (a user's own, e.g. /monitor/alarm; any "
                              "installed message type); empty = none"),
    "cm_period_s": Spec(0.1, "window of the live CM levels on cm/<sensor>/... (s of simulated time, whole blocks); "
                             "0 = none", lo=0.0, hi=60.0),
    "cm_bands_hz": Spec("[[10, 1000], [1000, 10000]]", "bands of the live CM band levels, YAML list of [lo_hz, hi_hz]"),
    # issue 24 (disks): a split rosbag2 set and a free-space floor (gear_rig.recording.split, .diskspace)
    "record_max_file_mb": Spec(0.0, "split the recording into files of this size (MB); 0 = one file", lo=0.0, hi=1e7),
    "record_max_file_s": Spec(0.0, "split the recording into files of this duration (s); 0 = one file", lo=0.0,
                              hi=1e7),
    "record_min_free_mb": Spec(256.0, "stop recording (finishing the file) below this free space (MB); 0 = off",
                               lo=0.0, hi=1e9),
}
LIVE = frozenset(name for name, spec in PARAMETERS.items() if spec.live)
COMPRESSIONS = ("lz4", "zstd", "none")


def declare(node) -> SimParams:
    """Declare every parameter on ``node`` and read them; ConfigError names a bad value or an unknown name. The
    values given (``-p``, params files) are checked first, so a misspelt or bad one is refused before anything else
    happens; the descriptors carry the ranges of docs/ros.md (``ros2 param describe``, rqt_reconfigure)."""
    from rclpy.exceptions import ParameterException

    check_unknown(node)
    given = getattr(node, "_parameter_overrides", {}) or {}
    for name, param in given.items():
        if name in PARAMETERS:
            check_value(name, param.value)
    values = {}
    for name, spec in PARAMETERS.items():
        try:
            value = node.declare_parameter(name, spec.default, descriptor(name)).value
        except (ParameterException, TypeError, ValueError) as exc:
            raise ConfigError(f"parameter {name}: {' '.join(str(exc).split())[:200]}") from None
        values[name] = coerce(name, spec.default, value)
    params = SimParams(**values)
    check_startup(params)
    if params.realtime and node.get_parameter("use_sim_time").value is True:
        raise ConfigError("parameter use_sim_time:=true needs realtime:=false: the node then publishes /clock and "
                          "stamps simulated time; with realtime:=true nothing publishes /clock and the stamps follow "
                          "the wall clock")
    return params


def descriptor(name: str):
    """The ParameterDescriptor of parameter ``name``: description, read-only unless live, and its range as a
    floating_point_range / integer_range (closed: an open lower end such as (0, 1e4] shows as [0, 1e4], and 0 itself
    is refused by the node's own check). Start-up parameters take any type here so that a wrong one gets the node's
    message (and integers are accepted for floats: `-p sample_rate_hz:=20000`); live ones keep their type, except
    floats."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    spec = PARAMETERS[name]
    dynamic = not spec.live or isinstance(spec.default, float)
    text = spec.text if spec.lo is None else f"{spec.text}; range {range_text(name)}"
    d = ParameterDescriptor(description=text, read_only=not spec.live, dynamic_typing=dynamic)
    hi = spec.upper()
    if spec.lo is not None and hi is not None:
        if isinstance(spec.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo), to_value=float(hi), step=0.0)]
        elif isinstance(spec.default, int) and not isinstance(spec.default, bool):
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=min(int(hi), 2**63 - 1), step=1)]
    return d


def check_value(name: str, value) -> None:
    """ConfigError if ``value`` has the wrong type for parameter ``name`` or lies outside its range."""
    spec = PARAMETERS[name]
    value = coerce(name, spec.default, value)
    if spec.lo is not None or spec.hi is not None:
        reason = bound_problem(name, value)
        if reason:
            if name == "blas_threads":
                reason += f" (this process may run on {cpu_count()} CPU(s))"
            raise ConfigError(reason)


def unknown_text(names, node_name: str = "") -> str:
    """'unknown parameter(s) ...: 'sampel_rate_hz' (did you mean sample_rate_hz?)' for misspelt names."""
    known = list(PARAMETERS) + ["use_sim_time"]
    hints = [f"{quote(name)} (did you mean {close[0]}?)" if (close := difflib.get_close_matches(name, known, 1))
             else quote(name) for name in names[:5]]
    more = f" and {len(names) - 5} more" if len(names) > 5 else ""
    where = f" for {node_name}" if node_name else ""
    return f"unknown parameter(s){where}: {', '.join(hints)}{more}; the parameters are listed in docs/ros.md"


def check_unknown(node) -> None:
    """Refuse parameters given to the node (``-p``, a params file) that it does not have: a misspelt name would
    otherwise be ignored without a word."""
    given = getattr(node, "_parameter_overrides", {}) or {}
    unknown = sorted(name for name in given if name not in PARAMETERS and not node.has_parameter(name))
    if unknown:
        raise ConfigError(unknown_text(unknown, node.get_fully_qualified_name()))


def record_topics(p: SimParams) -> list[str]:
    """The record_topics parameter as a list of topic names."""
    return [t.strip() for t in p.record_topics.split(",") if t.strip()]


def cm_bands(p: SimParams) -> tuple:
    """The cm_bands_hz parameter as ((lo, hi), ...) Hz (the default ones cut at sample_rate_hz / 2); ConfigError
    naming what is wrong."""
    from gear_rig.ros.cm_levels import check_bands

    bands = parse_structured("cm_bands_hz", p.cm_bands_hz, [])
    if p.cm_bands_hz == PARAMETERS["cm_bands_hz"].default:  # the default bands end at Nyquist for low rates
        nyquist = p.sample_rate_hz / 2
        bands = [[lo, min(hi, nyquist)] for lo, hi in bands if lo < nyquist]
    try:
        return check_bands(bands, p.sample_rate_hz, "parameter cm_bands_hz")
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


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
    return f"parameter {name} must be a finite number in {range_text(name)}, got {quote(value)}"


def range_text(name: str) -> str:
    """The range of a numeric parameter as docs/ros.md writes it: '(0, 10000]', '[1000, 1e+06]'."""
    spec = PARAMETERS[name]

    def text(x) -> str:
        return str(x) if isinstance(x, int) else f"{x:g}"

    low = f"({text(spec.lo)}" if spec.lo_open else f"[{text(spec.lo)}"
    return f"{low}, {text(spec.upper())}]"


def check_startup(p: SimParams) -> None:
    """Range checks of the start-up parameters (the engine checks its own settings again)."""
    for name, spec in PARAMETERS.items():
        if spec.lo is not None or spec.hi is not None:
            reason = bound_problem(name, getattr(p, name))
            if reason:
                if name == "blas_threads":
                    reason += f" (this process may run on {cpu_count()} CPU(s))"
                raise ConfigError(reason)
    if p.record:
        check_record_target(p.record)
    cm_bands(p)
    for topic in record_topics(p):
        if not re.fullmatch(r"/?[A-Za-z_~][A-Za-z0-9_/~{}]*", topic) or "//" in topic:
            raise ConfigError(f"parameter record_topics: {quote(topic)} is not a topic name")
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


def check_record_target(target: str, what: str = "parameter record") -> None:
    """ConfigError if a recording target names a file that exists: the node never overwrites a recording, and a run
    that was asked to record must not run unrecorded (exit status 2). A directory (or a path ending in '/') is fine:
    the file in it is named by date."""
    if target.endswith(("/", os.sep)) or os.path.isdir(target):
        return
    if os.path.lexists(target):
        raise ConfigError(f"{what}: {quote(target)} already exists; the rig never overwrites a recording: give a new "
                          f"file name, or a directory to get a file named by date in it")


def parse_structured(name: str, text: str, default):
    """A YAML/JSON string parameter as Python data (bounded, see load_yaml); ``default`` when empty;
    ConfigError if unparsable."""
    if not text.strip():
        return default
    data = load_yaml(text, f"parameter {name}")
    return default if data is None else data


def check_live_parameter(name: str, value) -> str:
    """'' if ``value`` is acceptable for live parameter ``name``, else the reason it is refused (``faults``: its
    syntax and size only; the node checks it completely with gear_rig.ros.sim_faults.validate)."""
    if name == "faults":
        from gear_rig.ros.sim_faults import parse
        try:
            parse(value)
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
    if p.channels.strip():  # issue 22: outputs on demand (the engine checks the names)
        kwargs["channels"] = tuple(n.strip() for n in p.channels.split(","))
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

"""Dataset specs: a strict, bounded YAML description of a fleet of runs, expanded into `RunSpec`s.

Layout (units in the key names; paths relative to the spec file; see docs/datasets.md):

    name: example
    rigs: [builtin, my_rig.yaml]           # builtin: the installed CM gearbox (cm_rig.yaml); files relative
    duration_s: 3.0
    sample_rate_hz: 10000.0
    channels: [tacho, acc_b1a.y]          # engine channel names; default: all ("time" is always first)
    format: mcap                          # mcap (default, a gear_rig recording) or npz
    design:
      mode: grid                          # grid: every combination; random: `runs` seeded draws
      speeds:                             # speed profiles of the input shaft
        - {rpm: 1500}                     # constant
        - {ramp_rpm: [1000, 3000], start_s: 0.5, ramp_s: 2.0}
        - {scenario: run_up.yaml}                # its speed/torque events (no faults, no torque at 0)
      loads_n_m: [50.0, 200.0]            # load torque from t = 0; random mode also {min: , max: }
      faults:
        - {kind: healthy}
        - {kind: tooth_crack, target: gear1, tooth: 3, sizes: [0.1, 0.3, 1.0]}   # random: sizes {min:, max:}
      onsets_s: [1.0]                     # fault onset times of the faulty runs (0 = from the start)
      instances: 3                        # instance seeds 0..2, or a list of seeds
      noise_seeds: 2                      # noise seeds 0..1, or a list
      runs: 500                           # random mode only: number of draws
      seed: 0                             # random mode only: seed of the draws

Every run is identified by a content hash of its inputs (the rig file's content, not its path; the speed
events; load; fault; onset; seeds; duration; rate; channels; format; gear_rig version): `RunSpec.run_id`.
A bad spec raises ConfigError naming the key path before any work starts.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from gear_rig.dataset.faults import FAULT_KINDS, HEALTHY, target_names
from gear_rig.errors import ConfigError
from gear_rig.model.schema import Section

MAX_RUNS = 1_000_000
MAX_DURATION_S = 3600.0
MIN_RATE_HZ, MAX_RATE_HZ = 1_000.0, 200_000.0
MAX_SPEED_RPM = 60_000.0
MAX_TORQUE_N_M = 1e5
MAX_LIST = 10_000
FORMATS = ("mcap", "npz")
BUILTIN = "builtin"
ID_HEX = 16


@dataclass(frozen=True)
class Rig:
    name: str          # the rig's own name (its `name:` key)
    source: str        # where it was read from (messages only; not part of any hash)
    yaml: str
    sha256: str


@dataclass(frozen=True)
class SpeedProfile:
    """label: for tables ("1500 rpm", "ramp 1000-3000 rpm", "scenario speed_ramp"); kind: constant, ramp or
    scenario; events: scenario events (plain dicts, `gear_rig.engine.parse_scenario` layout) of speed and torque
    commands; rpm: the constant speed (None otherwise)."""

    label: str
    kind: str
    events: tuple
    rpm: float | None = None


@dataclass(frozen=True)
class FaultEntry:
    kind: str
    target: str
    tooth: int
    sizes: tuple            # grid values, or () with size_range for random mode
    size_range: tuple = ()  # (min, max)


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run: everything the worker needs (the rig's YAML text travels with it). Sizes in the fault kind's
    unit; onset_s None for healthy runs."""

    run_id: str
    rig_name: str
    rig_yaml: str
    rig_sha256: str
    speed_label: str
    speed_kind: str
    speed_events: tuple
    speed_rpm: float | None
    load_n_m: float
    fault_kind: str
    fault_target: str
    fault_tooth: int | None
    fault_size: float | None
    fault_unit: str
    onset_s: float | None
    instance_seed: int
    noise_seed: int
    duration_s: float
    sample_rate_hz: float
    channels: tuple | None
    fmt: str
    version: str

    @property
    def n_samples(self) -> int:
        return round(self.duration_s * self.sample_rate_hz)

    @property
    def onset_sample(self) -> int | None:
        return None if self.onset_s is None else round(self.onset_s * self.sample_rate_hz)

    @property
    def file_name(self) -> str:
        return f"{self.run_id}.{self.fmt}"

    @property
    def operating_point(self) -> str:
        return f"{self.rig_name} | {self.speed_label} | {self.load_n_m:g} N m"

    def labels(self) -> dict:
        """The index row's label columns (JSON-able)."""
        return {"run_id": self.run_id, "rig": self.rig_name, "rig_sha256": self.rig_sha256,
                "speed_profile": self.speed_label, "speed_kind": self.speed_kind, "speed_rpm": self.speed_rpm,
                "load_n_m": self.load_n_m, "operating_point": self.operating_point,
                "healthy": self.fault_kind == HEALTHY,
                "fault_kind": self.fault_kind, "fault_target": self.fault_target, "fault_tooth": self.fault_tooth,
                "fault_size": self.fault_size, "fault_unit": self.fault_unit, "onset_s": self.onset_s,
                "onset_sample": self.onset_sample, "instance_seed": self.instance_seed,
                "noise_seed": self.noise_seed, "duration_s": self.duration_s, "sample_rate_hz": self.sample_rate_hz,
                "n_samples": self.n_samples, "format": self.fmt, "gear_rig_version": self.version}


def _inputs_hash(d: dict) -> str:
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:ID_HEX]


def make_run(**fields) -> RunSpec:
    """A RunSpec with its run_id: the hash of every input (rig by content hash, not its text or path)."""
    inputs = {k: v for k, v in fields.items() if k not in ("rig_yaml",)}
    inputs["speed_events"] = [dict(e) for e in fields["speed_events"]]
    inputs["channels"] = list(fields["channels"]) if fields["channels"] is not None else None
    return RunSpec(run_id=_inputs_hash(inputs), **fields)


@dataclass(frozen=True)
class DatasetSpec:
    name: str
    source: str
    rigs: tuple
    duration_s: float
    sample_rate_hz: float
    channels: tuple | None
    fmt: str
    mode: str
    speeds: tuple
    loads: tuple            # grid values, or () with load_range
    load_range: tuple
    faults: tuple
    onsets: tuple
    onset_range: tuple
    instances: tuple
    noise_seeds: tuple
    runs: int
    seed: int

    def to_dict(self) -> dict:
        d = asdict(self)
        d["rigs"] = [{"name": r.name, "sha256": r.sha256} for r in self.rigs]
        return d


# -- reading ---------------------------------------------------------------------------------------------------
def _read_text(path: Path, what: str, key: str) -> str:
    """The bounded document reader (`gear_rig.model.config_load.read_document`): a regular file of at most
    MAX_DOCUMENT_BYTES of UTF-8; a FIFO, a device, a binary file give one line, and the text is never quoted."""
    from gear_rig.model.config_load import read_document
    try:
        return read_document(path, what)
    except ConfigError as exc:
        raise ConfigError(f"{key}: {exc}") from None


def _rig(value, key: str, base: Path) -> Rig:
    from gear_rig.model.config_load import parse_config
    from gear_rig.resources import default_config_path
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{key} must be a rig file path or {BUILTIN!r}, got {value!r}")
    path = default_config_path() if value == BUILTIN else (base / value)
    text = _read_text(path, "rig file", key)
    cfg = parse_config(text, source=f"{key} ({value})")
    return Rig(cfg.name, str(path), text, hashlib.sha256(text.encode("utf-8")).hexdigest())


def _list(sec: Section, key: str, default=None) -> list:
    value = sec.raw(key, default)
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{sec.key_path(key)} must be a non-empty list, got {value!r}")
    if len(value) > MAX_LIST:
        raise ConfigError(f"{sec.key_path(key)} has {len(value)} items; at most {MAX_LIST}")
    return value


def _number(value, key: str, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{key} must be a finite number, got {value!r}")
    if not lo <= value <= hi:
        raise ConfigError(f"{key} must be in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _values_or_range(sec: Section, key: str, lo: float, hi: float, random: bool) -> tuple[tuple, tuple]:
    """A list of numbers (grid or random), or in random mode {min, max}: (values, ()) or ((), (min, max))."""
    value = sec.raw(key)
    path = sec.key_path(key)
    if isinstance(value, dict):
        if not random:
            raise ConfigError(f"{path}: a {{min, max}} range needs design.mode random; give a list")
        r = Section(value, path)
        a, b = r.number("min", ge=lo, le=hi), r.number("max", ge=lo, le=hi)
        r.finish()
        if b < a:
            raise ConfigError(f"{path}.max must be >= {path}.min, got {b!r} < {a!r}")
        return (), (a, b)
    items = _list(sec, key)
    return tuple(_number(v, f"{path}[{i}]", lo, hi) for i, v in enumerate(items)), ()


def _seeds(sec: Section, key: str) -> tuple:
    value = sec.raw(key, 1)
    path = sec.key_path(key)
    if isinstance(value, int) and not isinstance(value, bool):
        if not 1 <= value <= MAX_LIST:
            raise ConfigError(f"{path} must be a count in [1, {MAX_LIST}] or a list of seeds, got {value!r}")
        return tuple(range(value))
    items = _list(sec, key)
    seeds = []
    for i, v in enumerate(items):
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2 ** 63:
            raise ConfigError(f"{path}[{i}] must be an integer seed >= 0, got {v!r}")
        seeds.append(v)
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"{path} lists a seed twice: {seeds}")
    return tuple(seeds)


def _speed(value, key: str, base: Path, duration_s: float) -> SpeedProfile:
    s = Section(value, key)
    given = [k for k in ("rpm", "ramp_rpm", "scenario") if s.has(k)]
    if len(given) != 1:
        raise ConfigError(f"{key} needs exactly one of rpm, ramp_rpm, scenario; got {given or 'none'}")
    if given == ["rpm"]:
        rpm = s.number("rpm", ge=-MAX_SPEED_RPM, le=MAX_SPEED_RPM)
        s.finish()
        return SpeedProfile(f"{rpm:g} rpm", "constant", ({"time_s": 0.0, "speed_rpm": rpm},), rpm)
    if given == ["ramp_rpm"]:
        a, b = s.numbers("ramp_rpm", 2)
        for i, v in enumerate((a, b)):
            _number(v, f"{key}.ramp_rpm[{i}]", -MAX_SPEED_RPM, MAX_SPEED_RPM)
        start = s.number("start_s", 0.0, ge=0.0, lt=duration_s)
        ramp = s.number("ramp_s", duration_s - start, gt=0.0, le=MAX_DURATION_S)
        s.finish()
        return SpeedProfile(f"ramp {a:g}-{b:g} rpm", "ramp",
                            ({"time_s": 0.0, "speed_rpm": a}, {"time_s": start, "speed_rpm": b, "ramp_s": ramp}))
    from gear_rig.engine import parse_scenario
    from gear_rig.model.config_load import load_yaml
    rel = s.string("scenario")
    s.finish()
    path = base / rel
    text = _read_text(path, "scenario file", f"{key}.scenario")
    data = load_yaml(text, str(path))
    scenario = parse_scenario(data, f"{key}.scenario ({rel})")  # validates every event
    for i, e in enumerate(scenario.events):
        if e.faults is not None:
            raise ConfigError(f"{key}.scenario ({rel}): events[{i}] sets faults; in a dataset the faults come "
                              f"from design.faults (so every label is exact)")
        if e.time_s == 0.0 and e.ramp_s == 0.0 and e.torque_n_m is not None:
            raise ConfigError(f"{key}.scenario ({rel}): events[{i}] sets the torque at time 0; the load at t = 0 "
                              f"comes from design.loads_n_m")
    events = tuple(json.loads(json.dumps(e, sort_keys=True)) for e in data.get("events") or ())
    return SpeedProfile(f"scenario {scenario.name}", "scenario", events)


def _fault(value, key: str, random: bool) -> FaultEntry:
    s = Section(value, key)
    kind = s.string("kind", choices=(HEALTHY, *FAULT_KINDS))
    if kind == HEALTHY:
        s.finish()
        return FaultEntry(HEALTHY, "", 0, ())
    fk = FAULT_KINDS[kind]
    target = s.string("target")
    tooth = s.integer("tooth", 0, ge=0) if fk.uses_tooth else 0
    values, rng = _values_or_range(s, "sizes", -1e12, 1e12, random)
    for i, v in enumerate(values):
        reason = fk.check_size(v, f"{key}.sizes[{i}]")
        if reason:
            raise ConfigError(reason)
    for name, v in zip(("min", "max"), rng, strict=False):
        reason = fk.check_size(v, f"{key}.sizes.{name}")
        if reason:
            raise ConfigError(reason)
    s.finish()
    return FaultEntry(kind, target, tooth, values, rng)


def parse_spec(data, source: str = "<spec>", base: Path | None = None) -> DatasetSpec:
    """A validated DatasetSpec from the YAML document `data`; files are resolved against `base`."""
    base = base if base is not None else Path(".")
    try:
        top = Section(data, "")
        name = top.string("name", Path(source).stem)
        rigs_raw = _list(top, "rigs")
        rigs = tuple(_rig(v, f"rigs[{i}]", base) for i, v in enumerate(rigs_raw))
        duration = top.number("duration_s", gt=0.0, le=MAX_DURATION_S)
        fs = top.number("sample_rate_hz", ge=MIN_RATE_HZ, le=MAX_RATE_HZ)
        channels = top.raw("channels", None)
        if channels is not None:
            if not isinstance(channels, list) or not channels or not all(isinstance(c, str) and c for c in channels):
                raise ConfigError(f"channels must be a non-empty list of channel names, got {channels!r}")
            if len(set(channels)) != len(channels):
                raise ConfigError(f"channels lists a channel twice: {channels}")
            channels = tuple(c for c in channels if c != "time")
        fmt = top.string("format", "mcap", choices=FORMATS)
        d = top.section("design")
        mode = d.string("mode", "grid", choices=("grid", "random"))
        random = mode == "random"
        speeds = tuple(_speed(v, f"design.speeds[{i}]", base, duration) for i, v in enumerate(_list(d, "speeds")))
        loads, load_range = _values_or_range(d, "loads_n_m", -MAX_TORQUE_N_M, MAX_TORQUE_N_M, random)
        faults = tuple(_fault(v, f"design.faults[{i}]", random) for i, v in enumerate(_list(d, "faults")))
        if d.has("onsets_s"):
            onsets, onset_range = _values_or_range(d, "onsets_s", 0.0, duration, random)
        else:
            onsets, onset_range = (0.0,), ()
        for i, o in enumerate(onsets):
            if o >= duration:
                raise ConfigError(f"design.onsets_s[{i}] must be < duration_s {duration:g}, got {o!r}")
        if onset_range and onset_range[1] >= duration:
            raise ConfigError(f"design.onsets_s.max must be < duration_s {duration:g}, got {onset_range[1]!r}")
        instances = _seeds(d, "instances")
        noise = _seeds(d, "noise_seeds")
        if random and not d.has("runs"):
            raise ConfigError("design.runs is required with design.mode random (the number of draws)")
        runs = d.integer("runs", ge=1, le=MAX_RUNS) if random else 0
        seed = d.integer("seed", 0, ge=0) if random else 0
        if not random:
            for key in ("runs", "seed"):
                if d.has(key):
                    raise ConfigError(f"design.{key} applies to design.mode random only")
        d.finish()
        top.finish()
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    spec = DatasetSpec(name, source, rigs, duration, fs, channels, fmt, mode, speeds, loads, load_range, faults,
                       onsets, onset_range, instances, noise, runs, seed)
    count = expected_runs(spec)
    if count > MAX_RUNS:
        raise ConfigError(f"{source}: the design expands to {count} runs; at most {MAX_RUNS}")
    check_against_rigs(spec)
    return spec


def load_spec(path: str | Path) -> DatasetSpec:
    return read_spec(path)[0]


def read_spec(path: str | Path) -> tuple[DatasetSpec, str]:
    """The spec of a file and its text (read once, with the bounded document reader)."""
    from gear_rig.model.config_load import load_yaml, read_document
    path = Path(path)
    text = read_document(path, "dataset spec")
    return parse_spec(load_yaml(text, str(path)), str(path), path.parent), text


def check_against_rigs(spec: DatasetSpec) -> None:
    """Every fault target, tooth and channel must exist in every rig (ConfigError naming the key path)."""
    from gear_rig.dataset import runner
    from gear_rig.model.config_load import parse_config
    for r, rig in enumerate(spec.rigs):
        cfg = parse_config(rig.yaml, rig.source)
        for i, f in enumerate(spec.faults):
            if f.kind == HEALTHY:
                continue
            names = target_names(cfg, FAULT_KINDS[f.kind].target)
            if f.target not in names:
                raise ConfigError(f"{spec.source}: design.faults[{i}].target {f.target!r} is not a "
                                  f"{FAULT_KINDS[f.kind].target} of rig {rig.name!r} (rigs[{r}]); have {names}")
            sizes = [(f"sizes[{k}]", v) for k, v in enumerate(f.sizes)] or list(zip(("sizes.min", "sizes.max"),
                                                                                  f.size_range, strict=True))
            for where, size in sizes:       # every size: the engine's bounds may depend on it (a chip's length)
                reason = runner.check_fault(cfg, f.kind, f.target, f.tooth, size)
                if reason:
                    raise ConfigError(f"{spec.source}: design.faults[{i}].{where} = {size:g}: {reason} "
                                      f"(rig {rig.name!r})")
        if spec.channels is not None:
            have = runner.channel_names(rig.yaml, spec.sample_rate_hz)
            missing = [c for c in spec.channels if c not in have]
            if missing:
                raise ConfigError(f"{spec.source}: channels {missing} are not channels of rig {rig.name!r}; "
                                  f"have {list(have)}")


# -- expansion -------------------------------------------------------------------------------------------------
def expected_runs(spec: DatasetSpec) -> int:
    if spec.mode == "random":
        return spec.runs
    per_op = len(spec.rigs) * len(spec.speeds) * len(spec.loads) * len(spec.instances) * len(spec.noise_seeds)
    conditions = sum(1 if f.kind == HEALTHY else len(f.sizes) * len(spec.onsets) for f in spec.faults)
    return per_op * conditions


def _run(spec: DatasetSpec, rig: Rig, speed: SpeedProfile, load: float, fault: FaultEntry, size, onset,
         instance: int, noise: int, version: str) -> RunSpec:
    healthy = fault.kind == HEALTHY
    return make_run(rig_name=rig.name, rig_yaml=rig.yaml, rig_sha256=rig.sha256, speed_label=speed.label,
                    speed_kind=speed.kind, speed_events=speed.events, speed_rpm=speed.rpm, load_n_m=float(load),
                    fault_kind=fault.kind, fault_target=fault.target,
                    fault_tooth=(fault.tooth if not healthy and FAULT_KINDS[fault.kind].uses_tooth else None),
                    fault_size=None if healthy else float(size),
                    fault_unit="" if healthy else FAULT_KINDS[fault.kind].unit,
                    onset_s=None if healthy else float(onset), instance_seed=int(instance), noise_seed=int(noise),
                    duration_s=spec.duration_s, sample_rate_hz=spec.sample_rate_hz, channels=spec.channels,
                    fmt=spec.fmt, version=version)


def expand(spec: DatasetSpec) -> list[RunSpec]:
    """The runs of the spec, in a fixed order, duplicates (equal run_id) removed (`iter_runs` as a list)."""
    return list(iter_runs(spec))


def iter_runs(spec: DatasetSpec) -> Iterator[RunSpec]:
    """The runs of the spec one at a time, in a fixed order, duplicates (equal run_id) removed: a fleet of a
    million runs is generated without a million RunSpecs in memory (only their ids, to drop repeats)."""
    seen: set[str] = set()
    for r in _draws(spec):
        if r.run_id not in seen:
            seen.add(r.run_id)
            yield r


def _draws(spec: DatasetSpec) -> Iterator[RunSpec]:
    from gear_rig import __version__ as version
    if spec.mode == "grid":
        for rig, speed, load, fault, instance, noise in itertools.product(
                spec.rigs, spec.speeds, spec.loads, spec.faults, spec.instances, spec.noise_seeds):
            if fault.kind == HEALTHY:
                yield _run(spec, rig, speed, load, fault, None, None, instance, noise, version)
                continue
            for size, onset in itertools.product(fault.sizes, spec.onsets):
                yield _run(spec, rig, speed, load, fault, size, onset, instance, noise, version)
        return
    rng = np.random.default_rng(spec.seed)

    def pick(values, rng_range, quantum: float = 1e-9):
        if values:
            return values[int(rng.integers(len(values)))]
        return round(float(rng.uniform(*rng_range)) / quantum) * quantum

    for _ in range(spec.runs):
        rig = spec.rigs[int(rng.integers(len(spec.rigs)))]
        speed = spec.speeds[int(rng.integers(len(spec.speeds)))]
        load = pick(spec.loads, spec.load_range)
        fault = spec.faults[int(rng.integers(len(spec.faults)))]
        size = pick(fault.sizes, fault.size_range) if fault.kind != HEALTHY else None
        onset = pick(spec.onsets, spec.onset_range) if fault.kind != HEALTHY else None
        instance = spec.instances[int(rng.integers(len(spec.instances)))]
        noise = spec.noise_seeds[int(rng.integers(len(spec.noise_seeds)))]
        yield _run(spec, rig, speed, load, fault, size, onset, instance, noise, version)

"""Plain data of the engine's boundary: settings, sensor specifications, channels and output blocks (SI units)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gear_rig.errors import ConfigError


@dataclass(frozen=True)
class Channel:
    """One output column: name "<thing>.<quantity>" and unit (e.g. "m/s^2")."""

    name: str
    unit: str


@dataclass(frozen=True)
class Block:
    """Consecutive samples; `data` is [sample, channel], column 0 = time (s). May view a reused buffer."""

    start_index: int
    data: np.ndarray
    channels: tuple[Channel, ...] = ()

    @property
    def n_samples(self) -> int:
        return self.data.shape[0]

    def column(self, name: str) -> np.ndarray:
        return self.data[:, [c.name for c in self.channels].index(name)]


@dataclass(frozen=True)
class SensorSpec:
    """A virtual sensor: kind 'accelerometer' (m/s^2) or 'proximity' (m) at a location (docs/sensors.md).

    location: a bearing name, a housing point, a rigid-body (gear or disk) name, or "shaft:node".
      accelerometer at a bearing: on the housing at the point the bearing sits in (in a rig with a rigid housing,
      which is ground, the bearing's shaft node, as before the housing existed); at a housing point: there; at a
      body or shaft node: that point of the shaft (an ideal, rotating-frame-free measurement).
      proximity probe at a bearing: the shaft's journal relative to the housing point that holds the probe (shaft
      minus housing; rigid housing: the journal's absolute motion); at a body or shaft node: absolute motion.
    directions: subset of "xyz" (rig axes). sensitivity: output units per physical unit (1 = physical units out;
    otherwise `unit` names the output unit, e.g. "V"). mounted_resonance_hz / mounted_q: the accelerometer's
    mounted resonance (a second-order low-pass of unity DC gain and peak Q, before the noise; None = none;
    `gear_rig.engine.sensors.mounted_resonance`). noise_density: physical units per sqrt(Hz), white, added before the
    anti-alias filter. bandwidth_hz: Butterworth low-pass corner (None = no filter), filter_order 2 or 4. range:
    clipping at +/- range (output units, None = none). resolution_bits: ADC quantisation over +/- range (needs
    range; None = none). name, kind and location are required: built from a mapping (a `sensors` parameter, a
    recording's settings), a missing one is a ConfigError naming it, not a Python TypeError (`from_dict` also names
    an unknown key).
    """

    name: str = None  # type: ignore[assignment]  (required: checked in __post_init__)
    kind: str = None  # type: ignore[assignment]
    location: str = None  # type: ignore[assignment]
    directions: str = "xyz"
    sensitivity: float = 1.0
    unit: str | None = None
    noise_density: float = 0.0
    bandwidth_hz: float | None = None
    filter_order: int = 4
    range: float | None = None
    resolution_bits: int | None = None
    mounted_resonance_hz: float | None = None
    mounted_q: float = 30.0

    @classmethod
    def from_dict(cls, d: dict, where: str = "sensor") -> SensorSpec:
        """A SensorSpec from a mapping of its fields; ConfigError naming `where` and the key on a missing,
        unknown or bad one."""
        import dataclasses
        if not isinstance(d, dict):
            raise ConfigError(f"{where} must be a mapping of sensor fields, got {type(d).__name__}")
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(str(k) for k in d if k not in known)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)[:200]} (known: {', '.join(known)})")
        try:
            return cls(**d)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None

    def __post_init__(self):
        for key, what in (("name", "the channel prefix, e.g. acc_b1a"), ("kind", "accelerometer or proximity"),
                          ("location", "a bearing, a housing point, a gear or disk, or shaft:node")):
            value = getattr(self, key)
            if value is None:
                label = f"sensor {self.name!r}" if isinstance(self.name, str) else "a sensor"
                raise ConfigError(f"{label}: {key} is required ({what})")
            if not isinstance(value, str) or not value:
                raise ConfigError(f"sensor {self.name!r}: {key} must be a non-empty string, got {value!r}")
        if self.kind not in ("accelerometer", "proximity"):
            raise ConfigError(f"sensor {self.name!r}: kind must be 'accelerometer' or 'proximity', got {self.kind!r}")
        if not self.directions or set(self.directions) - set("xyz"):
            raise ConfigError(f"sensor {self.name!r}: directions must be letters of 'xyz', got {self.directions!r}")
        if self.filter_order not in (2, 4):
            raise ConfigError(f"sensor {self.name!r}: filter_order must be 2 or 4, got {self.filter_order}")
        if self.resolution_bits is not None and self.range is None:
            raise ConfigError(f"sensor {self.name!r}: resolution_bits needs a range")
        if self.noise_density < 0:
            raise ConfigError(f"sensor {self.name!r}: noise_density must be >= 0, got {self.noise_density}")
        if self.mounted_resonance_hz is not None:
            if self.kind != "accelerometer":
                raise ConfigError(f"sensor {self.name!r}: mounted_resonance_hz is an accelerometer's; a proximity "
                                  "probe has none")
            if not (isinstance(self.mounted_resonance_hz, (int, float)) and 100.0 <= self.mounted_resonance_hz <= 1e6):
                raise ConfigError(f"sensor {self.name!r}: mounted_resonance_hz must be in [100, 1e6] Hz, got "
                                  f"{self.mounted_resonance_hz!r}")
        if not (isinstance(self.mounted_q, (int, float)) and 1.0 <= self.mounted_q <= 500.0):
            raise ConfigError(f"sensor {self.name!r}: mounted_q must be in [1, 500], got {self.mounted_q!r}")

    @property
    def physical_unit(self) -> str:
        return "m/s^2" if self.kind == "accelerometer" else "m"

    @property
    def output_unit(self) -> str:
        return self.unit or (self.physical_unit if self.sensitivity == 1.0 else "V")


@dataclass(frozen=True)
class EngineSettings:
    """Engine settings. max_mode_frequency_hz None = min(0.4 x sample rate, 25 kHz).

    The motor follows the speed command through a first-order lag (motor_time_constant_s, 0 = none) whose
    rate is limited to max_accel_rad_s2. Gyroscopics are rescheduled on a speed grid (gear_rig/engine/core/schedule.py):
    speed_tolerance_rad_s None = the grid spacing the rig's own gyroscopic sensitivity calls for (estimated between 0
    and schedule_probe_speed_rad_s), a number = that spacing; the speed is checked every schedule_interval_samples;
    at most max_cached_systems discrete systems are kept. sensors None = `default_sensors(model)`.
    start_at_equilibrium: the run starts from the static deflection under the constant part of the inputs at the
    first sample (load torque, motor acceleration) plus the periodic steady state of the excitation at the initial
    speed, and the anti-alias filters start at that output level, so applying a load at start gives no start
    transient; False = start from zero elastic state.

    Gear meshes (gear_rig/engine/mesh/contact.py): mesh_physics 'rig' = each mesh as its rig file says (contact or
    linear), 'linear' = every mesh the seed's linear mesh. For contact meshes, three switches turn the new
    mechanisms off one by one: mesh_fluctuation (False = constant stiffness), tooth_errors (False = perfect teeth;
    True = errors drawn from each gear's accuracy_grade with instance_seed), contact_loss (False = teeth never
    separate). instance_seed picks one physical gearbox of the drawing (tooth errors; with a rig `variability`
    section also its residual unbalance, coupling alignment, probe runout and bearing clearances), independent of the
    run seed given to the Engine (noise and the run's day: oil temperature, set points). variability False: the
    rig's `variability` section is ignored (a nominal unit on a nominal day; docs/variability.md).

    channels: the names of the channels to compute (gear_rig/engine/core/selection.py; "time" is always the first);
    None = every channel. The others are not computed, and the kept ones are the same samples as in a run of every
    channel.

    bearing_emission: every bearing with rolling-element geometry emits what a healthy bearing of its quality class
    does (varying compliance, waviness, roughness; gear_rig/engine/bearings/emission.py): its geometry errors from
    instance_seed, its roughness and cage slip from the Engine's seed (the run's). False = bearings are linear
    springs only (the engine before issue 21). mesh_friction: the contact meshes' sliding tooth friction, reversing
    at the pitch point, with a friction coefficient of the run seed's and a random lubricant-film part
    (gear_rig/engine/mesh/friction.py); False = frictionless teeth.
    """

    sample_rate_hz: float = 50_000.0
    max_mode_frequency_hz: float | None = None
    motor_time_constant_s: float = 0.05
    max_accel_rad_s2: float = 2000.0
    initial_speed_rad_s: float = 0.0
    initial_torque_n_m: float = 0.0
    sensors: tuple[SensorSpec, ...] | None = None
    tacho_shaft: str | None = None
    tacho_pulses_per_rev: int = 1
    speed_tolerance_rad_s: float | None = None
    schedule_interval_samples: int = 512
    schedule_probe_speed_rad_s: float = 1000.0
    max_cached_systems: int = 32
    motor_node: int = 0
    load_node: int | None = None
    start_at_equilibrium: bool = True
    instance_seed: int = 0
    mesh_physics: str = "rig"
    mesh_fluctuation: bool = True
    tooth_errors: bool = True
    contact_loss: bool = True
    channels: tuple[str, ...] | None = None
    variability: bool = True
    bearing_emission: bool = True
    mesh_friction: bool = True
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.sample_rate_hz > 0:
            raise ConfigError(f"sample_rate_hz must be > 0, got {self.sample_rate_hz}")
        if self.max_accel_rad_s2 <= 0 or self.motor_time_constant_s < 0:
            raise ConfigError("max_accel_rad_s2 must be > 0 and motor_time_constant_s >= 0")
        if self.schedule_interval_samples < 1:
            raise ConfigError(f"schedule_interval_samples must be >= 1, got {self.schedule_interval_samples}")
        if self.speed_tolerance_rad_s is not None and not self.speed_tolerance_rad_s > 0:
            raise ConfigError(f"speed_tolerance_rad_s must be > 0 or None, got {self.speed_tolerance_rad_s}")
        if self.mesh_physics not in ("rig", "linear"):
            raise ConfigError(f"mesh_physics must be 'rig' or 'linear', got {self.mesh_physics!r}")
        if isinstance(self.instance_seed, bool) or not isinstance(self.instance_seed, int) or self.instance_seed < 0:
            raise ConfigError(f"instance_seed must be an integer >= 0, got {self.instance_seed!r}")
        if not 1 <= self.max_cached_systems <= 1024:
            raise ConfigError(f"max_cached_systems must be in 1..1024, got {self.max_cached_systems}")
        if self.tacho_pulses_per_rev < 1:
            raise ConfigError(f"tacho_pulses_per_rev must be >= 1, got {self.tacho_pulses_per_rev}")
        if self.channels is not None:
            if not isinstance(self.channels, (list, tuple)) or not all(isinstance(c, str) for c in self.channels):
                raise ConfigError(f"channels must be a list of channel names or None, got {self.channels!r}")
            object.__setattr__(self, "channels", tuple(self.channels))

    @property
    def cutoff_hz(self) -> float:
        if self.max_mode_frequency_hz is not None:
            return self.max_mode_frequency_hz
        return min(0.4 * self.sample_rate_hz, 25_000.0)


MOUNTED_RESONANCE_HZ = 28_000.0    # a stud-mounted industrial IEPE accelerometer (ISO 5348: 20-35 kHz)
MOUNTED_Q = 30.0


def default_sensors(model, sample_rate_hz: float = 50_000.0) -> tuple[SensorSpec, ...]:
    """A tri-axial accelerometer on the housing at every bearing (IEPE-like: mounted resonance 28 kHz, Q 30;
    0.5 mm/s^2/sqrt(Hz); anti-alias min(10 kHz, 0.4 fs); +/-500 m/s^2, 24 bit) and an x/y proximity probe at every
    bearing, measuring the journal relative to the housing (0.05 nm/sqrt(Hz), same anti-alias, +/-1 mm, 24 bit:
    a 0.12 nm step). In a rig with a rigid housing the accelerometers sit on the bearings' shaft nodes
    (docs/sensors.md). A planetary stage's ring sensors get an accelerometer each, as those on the housing
    (docs/planetary.md, "The transfer path")."""
    bw = min(10_000.0, 0.4 * sample_rate_hz)
    out = []
    for b in model.config.bearings:
        out.append(SensorSpec(f"acc_{b.name}", "accelerometer", b.name, "xyz", noise_density=5e-4,
                              bandwidth_hz=bw, range=500.0, resolution_bits=24,
                              mounted_resonance_hz=MOUNTED_RESONANCE_HZ, mounted_q=MOUNTED_Q))
    for b in model.config.bearings:
        out.append(SensorSpec(f"prox_{b.name}", "proximity", b.name, "xy", noise_density=5e-11,
                              bandwidth_hz=bw, range=1e-3, resolution_bits=24))
    for stage in getattr(model.config, "planetary_stages", ()):     # planetary stages: each ring sensor (same chain)
        for r in stage.ring_sensors:
            out.append(SensorSpec(f"acc_{r.name}", "accelerometer", r.name, "xyz", noise_density=5e-4,
                                  bandwidth_hz=bw, range=500.0, resolution_bits=24,
                                  mounted_resonance_hz=MOUNTED_RESONANCE_HZ, mounted_q=MOUNTED_Q))
    return tuple(out)

"""Helpers for the ROS tests: a fake engine with the gear_rig.engine API, a probe node, spectra.

The fake engine stands in for gear_rig.engine (docs/engine.md, "Engine API", is the contract): it
produces accelerometer signals at the mesh frequencies of the commanded speed, with an amplitude
that grows with torque and once-per-revolution sidebands for a tooth defect. ``engine_api()``
returns the real module when it is importable, else this fake.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import threading
import time
import types
from dataclasses import dataclass, field

import numpy as np

from gear_rig.errors import ConfigError


@dataclass(frozen=True)
class Channel:
    name: str
    unit: str


@dataclass(frozen=True)
class Block:
    start_index: int
    data: np.ndarray


@dataclass(frozen=True)
class SensorSpec:
    name: str
    kind: str
    location: str
    directions: str = "xyz"
    noise_density: float = 0.0


@dataclass(frozen=True)
class EngineSettings:
    sample_rate_hz: float = 50_000.0
    max_mode_frequency_hz: float | None = None
    motor_time_constant_s: float = 0.05
    max_accel_rad_s2: float = 2000.0
    initial_speed_rad_s: float = 0.0
    initial_torque_n_m: float = 0.0
    sensors: tuple | None = None
    instance_seed: int = 0
    start_at_equilibrium: bool = True
    channels: tuple | None = None


@dataclass(frozen=True)
class Faults:
    tooth_defects: tuple = field(default_factory=tuple)

    @classmethod
    def from_dict(cls, d: dict) -> Faults:
        unknown = set(d) - {"tooth_defects", "added_unbalance", "bearing_stiffness_loss"}
        if unknown:
            raise ConfigError(f"faults: unknown key(s) {sorted(unknown)}")
        defects = []
        for i, t in enumerate(d.get("tooth_defects", [])):
            sev = t.get("severity")
            if not isinstance(sev, int | float) or not 0 < sev <= 1:
                raise ConfigError(f"faults.tooth_defects[{i}].severity must be in (0, 1], got {sev!r}")
            if t.get("gear") not in ("gear1", "gear2", "gear3", "gear4"):
                raise ConfigError(f"faults.tooth_defects[{i}].gear unknown: {t.get('gear')!r}")
            defects.append(dict(t))
        return cls(tuple(defects))

    def to_dict(self) -> dict:
        return {"tooth_defects": [dict(t) for t in self.tooth_defects], "added_unbalance": [],
                "bearing_stiffness_loss": []}


def default_sensors(model) -> tuple:
    return tuple(SensorSpec(f"acc_{b.name}", "accelerometer", b.name) for b in model.config.bearings)


class Engine:
    """Signals, not dynamics: accelerometers = mesh tones (amplitude 1 + torque/100, plus tooth-defect
    modulation at the defective gear's shaft rate) + noise."""

    def __init__(self, model, settings: EngineSettings, seed: int = 0) -> None:
        self.model, self.settings = model, settings
        self.fs = settings.sample_rate_hz
        self._rng = np.random.default_rng(seed)
        self.sensors = settings.sensors or default_sensors(model)
        shafts = [s.name for s in model.config.shafts]
        ch = [Channel("time", "s")]
        ch += [Channel(f"{s.name}.{a}", "m/s^2") for s in self.sensors for a in "xyz"]
        ch += [Channel(f"{g.name}.{a}", "m") for g in model.config.gears for a in "xy"]
        ch += [Channel(f"{m.name}.force", "N") for m in model.config.meshes]
        ch += [Channel(f"{s}.speed", "rad/s") for s in shafts] + [Channel(f"{s}.angle", "rad") for s in shafts]
        ch += [Channel("tacho", "1")]
        self.channels = tuple(ch)
        self._shafts = shafts
        self.sample_index = 0
        self.input_speed_rad_s = settings.initial_speed_rad_s
        self._speed_cmd = settings.initial_speed_rad_s
        self.torque_n_m = settings.initial_torque_n_m
        self._angle = 0.0  # input-shaft angle
        self.faults = Faults()
        self._buf = np.zeros((0, len(ch)))

    @property
    def time_s(self) -> float:
        return self.sample_index / self.fs

    def set_speed_command(self, rad_s: float) -> None:
        self._speed_cmd = float(rad_s)

    def set_torque_command(self, n_m: float) -> None:
        self.torque_n_m = float(n_m)

    def set_faults(self, faults: Faults) -> None:
        self.faults = faults

    def shaft_angles_rad(self) -> dict:
        return {s: r * self._angle for s, r in self.model.train.speed_ratio.items()}

    def shaft_speeds_rad_s(self) -> dict:
        return self.model.shaft_speeds_rad_s(self.input_speed_rad_s)

    def step(self, n: int) -> Block:
        if self._buf.shape[0] != n:
            self._buf = np.zeros((n, len(self.channels)))
        out, dt = self._buf, 1.0 / self.fs
        k = np.arange(1, n + 1)
        tau = self.settings.motor_time_constant_s
        w0, wc = self.input_speed_rad_s, self._speed_cmd
        decay = np.exp(-k * dt / tau)
        speed = wc + (w0 - wc) * decay
        angle = self._angle + wc * k * dt + (w0 - wc) * tau * (1.0 - decay)
        ratios = self.model.train.speed_ratio
        out[:, 0] = (self.sample_index + np.arange(n)) * dt
        acc = np.zeros(n)
        amp = 1.0 + self.torque_n_m / 100.0
        for m in self.model.train.meshes:
            shaft = self.model.config.gear(m.driving_gear).shaft
            tone = amp * np.sin(m.driving_teeth * ratios[shaft] * angle)
            for t in self.faults.tooth_defects:
                g = self.model.config.gear(t["gear"])
                if m.driving_gear == g.name or m.driven_gear == g.name:
                    tone = tone * (1.0 + t["severity"] * np.cos(ratios[g.shaft] * angle))
            acc += tone
        c = 1
        for _ in self.sensors:
            noise = self._rng.standard_normal((n, 3)) * 0.05
            out[:, c:c + 3] = acc[:, None] * np.array([1.0, 0.7, 0.3]) + noise
            c += 3
        for _ in self.model.config.gears:
            out[:, c:c + 2] = 1e-6 * acc[:, None]
            c += 2
        for _ in self.model.config.meshes:
            out[:, c] = 1000.0 + self.torque_n_m * 10.0 + 50.0 * acc
            c += 1
        for s in self._shafts:
            out[:, c] = ratios[s] * speed
            c += 1
        for s in self._shafts:
            out[:, c] = ratios[s] * angle
            c += 1
        out[:, c] = (np.mod(angle, 2 * math.pi) < 0.1).astype(float)
        block = Block(self.sample_index, out)
        self.sample_index += n
        self.input_speed_rad_s = float(speed[-1])
        self._angle = float(angle[-1])
        return block


def load_scenario(path):
    raise NotImplementedError("the fake engine has no scenarios")


def run_scenario(engine, scenario, duration_s, block_samples):
    raise NotImplementedError("the fake engine has no scenarios")


FAKE_ENGINE = types.SimpleNamespace(Engine=Engine, EngineSettings=EngineSettings, SensorSpec=SensorSpec,
                                    Faults=Faults, Channel=Channel, Block=Block, default_sensors=default_sensors,
                                    load_scenario=load_scenario, run_scenario=run_scenario)


def real_engine_available() -> bool:
    """True once gear_rig/engine/__init__.py exports the API (a bare folder is a namespace package)."""
    if importlib.util.find_spec("gear_rig.engine") is None:
        return False
    try:
        return hasattr(importlib.import_module("gear_rig.engine"), "Engine")
    except ImportError:
        return False


def engine_api():
    """The real gear_rig.engine module if it exists, else the fake."""
    if real_engine_available():
        return importlib.import_module("gear_rig.engine")
    return FAKE_ENGINE


# -- spectra ----------------------------------------------------------------------------------------------------
def amplitude_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies in Hz, single-sided amplitude) of a Hann-windowed, mean-removed signal."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    w = np.hanning(x.size)
    spec = np.abs(np.fft.rfft(x * w)) * 2.0 / w.sum()
    return np.fft.rfftfreq(x.size, 1.0 / fs), spec


def amplitude_at(freqs: np.ndarray, spec: np.ndarray, f_hz: float, half_width_hz: float = 3.0) -> float:
    band = np.abs(freqs - f_hz) <= half_width_hz
    return float(spec[band].max())


def peak_frequency(freqs: np.ndarray, spec: np.ndarray, f_min_hz: float = 20.0) -> float:
    ok = freqs >= f_min_hz
    return float(freqs[ok][np.argmax(spec[ok])])


# -- a probe node that collects what the sim node publishes ------------------------------------------------------
class Probe:
    """A second node: collects vibration blocks, fault states, diagnostics; sends commands."""

    def __init__(self, executor, namespace: str = "/gear_rig") -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float64, Float64MultiArray, String

        from gear_rig.recording.vibration import block_from_msg

        self._block_from_msg = block_from_msg
        self.node = Node("probe")
        ns = namespace.rstrip("/")
        self.lock = threading.Lock()
        self.blocks: list[tuple[int, np.ndarray]] = []  # (first sample index, data)
        self.label = ""
        self.fault_states: list[str] = []
        self.diagnostics: list = []
        self.imu: list = []
        self.joints: list = []
        n = self.node
        # Keep-all: the reader acknowledges a block once it is queued, so the node's flow control
        # (realtime:=false) then never outruns this Python callback.
        n.create_subscription(Float64MultiArray, f"{ns}/vibration", self._on_block,
                              QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
        n.create_subscription(String, f"{ns}/fault_state", lambda m: self._add(self.fault_states, m.data),
                              QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                         durability=DurabilityPolicy.TRANSIENT_LOCAL))
        n.create_subscription(DiagnosticArray, "/diagnostics", lambda m: self._add(self.diagnostics, m), 10)
        n.create_subscription(Imu, f"{ns}/imu/acc_b1a", lambda m: self._add(self.imu, m), qos_profile_sensor_data)
        n.create_subscription(JointState, f"{ns}/joint_states", lambda m: self._add(self.joints, m),
                              qos_profile_sensor_data)
        self.speed_pub = n.create_publisher(Float64, f"{ns}/cmd/speed", 10)
        self.torque_pub = n.create_publisher(Float64, f"{ns}/cmd/torque", 10)
        self.Float64 = Float64
        executor.add_node(n)

    def _add(self, target: list, item) -> None:
        with self.lock:
            target.append(item)

    def _on_block(self, msg) -> None:
        label, data = self._block_from_msg(msg, "probe")
        with self.lock:
            self.label = label
            self.blocks.append((data[0, 0], data.copy()))

    def wait_for(self, predicate, timeout_s: float = 20.0, what: str = "condition") -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self.lock:
                if predicate(self):
                    return
            time.sleep(0.02)
        raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")

    def wait_connected(self, timeout_s: float = 10.0) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.speed_pub.get_subscription_count() and self.torque_pub.get_subscription_count():
                return
            time.sleep(0.02)
        raise AssertionError("sim node's command subscriptions never matched")

    def command(self, speed: float | None = None, torque: float | None = None) -> None:
        if speed is not None:
            self.speed_pub.publish(self.Float64(data=float(speed)))
        if torque is not None:
            self.torque_pub.publish(self.Float64(data=float(torque)))

    def n_blocks(self) -> int:
        with self.lock:
            return len(self.blocks)

    def samples_since(self, n_blocks_before: int) -> np.ndarray:
        with self.lock:
            return np.concatenate([d for _, d in self.blocks[n_blocks_before:]])


@contextlib.contextmanager
def spinning(*nodes):
    """Spin nodes on a background thread. Single-threaded, stopped by a flag before shutdown: rclpy
    7.1's MultiThreadedExecutor.shutdown destroys its guard condition while pool threads still use it."""
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    try:
        yield executor
    finally:
        stop.set()
        spinner.join(timeout=5.0)
        executor.shutdown()


@contextlib.contextmanager
def probed(node):
    """Spin `node` with a connected Probe beside it; yields the probe, destroys both afterwards."""
    try:
        with spinning(node) as executor:
            probe = Probe(executor)
            try:
                probe.wait_connected()
                yield probe
            finally:
                probe.node.destroy_node()
    finally:
        node.destroy_node()

"""``ros2 run gear_rig monitor``: condition indicators per shaft revolution from the rig's `vibration` stream.

Subscribes to `vibration` (live from the sim node or from a replay), order-tracks each shaft from the tacho
channel and, every time a shaft completes a revolution, computes the toolkit's indicators over its last
`window_revs` revolutions (`gear_rig.cm.records.window_indicators`: FM0, FM4, M6A, M8A, NA4 with a running
reference, SER, RMS, kurtosis, crest factor). Publishes per shaft and revolution:

- `cm/<shaft>` (std_msgs/Float64MultiArray): one value per label of `layout.dim[0].label`, written as the
  vibration stream's channel labels (`time[s],revolution[1],fm0[1],...,rms[m/s^2],...`);
- `/diagnostics` (diagnostic_msgs/DiagnosticArray): status `<node>: <shaft>` with the indicators as key/values;
  level WARN or ERROR when an alarm indicator passes its threshold: absolute thresholds (`warn_thresholds`,
  `error_thresholds`) and/or relative ones learned from the first `baseline_windows` windows of the same
  stream (mean + `warn_sigma` / `error_sigma` standard deviations, the deviation floored at
  `min_std_fraction` of the mean).

Stamps are simulation time (the stream's time channel). A gap in the stream restarts the order tracking
(baselines and NA4 references are kept). Parameters: `PARAMETERS` below and docs/cm.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from gear_rig.errors import ConfigError, GearRigError
from gear_rig.recording.vibration import channels_label

PARAMETERS: dict[str, tuple[object, str]] = {
    "config": ("", "rig YAML (tooth counts and speed ratios); empty = the installed CM gearbox (cm_rig.yaml)"),
    "channels": ("", "YAML mapping shaft -> vibration channel; empty = each shaft's first bearing's acc_<b>.x"),
    "shafts": ("", "comma-separated shafts to monitor; empty = every shaft that carries a gear"),
    "tacho_channel": ("tacho", "tachometer channel (pulses rise through 0.5)"),
    "tacho_shaft": ("", "shaft of the tacho; empty = the rig's drive shaft"),
    "pulses_per_rev": (1, "tacho pulses per revolution of its shaft"),
    "window_revs": (8, "revolutions of a shaft per indicator window (the TSA length)"),
    "warn_thresholds": ("", "YAML mapping of absolute WARN thresholds: {fm4: 6.0} or {shaft1.fm4: 6.0}"),
    "error_thresholds": ("", "YAML mapping of absolute ERROR thresholds"),
    "baseline_windows": (40, "learn relative thresholds from the first N windows of each shaft (0 = off)"),
    "alarm_indicators": ("fm4", "comma-separated indicators the relative thresholds apply to"),
    "warn_sigma": (6.0, "relative WARN threshold: baseline mean + warn_sigma x baseline std"),
    "error_sigma": (9.0, "relative ERROR threshold: baseline mean + error_sigma x baseline std"),
    "min_std_fraction": (0.05, "floor of the baseline std as a fraction of |baseline mean|"),
    "queue_depth": (0, "vibration subscription depth (reliable); 0 = keep all, so a fast replay or an offline sim "
                       "waits for the monitor instead of dropping blocks"),
    "max_buffer_s": (20.0, "longest stretch of stream kept for order tracking (s)"),
    "diagnostics_period_s": (1.0, "how often the stream status (keeping up or behind) goes to /diagnostics (s)"),
}
BEHIND_BUSY_FRACTION = 0.9  # busy this much of the wall time and slower than real time: behind a live stream
EXTRA_PULSES = 3          # tacho pulses either side of a window for the cubic t(angle) spline
SPLINE_MARGIN = 64        # samples either side of the resampled revolutions for the signal's cubic spline


@dataclass
class _Shaft:
    name: str
    ratio: float
    mesh_orders: tuple
    channel: str
    samples_per_rev: int = 0
    next_rev: int | None = None
    windows: int = 0
    baseline: list | None = None
    limits: dict | None = None    # indicator -> (warn, error) from the baseline
    trend: object = None
    revs: dict = field(default_factory=dict)   # revolution -> (its samples on the angle grid, its end time s)


def _mapping(node: Node, name: str) -> dict:
    from gear_rig.model.config_load import load_yaml
    text = node.get_parameter(name).value
    if not text:
        return {}
    value = load_yaml(text, f"parameter {name}")
    if not isinstance(value, dict):
        raise ConfigError(f"parameter {name} must be a YAML mapping, got {text!r}")
    for k, v in value.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            if name.endswith("thresholds"):
                raise ConfigError(f"parameter {name}: {k} must be a finite number, got {v!r}")
    return value


class StreamLoad:
    """The node's work on the stream: callback time and signal time processed, in total and since the last
    ``period`` (wall seconds on time.monotonic)."""

    def __init__(self, now: float) -> None:
        self.busy_s = self.period_busy_s = 0.0
        self.blocks = 0
        self.period_start, self.period_sim_s, self.last_sim_s = now, 0.0, None

    def add(self, busy_s: float, sim_end_s: float | None) -> None:
        self.busy_s += busy_s
        self.period_busy_s += busy_s
        self.blocks += 1
        if sim_end_s is not None:
            if self.last_sim_s is not None and sim_end_s > self.last_sim_s:
                self.period_sim_s += sim_end_s - self.last_sim_s
            self.last_sim_s = sim_end_s

    def period(self, now: float) -> dict[str, float]:
        """Figures of the period that ends now (then a new one starts)."""
        wall = max(now - self.period_start, 1e-9)
        values = {"blocks": float(self.blocks), "sim_time_s": self.last_sim_s or 0.0,
                  "busy_fraction": min(1.0, self.period_busy_s / wall),
                  "processing_real_time_factor": (self.period_sim_s / self.period_busy_s if self.period_busy_s > 0
                                                  else math.inf),
                  "stream_real_time_factor": self.period_sim_s / wall}
        self.period_start, self.period_busy_s, self.period_sim_s = now, 0.0, 0.0
        return values


class _Buffer:
    """The recent stream: time, tacho and the monitored channels, appended block by block (amortised)."""

    def __init__(self, n_cols: int, max_samples: int):
        self.data = np.empty((max(1024, 2 * max_samples), n_cols))
        self.n = 0
        self.max = max_samples

    def append(self, rows: np.ndarray) -> None:
        need = self.n + len(rows)
        if need > self.data.shape[0]:
            keep = min(self.n, self.max)
            self.data[:keep] = self.data[self.n - keep:self.n]
            self.n = keep
            if self.n + len(rows) > self.data.shape[0]:
                grown = np.empty((2 * (self.n + len(rows)), self.data.shape[1]))
                grown[:self.n] = self.data[:self.n]
                self.data = grown
        self.data[self.n:self.n + len(rows)] = rows
        self.n += len(rows)

    def view(self) -> np.ndarray:
        return self.data[:self.n]

    def clear(self) -> None:
        self.n = 0


class MonitorNode(Node):
    """Indicators per shaft revolution on `cm/<shaft>` and `/diagnostics`, with WARN/ERROR alarms."""

    def __init__(self, **node_kwargs) -> None:
        node_kwargs.setdefault("namespace", "gear_rig")
        super().__init__("monitor", **node_kwargs)
        from rcl_interfaces.msg import ParameterDescriptor
        for name, (default, text) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True))
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        for key in ("window_revs", "pulses_per_rev"):
            if p[key] < 1:
                raise ConfigError(f"parameter {key} must be >= 1, got {p[key]!r}")
        for key in ("baseline_windows", "queue_depth"):
            if p[key] < 0:
                raise ConfigError(f"parameter {key} must be >= 0, got {p[key]!r}")
        for key in ("warn_sigma", "error_sigma", "max_buffer_s", "diagnostics_period_s"):
            if not float(p[key]) > 0:
                raise ConfigError(f"parameter {key} must be > 0, got {p[key]!r}")
        self.p = p
        self.warn = _mapping(self, "warn_thresholds")
        self.error = _mapping(self, "error_thresholds")
        self.alarm_indicators = tuple(s.strip() for s in str(p["alarm_indicators"]).split(",") if s.strip())
        self._setup_rig(p)
        # The toolkit (scipy.signal and all) imported now, not in the first block's callback: seconds on a busy
        # machine, during which the first blocks of a live stream would queue up.
        import gear_rig.cm  # noqa: F401
        import gear_rig.cm.records  # noqa: F401
        self.buffer: _Buffer | None = None
        self.cols: dict[str, int] = {}
        self.fs = 0.0
        self.next_time: float | None = None
        self.pulses: list[float] = []
        self.pulse_base = 0              # absolute index of self.pulses[0]
        self.prev_tacho: tuple[float, float] | None = None
        self.statuses_published = 0
        self.alarms: list[tuple[str, int, float, int]] = []   # (shaft, level, sim time, revolution)
        qos = (QoSProfile(depth=int(p["queue_depth"]), reliability=ReliabilityPolicy.RELIABLE) if p["queue_depth"]
               else QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
        self.create_subscription(Float64MultiArray, "vibration", self._on_block, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._pubs = {s.name: self.create_publisher(Float64MultiArray, f"cm/{s.name}", 10) for s in self.shafts}
        self.load = StreamLoad(time.monotonic())
        self.create_timer(float(p["diagnostics_period_s"]), self._stream_status)
        self.get_logger().info(f"monitoring {', '.join(f'{s.name} ({s.channel})' for s in self.shafts)}, windows of "
                               f"{p['window_revs']} revolutions")

    # -- set-up -------------------------------------------------------------------------------------------------
    def _setup_rig(self, p: dict) -> None:
        from gear_rig.model.config_load import load_config
        from gear_rig.model.geartrain import resolve_gear_train
        from gear_rig.resources import default_config_path
        cfg = load_config(p["config"] or default_config_path())
        train = resolve_gear_train(cfg)
        tacho = p["tacho_shaft"] or cfg.drive.shaft
        if tacho not in train.speed_ratio:
            raise ConfigError(f"parameter tacho_shaft {tacho!r} is not a shaft; have {sorted(train.speed_ratio)}")
        chosen = [s.strip() for s in str(p["shafts"]).split(",") if s.strip()]
        names = [s.name for s in cfg.shafts]
        for s in chosen:
            if s not in names:
                raise ConfigError(f"parameter shafts: {s!r} is not a shaft; have {names}")
        channels = _mapping(self, "channels")
        self.rig_name = cfg.name
        self.shafts = []
        for s in cfg.shafts:
            orders = tuple(g.teeth for g in cfg.gears if g.shaft == s.name)
            if (chosen and s.name not in chosen) or not orders:
                continue
            ch = channels.get(s.name)
            if ch is None:
                first = next((b.name for b in cfg.bearings if b.shaft == s.name), None)
                ch = f"acc_{first}.x" if first else ""
            self.shafts.append(_Shaft(s.name, abs(train.speed_ratio[s.name] / train.speed_ratio[tacho]), orders,
                                      str(ch)))
        if not self.shafts:
            raise ConfigError("no shaft to monitor (parameter shafts, or no gears on the chosen shafts)")

    def _start_stream(self, names: tuple, units: tuple, block: np.ndarray) -> bool:
        """Column map and buffer from the first block; False (logged) if a needed channel is missing."""
        need = [self.p["tacho_channel"]] + [s.channel for s in self.shafts]
        missing = [c for c in need if c not in names]
        if missing:
            self.get_logger().error(f"vibration stream lacks channel(s) {missing}; have {list(names)}",
                                    throttle_duration_sec=5.0)
            return False
        if len(block) < 2:
            return False
        self.fs = 1.0 / float(block[1, 0] - block[0, 0])
        self.cols = {c: names.index(c) for c in dict.fromkeys(["time"] + need)}
        self.units = dict(zip(names, units, strict=True))
        self.buffer = _Buffer(len(self.cols), int(self.p["max_buffer_s"] * self.fs))
        return True

    # -- the stream ------------------------------------------------------------------------------------------------
    def _on_block(self, msg: Float64MultiArray) -> None:
        start = time.monotonic()
        try:
            self._process(msg)
        finally:
            self.load.add(time.monotonic() - start, self.next_time)

    def _stream_status(self) -> DiagnosticStatus:
        """Publish (and return) whether the node keeps up with the stream: the signal it processes per second of
        its own work (>= 1: fast enough for a live rig) and how busy it was since the last status. Busy most of
        the time and slower than real time means a live stream is outrunning it: WARN, and a warning on the log."""
        values = self.load.period(time.monotonic())
        behind = values["busy_fraction"] >= BEHIND_BUSY_FRACTION and values["processing_real_time_factor"] < 1.0
        rtf, busy = values["processing_real_time_factor"], values["busy_fraction"]
        message = (f"behind the stream: processes {rtf:.2f} s of signal per second of work, busy {100 * busy:.0f} % "
                   f"of the time" if behind else "keeping up")
        if behind:
            self.get_logger().warning(f"{message}; a live rig at real time outruns it (fewer shafts, a lower "
                                      f"sample rate or shorter windows help)", throttle_duration_sec=5.0)
        status = DiagnosticStatus(level=DiagnosticStatus.WARN if behind else DiagnosticStatus.OK,
                                  name=f"{self.get_fully_qualified_name()}: stream", message=message,
                                  hardware_id=self.rig_name,
                                  values=[KeyValue(key=k, value=f"{v:.6g}") for k, v in values.items()])
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = self.get_clock().now().to_msg()
        self._pub_diag.publish(diag)
        return status

    def _process(self, msg: Float64MultiArray) -> None:
        from gear_rig.recording.vibration import block_from_msg, parse_channels_label
        try:
            label, block = block_from_msg(msg, "vibration")
            names, units = parse_channels_label(label)
        except GearRigError as exc:
            self.get_logger().error(f"bad vibration block: {exc}", throttle_duration_sec=5.0)
            return
        if self.buffer is None and not self._start_stream(names, units, block):
            return
        t0 = float(block[0, 0])
        if self.next_time is not None and abs(t0 - self.next_time) > 0.5 / self.fs:
            self.get_logger().warning(f"gap in the vibration stream before t = {t0:.4f} s: order tracking restarts")
            self._restart()
        self.next_time = float(block[-1, 0]) + 1.0 / self.fs
        rows = block[:, list(self.cols.values())]
        self._find_pulses(rows[:, 0], rows[:, 1])
        self.buffer.append(rows)
        self._trim_pulses()
        for shaft in self.shafts:
            self._advance(shaft)

    def _restart(self) -> None:
        self.buffer.clear()
        self.pulses, self.pulse_base, self.prev_tacho = [], 0, None
        for s in self.shafts:
            s.next_rev = None
            s.revs.clear()

    def _find_pulses(self, t: np.ndarray, tacho: np.ndarray) -> None:
        if self.prev_tacho is not None:
            t = np.concatenate([[self.prev_tacho[0]], t])
            tacho = np.concatenate([[self.prev_tacho[1]], tacho])
        i = np.flatnonzero((tacho[:-1] < 0.5) & (tacho[1:] >= 0.5))
        frac = (0.5 - tacho[i]) / (tacho[i + 1] - tacho[i])
        self.pulses.extend((t[i] + frac * (t[i + 1] - t[i])).tolist())
        self.prev_tacho = (float(t[-1]), float(tacho[-1]))

    def _trim_pulses(self) -> None:
        start = self.buffer.view()[0, 0]
        drop = 0
        while drop < len(self.pulses) - 1 and self.pulses[drop + 1] < start:
            drop += 1
        if drop:
            del self.pulses[:drop]
            self.pulse_base += drop

    def _angle(self, shaft: _Shaft, pulse_index: int) -> float:
        """The shaft's angle (revolutions since the stream's first pulse) at an absolute pulse index."""
        return shaft.ratio * pulse_index / self.p["pulses_per_rev"]

    def _advance(self, shaft: _Shaft) -> None:
        """Compute every window that the pulses received so far complete."""
        from gear_rig.cm import samples_per_rev_for
        ppr, w = self.p["pulses_per_rev"], self.p["window_revs"]
        n = len(self.pulses)
        if n < 2 * EXTRA_PULSES + 2:
            return
        last_index = self.pulse_base + n - 1 - EXTRA_PULSES
        if shaft.next_rev is None:
            first_angle = self._angle(shaft, self.pulse_base + EXTRA_PULSES)
            shaft.next_rev = math.ceil(first_angle - 1e-9) + w
            rev_hz = (n - 1) / (self.pulses[-1] - self.pulses[0]) / ppr * shaft.ratio
            shaft.samples_per_rev = samples_per_rev_for(self.fs, rev_hz)
        while self._angle(shaft, last_index) >= shaft.next_rev:
            self._window(shaft, shaft.next_rev - w, shaft.next_rev)
            shaft.next_rev += 1

    def _window(self, shaft: _Shaft, rev_lo: int, rev_hi: int) -> None:
        """The indicators of revolutions [rev_lo, rev_hi). Each revolution is resampled onto the angle grid once,
        when it first enters a window, and kept while windows still hold it: a new window resamples only its
        newest revolution, not all window_revs of them (8x less work at 8 revolutions, and what lets the node keep
        up with 50 kHz on one core, scripts/bench_monitor.py)."""
        from gear_rig.cm import NA4Trend
        from gear_rig.cm.records import window_indicators
        for old in [r for r in shaft.revs if r < rev_lo]:
            del shaft.revs[old]
        missing = [r for r in range(rev_lo, rev_hi) if r not in shaft.revs]
        if missing and not self._resample(shaft, missing[0], rev_hi):
            return
        if any(r not in shaft.revs for r in range(rev_lo, rev_hi)):
            return
        if shaft.trend is None:
            shaft.trend = NA4Trend(shaft.mesh_orders)
        revolutions = np.stack([shaft.revs[r][0] for r in range(rev_lo, rev_hi)])
        values = window_indicators(revolutions, shaft.mesh_orders, shaft.trend)
        shaft.windows += 1
        self._publish(shaft, rev_hi, shaft.revs[rev_hi - 1][1], values)

    def _resample(self, shaft: _Shaft, rev_lo: int, rev_hi: int) -> bool:
        """Resample revolutions [rev_lo, rev_hi) of the shaft (the tacho's pulses EXTRA_PULSES either side give
        the time-of-angle spline) into shaft.revs; False (logged) when the stream cannot give them."""
        from gear_rig.cm import angular_resample
        ppr = self.p["pulses_per_rev"]
        k_lo = max(self.pulse_base, math.floor(rev_lo * ppr / shaft.ratio) - EXTRA_PULSES)
        k_hi = min(self.pulse_base + len(self.pulses) - 1, math.ceil(rev_hi * ppr / shaft.ratio) + EXTRA_PULSES)
        pulses = np.asarray(self.pulses[k_lo - self.pulse_base:k_hi - self.pulse_base + 1])
        data = self.buffer.view()
        # The samples of these revolutions and SPLINE_MARGIN either side: the cubic spline through them matches the
        # one through the whole buffer to rounding inside (its end conditions fade by ~0.27 per sample).
        index = np.arange(k_lo, k_lo + len(pulses), dtype=float)
        t_lo, t_hi = np.interp(np.array([rev_lo, rev_hi]) * ppr / shaft.ratio, index, pulses)
        i0 = max(0, int(np.searchsorted(data[:, 0], t_lo)) - SPLINE_MARGIN)
        i1 = min(len(data), int(np.searchsorted(data[:, 0], t_hi)) + SPLINE_MARGIN)
        col = list(self.cols).index(shaft.channel)
        try:
            sig = angular_resample(data[i0:i1, col], self.fs, pulses, pulses_per_rev=ppr, ratio=shaft.ratio,
                                   samples_per_rev=shaft.samples_per_rev, t0_s=float(data[i0, 0]),
                                   angle0_rev=self._angle(shaft, k_lo))
        except ValueError as exc:
            self.get_logger().warning(f"{shaft.name}: revolutions {rev_lo}-{rev_hi}: {exc}", throttle_duration_sec=5.0)
            return False
        revolutions = sig.revolutions()
        for r in range(rev_lo, rev_hi):
            j = r - sig.first_rev
            if 0 <= j < sig.n_revs:
                shaft.revs[r] = (revolutions[j].copy(), float(sig.rev_times_s[j + 1]))
        return True

    # -- alarms and publishing -------------------------------------------------------------------------------------
    def _limits(self, shaft: _Shaft, values: dict) -> dict:
        """{indicator: (warn, error)} in force for this window (absolute and learned, the lower of each)."""
        limits: dict[str, list] = {}
        for level, table in ((0, self.warn), (1, self.error)):
            for key, thr in table.items():
                sh, _, ind = key.rpartition(".")
                if sh and sh != shaft.name:
                    continue
                cur = limits.setdefault(ind, [math.inf, math.inf])
                cur[level] = min(cur[level], float(thr))
        nb = self.p["baseline_windows"]
        if nb:
            if shaft.baseline is None:
                shaft.baseline = []
            if shaft.limits is None:
                shaft.baseline.append({k: values.get(k, math.nan) for k in self.alarm_indicators})
                if len(shaft.baseline) >= nb:
                    shaft.limits = {}
                    for ind in self.alarm_indicators:
                        v = np.array([b[ind] for b in shaft.baseline], dtype=float)
                        v = v[np.isfinite(v)]
                        if v.size < 2:
                            continue
                        mean = float(v.mean())
                        std = max(float(v.std(ddof=1)), self.p["min_std_fraction"] * abs(mean))
                        shaft.limits[ind] = (mean + self.p["warn_sigma"] * std, mean + self.p["error_sigma"] * std,
                                             mean, std)
            for ind, (w, e, _m, _s) in (shaft.limits or {}).items():
                cur = limits.setdefault(ind, [math.inf, math.inf])
                cur[0], cur[1] = min(cur[0], w), min(cur[1], e)
        return {k: tuple(v) for k, v in limits.items()}

    def _publish(self, shaft: _Shaft, revolution: int, end_s: float, values: dict) -> None:
        limits = self._limits(shaft, values)
        level, reasons = DiagnosticStatus.OK, []
        for ind, (warn, err) in sorted(limits.items()):
            v = values.get(ind, math.nan)
            if not math.isfinite(v):
                continue
            if v > err:
                level = DiagnosticStatus.ERROR
                reasons.append(f"{ind} {v:.3g} > {err:.3g} (ERROR)")
            elif v > warn:
                level = max(level, DiagnosticStatus.WARN)
                reasons.append(f"{ind} {v:.3g} > {warn:.3g} (WARN)")
        learning = self.p["baseline_windows"] and shaft.limits is None
        message = "; ".join(reasons) or (f"learning baseline ({len(shaft.baseline or [])}/"
                                         f"{self.p['baseline_windows']} windows)" if learning else "OK")
        if level != DiagnosticStatus.OK:
            self.alarms.append((shaft.name, int(level[0]) if isinstance(level, bytes) else int(level), end_s,
                                revolution))
            text = f"{shaft.name} at t = {end_s:.3f} s (revolution {revolution}): {message}"
            if level == DiagnosticStatus.ERROR:   # on the log too, at most once a second per level
                self.get_logger().error(text, throttle_duration_sec=1.0)
            else:
                self.get_logger().warning(text, throttle_duration_sec=1.0)
        stamp = rclpy.time.Time(nanoseconds=int(round(end_s * 1e9))).to_msg()
        status = DiagnosticStatus(level=level, name=f"{self.get_fully_qualified_name()}: {shaft.name}",
                                  message=message, hardware_id=self.rig_name)
        kv = {"sim_time_s": end_s, "revolution": revolution, "window_revs": self.p["window_revs"],
              "channel": shaft.channel, **values}
        for ind, (w, e) in limits.items():
            kv[f"{ind}.warn_threshold"], kv[f"{ind}.error_threshold"] = w, e
        status.values = [KeyValue(key=k, value=(f"{v:.6g}" if isinstance(v, float) else str(v))) for k, v in kv.items()]
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = stamp
        self._pub_diag.publish(diag)
        names = ["time", "revolution", *values]
        units = ["s", "1"] + [self.units.get(shaft.channel, "1") if k == "rms" else "1" for k in values]
        arr = Float64MultiArray()
        arr.layout.dim = [MultiArrayDimension(label=channels_label(names, units), size=len(names), stride=len(names))]
        arr.data = [end_s, float(revolution)] + [float(v) for v in values.values()]
        self._pubs[shaft.name].publish(arr)
        self.statuses_published += 1


def main(args=None) -> int:
    """Entry point of ``ros2 run gear_rig monitor`` and ``gear-rig monitor``; returns the exit status."""
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = MonitorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (GearRigError, FileNotFoundError) as exc:
        rclpy.logging.get_logger("gear_rig.monitor").error(str(exc))
        status = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    raise SystemExit(main())

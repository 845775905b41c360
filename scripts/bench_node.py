#!/usr/bin/env python3
"""Benchmark the sim node in real time: late blocks, blocks lost by a subscriber, node CPU use.

For each sample rate the node runs as its own process (``python -m gear_rig.ros.sim_node``, realtime:=true)
and this process subscribes to its vibration stream (reliable, keep-last 100). Reported per rate over the
measurement window (after a warm-up): late blocks (the node's /diagnostics), blocks lost by the
subscriber (gaps in the sample index), real-time factor, and the node's CPU use from /proc/<pid>/stat
as a fraction of one core.

``--startup N`` measures the start-up instead, N times each (medians; docs/ros.md, "Start-up"): a bare rclpy
node (the floor), the refusal of a misspelt parameter (before the engine is imported), the pieces (importing
the engine, building the rig's model and engine, its first block) and the node's first block at this
subscriber, with a warm numba cache. Run it inside a loopback-only network namespace (scripts/test.sh makes one):

  unshare -rn bash -c 'ip link set lo up && .venv/bin/python scripts/bench_node.py --seconds 10'
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from dataclasses import asdict, replace
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
CLK_TCK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s), from /proc/<pid>/stat (fields 14 and 15)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def sensors_for(rate_hz: float, config: str) -> str:
    """The engine's default sensors, with anti-alias corners moved below 0.4 x rate where needed."""
    from gear_rig.engine import default_sensors
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    from gear_rig.ros.params import default_config_path

    specs = default_sensors(assemble(load_config(config or default_config_path())))
    if all(s.bandwidth_hz is None or s.bandwidth_hz < 0.5 * rate_hz for s in specs):
        return ""
    fixed = [replace(s, bandwidth_hz=min(s.bandwidth_hz, 0.4 * rate_hz)) if s.bandwidth_hz else s for s in specs]
    return json.dumps([asdict(s) for s in fixed])


class Subscriber:
    """Counts vibration blocks and gaps; keeps the node's latest diagnostics values."""

    def __init__(self, node, namespace: str) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray

        self.lock = threading.Lock()
        self.reset()
        self.diag: dict = {}
        node.create_subscription(Float64MultiArray, f"{namespace}/vibration", self._on_block,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)

    def reset(self) -> None:
        with getattr(self, "lock", threading.Lock()):
            self.blocks = 0
            self.lost = 0
            self.next_index = None
            self.first_sim_s = self.last_sim_s = None

    def _on_block(self, msg) -> None:
        n, c = msg.layout.dim[0].size, msg.layout.dim[1].size
        t0 = msg.data[0]
        with self.lock:
            if self.first_sim_s is None:
                self.first_sim_s = t0
            self.last_sim_s = t0
            index = round(t0 * self.rate_hz)
            if self.next_index is not None and index != self.next_index:
                self.lost += max(0, (index - self.next_index) // n)
            self.next_index = index + n
            self.blocks += 1
            del c

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.endswith("simulation"):
                with self.lock:
                    self.diag = {kv.key: kv.value for kv in status.values}


def bench(rate_hz: float, seconds: float, warmup_s: float, block_s: float, config: str, sub: Subscriber,
          typed_rate_hz: float = 50.0, record: str = "") -> dict:
    ros_args = ["-p", f"typed_rate_hz:={typed_rate_hz}", "-p", "realtime:=true",
                "-p", f"sample_rate_hz:={rate_hz}", "-p", f"block_duration_s:={block_s}",
                "-p", f"duration_s:={seconds + warmup_s + 5.0}", "-p", "initial_speed_rad_s:=150.0",
                "-p", "initial_torque_n_m:=200.0", "-p", "diagnostics_period_s:=0.5"]
    if config:
        ros_args += ["-p", f"config:={config}"]
    if record:
        ros_args += ["-p", f"record:={record}"]
        Path(record).unlink(missing_ok=True)  # record:= never overwrites an existing file
    sensors = sensors_for(rate_hz, config)
    if sensors:
        ros_args += ["-p", f"sensors:='{sensors}'"]  # quoted: -p values are YAML
    proc = subprocess.Popen([sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", *ros_args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        sub.rate_hz = rate_hz
        end = time.monotonic() + 60.0
        while sub.blocks == 0 and time.monotonic() < end and proc.poll() is None:
            time.sleep(0.05)
        if sub.blocks == 0:
            raise RuntimeError(f"no blocks from the node at {rate_hz:g} Hz:\n{proc.communicate(timeout=10)[0]}")
        time.sleep(warmup_s)
        with sub.lock:
            late0 = int(sub.diag.get("late_blocks", 0))
        sub.reset()
        cpu0, wall0 = cpu_seconds(proc.pid), time.monotonic()
        time.sleep(seconds)
        cpu1, wall1 = cpu_seconds(proc.pid), time.monotonic()
        with sub.lock:
            blocks, lost = sub.blocks, sub.lost
            sim_span = (sub.last_sim_s - sub.first_sim_s + block_s) if sub.first_sim_s is not None else 0.0
        time.sleep(1.0)  # let the diagnostics of the window arrive
        with sub.lock:
            late1 = int(sub.diag.get("late_blocks", 0))
            max_late_ms = float(sub.diag.get("max_lateness_ms", "nan"))
        result = {"rate_hz": rate_hz, "recording": bool(record), "seconds": round(wall1 - wall0, 2),
                  "blocks_received": blocks, "blocks_lost": lost, "late_blocks": late1 - late0,
                  "late_blocks_total": late1, "max_lateness_ms_total": max_late_ms,
                  "real_time_factor": round(sim_span / (wall1 - wall0), 4),
                  "cpu_fraction_of_one_core": round((cpu1 - cpu0) / (wall1 - wall0), 3)}
        with sub.lock:
            sim_total_s = (sub.last_sim_s or 0.0) + block_s
    finally:
        proc.terminate()  # SIGTERM: the node finishes its recording
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if record:
        result["record_mb_per_min"] = round(os.path.getsize(record) / 1e6 / (sim_total_s / 60.0), 1)
    return result


PIECES = """
import time; t0 = time.monotonic()
import gear_rig.engine as api; t1 = time.monotonic()
from gear_rig.model.assembly import assemble; from gear_rig.model.config_load import load_config
from gear_rig.resources import default_config_path
model = assemble(load_config(default_config_path())); t2 = time.monotonic()
engine = api.Engine(model, api.EngineSettings(sample_rate_hz=50000.0, initial_speed_rad_s=150.0,
                                              initial_torque_n_m=200.0)); t3 = time.monotonic()
engine.step(500); t4 = time.monotonic()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)
"""


def _timed(cmd: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    start = time.monotonic()
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return time.monotonic() - start, result


def startup(repeats: int, sub: Subscriber) -> dict:
    """Start-up figures, medians of `repeats` runs (module docstring)."""
    import statistics

    py = sys.executable
    floor = [_timed([py, "-c", "import rclpy; rclpy.init(); rclpy.create_node('floor'); rclpy.shutdown()"])[0]
             for _ in range(repeats)]
    refusal = []
    for _ in range(repeats):
        elapsed, result = _timed([py, "-m", "gear_rig.ros.sim_node", "--ros-args", "-p", "sampel_rate_hz:=1.0"])
        assert result.returncode == 2, result.stderr
        refusal.append(elapsed)
    pieces = [[float(v) for v in _timed([py, "-c", PIECES])[1].stdout.split()] for _ in range(repeats)]
    first = []
    for k in range(repeats + 1):  # the first run warms the caches, it is not counted
        sub.reset()
        sub.rate_hz = 50_000.0
        start = time.monotonic()
        proc = subprocess.Popen([py, "-m", "gear_rig.ros.sim_node", "--ros-args", "-p", "realtime:=true",
                                 "-p", "initial_speed_rad_s:=150.0", "-p", "initial_torque_n_m:=200.0"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            while sub.blocks == 0 and time.monotonic() - start < 120 and proc.poll() is None:
                time.sleep(0.005)
            if k:
                first.append(time.monotonic() - start)
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    med = statistics.median
    return {"repeats": repeats, "load_average_1min": round(os.getloadavg()[0], 2),
            "bare_rclpy_node_s": round(med(floor), 3), "misspelt_parameter_refused_s": round(med(refusal), 3),
            "import_engine_s": round(med(p[0] for p in pieces), 3),
            "build_model_s": round(med(p[1] for p in pieces), 3),
            "build_engine_s": round(med(p[2] for p in pieces), 3), "first_step_s": round(med(p[3] for p in pieces), 3),
            "first_block_received_s": round(med(first), 3)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="measurement time per rate (s, default 60)")
    ap.add_argument("--warmup", type=float, default=2.0, help="warm-up before measuring (s, default 2)")
    ap.add_argument("--rates", type=float, nargs="+", default=[20_000.0, 50_000.0, 100_000.0],
                    help="sample rates (Hz)")
    ap.add_argument("--block-duration", type=float, default=0.01, help="block_duration_s (default 0.01)")
    ap.add_argument("--typed-rate", type=float, default=50.0, help="typed_rate_hz (default 50)")
    ap.add_argument("--config", default="", help="rig YAML (default: the node's, the CM gearbox)")
    ap.add_argument("--record", metavar="DIR", default="",
                    help="also run each rate while recording to DIR/bench_<rate>.mcap (recording overhead)")
    ap.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    ap.add_argument("--startup", type=int, metavar="N", default=0, help="measure the start-up instead, N times")
    args = ap.parse_args(argv)
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        print("warning: not inside loopback-only (ROS_AUTOMATIC_DISCOVERY_RANGE != LOCALHOST)", file=sys.stderr)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    node = rclpy.create_node("bench_subscriber")
    sub = Subscriber(node, "/gear_rig")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    results = []
    try:
        if args.startup:
            print(json.dumps(startup(args.startup, sub), indent=1))
            return 0
        runs = [(rate, "") for rate in args.rates]
        if args.record:
            os.makedirs(args.record, exist_ok=True)
            runs = [(rate, rec) for rate in args.rates
                    for rec in ("", os.path.join(args.record, f"bench_{rate:.0f}.mcap"))]
        for rate, record in runs:
            results.append(bench(rate, args.seconds, args.warmup, args.block_duration, args.config, sub,
                                 args.typed_rate, record))
            if not args.json:
                r = results[-1]
                extra = f"  recording {r['record_mb_per_min']:.0f} MB/min" if record else ""
                print(f"{r['rate_hz']:>8.0f} Hz  {r['seconds']:>6.1f} s  blocks {r['blocks_received']:>6}  "
                      f"lost {r['blocks_lost']:>3}  late {r['late_blocks']:>3} (total {r['late_blocks_total']}, "
                      f"max {r['max_lateness_ms_total']:.1f} ms)  RTF {r['real_time_factor']:.4f}  "
                      f"CPU {100 * r['cpu_fraction_of_one_core']:.1f} % of a core{extra}", flush=True)
    finally:
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    if args.json:
        print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

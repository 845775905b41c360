#!/usr/bin/env python3
"""How many live rigs one machine holds in real time: N sim nodes at --rate, late blocks and CPU per rig.

For each mode and each N: `processes` starts N sim node processes (``python -m gear_rig.ros.sim_node``) under the
namespaces /rig0 .. /rig<N-1>; `host` starts one process hosting the N rigs on one executor
(``python -m gear_rig.ros.multi_rig --rigs N``). Every rig runs in real time (blocks of --block-duration, the default
sensors and all their channels, or --channels), at 150 rad/s and 200 N m. This process subscribes to /diagnostics
only (each rig's late-block count, gear_rig/ros/sim_diagnostics.py): after every rig has reported and --warmup
seconds, it counts the late blocks of every rig over --seconds and the processes' CPU time (/proc/<pid>/stat), and
prints rigs, sample rate, late blocks (sum over the rigs, and the worst rig), CPU per rig (fraction of one core) and
the machine's load average. A late block is one produced after its wall-clock deadline (gear_rig/ros/pacing.py).
Run it inside a loopback-only network namespace, as scripts/test.sh makes one:

  unshare -rn bash -c 'ip link set lo up && .venv/bin/python scripts/bench_multi_rig.py --rigs 2 4 8 --seconds 60'
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
CLK_TCK = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s), from /proc/<pid>/stat (fields 14 and 15)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


class Diagnostics:
    """The latest values of every sim node's /diagnostics status, by node name."""

    def __init__(self, node) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        self.lock = threading.Lock()
        self.values: dict[str, dict] = {}
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.endswith(": simulation"):
                with self.lock:
                    self.values[status.name.split(":")[0]] = {kv.key: kv.value for kv in status.values}

    def clear(self) -> None:
        with self.lock:
            self.values.clear()

    def late(self, names) -> dict[str, int]:
        with self.lock:
            return {n: int(self.values[n]["late_blocks"]) for n in names if n in self.values}


def node_params(args, duration_s: float) -> list[str]:
    out = ["-p", "realtime:=true", "-p", f"sample_rate_hz:={args.rate}",
           "-p", f"block_duration_s:={args.block_duration}", "-p", f"typed_rate_hz:={args.typed_rate}",
           "-p", f"duration_s:={duration_s}",
           "-p", "initial_speed_rad_s:=150.0", "-p", "initial_torque_n_m:=200.0", "-p", "diagnostics_period_s:=1.0"]
    if args.channels:
        out += ["-p", f"channels:={args.channels}"]
    return out


def start(mode: str, n: int, args) -> list[subprocess.Popen]:
    duration = args.warmup + args.seconds + 60.0 + 8.0 * n     # outlives the start-up of every rig and the window
    ros = node_params(args, duration)
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE, "text": True}
    if mode == "host":
        return [subprocess.Popen([sys.executable, "-m", "gear_rig.ros.multi_rig", "--rigs", str(n), "--ros-args", *ros],
                                 cwd=REPO, **quiet)]
    return [subprocess.Popen([sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", "-r", f"__ns:=/rig{i}",
                              *ros, "-p", f"seed:={i}", "-p", f"instance_seed:={i}"], cwd=REPO, **quiet)
            for i in range(n)]


def stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def bench(mode: str, n: int, args, diag: Diagnostics) -> dict:
    names = [f"/rig{i}/sim" for i in range(n)]
    diag.clear()                # (the previous run's rigs had the same names)
    procs = start(mode, n, args)
    try:
        deadline = time.monotonic() + 60.0 + 15.0 * n
        while len(diag.late(names)) < n:
            if time.monotonic() > deadline or any(p.poll() is not None for p in procs):
                err = "".join(p.stderr.read() or "" for p in procs if p.poll() is not None)[-2000:]
                raise RuntimeError(f"{mode}, {n} rigs: not every rig reported on /diagnostics\n{err}")
            time.sleep(0.2)
        time.sleep(args.warmup)
        late0, cpu0, t0 = diag.late(names), sum(cpu_seconds(p.pid) for p in procs), time.monotonic()
        time.sleep(args.seconds)
        cpu1, t1 = sum(cpu_seconds(p.pid) for p in procs), time.monotonic()
        time.sleep(1.5)         # the window's last diagnostics
        late1 = diag.late(names)
        per_rig = {k: late1[k] - late0.get(k, 0) for k in late1}
        return {"mode": mode, "rigs": n, "seconds": t1 - t0, "late": sum(per_rig.values()),
                "worst": max(per_rig.values()), "cpu_per_rig": (cpu1 - cpu0) / (t1 - t0) / n,
                "load": os.getloadavg()[0]}
    finally:
        stop(procs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rigs", type=int, nargs="+", default=[2, 4, 6, 8, 10, 12], help="rig counts to try")
    ap.add_argument("--modes", nargs="+", default=["processes", "host"], choices=["processes", "host"])
    ap.add_argument("--rate", type=float, default=20_000.0, help="sample rate (Hz, default 20000)")
    ap.add_argument("--seconds", type=float, default=60.0, help="measurement window (s, default 60)")
    ap.add_argument("--warmup", type=float, default=5.0, help="after every rig reported (s, default 5)")
    ap.add_argument("--block-duration", type=float, default=0.01, help="block_duration_s (default 0.01)")
    ap.add_argument("--typed-rate", type=float, default=50.0, help="typed_rate_hz (default 50)")
    ap.add_argument("--channels", default="", help="the node's channels parameter (default: every channel)")
    args = ap.parse_args(argv)
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        print("warning: not inside loopback-only (ROS_AUTOMATIC_DISCOVERY_RANGE != LOCALHOST)", file=sys.stderr)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    node = rclpy.create_node("bench_multi_rig")
    diag = Diagnostics(node)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    print(f"{os.cpu_count()} cores; {args.rate:g} Hz, blocks of {args.block_duration:g} s, {args.seconds:g} s windows, "
          f"channels: {args.channels or 'all'}")
    print("| mode | rigs | sample rate | late blocks (all rigs) | worst rig | CPU per rig | load average |")
    print("|---|---|---|---|---|---|---|")
    try:
        for mode in args.modes:
            for n in args.rigs:
                r = bench(mode, n, args, diag)
                print(f"| {r['mode']} | {r['rigs']} | {args.rate:g} Hz | {r['late']} | {r['worst']} | "
                      f"{100 * r['cpu_per_rig']:.1f} % of a core | {r['load']:.1f} |", flush=True)
    finally:
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

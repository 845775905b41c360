#!/usr/bin/env python3
"""Soak the sim node with live fault sets (issue 24's "what it must show"), or sweep their sizes.

soak (default): the node runs in real time as its own process; every ``--period`` s this process sets a new
``faults`` parameter of ``--entries`` entries (capped at the targets the rig has: on the three-shaft rig every one
of its 153 teeth, 4 gear bodies, and the 6 bearings' stiffness losses and 24 localized defects, 187 in all; the
bearing lists are the same in every set after the first, since each change of them re-reduces the model on the
loop thread), for ``--minutes``. It reports the gaps in the sample stream (each block must start one sample after
the previous one ended), late blocks and the largest lateness (the node's /diagnostics), the sets answered /
refused / applied (fault_state), the answer times of the set-parameters service, and the resident memory (RSS) of
the node and of its table worker process, sampled every second.

--sweep: one set of each size in --sizes (all tooth defects first, then the other lists), each waited for until
it is applied; per size the time to apply and the late blocks and largest lateness while it was prepared.
Both print a baseline (the same node left alone for --baseline s) in the same run.

Run it inside a loopback-only network namespace, as scripts/test.sh makes one:
  unshare -rn bash -c 'ip link set lo up && .venv/bin/python scripts/soak_faults.py --minutes 10'
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def rss_mb(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="ascii") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(entry))
            except (OSError, ValueError, IndexError):
                pass
    return out


def targets(model) -> dict:
    """Every fault target of the rig, by list."""
    cfg = model.config
    return {"tooth_defects": [(g.name, k) for g in cfg.gears for k in range(g.teeth)],
            "added_unbalance": [b.name for b in cfg.rigid_bodies],
            "bearing_stiffness_loss": [b.name for b in cfg.bearings],
            "bearing_defects": [(b.name, kind) for b in cfg.bearings if b.rolling_elements is not None
                                for kind in ("outer", "inner", "ball", "cage")]}


def fault_set(model, entries: int, rng: random.Random, bearings_fixed: bool = True) -> dict:
    """A random set of `entries` entries (tooth defects first, then unbalance, then the bearing lists)."""
    t = targets(model)
    out: dict = {"tooth_defects": [], "added_unbalance": [], "bearing_stiffness_loss": [], "bearing_defects": []}
    left = entries
    for gear, tooth in rng.sample(t["tooth_defects"], min(left, len(t["tooth_defects"]))):
        kind = rng.choice(("chip", "spall", "crack"))
        severity = round(rng.uniform(0.1, 0.6), 3)
        out["tooth_defects"].append({"gear": gear, "tooth": tooth, "kind": kind, "severity": severity})
    left = entries - len(out["tooth_defects"])
    for body in t["added_unbalance"][:max(0, left)]:
        out["added_unbalance"].append({"body": body, "unbalance_g_mm": round(rng.uniform(1.0, 50.0), 2),
                                       "phase_deg": round(rng.uniform(0, 360), 1)})
    left = entries - len(out["tooth_defects"]) - len(out["added_unbalance"])
    fixed = random.Random(0) if bearings_fixed else rng
    for bearing in t["bearing_stiffness_loss"][:max(0, left)]:
        out["bearing_stiffness_loss"].append({"bearing": bearing, "fraction": round(fixed.uniform(0.05, 0.3), 3)})
    left -= len(out["bearing_stiffness_loss"])
    for bearing, kind in t["bearing_defects"][:max(0, left)]:
        out["bearing_defects"].append({"bearing": bearing, "kind": kind, "size_mm": round(fixed.uniform(0.1, 0.4), 3)})
    return {k: v for k, v in out.items() if v}


class Watch:
    """Subscriber: block continuity, diagnostics, fault states."""

    def __init__(self, node, rate_hz: float) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray, String

        self.rate_hz = rate_hz
        self.lock = threading.Lock()
        self.blocks = self.gaps = 0
        self.next_index = None
        self.diag: dict = {}
        self.fault_states: list[dict] = []
        node.create_subscription(Float64MultiArray, "/gear_rig/vibration", self._on_block,
                                 QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)
        node.create_subscription(String, "/gear_rig/fault_state", self._on_fault,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def _on_block(self, msg) -> None:
        n = msg.layout.dim[0].size
        index = round(msg.data[0] * self.rate_hz)
        with self.lock:
            if self.next_index is not None and index != self.next_index:
                self.gaps += 1
            self.next_index = index + n
            self.blocks += 1

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.endswith("simulation"):
                with self.lock:
                    self.diag = {kv.key: kv.value for kv in status.values}

    def _on_fault(self, msg) -> None:
        with self.lock:
            self.fault_states.append(json.loads(msg.data))

    def snapshot(self) -> dict:
        with self.lock:
            return {"blocks": self.blocks, "gaps": self.gaps, "late_blocks": int(self.diag.get("late_blocks", 0)),
                    "max_lateness_ms": float(self.diag.get("max_lateness_ms", 0.0)),
                    "fault_states": len(self.fault_states)}


def start_node(args) -> subprocess.Popen:
    ros_args = ["-p", "realtime:=true", "-p", f"sample_rate_hz:={args.rate}", "-p", "initial_speed_rad_s:=150.0",
                "-p", "initial_torque_n_m:=200.0", "-p", "diagnostics_period_s:=0.5"]
    if args.rig:
        ros_args += ["-p", f"config:={args.rig}"]
    sys.path.insert(0, str(REPO / "scripts"))
    from bench_node import sensors_for  # below 25 kHz the default anti-alias corners move to 0.4 x the rate

    sensors = sensors_for(args.rate, args.rig)
    if sensors:
        ros_args += ["-p", f"sensors:='{sensors}'"]
    return subprocess.Popen([sys.executable, "-m", "gear_rig.ros.sim_node", "--ros-args", *ros_args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def set_faults(client, text: str, timeout_s: float = 60.0):
    from rclpy.parameter import Parameter

    start = time.monotonic()
    future = client.set_parameters([Parameter("faults", value=text)])
    while not future.done() and time.monotonic() - start < timeout_s:
        time.sleep(0.005)
    if not future.done():
        return False, "no answer", time.monotonic() - start
    result = future.result().results[0]
    return result.successful, result.reason, time.monotonic() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--period", type=float, default=10.0, help="seconds between fault sets")
    parser.add_argument("--entries", type=int, default=256)
    parser.add_argument("--rate", type=float, default=25_000.0, help="sample rate (Hz)")
    parser.add_argument("--rig", default="", help="rig YAML (default: the node's, the CM gearbox)")
    parser.add_argument("--baseline", type=float, default=20.0, help="seconds left alone first")
    parser.add_argument("--sweep", action="store_true", help="one set of each size of --sizes instead")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32, 64, 128, 153, 187])
    args = parser.parse_args(argv)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient

    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    from gear_rig.ros.params import default_config_path

    model = assemble(load_config(args.rig or default_config_path()))
    available = sum(len(v) for v in targets(model).values())
    rclpy.init()
    node = rclpy.create_node("soak_faults")
    watch = Watch(node, args.rate)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)],
                               daemon=True)
    spinner.start()
    proc = start_node(args)
    report: dict = {"rate_hz": args.rate, "targets_of_the_rig": available}
    try:
        client = AsyncParameterClient(node, "/gear_rig/sim")
        if not client.wait_for_services(timeout_sec=120.0):
            raise RuntimeError(f"the node did not come up: {proc.stderr.read() if proc.poll() is not None else ''}")
        end = time.monotonic() + 120
        while watch.snapshot()["blocks"] < 10 and time.monotonic() < end:
            time.sleep(0.1)
        time.sleep(2.0)
        base0 = watch.snapshot()
        time.sleep(args.baseline)
        base1 = watch.snapshot()
        report["baseline"] = {"seconds": args.baseline, "blocks": base1["blocks"] - base0["blocks"],
                              "gaps": base1["gaps"] - base0["gaps"],
                              "late_blocks": base1["late_blocks"] - base0["late_blocks"],
                              "max_lateness_ms_since_start": base1["max_lateness_ms"],
                              "rss_node_mb": round(rss_mb(proc.pid), 1)}
        rng = random.Random(1)
        if args.sweep:
            report["sweep"] = sweep(args, model, client, watch, rng, proc)
        else:
            report["soak"] = soak(args, model, client, watch, rng, proc, available)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
        stop.set()
        spinner.join(timeout=5)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(report, indent=2))
    return 0


def sweep(args, model, client, watch, rng, proc) -> list:
    rows = []
    for size in args.sizes:
        data = fault_set(model, size, rng, bearings_fixed=False)
        before = watch.snapshot()
        ok, reason, answer_s = set_faults(client, json.dumps(data))
        start = time.monotonic()
        while ok and watch.snapshot()["fault_states"] <= before["fault_states"] and time.monotonic() - start < 300:
            time.sleep(0.01)
        applied_s = time.monotonic() - start + answer_s
        time.sleep(2.0)  # the diagnostics of the period
        after = watch.snapshot()
        rows.append({"entries": size, "accepted": ok, "reason": reason[:120], "answer_s": round(answer_s, 3),
                     "applied_after_s": round(applied_s, 2), "gaps": after["gaps"] - before["gaps"],
                     "late_blocks": after["late_blocks"] - before["late_blocks"],
                     "max_lateness_ms_since_start": after["max_lateness_ms"]})
        print(json.dumps(rows[-1]), flush=True)
    return rows


def soak(args, model, client, watch, rng, proc, available) -> dict:
    entries = min(args.entries, available)
    start = time.monotonic()
    end = start + 60.0 * args.minutes
    before = watch.snapshot()
    rss, answers, refused, sent = [], [], 0, 0
    next_set = start
    while time.monotonic() < end:
        now = time.monotonic()
        if now >= next_set:
            ok, reason, answer_s = set_faults(client, json.dumps(fault_set(model, entries, rng)))
            sent += 1
            answers.append(answer_s)
            refused += not ok
            if not ok:
                print(f"refused: {reason}", flush=True)
            next_set += args.period
        kids = children(proc.pid)
        rss.append((round(now - start, 1), rss_mb(proc.pid), sum(rss_mb(k) for k in kids)))
        time.sleep(1.0)
    time.sleep(2.0)
    after = watch.snapshot()
    first_minute = [r for r in rss if r[0] >= 60.0][:5] or rss[:5]
    return {"minutes": args.minutes, "entries_per_set": entries, "sets_sent": sent, "sets_refused": refused,
            "sets_applied": after["fault_states"] - before["fault_states"],
            "answer_s_max": round(max(answers), 3) if answers else None,
            "answer_s_median": round(sorted(answers)[len(answers) // 2], 3) if answers else None,
            "blocks": after["blocks"] - before["blocks"], "gaps": after["gaps"] - before["gaps"],
            "late_blocks": after["late_blocks"] - before["late_blocks"],
            "max_lateness_ms_since_start": after["max_lateness_ms"],
            "rss_node_mb_after_1_min": round(first_minute[0][1], 1), "rss_node_mb_end": round(rss[-1][1], 1),
            "rss_node_mb_max": round(max(r[1] for r in rss), 1),
            "rss_worker_mb_end": round(rss[-1][2], 1), "rss_worker_mb_max": round(max(r[2] for r in rss), 1)}


if __name__ == "__main__":
    raise SystemExit(main())

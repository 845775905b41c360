"""Throughput of `gear-rig dataset` on the embedded LocalCluster: runs per hour per worker for the example spec and
the per-run overhead of 10 ms and 3 s runs, for this tree and for the dataset code before issue 22 in the same run.

    .venv/bin/python scripts/bench_dataset.py [--spec config/datasets/example.yaml] [--runs 40] [--baseline REF]

For each tree (this one, then a `git archive` of --baseline, default 209ac03: the commit before issue 22; "" = none),
in a process of its own: the first --runs runs of the spec are generated into a fresh directory on a one-worker
cluster (its start-up is not counted, and its worker's first run, the spec's last, is timed apart: imports, kernels,
the rig's model and the per-worker tables), then the same runs cut to 10 ms of simulated time. What a run costs besides
simulating is its overhead: a 10 ms run is nearly all overhead (model, engine set-up, start state, file, checksum,
fsync, scheduling); for the 3 s runs it is the wall time per run minus what the engine alone takes to step a warm
engine through the same 3 s (measured in the same process, one thread, the spec's channels where the tree can
select them). Prints the machine's load average: a task whose wall time is well above its CPU time waited for a
core or the disk. Run it inside a loopback-only namespace (Dask talks TCP over 127.0.0.1), as scripts/test.sh does.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "scripts"))
from bench_engine import baseline_tree  # noqa: E402 - the same baseline, unpacked the same way

WORKER = r'''
import dataclasses, json, math, shutil, sys, time
from pathlib import Path
import gear_rig   # pins BLAS to one thread before numpy loads
cfg = json.loads(sys.argv[1])
from distributed import Client
from gear_rig.dataset import expand, load_spec
from gear_rig.dataset.cluster import local_cluster
from gear_rig.dataset.generate import generate

def generation(spec, runs, warm_runs, root, label):
    """The runs on a new one-worker cluster whose worker first generated warm_runs (its one-off start: imports,
    kernels, the rig's model and tables), timed apart."""
    out = Path(root) / label
    with local_cluster(1) as cluster, Client(cluster) as client:
        client.wait_for_workers(1)
        started = time.perf_counter()
        warm = generate(spec, out / "warm", client, progress=False, runs=warm_runs)
        first_s = time.perf_counter() - started
        started = time.perf_counter()
        summary = generate(spec, out / "timed", client, progress=False, runs=runs)
        wall = time.perf_counter() - started
    shutil.rmtree(out, ignore_errors=True)
    if summary.failed or warm.failed:
        raise SystemExit(f"runs failed: {(summary.failed + warm.failed)[:3]}")
    return {"runs": summary.done, "wall_s": wall, "per_run_s": wall / summary.done, "first_s": first_s,
            "task_s": summary.task_s / summary.done, "cpu_s": summary.task_cpu_s / summary.done}

def engine_seconds(spec, run):
    """Seconds a warm engine takes to step through the run (one thread, the spec's channels if selectable)."""
    from gear_rig.dataset import runner
    from gear_rig.engine import Engine
    scenario, _ = runner.scenario_of(run)
    settings = runner.engine_settings(run, scenario)     # (the baseline's: every channel)
    model = runner.model_of(run.rig_yaml)
    best = math.inf
    for _ in range(3):
        eng = Engine(model, settings, seed=run.noise_seed)
        eng.output_thread = False
        eng.step(256)
        t0 = time.perf_counter()
        k = 256
        while k < run.n_samples:
            eng.step(min(8192, run.n_samples - k))
            k += 8192
        best = min(best, time.perf_counter() - t0)
    return best

spec = load_spec(cfg["spec"])
every = expand(spec)
runs, warm_runs = every[:cfg["runs"]], every[-1:]
short_spec = dataclasses.replace(spec, duration_s=0.01)
short_every = expand(short_spec)
short, short_warm = short_every[:cfg["runs"]], short_every[-1:]
full = generation(spec, runs, warm_runs, cfg["root"], "full")
tiny = generation(short_spec, short, short_warm, cfg["root"], "short")
print(json.dumps({"full": full, "short": tiny, "engine_s": engine_seconds(spec, runs[0]),
                  "duration_s": spec.duration_s, "fs": spec.sample_rate_hz, "channels": len(spec.channels or [])}))
'''


def measure(tree: Path, spec: str, runs: int, root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    root.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([sys.executable, "-c", WORKER, json.dumps({"spec": spec, "runs": runs, "root": str(root)})],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=7200)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: {proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spec", default=str(REPO / "config" / "datasets" / "example.yaml"))
    ap.add_argument("--runs", type=int, default=40, help="first N runs of the spec (default 40)")
    ap.add_argument("--baseline", default="209ac03", help="git ref of the baseline ('' = none)")
    args = ap.parse_args()
    load0 = os.getloadavg()
    print(f"{Path(args.spec).name}: first {args.runs} runs; {os.cpu_count()} cores; load average before "
          f"{load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_dataset_") as tmp:
        base = baseline_tree(args.baseline, Path(tmp)) if args.baseline else None
        if base is not None:        # its numba cache, before anything is timed
            subprocess.run([sys.executable, "-m", "gear_rig.engine.warm"], cwd=base, check=True, capture_output=True,
                           env={**os.environ, "PYTHONPATH": str(base)})
        for label, tree in (("issue 22", REPO), (f"baseline {args.baseline}", base)):
            if tree is not None:
                rows.append((label, measure(tree, args.spec, args.runs, Path(tmp) / label.replace(" ", "_"))))
    load1 = os.getloadavg()
    r0 = rows[0][1]
    print(f"runs of {r0['duration_s']:g} s at {r0['fs']:g} Hz, {r0['channels']} channels; 1 worker")
    print("| code | worker's first run s | runs/hour/worker | s per 3 s run (CPU) | overhead per 3 s run | "
          "s per 10 ms run (CPU) | engine alone, 3 s |")
    print("|---|---|---|---|---|---|---|")
    for label, r in rows:
        f, s = r["full"], r["short"]
        print(f"| {label} | {f['first_s']:.2f} | {3600 / f['per_run_s']:.0f} | "
              f"{f['per_run_s']:.3f} ({f['cpu_s']:.3f}) | {f['per_run_s'] - r['engine_s']:.3f} | "
              f"{s['per_run_s']:.3f} ({s['cpu_s']:.3f}) | {r['engine_s']:.3f} |")
    if len(rows) == 2:
        a, b = rows[0][1], rows[1][1]
        print(f"runs/hour/worker: {b['full']['per_run_s'] / a['full']['per_run_s']:.2f} x the baseline; per-run "
              f"overhead of a 10 ms run: {a['short']['per_run_s']:.3f} s against {b['short']['per_run_s']:.3f} s")
    print(f"load average after: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

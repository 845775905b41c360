"""Real-time factor (simulated s per wall s) and CPU cost of the engine, next to the engine before issue 22 measured in
the same run: the default rig (contact meshes, housing, 52 channels) steady at 3000 rpm and 100 N m with every channel
and with the example dataset's 5 channels (config/datasets/example.yaml), both again as the "ideal machine" (issue
21's variability, healthy-bearing emission and tooth friction off: the baseline's physics), a 2 s run-up 0 -> 6000 rpm
(in a new process: its speed-grid systems are built during the run; and "warm", after a first run-up in the same
process, as a fleet worker runs it), config/motor_rig.yaml (speed loop, ripple, two encoders) and config/cm_rig.yaml
(the runs' built-in rig since issue 21: motor drive, hunting teeth, a unit's variability; its RTF against the paper
rig's is printed), config/planetary_rig.yaml (issue 23: 3 planets, 7 coupled contact meshes, the ring sensor's
transfer path) at its rated point, 1500 rpm and 4 kN m (no baseline: the engine before issue 22 had no stage meshes),
plus the cold start to the first block.

Every case runs in its own process (a new process per repetition, best of --repeat), alternating between this tree
and the baseline, a `git archive` of --baseline (default 209ac03, the commit before issue 22; "" = none) into a
temporary directory, so that both see the same machine load. The baseline has no channel selection: its 5-channel
figure is its full run (what a dataset run cost before). RTF uses the wall clock (the engine's second thread counts);
"CPU" is the process's CPU time per simulated second (both threads), which a shared machine disturbs less. BLAS on one
thread (gear_rig pins it at import).

  .venv/bin/python scripts/bench_engine.py [--repeat 3] [--seconds 2] [--rates 50] [--baseline REF] [--stages]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FIVE = ["tacho", "shaft1.speed", "acc_b1a.x", "acc_b2a.x", "acc_b3a.x"]
# the physics of the baseline: the engine's realistic-machine switches of issue 21 off (a unit's day-to-day
# variability, healthy-bearing emission, tooth friction), so that "x RTF" compares like with like
IDEAL = {"variability": False, "bearing_emission": False, "mesh_friction": False}

CASE = r'''
import json, math, sys, time
cfg = json.loads(sys.argv[1])
t_import = time.perf_counter()
from gear_rig.engine import Engine, EngineSettings
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
RPM = 2 * math.pi / 60
model = assemble(load_config(cfg["rig"]))
kw = {}
if cfg["channels"] is not None and "channels" in EngineSettings.__dataclass_fields__:
    kw["channels"] = tuple(cfg["channels"])
for key, value in cfg.get("settings", {}).items():     # switches the baseline may not have (it had none of them on)
    if key in EngineSettings.__dataclass_fields__:
        kw[key] = value
fs, sim = cfg["fs"], cfg["seconds"]

import threading
from gear_rig.engine.core import reduction
_lock, _build = threading.Lock(), [0.0, 0]
_init = reduction.DiscreteSystem.__init__

def _timed_init(self, *a, **k):      # the CPU time of the discrete systems' builds, on whichever thread
    t0 = time.thread_time()
    _init(self, *a, **k)
    with _lock:
        _build[0] += time.thread_time() - t0
        _build[1] += 1

reduction.DiscreteSystem.__init__ = _timed_init
STAGES = {}

def instrument(eng):
    """Per-stage CPU time (thread_time) of a one-thread engine: drive, inputs, scan, outputs (product + chain)."""
    import gear_rig.engine.core.engine as ce
    def wrap(obj, name, label):
        fn = getattr(obj, name)
        def timed(*a, **k):
            t0 = time.thread_time()
            r = fn(*a, **k)
            STAGES[label] = STAGES.get(label, 0.0) + time.thread_time() - t0
            return r
        setattr(obj, name, timed)
    wrap(eng.drive, "samples", "drive")
    wrap(eng.inputs, "build_fast", "inputs")
    wrap(eng.contact, "scan", "scan")
    wrap(eng.chain, "process_rows", "chain")
    wrap(eng, "_outputs", "outputs")
    wrap(eng, "step", "step")

def run():
    speed0 = 0.0 if cfg["ramp"] else cfg.get("rpm", 3000.0) * RPM
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed0,
                                       initial_torque_n_m=cfg.get("torque", 100.0), **kw))
    block = int(fs * 0.1)
    eng.step(block)
    if cfg["stages"]:
        eng.output_thread = False
        instrument(eng)
    if cfg["ramp"]:
        eng.set_speed_command(6000 * RPM, ramp_s=sim)
    _build[:] = [0.0, 0]
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(int(round(sim / 0.1))):
        eng.step(block)
    return time.perf_counter() - t0, time.process_time() - c0, eng

if cfg["cold_start"]:
    t0 = time.perf_counter()
    e = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=314.0, initial_torque_n_m=100.0, **kw))
    e.step(500)
    print(json.dumps({"cold_start_s": time.perf_counter() - t_import}))
    sys.exit()
if cfg["warm"]:
    run()
wall, cpu, eng = run()
stages = {k: 1e3 * v / sim for k, v in STAGES.items()}
if stages:
    stages["product"] = stages.pop("outputs") - stages["chain"]
    stages["other"] = stages.pop("step") - sum(stages.values())
print(json.dumps({"rtf": sim / wall, "cpu_ms": 1e3 * cpu / sim, "channels": len(eng.channels),
                  "states": eng._sys.n_states, "systems": eng._cache.built, "build_ms": 1e3 * _build[0],
                  "builds": _build[1], "stages": stages}))
'''


def baseline_tree(ref: str, where: Path) -> Path | None:
    """`git archive ref` unpacked under `where` (None if the ref is unknown)."""
    proc = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", ref], capture_output=True)
    if proc.returncode != 0:
        print(f"baseline {ref!r}: {proc.stderr.decode().strip()}; no baseline", file=sys.stderr)
        return None
    out = where / "baseline"
    out.mkdir()
    with tempfile.TemporaryFile() as fh:
        fh.write(proc.stdout)
        fh.seek(0)
        with tarfile.open(fileobj=fh) as tar:
            tar.extractall(out, filter="data")
    return out


def run_case(tree: Path, cfg: dict) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-c", CASE, json.dumps(cfg)], cwd=tree, env=env, capture_output=True,
                          text=True, timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"case {cfg} in {tree} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def best(tree: Path, cfg: dict, repeat: int) -> dict:
    runs = [run_case(tree, cfg) for _ in range(repeat)]
    key = "cold_start_s" if cfg["cold_start"] else "cpu_ms"
    out = min(runs, key=lambda r: r[key])
    if not cfg["cold_start"]:
        out["rtf"] = max(r["rtf"] for r in runs)        # best wall and best CPU, each over the repeats
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per run")
    ap.add_argument("--rates", type=float, nargs="+", default=[50.0], help="sample rates, kHz")
    ap.add_argument("--baseline", default="209ac03", help="git ref of the baseline engine ('' = none)")
    ap.add_argument("--stages", action="store_true", help="also the CPU time by stage, one thread")
    args = ap.parse_args()
    default = str(REPO / "config" / "three_shaft_rig.yaml")
    motor = str(REPO / "config" / "motor_rig.yaml")
    cm = str(REPO / "config" / "cm_rig.yaml")
    planetary = str(REPO / "config" / "planetary_rig.yaml")
    load0 = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f}; best of {args.repeat}, "
          f"{args.seconds:g} simulated s per run; baseline: {args.baseline or 'none'}")
    with tempfile.TemporaryDirectory(prefix="bench_engine_") as tmp:
        base = baseline_tree(args.baseline, Path(tmp)) if args.baseline else None
        if base is not None:    # compile its kernels into its own numba cache before timing anything
            run_case(base, {"rig": default, "fs": 5000.0, "seconds": 0.1, "ramp": False, "channels": None,
                            "cold_start": False, "warm": False, "stages": False})
        print(f"{'kHz':>4} {'case':>28} {'chans':>5} {'RTF':>7} {'CPU ms/s':>9} {'base RTF':>9} {'base CPU':>9} "
              f"{'x RTF':>6} {'x CPU':>6}")
        for rate in args.rates:
            fs = 1e3 * rate
            cases = [("default rig, all channels", default, False, None, False),
                     ("default rig, 5 channels", default, False, FIVE, False),
                     ("ideal machine, all channels", default, False, None, IDEAL),
                     ("ideal machine, 5 channels", default, False, FIVE, IDEAL),
                     ("0-6000 rpm, new process", default, True, None, False),
                     ("0-6000 rpm, warm", default, True, None, True),
                     ("motor rig, all channels", motor, False, None, False),
                     ("CM gearbox, all channels", cm, False, None, False),
                     ("planetary, 3 planets", planetary, False, None, False)]
            steady = {}
            for label, rig, ramp, channels, warm in cases:
                settings = warm if isinstance(warm, dict) else {}
                warm = warm is True
                cfg = {"rig": rig, "fs": fs, "seconds": args.seconds, "ramp": ramp, "channels": channels,
                       "cold_start": False, "warm": warm, "stages": False, "settings": settings}
                if rig == planetary:
                    cfg.update(rpm=1500.0, torque=4000.0)
                new = best(REPO, cfg, args.repeat)
                old = (best(base, cfg, args.repeat) if base is not None and not warm and rig not in (cm, planetary)
                       else None)
                if not ramp and channels is None and not settings:
                    steady.setdefault(rig, new)
                cols = (f"{old['rtf']:9.1f} {old['cpu_ms']:9.1f} {new['rtf'] / old['rtf']:6.2f} "
                        f"{old['cpu_ms'] / new['cpu_ms']:6.2f}") if old else f"{'':9} {'':9} {'':6} {'':6}"
                extra = ""
                if rig in (cm, planetary):
                    extra = f"  {new['rtf'] / steady[default]['rtf']:.2f} x the paper rig's RTF"
                if ramp:
                    ref = steady[default]
                    extra = (f"  {new['systems']} systems ({new['builds']} built, {new['build_ms']:.0f} ms CPU); "
                             f"{new['rtf'] / ref['rtf']:.2f} x the steady RTF, {ref['cpu_ms'] / new['cpu_ms']:.2f} x "
                             f"its CPU rate")
                    if old:
                        extra += f"; baseline: {old['builds']} built, {old['build_ms']:.0f} ms"
                print(f"{rate:4.0f} {label:>28} {new['channels']:5d} {new['rtf']:7.1f} {new['cpu_ms']:9.1f} {cols}"
                      f"{extra}", flush=True)
        if args.stages:
            print("CPU ms per simulated s by stage, one thread (the output thread off), 50 kHz, default rig:")
            for label, channels in (("all channels", None), ("5 channels", FIVE)):
                cfg = {"rig": default, "fs": 50_000.0, "seconds": args.seconds, "ramp": False, "channels": channels,
                       "cold_start": False, "warm": False, "stages": True}
                for tree, name in ((REPO, "issue 22"), (base, "baseline")):
                    if tree is None:
                        continue
                    r = best(tree, cfg, args.repeat)
                    st = "  ".join(f"{k} {v:5.1f}" for k, v in r["stages"].items())
                    print(f"  {label:>12} {name:>9}: total {r['cpu_ms']:6.1f}  {st}")
        cold = {"rig": default, "fs": 50_000.0, "seconds": 0.0, "ramp": False, "channels": None, "cold_start": True,
                "warm": False, "stages": False}
        new = best(REPO, cold, args.repeat)["cold_start_s"]
        old = best(base, cold, args.repeat)["cold_start_s"] if base is not None else float("nan")
        print(f"cold start to the first block (new process, 50 kHz, warm numba cache): {new:.2f} s, "
              f"baseline {old:.2f} s")
    load1 = os.getloadavg()
    print(f"load average after: {load1[0]:.1f} {load1[1]:.1f} {load1[2]:.1f}")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"({time.perf_counter() - t0:.0f} s)")

"""Real-time factor (simulated s per wall s) of the engine on the default rig with its default sensors and the mesh
physics on (contact meshes: time-varying stiffness, tooth errors, contact loss), at 20, 50 and 100 kHz, steady
(3000 rpm, 100 N m), with two bearing defects, and during a 0 -> 6000 rpm run-up, next to baselines measured in the
same run:
- the rig before the housing (issue 10): the housing rigid, the same sensors on the shaft nodes without the mounted
  resonance ("grounded"; the column cost/gnd is each case's cost relative to it),
- config/motor_rig.yaml (drive kind motor: the speed loop, ripple, load fluctuation, two encoders) against the
  default rig's ideal drive (issue 12),
- the same engine with the seed's linear meshes (mesh_physics='linear': the engine before the mesh physics, in its
  new kernels),
- scipy.signal.lsim on the full unreduced model over a short span (what a naive time integration costs),
- config/planetary_rig.yaml (issue 23: a planetary stage with 3 planets, 7 contact meshes, the ring sensor) at its
  rated point, beside the default rig at each rate,
- the engine without numba (GEAR_RIG_NO_NUMBA=1, a subprocess, 20 kHz only),
plus the cold-start time to the first block (new process) with a warm and with a cold numba cache.
Best of `--repeat` runs (the machine may be shared), with the per-stage cost (ms per simulated second) of the best
run. Single-threaded BLAS (gear_rig pins it at import).

  .venv/bin/python scripts/bench_engine.py [--repeat 3] [--seconds 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.signal

from gear_rig.engine import Engine, EngineSettings, default_sensors
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.housing import rigid_housing
from gear_rig.resources import default_config_path

RPM = 2 * math.pi / 60
STAGES = (("drive", "drive", "samples"), ("inputs", "inputs", "build_fast"), ("dynamics", None, "_dynamics"))


def _instrument(eng: Engine, acc: dict) -> None:
    """Wrap each stage's method on this engine instance with a perf_counter accumulator."""
    for label, attr, meth in STAGES:
        obj = eng if attr is None else getattr(eng, attr)
        fn = getattr(obj, meth)

        def timed(*a, _fn=fn, _label=label, **k):
            t0 = time.perf_counter()
            r = _fn(*a, **k)
            acc[_label] += time.perf_counter() - t0
            return r
        setattr(obj, meth, timed)


def bench_engine(model, fs: float, sim_s: float, repeat: int, ramp: bool, physics: str = "rig", sensors=None,
                 faults=None, speed_rpm: float = 3000.0, torque_n_m: float = 100.0):
    """(RTF, stage ms per simulated s, engine) of the best of `repeat` runs."""
    best = None
    for _ in range(repeat):
        speed0 = 0.0 if ramp else speed_rpm * RPM
        eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed0, initial_torque_n_m=torque_n_m,
                                           mesh_physics=physics, sensors=sensors(model, fs) if sensors else None))
        if faults:
            eng.set_faults(faults)
        block = int(fs * 0.1)
        eng.step(block)
        if ramp:
            eng.set_speed_command(6000 * RPM, ramp_s=sim_s)
        acc = dict.fromkeys([s[0] for s in STAGES], 0.0)
        _instrument(eng, acc)
        t0 = time.perf_counter()
        for _ in range(int(round(sim_s / 0.1))):
            eng.step(block)
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, acc, eng)
    wall, acc, eng = best
    acc["other"] = wall - sum(acc.values())
    return sim_s / wall, {k: 1e3 * v / sim_s for k, v in acc.items()}, eng


def bench_lsim(model, speed: float, repeat: int) -> float:
    """lsim of the full model (2n states) with the engine's inputs over 0.02 s at 50 kHz."""
    fs, n = 50_000.0, 1000
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed, sensors=(),
                                       mesh_physics="linear"))
    phi = np.empty((n, 3))
    w, acc = eng.drive.samples(0, n, phi)
    u = eng.inputs.build(w, acc, phi, 100.0, np.ones(n), np.empty((n, eng.reduced.n_inputs)))
    N = model.n_dof
    Minv = np.linalg.inv(model.M)
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-Minv @ model.K, -Minv @ (model.C + speed * model.G)]])
    B = np.vstack([np.zeros((N, u.shape[1])), Minv @ eng.reduced.B])
    C = np.eye(2 * N)[:N]
    t = np.arange(n) / fs
    best = np.inf
    for _ in range(max(1, repeat // 2)):
        t0 = time.perf_counter()
        scipy.signal.lsim((A, B, C, np.zeros((N, u.shape[1]))), u, t)
        best = min(best, time.perf_counter() - t0)
    return n / fs / best


COLD_START = """
import time; t0 = time.perf_counter()
from gear_rig.engine import Engine, EngineSettings, default_sensors
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.housing import rigid_housing
from gear_rig.resources import default_config_path
e = Engine(assemble(load_config(default_config_path())), EngineSettings(sample_rate_hz=50000.0,
           initial_speed_rad_s=314.0, initial_torque_n_m=100.0))
e.step(500)
print(time.perf_counter() - t0)
"""

NO_NUMBA = """
import time
from gear_rig.engine import Engine, EngineSettings, default_sensors
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.housing import rigid_housing
from gear_rig.resources import default_config_path
e = Engine(assemble(load_config(default_config_path())), EngineSettings(sample_rate_hz=20000.0,
           initial_speed_rad_s=314.0, initial_torque_n_m=100.0))
e.step(2000)
t0 = time.perf_counter(); e.step(2000); print(0.1 / (time.perf_counter() - t0))
"""


def _python(code: str, env: dict) -> float:
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def cold_starts(repeat: int) -> tuple[float, float]:
    """(seconds to the first block in a new process with the warm cache, with an empty cache)."""
    warm = min(_python(COLD_START, {}) for _ in range(repeat))
    with tempfile.TemporaryDirectory() as cache:
        cold = _python(COLD_START, {"NUMBA_CACHE_DIR": cache})
    return warm, cold


def grounded_sensors(model, fs):
    """The sensors of the rig before the housing (issue 10): the same channels, on the shaft nodes of a rigid
    housing, without the accelerometers' mounted resonance."""
    return tuple(dataclasses.replace(s, mounted_resonance_hz=None) for s in default_sensors(model, fs))


BEARING_DEFECTS = {"bearing_defects": [{"bearing": "b1a", "kind": "outer", "size_mm": 0.5},
                                       {"bearing": "b3b", "kind": "inner", "size_mm": 0.5}]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per run")
    ap.add_argument("--rates", type=float, nargs="+", default=[20.0, 50.0, 100.0], help="sample rates, kHz")
    args = ap.parse_args()
    cfg = load_config(default_config_path())
    model = assemble(cfg)
    grounded = assemble(rigid_housing(cfg))
    motor = assemble(load_config(Path(__file__).resolve().parent.parent / "config" / "motor_rig.yaml"))
    planetary = assemble(load_config(Path(__file__).resolve().parent.parent / "config" / "planetary_rig.yaml"))
    base = bench_lsim(model, 3000 * RPM, args.repeat)
    print(f"baseline: scipy.signal.lsim, full model ({2 * model.n_dof} states), 50 kHz: RTF {base:8.3f}")
    print(f"{'fs kHz':>7} {'case':>20} {'modes':>5} {'states':>6} {'chans':>5} {'RTF':>7} {'x lsim':>7} "
          f"{'cost/gnd':>8}   per-stage ms per simulated s")
    cases = (("grounded, contact", grounded, False, "rig", grounded_sensors, None),
             ("steady, linear", model, False, "linear", None, None),
             ("steady, contact", model, False, "rig", None, None),
             ("+2 bearing defects", model, False, "rig", None, BEARING_DEFECTS),
             ("motor drive, 2 enc.", motor, False, "rig", None, None),
             ("0-6000 rpm, contact", model, True, "rig", None, None))
    for fs in [1e3 * r for r in args.rates]:
        grounded_rtf = None
        for label, m, ramp, physics, sensors, faults in cases:
            rtf, stages, eng = bench_engine(m, fs, args.seconds, args.repeat, ramp, physics, sensors, faults)
            grounded_rtf = grounded_rtf or rtf
            st = "  ".join(f"{k} {v:5.1f}" for k, v in stages.items())
            extra = f"  ({eng._cache.built} speed-grid systems)" if ramp else ""
            print(f"{fs / 1e3:7.0f} {label:>20} {eng.n_modes:5d} {eng._sys.n_states:6d} {len(eng.channels):5d} "
                  f"{rtf:7.1f} {rtf / base:7.0f} {grounded_rtf / rtf:8.2f}   {st}{extra}")
        # issue 23: config/planetary_rig.yaml, 3 planets (7 contact meshes, the ring sensor's transfer path) at its
        # rated point, 1500 rpm and 4 kN m at the output
        rtf, stages, eng = bench_engine(planetary, fs, args.seconds, args.repeat, False, speed_rpm=1500.0,
                                        torque_n_m=4000.0)
        st = "  ".join(f"{k} {v:5.1f}" for k, v in stages.items())
        print(f"{fs / 1e3:7.0f} {'planetary, 3 planets':>20} {eng.n_modes:5d} {eng._sys.n_states:6d} "
              f"{len(eng.channels):5d} {rtf:7.1f} {rtf / base:7.0f} {grounded_rtf / rtf:8.2f}   {st}")
    slow = _python(NO_NUMBA, {"GEAR_RIG_NO_NUMBA": "1"})
    print(f"without numba (plain Python kernels), 20 kHz steady contact: RTF {slow:.3f}")
    warm, cold = cold_starts(args.repeat)
    print(f"cold start to the first block (new process, 50 kHz): {warm:.2f} s with a warm numba cache, "
          f"{cold:.2f} s with an empty one")


if __name__ == "__main__":
    main()

"""The figures of docs/variability.md: what the built-in CM gearbox (config/cm_rig.yaml) shows, healthy and with a
fault, from the engine directly (the same samples `gear-rig simulate` writes).

  .venv/bin/python scripts/unit_variability.py [--part tsa|onex|start|hunting|misalignment|numbering|all]
                                               [--fs 20000]

- tsa: healthy runs of one unit (instance 0) with run seeds 0..7 at 1500 and 3000 rpm, 200 and 800 N m: the RMS of
  an 8-revolution TSA of shaft1 (acc_b1a.x, revolutions 5-12) and its spread over the run seeds (coefficient of
  variation), the mean input speed, and whether the mesh force is the same between two run seeds;
- onex: healthy instances 0..5 at 3000 rpm, 200 N m: the 1x velocity (RMS, mm/s) on the housing at every bearing
  (largest of x, y) and the proximity probes' orbit (peak to peak, um) at b1a;
- start: the kurtosis of an untrimmed healthy record against the same record without its first 0.2 s, with the
  steady start (default) and with the start transient (`start_at_equilibrium=False`);
- hunting: a 2 mm spall on gear1 tooth 3: FM4 of shaft1's and shaft2's TSA (acc_b1a.x, 2 s), healthy and faulty, on
  the CM rig (22:47, 23:61) and on the paper's rig (23:46, 21:63);
- misalignment: the 2x velocity on the housing at b1a with the instance's healthy alignment and with coupling
  misalignment faults of 0.1, 0.3 and 0.6 mm parallel offset, at 200 and 800 N m;
- numbering: where a 2 mm spall on a tooth peaks in its shaft's TSA against where that tooth meshes.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from gear_rig.cm import angular_resample, fm4, kurtosis, tacho_pulse_times, tsa
from gear_rig.engine import Engine, EngineSettings, Faults
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config

ROOT = Path(__file__).resolve().parent.parent
RPM = 2 * math.pi / 60


def run(model, fs, seconds, rpm, torque, instance=0, seed=0, faults=None, **kw):
    e = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                                     instance_seed=instance, **kw), seed=seed)
    e.output_thread = False
    if faults:
        e.set_faults(Faults.from_dict(faults))
    data = e.step(int(round(fs * seconds))).data.copy()
    return {c.name: data[:, i] for i, c in enumerate(e.channels)}


def shaft_tsa(rec, fs, channel, ratio, first=0, revs=None, spr=512):
    pulses = tacho_pulse_times(rec["tacho"], fs)
    sig = angular_resample(rec[channel], fs, pulses, ratio=ratio, samples_per_rev=spr).revolutions()
    sig = sig[first:] if revs is None else sig[first:first + revs]
    return tsa(sig.ravel(), spr), len(sig)


def line_velocity_mm_s(x, fs, f, skip=0.25):
    """RMS velocity (mm/s) of the line at f (Hz) in an acceleration record (its last 1 - skip)."""
    n0 = int(len(x) * skip)
    t = np.arange(n0, len(x)) / fs
    amp = 2 * abs(np.mean(x[n0:] * np.exp(-2j * np.pi * f * t)))
    return amp / (2 * np.pi * f) / math.sqrt(2) * 1e3


def part_tsa(model, fs):
    for rpm in (1500, 3000):
        for torque in (200, 800):
            seconds = 14 / (rpm / 60) + 0.02
            values, speeds, forces = [], [], []
            for seed in range(8):
                rec = run(model, fs, seconds, rpm, torque, seed=seed)
                avg, _ = shaft_tsa(rec, fs, "acc_b1a.x", 1.0, first=5, revs=8)
                values.append(float(np.std(avg)))
                speeds.append(float(rec["shaft1.speed"].mean()))
                forces.append(rec["mesh12.force"][:200])
            v = np.array(values)
            same = all(np.array_equal(forces[0], f) for f in forces[1:])
            print(f"tsa  {rpm:5d} rpm {torque:4d} N m: 8-rev TSA RMS over 8 run seeds {v.mean():.3f} m/s^2, "
                  f"CV {100 * v.std(ddof=1) / v.mean():.1f} %, range {v.min():.3f}-{v.max():.3f}; mean speed "
                  f"{min(speeds) / RPM:.1f}-{max(speeds) / RPM:.1f} rpm; mesh force identical between seeds: {same}")


def part_onex(model, fs):
    f1 = 50.0
    for inst in range(6):
        rec = run(model, fs, 1.0, 3000, 200, instance=inst)
        v = {b.name: max(line_velocity_mm_s(rec[f"acc_{b.name}.{d}"], fs, f1) for d in "xy")
             for b in model.config.bearings}
        n0 = len(rec["time"]) // 4
        orbit = (np.ptp(rec["prox_b1a.x"][n0:]) * 1e6, np.ptp(rec["prox_b1a.y"][n0:]) * 1e6)
        print(f"onex instance {inst}: 1x velocity RMS on the housing (mm/s, larger of x, y) "
              + " ".join(f"{k} {x:.2f}" for k, x in v.items())
              + f"; probe b1a orbit {orbit[0]:.1f} x {orbit[1]:.1f} um p-p")


def part_start(model, fs):
    for label, kw in (("steady start", {}), ("start transient", {"start_at_equilibrium": False})):
        rec = run(model, fs, 1.0, 3000, 200, **kw)
        n0 = int(0.2 * fs)
        for ch in ("acc_b1a.x", "acc_b2a.y"):
            x = rec[ch]
            print(f"start {label:16s} {ch}: kurtosis untrimmed {kurtosis(x):.2f}, without the first 0.2 s "
                  f"{kurtosis(x[n0:]):.2f}; first 1 ms peak {np.abs(x[:int(fs / 1000)]).max():.2f} m/s^2, "
                  f"steady peak {np.abs(x[n0:]).max():.2f}")


def part_hunting(fs):
    faults = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": "spall", "size_mm": 2.0}]}
    for name in ("cm_rig.yaml", "three_shaft_rig.yaml"):
        model = assemble(load_config(ROOT / "config" / name))
        cfg = model.config
        ratio2 = abs(model.train.speed_ratio["shaft2"])
        teeth = {g.name: g.teeth for g in cfg.gears}
        out = []
        for label, f in (("healthy", None), ("spall", faults)):
            rec = run(model, fs, 2.0, 1500, 800, faults=f)
            a1, n1 = shaft_tsa(rec, fs, "acc_b1a.x", 1.0)
            a2, n2 = shaft_tsa(rec, fs, "acc_b1a.x", ratio2)
            out.append((label, fm4(a1, [teeth["gear1"]]), fm4(a2, [teeth["gear2"], teeth["gear3"]]), n1, n2))
        counts = f"{teeth['gear1']}:{teeth['gear2']}, {teeth['gear3']}:{teeth['gear4']}"
        print(f"hunting {cfg.name} ({counts}), 2 mm spall on gear1 tooth 3, 1500 rpm 800 N m: FM4 of shaft1's TSA "
              f"({out[0][3]} revs) {out[0][1]:.2f} -> {out[1][1]:.2f}, of shaft2's TSA ({out[0][4]} revs) "
              f"{out[0][2]:.2f} -> {out[1][2]:.2f}")


def part_misalignment(model, fs):
    for torque in (200, 800):
        row = []
        for par in (None, 0.1, 0.3, 0.6):
            f = None if par is None else {"coupling_misalignment": [{"parallel_mm": par}]}
            rec = run(model, fs, 1.0, 3000, torque, faults=f)
            row.append(max(line_velocity_mm_s(rec[f"acc_b1a.{d}"], fs, 100.0) for d in "xy"))
        print(f"misalignment {torque} N m, 3000 rpm: 2x velocity RMS at b1a (mm/s, larger of x, y): healthy "
              f"{row[0]:.3f}, parallel 0.1 / 0.3 / 0.6 mm {row[1]:.3f} / {row[2]:.3f} / {row[3]:.3f}")


def part_numbering(model, fs):
    """Where a 2 mm spall on tooth k peaks in its shaft's TSA against where tooth k meshes (revolutions after the
    first detected tacho pulse, one input turn in)."""
    from gear_rig.cm import difference_signal
    from gear_rig.model.geartrain import tooth_mesh_angles_rad
    cfg, spr = model.config, 1024
    for gear, teeth in (("gear1", (3, 14)), ("gear2", (5, 30))):
        shaft = cfg.gear(gear).shaft
        ratio = model.train.speed_ratio[shaft]
        orders = [g.teeth for g in cfg.gears if g.shaft == shaft]
        for tooth in teeth:
            f = {"tooth_defects": [{"gear": gear, "tooth": tooth, "kind": "spall", "size_mm": 2.0}]}
            rec = run(model, fs, 1.5, 1500, 800, faults=f)
            avg, _ = shaft_tsa(rec, fs, "acc_b1a.x", abs(ratio), spr=spr)
            d = difference_signal(avg, orders)
            energy = np.convolve(np.r_[d, d] ** 2, np.ones(16) / 16, mode="same")[spr // 2:spr // 2 + spr]
            peak = ((np.argmax(energy) + spr // 2) % spr) / spr
            angle = tooth_mesh_angles_rad(cfg, model.train, gear, tooth)["mesh12"] / (2 * math.pi)
            meshes = ((angle - ratio) if ratio > 0 else (ratio - angle)) % 1.0
            print(f"numbering {gear} tooth {tooth:2d} ({shaft}, {'ccw' if ratio > 0 else 'cw'}): meshes at "
                  f"{meshes:.3f} rev of the TSA, the spall's TSA peaks at {peak:.3f} rev")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="all",
                    choices=("tsa", "onex", "start", "hunting", "misalignment", "numbering", "all"))
    ap.add_argument("--fs", type=float, default=20_000.0)
    args = ap.parse_args()
    model = assemble(load_config(ROOT / "config" / "cm_rig.yaml"))
    parts = ("tsa", "onex", "start", "hunting", "misalignment", "numbering") if args.part == "all" else (args.part,)
    for part in parts:
        if part == "hunting":
            part_hunting(args.fs)
        else:
            globals()[f"part_{part}"](model, args.fs)


if __name__ == "__main__":
    main()

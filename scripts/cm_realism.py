"""Measures issue 21's "what it must show" on the engine of this branch and prints the figures (docs/cm.md quotes
them). Each item uses what the branch has: where a mechanism is missing (e.g. a drive that varies), the figure
shows it. All runs: the default rig unless --rig, 20 kHz, the x accelerometer on the shaft's first bearing, after
SKIP_S of settling; units are instances (instance seed) and their days (the Engine's run seed).

1. variability: healthy runs of one unit with different run seeds: the spread of the 8-revolution TSA RMS, and
   whether the mesh force and the shaft speed differ between run seeds;
2. own-unit AUC: FM4 on 8-revolution windows of a crack against the same unit's healthy runs (other run seeds):
   0.1 depth at 3000 rpm, 0.7 depth at 800 N m;
3. tooth-fault severity: FM4 and TSA change (RMS of the faulty minus the healthy TSA of the same unit and seeds,
   over the healthy TSA's RMS) over each fault's size series on gear1, at 1500 rpm and two loads;
4. healthy bearings: the broadband floor of the housing accelerometer (the median of its PSD per band) against the
   sensor's noise density, with and without the bearings' emission and the teeth's friction, and the
   varying-compliance lines at the ball-pass frequency Z x FTF of b1a (their height with the emission over
   without; the gear train's lines around them are the same in both runs);
5. bearing-defect difficulty: the four kinds at one size on b1a, by the envelope method after cepstral
   pre-whitening (kurtogram band of the whitened signal; the fault line's height over the envelope spectrum's
   median, faulty over healthy in the same band), over run seeds;
6. hunting teeth: a chip on gear1: FM4 on its own shaft and on shaft2 (this branch's rig, and a hunting-tooth
   variant 23:47, 21:62 built here when the rig has integer ratios);
7. 1x and orbits: the housing's 1x velocity (mm/s) at 3000 rpm and the probes' 1x orbit (um).

    .venv/bin/python scripts/cm_realism.py [--quick] [--rig FILE] [--only 3,5]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import signal

from gear_rig import cm
from gear_rig.dataset.scoring import auc
from gear_rig.engine import Engine, EngineSettings
from gear_rig.model.assembly import assemble
from gear_rig.model.bearings.kinematics import defect_frequencies
from gear_rig.model.config_load import load_config
from gear_rig.resources import default_config_path

RPM = 2 * math.pi / 60
FS = 20_000.0
SKIP_S = 0.2
SENSOR_NOISE = 5e-4       # m/s^2/sqrt(Hz): the default accelerometer's noise density
WINDOW_REVS = 8


class Bench:
    """Runs of one rig: `run(...)` -> {channel: samples after SKIP_S} for the channels asked."""

    def __init__(self, rig: Path):
        self.rig = rig
        self.model = assemble(load_config(rig))

    def run(self, rpm: float, torque: float, seconds: float, faults=None, instance: int = 0, seed: int = 0,
            channels=("acc_b1a.x",), **settings) -> dict:
        st = EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                            instance_seed=instance, **settings)
        eng = Engine(self.model, st, seed=seed)
        if faults:
            eng.set_faults(faults)
        block = eng.step(int((seconds + SKIP_S) * FS))
        names = [c.name for c in eng.channels]
        k0 = int(SKIP_S * FS)
        want = set(channels) | {"time", "tacho", "shaft1.speed"}
        return {c: block.data[k0:, names.index(c)].copy() for c in want if c in names}

    def revolutions(self, rec: dict, channel: str, shaft: str = "shaft1") -> np.ndarray:
        ratio = abs(self.model.train.speed_ratio[shaft] / self.model.train.speed_ratio["shaft1"])
        pulses = cm.tacho_pulse_times(rec["tacho"], FS, t0_s=float(rec["time"][0]))
        spr = cm.samples_per_rev_for(FS, ratio / float(np.median(np.diff(pulses))))
        return cm.angular_resample(rec[channel], FS, pulses, ratio=ratio, samples_per_rev=spr,
                                   t0_s=float(rec["time"][0])).revolutions()

    def orders(self, shaft: str) -> tuple[int, ...]:
        return tuple(g.teeth for g in self.model.config.gears if g.shaft == shaft)


def windows(revs: np.ndarray, orders, n: int = WINDOW_REVS) -> list[np.ndarray]:
    return [revs[j:j + n].mean(axis=0) for j in range(0, revs.shape[0] - n + 1, n)]


def _tooth(kind: str, size: float, gear: str = "gear1", tooth: int = 3) -> dict:
    key = "depth_fraction" if kind == "crack" else "size_mm"
    return {"tooth_defects": [{"gear": gear, "tooth": tooth, "kind": kind, key: size}]}


# -- 1 ---------------------------------------------------------------------------------------------------------------
def variability(b: Bench, quick: bool) -> None:
    seeds = range(3 if quick else 5)
    rms, forces, speeds = [], [], []
    for s in seeds:
        rec = b.run(3000, 800, 1.0 if quick else 2.0, seed=s, channels=("acc_b1a.x", "mesh12.force"))
        rms += [float(np.std(t)) for t in windows(b.revolutions(rec, "acc_b1a.x"), b.orders("shaft1"))]
        forces.append(rec["mesh12.force"])
        speeds.append(rec["shaft1.speed"])
    rms = np.array(rms)
    n = min(len(f) for f in forces)
    df = max(float(np.max(np.abs(forces[0][:n] - f[:n]))) for f in forces[1:])
    print(f"1. variability (3000 rpm, 800 N m, instance 0, run seeds {list(seeds)}): 8-rev TSA RMS of acc_b1a.x "
          f"{rms.mean():.3f} m/s^2, spread (std/mean) {100 * rms.std() / rms.mean():.2f} % over {rms.size} windows "
          f"(issue: 2-10 %); mesh12 force between run seeds differs by up to {df:.1f} N; shaft1 speed std within a "
          f"run {float(np.std(speeds[0])):.3g} rad/s")


# -- 2 ---------------------------------------------------------------------------------------------------------------
def own_unit_auc(b: Bench, quick: bool) -> None:
    seconds = 1.5 if quick else 3.0
    healthy_seeds, faulty_seeds = ((0, 1), (2,)) if quick else ((0, 1, 2), (3, 4))
    def fm4s(rpm, torque, faults, seeds):
        out = []
        for s in seeds:
            rec = b.run(rpm, torque, seconds, faults, seed=s)
            out += [cm.fm4(t, b.orders("shaft1")) for t in windows(b.revolutions(rec, "acc_b1a.x"), b.orders("shaft1"))]
        return out

    for depth, rpm, torque in ((0.1, 3000, 800), (0.1, 3000, 200), (0.7, 1500, 800), (0.7, 3000, 800)):
        h, f = fm4s(rpm, torque, None, healthy_seeds), fm4s(rpm, torque, _tooth("crack", depth), faulty_seeds)
        print(f"2. own-unit AUC of FM4, crack {depth} on gear1 at {rpm} rpm, {torque:.0f} N m: {auc(f, h):.3f} "
              f"({len(f)} faulty vs {len(h)} healthy 8-rev windows of instance 0, run seeds {faulty_seeds} vs "
              f"{healthy_seeds}; healthy FM4 {np.mean(h):.2f} +- {np.std(h):.2f}, faulty {np.mean(f):.2f})")


# -- 3 ---------------------------------------------------------------------------------------------------------------
SERIES = {"crack": (0.1, 0.3, 0.5, 0.7), "chip": (0.25, 0.5, 1.5, 4.0), "spall": (0.5, 1.5, 3.0)}


def severity(b: Bench, quick: bool) -> None:
    seconds = 1.2 if quick else 2.5
    for torque in (200.0, 800.0):
        rec = b.run(1500, torque, seconds)
        orders = b.orders("shaft1")
        revs_h = b.revolutions(rec, "acc_b1a.x")
        t_h = revs_h.mean(axis=0)
        fm4_h = [cm.fm4(t, orders) for t in windows(revs_h, orders)]
        var_h = float(np.mean([cm.residual_variance(t, orders) for t in windows(revs_h, orders)]))
        na4_h = np.mean([cm.na4(t, orders, reference_variance=var_h) for t in windows(revs_h, orders)])
        print(f"3. severity, gear1 tooth 3, 1500 rpm, {torque:.0f} N m (healthy FM4 {np.mean(fm4_h):.2f} +- "
              f"{np.std(fm4_h) / math.sqrt(len(fm4_h)):.2f}, NA4* {na4_h:.2f} on its own baseline):")
        for kind, sizes in SERIES.items():
            fm4, na4s, change = [], [], []
            for size in sizes:
                revs = b.revolutions(b.run(1500, torque, seconds, _tooth(kind, size)), "acc_b1a.x")
                t = revs.mean(axis=0)
                ws = windows(revs, orders)
                fm4.append(float(np.mean([cm.fm4(w, orders) for w in ws])))
                na4s.append(float(np.mean([cm.na4(w, orders, reference_variance=var_h) for w in ws])))
                change.append(100 * float(np.std(t - t_h) / np.std(t_h)))
            mono = [all(np.diff(v) > 0) for v in (fm4, na4s, change)]
            print(f"   {kind:5s} {'/'.join(f'{s:g}' for s in sizes):>16}: FM4 {' / '.join(f'{x:.2f}' for x in fm4)}"
                  f" (monotonic: {mono[0]}), NA4* {' / '.join(f'{x:.2f}' for x in na4s)} ({mono[1]}), TSA change "
                  f"{' / '.join(f'{x:.1f}' for x in change)} % ({mono[2]})")


# -- 4 ---------------------------------------------------------------------------------------------------------------
BANDS_HZ = ((200, 1000), (1000, 3000), (3000, 6000), (6000, 8000))


def _floor(x: np.ndarray) -> list[float]:
    """The broadband floor of x in BANDS_HZ: the square root of the median of its Welch PSD (the median steps over
    the gear lines and their sidebands), in units of the sensor's noise density."""
    f, p = signal.welch(x, FS, nperseg=8192)
    return [float(np.sqrt(np.median(p[(f > lo) & (f < hi)]))) / SENSOR_NOISE for lo, hi in BANDS_HZ]


def _line_heights(x: np.ndarray, f0: float) -> np.ndarray:
    """The amplitude spectrum's largest value within the ball-pass lines' slip band at f0 x 1..3 (the balls slip:
    the lines sit at or a little below Z x FTF)."""
    fa, a = cm.amplitude_spectrum(x, FS)
    return np.array([a[(fa > h * f0 * 0.985) & (fa < h * f0 * 1.002)].max() for h in (1, 2, 3)])


def healthy_bearings(b: Bench, quick: bool) -> None:
    """The same healthy run (unit, day, speed variation) with and without the bearings' emission and the teeth's
    friction: the broadband floor they add over the sensor's noise, and the ball-pass lines of b1a."""
    rpm, torque = 3000.0, 800.0
    seconds = 2.0 if quick else 4.0
    chans = ("acc_b1a.x", "acc_b1a.y")
    full = b.run(rpm, torque, seconds, channels=chans)
    ideal = b.run(rpm, torque, seconds, channels=chans, bearing_emission=False, mesh_friction=False)
    g = b.model.config.bearings[0].rolling_elements
    bpfo = defect_frequencies(g).bpfo * rpm / 60
    for ch in chans:
        on, off = _floor(full[ch]), _floor(ideal[ch])
        print(f"4. healthy bearings, {ch} at {rpm:.0f} rpm, {torque:.0f} N m: broadband floor / sensor noise in "
              f"{', '.join(f'{lo}-{hi} Hz' for lo, hi in BANDS_HZ)}: {' / '.join(f'{x:.2f}' for x in on)} "
              f"(without emission and friction {' / '.join(f'{x:.2f}' for x in off)}); b1a's ball pass (BPFO "
              f"{bpfo:.1f} Hz) x1..3 with the emission / without: "
              f"{' / '.join(f'{x:.1f}' for x in _line_heights(full[ch], bpfo) / _line_heights(ideal[ch], bpfo))}")


# -- 5 ---------------------------------------------------------------------------------------------------------------
def _envelope_line(w: np.ndarray, f0: float, band) -> float:
    fe, a = cm.envelope_spectrum(w, FS, band)
    half = [max(0.015 * h * f0, 1.5 * fe[1]) for h in (1, 2, 3)]        # the slip's spread, at least a bin
    peaks = [a[np.abs(fe - h * f0) <= half[h - 1]].max() for h in (1, 2, 3)]
    around = (fe > 0.3 * f0) & (fe < 3.5 * f0)
    for h in (1, 2, 3):
        around &= np.abs(fe - h * f0) > 2 * half[h - 1]
    return float(np.mean(peaks) / np.median(a[around]))


def bearing_difficulty(b: Bench, quick: bool, size_mm: float = 0.5) -> None:
    rpm, torque, seconds = 1500.0, 400.0, 2.0
    seeds = range(2 if quick else 4)
    g = b.model.config.bearings[0].rolling_elements
    fr = defect_frequencies(g)
    rate = {"outer": fr.bpfo, "inner": fr.bpfi, "ball": 2 * fr.bsf, "cage": fr.ftf}
    ratio = {k: [] for k in rate}
    for s in seeds:
        healthy = cm.cepstral_prewhitening(b.run(rpm, torque, seconds, seed=s, channels=("acc_b1a.y",))["acc_b1a.y"])
        for kind, r in rate.items():
            faults = {"bearing_defects": [{"bearing": "b1a", "kind": kind, "size_mm": size_mm}]}
            w = cm.cepstral_prewhitening(b.run(rpm, torque, seconds, faults, seed=s, channels=("acc_b1a.y",))[
                "acc_b1a.y"])
            lo, hi = cm.fast_kurtogram(w, FS, max_level=6).band_hz()
            band = (max(lo, 1.0), min(hi, FS / 2 - 1.0))
            f0 = r * rpm / 60
            ratio[kind].append(_envelope_line(w, f0, band) / _envelope_line(healthy, f0, band))
    order = sorted(ratio, key=lambda k: np.median(ratio[k]))
    print(f"5. bearing defects of {size_mm} mm on b1a, {rpm:.0f} rpm, {torque:.0f} N m, acc_b1a.y, CPW + kurtogram "
          f"band + squared envelope: the fault line's height over healthy (same band), median over run seeds "
          f"{list(seeds)}: " + ", ".join(f"{k} {np.median(ratio[k]):.2f} ({' '.join(f'{x:.1f}' for x in ratio[k])})"
                                         for k in rate) + f"; hardest first: {', '.join(order)}")


# -- 6 ---------------------------------------------------------------------------------------------------------------
def hunting(b: Bench, quick: bool) -> None:
    cfg = b.model.config
    teeth = {g.name: g.teeth for g in cfg.gears}
    rigs = [("this rig", b)]
    if math.gcd(teeth["gear1"], teeth["gear2"]) > 1 or math.gcd(teeth["gear3"], teeth["gear4"]) > 1:
        text = b.rig.read_text().replace("teeth: 46", "teeth: 47").replace("teeth: 63", "teeth: 62")
        path = Path(tempfile.mkdtemp()) / "hunting_rig.yaml"
        path.write_text(text)
        rigs.append(("23:47, 21:62", Bench(path)))
    for label, rb in rigs:
        out = []
        for faults in (None, _tooth("chip", 4.0)):
            rec = rb.run(3000, 800, 1.5 if quick else 3.0, faults, channels=("acc_b1a.x", "acc_b2a.x"))
            vals = []
            for shaft, ch in (("shaft1", "acc_b1a.x"), ("shaft2", "acc_b2a.x")):
                ws = windows(rb.revolutions(rec, ch, shaft), rb.orders(shaft))
                vals.append(float(np.mean([cm.fm4(t, rb.orders(shaft)) for t in ws])))
            out.append(vals)
        print(f"6. hunting teeth ({label}), 4 mm chip on gear1, 3000 rpm, 800 N m: FM4 on shaft1 {out[0][0]:.2f} -> "
              f"{out[1][0]:.2f}, on shaft2 {out[0][1]:.2f} -> {out[1][1]:.2f}")


# -- 7 ---------------------------------------------------------------------------------------------------------------
def one_x(b: Bench, quick: bool) -> None:
    rec = b.run(3000, 800, 1.0, channels=("acc_b1a.x", "acc_b1a.y", "prox_b1a.x", "prox_b1a.y"))
    f1 = 50.0
    vel, orbit = [], []
    for ch in ("acc_b1a.x", "acc_b1a.y"):
        f, a = cm.amplitude_spectrum(rec[ch], FS)
        vel.append(float(a[np.abs(f - f1) <= 0.02 * f1].max() / (2 * math.pi * f1)) * 1e3 / math.sqrt(2))
    for ch in ("prox_b1a.x", "prox_b1a.y"):
        f, a = cm.amplitude_spectrum(rec[ch], FS)
        orbit.append(float(a[np.abs(f - f1) <= 0.02 * f1].max()) * 1e6)   # the drive's speed varies: +-2 %
    print(f"7. 1x at 3000 rpm, 800 N m: housing velocity at b1a {vel[0]:.3f} / {vel[1]:.3f} mm/s RMS (x / y; "
          f"issue: 0.3-3), probe orbit at b1a {orbit[0]:.4f} / {orbit[1]:.4f} um (0-peak, x / y; issue: um-level)")


ITEMS = {1: variability, 2: own_unit_auc, 3: severity, 4: healthy_bearings, 5: bearing_difficulty, 6: hunting,
         7: one_x}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rig", type=Path, default=None, help="rig file (default: the built-in rig)")
    ap.add_argument("--quick", action="store_true", help="fewer and shorter runs")
    ap.add_argument("--only", default="", help="comma-separated item numbers (default: all)")
    args = ap.parse_args()
    bench = Bench(args.rig or default_config_path())
    items = [int(i) for i in args.only.split(",") if i] or sorted(ITEMS)
    for i in items:
        t0 = time.perf_counter()
        ITEMS[i](bench, args.quick)
        print(f"   ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

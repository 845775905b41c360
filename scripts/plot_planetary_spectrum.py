"""The ring sensor's spectrum of the example planetary rig around its mesh frequency, healthy and with a sun fault,
for the README and docs/planetary.md (docs/img/planetary_spectrum.png).

config/planetary_rig.yaml at 1500 rpm and 4 kN m at the output, 20 kHz, the accelerometer on the casing over the
ring (acc_ring_top, radial: y), 8 s (0.125 Hz lines), the ideal machine: perfect teeth, no variability, no bearing
emission, no tooth friction (at this light load, 2 um of mesh deflection, the example's ISO class 6 errors have lines
of their own at the sun's rate, and the day's speed variation and the bearings' floor cover the rest: together they
hide a chip; the script prints that case too). Top: around the mesh frequency f_m, with the planet-pass sidebands
f_m + 3k f_c marked (the planets mesh in phase: the orders a multiple of N = 3 carry them in a symmetric gearbox,
McFadden & Smith 1985, Inalpolat & Kahraman 2009; the example's casing and floating sun are not symmetric, so the
others are there too);
bottom: the same with a 3 mm chip across sun tooth 4 from t = 0, whose lines sit at f_m + j f_sf (+ k f_c),
f_sf = N f_m / Z_s (Feng & Zuo 2012). Prints the lines at f_m + k f_c (k = -6..6) and at f_m + j f_sf.
Run: .venv/bin/python scripts/plot_planetary_spectrum.py [--out docs/img] [--seconds 8]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gear_rig.engine import Engine, EngineSettings  # noqa: E402
from gear_rig.model.assembly import assemble  # noqa: E402
from gear_rig.model.config_load import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RPM = 2 * math.pi / 60
FS = 20_000.0
SUN_FAULT = {"tooth_defects": [{"gear": "stage1.sun", "tooth": 4, "kind": "chip", "size_mm": 3.0,
                                 "width_fraction": 1.0}]}


def ring_signal(model, seconds: float, faults=None, real: bool = False) -> np.ndarray:
    """The ring sensor after 0.5 s. real=False: the ideal machine (perfect teeth, no variability, no bearing
    emission, no tooth friction), where the fault's own lines show; real=True: the engine's defaults (ISO class 6
    teeth, the unit's and the day's draws, emission, friction), the same run seed for the healthy and faulty run."""
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=1500 * RPM, initial_torque_n_m=4000.0,
                                       instance_seed=0, tooth_errors=real, variability=real, bearing_emission=real,
                                       mesh_friction=real), seed=0)
    if faults:
        eng.set_faults(faults)
    names = [c.name for c in eng.channels]
    eng.step(int(0.5 * FS))            # past the start
    out = [eng.step(int(FS)).data[:, names.index("acc_ring_top.y")].copy() for _ in range(int(seconds))]
    return np.concatenate(out)


def spectrum(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = np.hanning(len(x))
    return np.fft.rfftfreq(len(x), 1 / FS), np.abs(np.fft.rfft((x - x.mean()) * w)) * 2.0 / w.sum()


def line(f, a, f0):
    i = int(round(f0 / (f[1] - f[0])))
    return float(a[i - 1:i + 2].max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args()
    model = assemble(load_config(ROOT / "config" / "planetary_rig.yaml"))
    fr = model.planetary[0].frequencies(1500 * RPM)
    fm, fc, fsf = fr.mesh_hz, fr.carrier_hz, fr.sun_fault_hz
    pinion_mesh = model.mesh_frequency_hz(0, 1500 * RPM)
    healthy, faulty = ring_signal(model, args.seconds), ring_signal(model, args.seconds, SUN_FAULT)
    fh, ah = spectrum(healthy)
    ff, af = spectrum(faulty)
    print(f"f_m {fm:.3f} Hz, f_c {fc:.4f} Hz, planet pass {fr.planet_pass_hz:.3f} Hz, sun fault {fsf:.3f} Hz")
    print("k (f_m + k f_c):   " + " ".join(f"{k:7d}" for k in range(-6, 7)))
    print("healthy [m/s^2]:   " + " ".join(f"{line(fh, ah, fm + k * fc):7.4f}" for k in range(-6, 7)))
    print("sun fault [m/s^2]: " + " ".join(f"{line(ff, af, fm + k * fc):7.4f}" for k in range(-6, 7)))
    print("j (f_m + j f_sf):  " + " ".join(f"{j:7d}" for j in (-2, -1, 1, 2)))
    print("healthy [m/s^2]:   " + " ".join(f"{line(fh, ah, fm + j * fsf):7.4f}" for j in (-2, -1, 1, 2)))
    print("sun fault [m/s^2]: " + " ".join(f"{line(ff, af, fm + j * fsf):7.4f}" for j in (-2, -1, 1, 2)))
    eh, ef = (spectrum(ring_signal(model, args.seconds, faults, real=True)) for faults in (None, SUN_FAULT))
    print("the real machine (tooth errors, variability, emission, friction), f_m + j f_sf, fault / healthy: "
          + " ".join(
        f"{line(*ef, fm + j * fsf) / line(*eh, fm + j * fsf):.2f}" for j in (-2, -1, 1, 2)))

    fig, axes = plt.subplots(2, 1, figsize=(10, 6.2), sharex=True, sharey=True)
    lo, hi = fm - 1.3 * fsf, fm + 1.3 * fsf
    for ax, (f, a, title) in zip(axes, ((fh, ah, "healthy"), (ff, af, "3 mm chip across a sun tooth")), strict=True):
        keep = (f > lo) & (f < hi)
        ax.semilogy(f[keep], a[keep], color="0.25", lw=0.7)
        for k in range(-40, 41):
            x = fm + k * fc
            if lo < x < hi and k % 3 == 0:
                ax.axvline(x, color="C0", lw=0.6, alpha=0.35)
        for j in (-1, 1):
            ax.axvline(fm + j * fsf, color="C3", lw=1.0, ls="--")
        ax.axvline(fm, color="C0", lw=1.2)
        for h in range(1, 8):       # the parallel pinion-wheel mesh's harmonics (23 teeth on the carrier) and theirs
            x = h * pinion_mesh
            if lo < x < hi:
                ax.axvline(x, color="C2", lw=1.0, ls=":")
                ax.annotate(f"pinion-wheel {h}x", (x, 0.5), xycoords=("data", "axes fraction"), fontsize=7,
                            color="C2", rotation=90, ha="right")
        ax.set_title(f"acc_ring_top.y, {title}", fontsize=10)
        ax.set_ylabel("amplitude [m/s$^2$]")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylim(1e-4, None)
    axes[1].set_xlabel(f"frequency [Hz]   (f_m = {fm:.1f} Hz solid; planet-pass sidebands f_m + 3k f_c blue, "
                       f"f_c = {fc:.3f} Hz; f_m +- f_sf red dashed, f_sf = {fsf:.2f} Hz)")
    fig.suptitle("config/planetary_rig.yaml, 1500 rpm, 4 kN m, the ideal machine: the casing over the ring, "
                 "8 s at 20 kHz", fontsize=11)
    fig.tight_layout()
    out = Path(args.out) / "planetary_spectrum.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

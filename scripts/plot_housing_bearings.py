"""Figures of the housing and the bearing defects for docs/bearing-defects.md, docs/sensors.md and the README
(docs/img/):
  bearing_spectra.png    housing accelerometer acc_b1a.y of the default rig at 1500 rpm, 200 N m: the spectrum of a
                         healthy run and of each localized defect on b1a (0.5 mm), with the kurtogram's band
  bearing_envelopes.png  the envelope spectra of that band, the defect frequencies from the bearing's geometry marked
  mounted_resonance.png  the accelerometer's mounted resonance at 100 kHz (28 kHz, Q 30) on the impacts of an
                         outer-race defect, against the same sensor without it
Run: .venv/bin/python scripts/plot_housing_bearings.py [--out docs/img]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import scipy.signal  # noqa: E402

from gear_rig.cm.kurtogram import fast_kurtogram  # noqa: E402
from gear_rig.cm.spectra import envelope_spectrum  # noqa: E402
from gear_rig.engine import Engine, EngineSettings, SensorSpec  # noqa: E402
from gear_rig.model.assembly import assemble  # noqa: E402
from gear_rig.model.bearings.kinematics import defect_frequencies  # noqa: E402
from gear_rig.model.config_load import load_config  # noqa: E402
from gear_rig.resources import PAPER_RIG, default_config_path  # noqa: E402

FS = 50_000.0
F_SHAFT = 25.0
KINDS = (None, "outer", "inner", "ball", "cage")


def _run(model, kind, seconds=4.0, fs=FS, sensors=None):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=2 * math.pi * F_SHAFT,
                                       initial_torque_n_m=200.0, sensors=sensors), seed=3)
    if kind:
        eng.set_faults({"bearing_defects": [{"bearing": "b1a", "kind": kind, "size_mm": 0.5}]})
    return eng.step(int(seconds * fs))


def spectra_and_envelopes(model, out: Path) -> None:
    geometry = next(b for b in model.config.bearings if b.name == "b1a").rolling_elements
    f = defect_frequencies(geometry)
    marks = {"outer": ("BPFO", f.bpfo), "inner": ("BPFI", f.bpfi), "ball": ("2 BSF", 2 * f.bsf),
             "cage": ("FTF", f.ftf)}
    runs = {k: _run(model, k).column("acc_b1a.y").copy() for k in KINDS}
    fig, axes = plt.subplots(len(KINDS), 1, figsize=(10, 11), sharex=True)
    fig2, axes2 = plt.subplots(len(KINDS), 1, figsize=(10, 11), sharex=True)
    for ax, ax2, kind in zip(axes, axes2, KINDS, strict=True):
        x = runs[kind]
        fr, p = scipy.signal.welch(x, fs=FS, nperseg=4096)
        k = fast_kurtogram(x, FS)
        lo, hi = k.band_hz()
        band = (max(lo, 50.0), min(hi, 0.49 * FS))
        ax.semilogy(fr / 1e3, p, lw=0.7)
        ax.axvspan(band[0] / 1e3, band[1] / 1e3, color="tab:orange", alpha=0.15)
        label = kind or "healthy"
        ax.set_title(f"{label}: acc_b1a.y PSD; kurtogram band {band[0]:.0f}-{band[1]:.0f} Hz, SK {k.best_kurtosis:.1f}",
                     fontsize=9)
        ax.set_ylabel("(m/s^2)^2/Hz")
        ref = kind or "outer"           # the healthy run's envelope in the outer-race defect's band
        rband = band if kind else (max(fast_kurtogram(runs[ref], FS).band_hz()[0], 50.0),
                                   min(fast_kurtogram(runs[ref], FS).band_hz()[1], 0.49 * FS))
        fe, ae = envelope_spectrum(x, FS, rband)
        sel = fe < 500
        ax2.plot(fe[sel], ae[sel], lw=0.7)
        name, rate = marks[ref]
        for h in (1, 2, 3):
            ax2.axvline(h * rate * F_SHAFT, color="tab:red", ls="--", lw=0.6)
        ax2.axvline(F_SHAFT, color="grey", ls=":", lw=0.6)
        ax2.set_title(f"{label}: envelope spectrum of {rband[0]:.0f}-{rband[1]:.0f} Hz; dashed: {name} "
                      f"= {rate * F_SHAFT:.2f} Hz and harmonics, dotted: 1x", fontsize=9)
        ax2.set_ylabel("(m/s^2)^2")
    axes[-1].set_xlabel("frequency [kHz]")
    axes2[-1].set_xlabel("frequency [Hz]")
    fig.suptitle("Default rig, 1500 rpm, 200 N m: housing accelerometer at b1a, a 0.5 mm defect on b1a", fontsize=10)
    fig2.suptitle("Envelope spectra (squared envelope) of the kurtogram's band", fontsize=10)
    for fg, name in ((fig, "bearing_spectra.png"), (fig2, "bearing_envelopes.png")):
        fg.tight_layout()
        fg.savefig(out / name, dpi=110)
        plt.close(fg)


def mounted_resonance(model, out: Path) -> None:
    fs = 100_000.0
    fig, ax = plt.subplots(figsize=(9, 3.8))
    for fn, label in ((28_000.0, "mounted resonance 28 kHz, Q 30"), (None, "no mounted resonance")):
        sensors = (SensorSpec("acc", "accelerometer", "b1a", "y", bandwidth_hz=40_000.0, mounted_resonance_hz=fn),)
        eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=2 * math.pi * F_SHAFT,
                                           initial_torque_n_m=200.0, sensors=sensors), seed=2)
        eng.set_faults({"bearing_defects": [{"bearing": "b1a", "kind": "outer", "size_mm": 0.5}]})
        x = eng.step(int(1.0 * fs)).column("acc.y")
        f, p = scipy.signal.welch(x, fs=fs, nperseg=4096)
        ax.semilogy(f / 1e3, p, lw=0.8, label=label)
    ax.set_xlabel("frequency [kHz]")
    ax.set_ylabel("(m/s^2)^2/Hz")
    ax.set_title("Housing accelerometer at b1a, 100 kHz, 40 kHz anti-alias, an outer-race defect's impacts", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "mounted_resonance.png", dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "img"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = assemble(load_config(default_config_path(PAPER_RIG)))
    spectra_and_envelopes(model, out)
    mounted_resonance(model, out)
    print(f"wrote bearing_spectra.png, bearing_envelopes.png, mounted_resonance.png to {out}")


if __name__ == "__main__":
    main()

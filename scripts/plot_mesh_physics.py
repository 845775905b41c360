"""Figures of the engine's mesh physics for docs/engine.md and the README (docs/img/):
  tvms.png                  time-varying mesh stiffness over two mesh cycles: the spur pair (single/double contact)
                            and the default rig's two helical meshes, ideal and with one gearbox's class-5 errors
  crack_spectra.png         mesh-force spectra around mesh12's GMF: healthy vs a 50 % root crack on gear1, with perfect
                            teeth and with class-5 tooth errors (same gearbox, same seeds)
  torque_step_separation.png  mesh force through a 300 -> 2 N m load step: the teeth separate (force exactly 0)
  spur_jump.png             the spur pair swept up and down through its mesh resonance at 20 N m: softening jumps
Run: .venv/bin/python scripts/plot_mesh_physics.py [--out docs/img]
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
from gear_rig.engine.mesh.tables import build_mesh_tables  # noqa: E402
from gear_rig.model.assembly import assemble  # noqa: E402
from gear_rig.model.config_load import load_config  # noqa: E402
from gear_rig.resources import PAPER_RIG, default_config_path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RPM = 2 * math.pi / 60


def tvms(out: Path) -> None:
    spur = assemble(load_config(ROOT / "config" / "spur_pair_rig.yaml"))
    rig = assemble(load_config(default_config_path(PAPER_RIG)))
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), sharey=False)
    theta = np.linspace(0.0, 2.0, 2000, endpoint=False)
    for ax, (model, mesh, title) in zip(axes, ((spur, 0, "spur pair 50/50 (eps_alpha 1.75)"),
                                               (rig, 0, "default rig mesh12 (helical, 23/46)"),
                                               (rig, 1, "default rig mesh34 (helical, 21/63)")), strict=True):
        for errors, style, label in ((False, "-", "ideal teeth"), (True, "--", "class-5 teeth, instance 0")):
            t = next(x for x in build_mesh_tables(model, EngineSettings(tooth_errors=errors)) if x.mesh == mesh)
            k, _ = t.pair_values(theta + 7.0)
            ax.plot(theta, k.sum(axis=1) / 1e6, style, label=f"{label}")
            if not errors:
                for lag in range(k.shape[1]):
                    ax.plot(theta, k[:, lag] / 1e6, ":", lw=0.8, color="0.6")
        ax.axhline(model.train.meshes[mesh].stiffness_n_per_m / 1e6, color="k", lw=0.6)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("mesh phase (base pitches)")
    axes[0].set_ylabel("stiffness (N/um)")
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle("Time-varying mesh stiffness (potential-energy tooth model; thin line: each tooth pair; "
                 "horizontal: the modal mesh stiffness = its mean)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "tvms.png", dpi=110)
    plt.close(fig)


def _run(model, fs, seconds, rpm, torque, faults=None, steps=(), **settings):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                                       **settings), seed=1)
    if faults:
        eng.set_faults(faults)
    eng.step(int(0.2 * fs))
    out, k = [], 0
    n = int(seconds * fs)
    for at, action in [*steps, (n, None)]:
        out.append(eng.step(at - k).data.copy())
        k = at
        if action is not None:
            action(eng)
    data = np.vstack(out)
    return {c.name: data[:, i] for i, c in enumerate(eng.channels)}


def crack_spectra(out: Path) -> None:
    model = assemble(load_config(default_config_path(PAPER_RIG)))
    fs, f1 = 20_000.0, 50.0
    gmf = 23 * f1
    crack = {"tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": "crack", "depth_fraction": 0.5}]}
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8), sharey=True)
    for ax, errors, title in ((axes[0], False, "perfect teeth"), (axes[1], True, "ISO class-5 teeth (instance 0)")):
        for faults, label, colour in ((None, "healthy", "C0"), (crack, "50 % root crack, gear1 tooth 3", "C3")):
            s = _run(model, fs, 4.0, 3000.0, 100.0, faults, tooth_errors=errors)
            x = s["mesh12.force"] - s["mesh12.force"].mean()
            w = np.hanning(len(x))
            f = np.fft.rfftfreq(len(x), 1 / fs)
            a = np.abs(np.fft.rfft(x * w)) * 2 / w.sum()
            sel = (f > gmf - 12 * f1) & (f < gmf + 12 * f1)
            ax.semilogy(f[sel], a[sel], color=colour, lw=0.8, label=label)
        ax.set_title(f"mesh12 force around GMF {gmf:g} Hz, 3000 rpm, 100 N m: {title}", fontsize=9)
        ax.set_xlabel("frequency (Hz); sidebands every 50 Hz (shaft 1)")
    axes[0].set_ylabel("amplitude (N)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "crack_spectra.png", dpi=110)
    plt.close(fig)


def torque_step(out: Path) -> None:
    model = assemble(load_config(default_config_path(PAPER_RIG)))
    fs = 50_000.0
    s = _run(model, fs, 0.3, 3000.0, 300.0, steps=[(int(0.1 * fs), lambda e: e.set_torque_command(2.0))])
    t = s["time"] - s["time"][0]
    fig, axes = plt.subplots(2, 1, figsize=(11, 5.5))
    for name in ("mesh12.force", "mesh34.force"):
        axes[0].plot(t, s[name], lw=0.6, label=name)
    axes[0].axvline(0.1, color="k", lw=0.6)
    axes[0].set_ylabel("tooth force (N)")
    axes[0].set_title("300 -> 2 N m load step at 0.1 s (3000 rpm): the lightly loaded teeth separate, the force "
                      "is 0 there and never tensile", fontsize=9)
    axes[0].legend(fontsize=8)
    sel = (t > 0.2) & (t < 0.23)
    axes[1].plot(t[sel] * 1e3, s["mesh12.force"][sel], lw=0.8)
    axes[1].set_xlabel("time (ms)")
    axes[1].set_ylabel("mesh12 force (N)")
    axes[1].set_title("after the step (zoom): contact, separation, impact", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "torque_step_separation.png", dpi=110)
    plt.close(fig)


def spur_jump(out: Path) -> None:
    model = assemble(load_config(ROOT / "config" / "spur_pair_rig.yaml"))
    fs = 25_000.0
    fig, ax = plt.subplots(figsize=(8, 4))
    for a, b, label, colour in ((1500.0, 3300.0, "sweep up", "C0"), (3300.0, 1500.0, "sweep down", "C3")):
        eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=a * RPM, initial_torque_n_m=20.0,
                                           tooth_errors=False, sensors=(), max_accel_rad_s2=1e4), seed=0)
        eng.step(int(0.1 * fs))
        eng.set_speed_command(b * RPM, ramp_s=4.0)
        d = eng.step(int(4.02 * fs)).data
        names = [c.name for c in eng.channels]
        win = 500
        n = len(d) // win
        g = d[:n * win, names.index("input.speed")].reshape(n, win).mean(axis=1) * 50 / (2 * math.pi)
        rms = d[:n * win, names.index("mesh.force")].reshape(n, win).std(axis=1)
        ax.plot(g, rms, color=colour, lw=1.0, label=label)
    ax.set_xlabel("mesh frequency (Hz)")
    ax.set_ylabel("dynamic tooth force, RMS (N)")
    ax.set_title("Spur pair at 20 N m through its mesh resonance (~2.2 kHz): softening jumps and hysteresis "
                 "(cf. Kahraman & Blankenship 1997)", fontsize=9)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "spur_jump.png", dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    out = Path(ap.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    for fn in (tvms, crack_spectra, torque_step, spur_jump):
        fn(out)
        print(f"wrote {out / (fn.__name__ + '.png')}")


if __name__ == "__main__":
    main()

"""The default rig's housing: its own modes, the rig's modes with it and with it rigid, and the 1x housing velocity
that ISO 21940-11 grade G6.3 unbalance gives (ISO 20816-1 expects about 1-3 mm/s RMS of a healthy machine).

    .venv/bin/python scripts/housing_calibration.py [RIG.yaml] [--rpm 3000] [--grade 6.3] [--sweep] [--plot PNG]

Frequency-domain forced response (gear_rig.analysis.response, direct solve), unbalance only; velocities are RMS,
per bearing housing point and direction, over the 1x lines of all shafts. docs/housing.md quotes its output.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import scipy.linalg

from gear_rig.analysis.balance import permissible_unbalance_kg_m, with_balance_grade
from gear_rig.analysis.modal import modal_analysis
from gear_rig.analysis.response import forced_response, point_velocity_rms_m_s
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.housing import rigid_housing
from gear_rig.model.housing.matrices import housing_matrices
from gear_rig.resources import PAPER_RIG, default_config_path

RPM = 2.0 * math.pi / 60.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=None)
    ap.add_argument("--rpm", type=float, default=3000.0, help="input-shaft speed of the check (default 3000)")
    ap.add_argument("--grade", type=float, default=6.3, help="ISO 21940-11 balance grade G, mm/s (default 6.3)")
    ap.add_argument("--sweep", action="store_true", help="also the level from 500 to 6000 rpm (same unbalance)")
    ap.add_argument("--plot", metavar="PNG", help="draw the sweep (implies --sweep) to this file")
    args = ap.parse_args()
    cfg = load_config(args.config or default_config_path(PAPER_RIG))
    h = housing_matrices(cfg.housing)
    if h is None:
        raise SystemExit(f"{cfg.name}: the housing is rigid; nothing to calibrate")
    w2 = scipy.linalg.eigh(h.K, h.M, eigvals_only=True)
    print(f"{cfg.name}: housing ({cfg.housing.kind}, {h.n_dof} DOF) alone on its mounts [Hz]:")
    print("  " + " ".join(f"{f:.1f}" for f in np.sqrt(w2) / (2 * math.pi)))
    model = assemble(cfg)
    with_h = modal_analysis(model, 0.0, 16)
    grounded = modal_analysis(assemble(rigid_housing(cfg)), 0.0, 8)
    print("rig with its housing, first 16 modes [Hz] (kind):")
    print("  " + " ".join(f"{f:.1f} ({k})" for f, k in zip(with_h.frequencies_hz, with_h.kinds, strict=True)))
    print("rig with the housing rigid, first 8 [Hz]: " + " ".join(f"{f:.1f}" for f in grounded.frequencies_hz))
    speed = args.rpm * RPM
    U = permissible_unbalance_kg_m(cfg, args.grade, speed)
    print(f"G{args.grade:g} at {args.rpm:g} rpm input: permissible residual unbalance per rotor (ISO 21940-11): "
          + ", ".join(f"{s} {u * 1e6:.1f} g mm" for s, u in U.items()))
    balanced = assemble(with_balance_grade(cfg, args.grade, speed))
    res = forced_response(balanced, [speed], "unbalance", "direct", mesh_eccentricity=False, parametric=False)
    print(f"1x housing velocity, RMS over the lines {', '.join(res.harmonic_names)} [mm/s], x y z:")
    worst = 0.0
    for b in cfg.bearings:
        v = point_velocity_rms_m_s(balanced, res, b.name)[0] * 1e3
        worst = max(worst, float(np.max(v[:2])))
        print(f"  {b.name} (point {b.housing_point}): {v[0]:.2f} {v[1]:.2f} {v[2]:.2f}")
    print(f"largest radial (x, y) level at the bearing points: {worst:.2f} mm/s RMS")
    if args.sweep or args.plot:
        rpm = np.arange(500.0, 6001.0, 250.0)
        res = forced_response(balanced, rpm * RPM, "unbalance", "direct", mesh_eccentricity=False, parametric=False)
        top = np.max([point_velocity_rms_m_s(balanced, res, b.name)[:, :2].max(axis=1) for b in cfg.bearings], axis=0)
        print("largest radial level vs input speed (unbalance fixed at the check speed's) [rpm: mm/s RMS]:")
        print("  " + " ".join(f"{r:.0f}: {v * 1e3:.2f}" for r, v in zip(rpm, top, strict=True)))
    if args.plot:
        _plot(args, cfg, balanced, speed, with_h.frequencies_hz[:6])


def _plot(args, cfg, balanced, speed, mount_hz) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm = np.linspace(500.0, 6000.0, 441)
    res = forced_response(balanced, rpm * RPM, "unbalance", "direct", mesh_eccentricity=False, parametric=False)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for b in cfg.bearings[:2]:
        v = point_velocity_rms_m_s(balanced, res, b.name) * 1e3
        ax.semilogy(rpm, v[:, 0], label=f"{b.name} x")
        ax.semilogy(rpm, v[:, 1], "--", label=f"{b.name} y")
    for f in mount_hz:   # input 1x (60 f rpm) and shaft2's 1x crossings of the mount modes
        ax.axvline(60.0 * f, color="0.8", lw=0.8)
    ax.axvline(args.rpm, color="k", lw=1.0, ls=":")
    ax.axhspan(1.0, 3.0, color="C2", alpha=0.12, label="1-3 mm/s (ISO 20816-1, healthy)")
    ax.set_xlabel("input-shaft speed [rpm]")
    ax.set_ylabel("1x velocity, RMS over the shafts' 1x lines [mm/s]")
    ax.set_title(f"{cfg.name}: housing velocity at bearing points, G{args.grade:g} unbalance set at {args.rpm:g} rpm\n"
                 "(grey: input 1x = a mode on the mounts)", fontsize=9)
    ax.set_ylim(1e-3, 20.0)
    ax.set_xlim(rpm[0], rpm[-1])
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()

"""The two forced-response comparisons with the seed paper for docs/validation.md (docs/img/), on the paper's rig
(config/three_shaft_rig.yaml, its housing as the file has it), 100-10000 rpm:
  response_te_vs_unbalance.png  dynamic mesh force from unbalance (and eccentricity) against that from the
                                transmission error (the contact meshes' own under 100 N m, ideal teeth), as the
                                seed's Figs. 7-8 compare them
  response_mesh_damping.png     the TE's mesh force with the mesh damping c12 / c34 replaced by 0, the paper's
                                3.1e2 / 4.14e2 N s/m and 10x and 100x those (the seed's Fig. 9)
Both are `gear_rig.analysis.response.forced_response` (method reduced; harmonic balance for the time-varying
meshes, as `gear-rig response`) drawn by `gear_rig.plots.response.mesh_force_figure`.
Run: .venv/bin/python scripts/plot_response_comparisons.py [--out docs/img] [--points 500]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gear_rig.analysis.response import forced_response
from gear_rig.analysis.studies import with_meshes
from gear_rig.cli.response import DEFAULT_TORQUE_N_M
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.plots.response import mesh_force_figure
from gear_rig.resources import PAPER_RIG, default_config_path

ROOT = Path(__file__).resolve().parent.parent
RPM_TO_RAD_S = np.pi / 30.0
# (c12, c34) in N s/m: none, the paper's Table 3 columns
DAMPING = ((0.0, 0.0), (3.1e2, 4.14e2), (3.1e3, 4.14e3), (3.1e4, 4.14e4))


def _force(model, rpm: np.ndarray, excitation: str) -> np.ndarray:
    res = forced_response(model, rpm * RPM_TO_RAD_S, excitation, load_torque_n_m=DEFAULT_TORQUE_N_M)
    return res.mesh_force_amplitude_n()


def te_vs_unbalance(cfg, rpm: np.ndarray, out: Path) -> None:
    model = assemble(cfg)
    names = [m.name for m in model.train.meshes]
    curves = {"unbalance": (rpm, _force(model, rpm, "unbalance")),
              f"TE ({DEFAULT_TORQUE_N_M:g} N m)": (rpm, _force(model, rpm, "te"))}
    for label, (_, f) in curves.items():
        print(f"{label}: peak " + ", ".join(f"{n} {f[:, k].max():.4g} N" for k, n in enumerate(names)))
    fig = mesh_force_figure(curves, names, "dynamic mesh force: unbalance vs transmission error")
    fig.savefig(out / "response_te_vs_unbalance.png", dpi=110)


def mesh_damping(cfg, rpm: np.ndarray, out: Path) -> None:
    curves = {}
    names = [m.name for m in cfg.meshes]
    for c12, c34 in DAMPING:
        f = _force(assemble(with_meshes(cfg, damping_n_s_per_m=[c12, c34])), rpm, "te")
        label = f"c = {c12:g} / {c34:g} N s/m"
        curves[label] = (rpm, f)
        print(f"{label}: TE peak " + ", ".join(f"{n} {f[:, k].max():.4g} N" for k, n in enumerate(names)))
    fig = mesh_force_figure(curves, names, "transmission-error mesh force versus mesh damping")
    fig.savefig(out / "response_mesh_damping.png", dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"))
    ap.add_argument("--points", type=int, default=500, help="speeds from 100 to 10000 rpm (default 500)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_config(default_config_path(PAPER_RIG))
    rpm = np.linspace(100.0, 10000.0, max(args.points, 2))
    te_vs_unbalance(cfg, rpm, out)
    mesh_damping(cfg, rpm, out)
    print(f"wrote response_te_vs_unbalance.png, response_mesh_damping.png to {out}")


if __name__ == "__main__":
    main()

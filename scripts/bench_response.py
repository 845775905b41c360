"""Time the forced response on the default rig, 500 speeds 100-10000 rpm, unbalance + TE at 100 N m, next to
baselines in the same run:
- the time-invariant solve (each mesh at its mean stiffness, parametric=False): reduced (the Ritz basis with
  static correction) against direct (batched numpy solves) and a naive scipy.linalg.solve per speed and harmonic;
- the harmonic balance of the contact meshes (the default for this rig): reduced (Ritz receptance, one
  state-space eigen-solution per speed) against direct (the full model at every line), the latter extrapolated
  from 20 speeds.

Run: .venv/bin/python scripts/bench_response.py  (OMP_NUM_THREADS=1 gives steadier numbers on a busy machine)
"""

import time

import numpy as np
import scipy.linalg

from gear_rig.analysis.response import _force_phasors, forced_response
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.excitation import harmonic_loads
from gear_rig.resources import PAPER_RIG, default_config_path


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * min(times)


def main():
    model = assemble(load_config(default_config_path(PAPER_RIG)))
    speeds = np.linspace(100.0, 10000.0, 500) * 2 * np.pi / 60
    loads = harmonic_loads(model, "both", 100.0)
    F = _force_phasors(model, speeds, loads)
    sub = speeds[::25]

    def naive():  # one scipy.linalg.solve per speed per harmonic, full model (20 speeds, scaled to 500)
        for i, om in enumerate(sub):
            for h, load in enumerate(loads):
                w = load.frequency_ratio * abs(om)
                Z = model.K - w**2 * model.M + 1j * w * (model.C + om * model.G)
                scipy.linalg.solve(Z, F[25 * i, h])

    lti = dict(load_torque_n_m=100.0, parametric=False)
    print(f"default rig, {model.n_dof} DOF, 500 speeds, unbalance + TE at 100 N m")
    print(f"time-invariant (mean mesh stiffness, {len(loads)} harmonics):")
    print(f"  naive (scipy.linalg.solve per speed per harmonic, extrapolated): {best_of(naive, 1) * 25:8.0f} ms")
    print(f"  reduced (Ritz basis with static correction):                    "
          f"{best_of(lambda: forced_response(model, speeds, 'both', 'reduced', **lti), 2):8.0f} ms")
    d = best_of(lambda: forced_response(model, sub, "both", "direct", **lti), 1) * 25
    print(f"  direct (batched numpy solve, extrapolated from 20 speeds):       {d:8.0f} ms")
    hb = forced_response(model, sub[:1], "both", "reduced", load_torque_n_m=100.0)
    print(f"harmonic balance of the contact meshes ({len(hb.harmonic_names)} lines, the default):")
    print(f"  reduced (Ritz receptance, modal per speed):                     "
          f"{best_of(lambda: forced_response(model, speeds, 'both', 'reduced', load_torque_n_m=100.0), 1):8.0f} ms")
    d = best_of(lambda: forced_response(model, sub, "both", "direct", load_torque_n_m=100.0), 1) * 25
    print(f"  direct (the full model at every line, extrapolated from 20):     {d:8.0f} ms")


if __name__ == "__main__":
    main()

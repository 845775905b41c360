"""Speed of the modal analyses on the default rig, next to a baseline in the same process.

Prints ms per analysis: reduced (QR damped, the default) vs the full 2n state-space solve (baseline),
a 50-speed Campbell diagram, and `gear-rig modal` from a cold process.
Run: .venv/bin/python scripts/bench_modal.py
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from gear_rig.analysis.campbell import campbell
from gear_rig.analysis.modal import modal_analysis
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.resources import PAPER_RIG, default_config_path


def best_ms(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * min(times)


def main() -> None:
    path = default_config_path(PAPER_RIG)
    t_load = best_ms(lambda: assemble(load_config(path)))
    model = assemble(load_config(path))
    speed = 10000 * 2 * np.pi / 60
    print(f"default rig: {model.n_dof} DOF")
    print(f"load + assemble                 {t_load:8.1f} ms")
    print(f"modal, reduced (QR damped)      {best_ms(lambda: modal_analysis(model, speed, 10)):8.1f} ms   (aim <= 50)")
    print(f"modal, full 2n state space      {best_ms(lambda: modal_analysis(model, speed, 10, 'full'), 3):8.1f} ms"
          "   (baseline)")
    speeds = np.linspace(0, 12000, 50) * 2 * np.pi / 60
    print(f"Campbell, 50 speeds (reduced)   {best_ms(lambda: campbell(model, speeds, 10), 3):8.1f} ms   (aim <= 1000)")
    print(f"Campbell, 50 speeds, full/speed {50 * best_ms(lambda: modal_analysis(model, speed, 16, 'full'), 1):8.1f} ms"
          "   (baseline estimate)")
    cold = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "gear_rig.cli", "modal", "--json"], check=True, capture_output=True)
        cold.append(time.perf_counter() - t0)
    print(f"gear-rig modal, cold process    {1e3 * min(cold):8.1f} ms   (aim <= 2000)")


if __name__ == "__main__":
    main()

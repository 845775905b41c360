"""``python -m gear_rig.engine.warm``: compile every engine kernel into numba's on-disk cache (see
gear_rig/engine/base/jit.py), so that no run pays the first compile. scripts/setup_env.sh runs it; a warm cache makes it
take about a second. Prints what it did and where the cache is; exit status 0 (also without numba: nothing to do).
"""

from __future__ import annotations

import os
import sys
import time


def warm(verbose: bool = True) -> float:
    """Run small engines through every kernel (contact meshes, linear meshes, sensors, ramps); seconds taken."""
    from gear_rig.engine.base import jit
    if not jit.HAVE_NUMBA:
        if verbose:
            print(f"gear_rig: numba not available ({jit.NUMBA_PROBLEM}); nothing to compile", file=sys.stderr)
        return 0.0
    import numpy as np

    from gear_rig.engine import Engine, EngineSettings
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    from gear_rig.resources import CM_RIG, PAPER_RIG, default_config_path

    t0 = time.perf_counter()
    # both built-in rigs: the CM gearbox's motor drive and the paper rig's ideal drive compile different kernels
    runs = [(assemble(load_config(default_config_path(rig))), physics) for rig, physics in
            ((CM_RIG, "rig"), (PAPER_RIG, "rig"), (PAPER_RIG, "linear"))]
    for model, physics in runs:
        eng = Engine(model, EngineSettings(sample_rate_hz=5_000.0, initial_speed_rad_s=200.0, initial_torque_n_m=50.0,
                                           mesh_physics=physics), seed=0)
        eng.step(700)
        eng.set_speed_command(260.0, ramp_s=0.05)
        eng.set_torque_command(20.0, ramp_s=0.02)
        block = eng.step(700)
        if not np.all(np.isfinite(block.data)):
            raise RuntimeError("warm-up run gave non-finite samples")
    # a channel selection (an odd number of product rows, a short chain)
    Engine(model, EngineSettings(sample_rate_hz=5_000.0, initial_speed_rad_s=200.0,
                                 channels=("acc_b1a.x", "prox_b1a.y", "gear1.z")), seed=0).step(700)
    seconds = time.perf_counter() - t0
    if verbose:
        where = os.environ.get("NUMBA_CACHE_DIR") or "next to the gear_rig sources"
        print(f"gear_rig: engine kernels compiled or loaded in {seconds:.1f} s (numba cache: {where})",
              file=sys.stderr)
    return seconds


if __name__ == "__main__":
    warm()

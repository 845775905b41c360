"""Cost of the drive's building blocks per sample (ns) and per simulated second at 50 kHz (ms), next to the engine's
own cost on the default rig in the same run: the PI controller step on a rigid inertia, torque ripple (3 orders),
the band-limited load fluctuation, and encoders (1/rev tacho; 1024 lines; 4096 lines with jitter and counter clock),
each through `IncrementalEncoder.step` and through per-sample `encoder_sample` calls from a compiled loop.
Best of `--repeat` runs (the machine may be shared). Run with OPENBLAS_NUM_THREADS=1 for a single-core figure.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from gear_rig.engine.base.jit import njit
from gear_rig.engine.drive import controller as ctl
from gear_rig.engine.drive import signals as ds
from gear_rig.engine.sensors import encoder_kernel as ek
from gear_rig.engine.sensors.encoders import IncrementalEncoder
from gear_rig.model.config import Encoder, TorqueHarmonic

FS = 50_000.0
SPEED = 300.0      # rad/s at the encoder


@njit
def _rigid_loop(p, s, n, fs, inertia, command, load, out):
    w = 0.0
    for k in range(n):
        u = ctl.controller_step(p, s, command, w)
        w += (u - load) / (inertia * fs)
        out[k] = w


@njit
def _ripple_loop(theta, orders, amps, phases, out):
    for k in range(theta.shape[0]):
        out[k] = ds.harmonic_torque(theta[k], orders, amps, phases)


@njit
def _per_sample(k0, phi, w, E, pf, ip, sf, si, queue, hist, log, pool, out):
    for i in range(phi.shape[0]):
        ek.encoder_sample(k0 + i, phi[i], w[i], E, pf, ip, sf, si, queue, hist, log, pool, out, i)


def _best(fn, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _encoder(lines, **kw) -> Encoder:
    return Encoder("enc", "shaft1:0", lines, "shaft1", 0, **kw)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds per measurement")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-engine", action="store_true", help="skip the engine reference figure")
    a = ap.parse_args()
    n = int(a.seconds * FS)
    t = np.arange(n) / FS
    phi, w = SPEED * t, np.full(n, SPEED)
    rows = []

    kp, ki = ctl.pi_gains(0.08, 8.0, 0.7)
    p = ctl.controller_params(kp, ki, 100.0, FS, 5e-4, 1000.0)
    out = np.empty(n)
    _rigid_loop(p, ctl.controller_state(), 10, FS, 0.08, 100.0, 5.0, out)
    rows.append(("PI controller step (+ rigid plant)",
                 _best(lambda: _rigid_loop(p, ctl.controller_state(), n, FS, 0.08, 100.0, 5.0, out), a.repeat)))
    arrays = ds.harmonic_arrays((TorqueHarmonic(8, 0.4), TorqueHarmonic(36, 0.1), TorqueHarmonic(72, 0.05)))
    _ripple_loop(phi[:10], *arrays, out)
    rows.append(("torque ripple, 3 orders", _best(lambda: _ripple_loop(phi, *arrays, out), a.repeat)))
    noise = ds.BandLimitedNoise(3.0, 40.0, FS, seed=1)

    def fluct():
        for k in range(0, n, 512):
            noise.samples(min(512, n - k))
    rows.append(("load fluctuation (blocks of 512)", _best(fluct, a.repeat)))

    encoders = (("tacho, 1 line", _encoder(1, index=False)), ("encoder, 1024 lines", _encoder(1024)),
                ("encoder, 4096 lines, jitter + clock", _encoder(4096, jitter_rms_s=2e-8, counter_clock_hz=8e7,
                                                                  speed_window_s=1e-3)))
    for label, spec in encoders:
        def by_step(spec=spec):
            enc = IncrementalEncoder(spec, FS)
            for k in range(0, n, 512):
                enc.step(phi[k:k + 512], w[k:k + 512])

        def by_sample(spec=spec):
            enc = IncrementalEncoder(spec, FS)
            enc.start(phi[0], w[0])
            res = np.empty((512, ek.N_OUT))
            for k in range(0, n, 512):
                enc.reserve(512, SPEED)
                _per_sample(k, phi[k:k + 512], w[k:k + 512], *enc.kernel_arrays(), res[:min(512, n - k)])
                enc.take_log()
        by_step()
        by_sample()
        rows.append((f"{label}: step, blocks of 512", _best(by_step, a.repeat)))
        rows.append((f"{label}: encoder_sample", _best(by_sample, a.repeat)))

    if not a.no_engine:
        from gear_rig.engine import Engine, EngineSettings
        from gear_rig.model.assembly import assemble
        from gear_rig.model.config_load import load_config
        from gear_rig.resources import PAPER_RIG, default_config_path
        model = assemble(load_config(default_config_path(PAPER_RIG)))
        eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=150.0, initial_torque_n_m=100.0))
        eng.step(512)

        def engine():
            for _ in range(0, n, 512):
                eng.step(512)
        rows.append(("engine, default rig and sensors (reference)", _best(engine, a.repeat)))

    print(f"{a.seconds:g} simulated s at {FS / 1e3:g} kHz, {SPEED:g} rad/s at the encoders, best of {a.repeat}")
    print(f"{'block':<58} {'ns/sample':>10} {'ms per sim s':>13}")
    for label, sec in rows:
        print(f"{label:<58} {sec / n * 1e9:10.1f} {sec / a.seconds * 1e3:13.2f}")


if __name__ == "__main__":
    main()

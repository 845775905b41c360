"""The engine's start state: the state before the first sample is the steady response to the inputs frozen at
sample 0 (speed, acceleration, load torque, faults): the static deflection under their constant part plus the
periodic steady state of unbalance, TE, defects and the meshes' linearised stiffness fluctuation at the current
speed (at standstill: the static deflection under the whole input). The contact meshes' feedback is linearised
about the static deflection, tooth errors included (`MeshContact.add_periodic_force`). Every input is a sum of
functions of one shaft angle each, so each shaft's part is a Fourier series sampled on a grid of STEADY_GRID angles
per revolution, and its response is the discrete system's harmonic response (`DiscreteSystem.harmonic_response`).
"""

from __future__ import annotations

import math

import numpy as np

STEADY_GRID = 2048      # angle samples per shaft revolution for the Fourier series of the start state


def steady_start(engine, speed: float, accel: float, phi: np.ndarray, direction: float, cols: np.ndarray,
                 torque: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(state z, feedback dF, the harmonics' per-sample factors mu, the published outputs' harmonic amplitudes y)
    of `engine`'s current system at the first sample (inputs on the active columns `cols`)."""
    ns, N = len(engine.shaft_names), STEADY_GRID
    ni = engine.reduced.n_inputs
    theta = 2 * math.pi * np.arange(N) / N
    order = np.fft.fftfreq(N, 1.0 / N)
    full = np.full(N, speed), np.full(N, accel), np.full(N, direction)
    parts, mus, dc = [], [np.ones(1)], np.zeros(ni)
    f_all = np.zeros((N, ni))
    for s in range(ns):
        ph = np.zeros((N, ns))
        ph[:, s] = theta
        f = engine.inputs.build(full[0], full[1], ph, torque, full[2], np.empty((N, len(cols))), cols)
        f_all[:] = 0.0
        f_all[:, cols] = f
        engine.contact.add_periodic_force(s, theta, torque, f_all, engine._fb_cols)
        c = np.fft.fft(f_all, axis=0) / N                      # f(theta) = sum_h c_h e^{i h theta}
        dc += c[0].real
        c = c[1:] * np.exp(1j * order[1:] * phi[s])[:, None]
        parts.append(c)
        mus.append(np.exp(1j * order[1:] * engine.drive.ratios[s] * speed * engine.dt))
    ph = np.zeros((1, ns))
    f0 = np.zeros((1, ni))
    f0[:, cols] = engine.inputs.build(full[0][:1], full[1][:1], ph, torque, full[2][:1],
                                      np.empty((1, len(cols))), cols)
    engine.contact.add_periodic_force(None, None, torque, f0, engine._fb_cols)
    dc -= (ns - 1) * f0[0]             # each shaft's grid held the others at angle 0 (the feedback columns hold
                                       # each shaft's own function only: f0 has none, their means add up)
    a = np.vstack([dc[None, :].astype(complex)] + parts)
    z, y = engine._sys.harmonic_response(np.concatenate(mus), a)
    return z, f0[0, engine._fb_cols].copy(), np.concatenate(mus), y


def harmonic_index(shaft: int, order: int) -> int:
    """The index, among `steady_start`'s harmonics (its mu), of a shaft's signed order (|order| < STEADY_GRID / 2)."""
    N = STEADY_GRID
    if not 0 < abs(order) < N // 2:
        raise ValueError(f"order must be nonzero with |order| < {N // 2}, got {order!r}")
    return 1 + shaft * (N - 1) + (order - 1 if order > 0 else N + order - 1)

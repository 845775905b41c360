"""The block's columns that are not rows of the output product: time, the shafts' speeds and angles, the tacho (the
drive's kinematics), the motor's and the load's torque (drive kind motor) and the encoders' channels (the rigid angle
plus the elastic twist rows of the product). Only the kept ones are written (gear_rig/engine/core/selection.py);
an encoder none of whose channels is kept is not stepped.
"""

from __future__ import annotations

import math

import numpy as np


def kinematic_columns(sel, data: np.ndarray, k: int, dt: float, speed: np.ndarray, ratios: np.ndarray,
                      phi: np.ndarray, tacho_shaft: int, pulses_per_rev: int) -> None:
    """time, the kept shaft speeds and angles and the tacho of samples k .. k + n into data[n, kept channels]."""
    n = len(speed)
    data[:, 0] = (k + np.arange(n)) * dt
    if sel.all_speeds:
        c = sel.speed_cols[0]
        np.multiply(speed[:, None], ratios[None, :], out=data[:, c:c + len(ratios)])
    elif len(sel.speed_shafts):
        data[:, sel.speed_cols] = speed[:, None] * ratios[sel.speed_shafts][None, :]
    if sel.all_angles:
        c = sel.angle_cols[0]
        data[:, c:c + phi.shape[1]] = phi
    elif len(sel.angle_shafts):
        data[:, sel.angle_cols] = phi[:, sel.angle_shafts]
    if sel.tacho_col >= 0:
        data[:, sel.tacho_col] = (np.mod(phi[:, tacho_shaft] * (pulses_per_rev / (2 * math.pi)), 1.0) < 0.5)


def drive_columns(sel, data: np.ndarray, drive, encoders, twist: np.ndarray | None, phi: np.ndarray,
                  speed: np.ndarray) -> None:
    """The kept motor and load torque (kind motor) and the kept encoders' channels of this block into data.
    encoders: every (IncrementalEncoder, shaft index) of the layout; twist [n, 2 x kept encoders]: their twist rows."""
    motor, load = sel.torque_cols
    if motor >= 0:
        data[:, motor] = drive.motor_torque
    if load >= 0:
        data[:, load] = drive.load_torque
    ratios = drive.ratios
    for j, (i, kernel_cols, cols) in enumerate(sel.encoders):
        enc, s = encoders[i]
        angle = phi[:, s] + twist[:, 2 * j]
        rate = speed * ratios[s] + twist[:, 2 * j + 1]
        block = enc.step(angle, rate)
        data[:, cols] = block.samples[:, kernel_cols]

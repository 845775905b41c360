"""The rigid-body motion of a `drive: {kind: motor}` rig: the train's rotation as a state, driven by the motor under
its digital speed controller against the load (docs/drive.md, "The drive in the engine").

Per engine sample k (period dt), with J the train's rigid inertia at the input shaft (every shaft, gear and disk,
the motor rotor and the load, reflected by the squared speed ratios: u_rb^T M u_rb) and g = |r_L| the load shaft's
speed ratio:
    set-point c_k       the speed command (a step or a linear ramp; the controller adds its own rate limit)
    motor torque        T_m,k = u_k + ripple(theta_in,k),  u_k = controller_step(c_k, measured speed) (one
                        controller period of computation delay, zero-order hold, torque limit and anti-windup:
                        gear_rig.engine.drive.controller), ripple over the rotor angle (= the input shaft's rigid angle)
    load torque         T_L,k = command_k + fluctuation_k + harmonics(theta_L,k)  (opposing the rotation)
    acceleration        alpha_k = (T_m,k - g T_L,k d_k) / J,  d_k the direction the load opposes: the sign of the
                        speed, turned only once the speed is DIRECTION_BAND_RAD_S the other way (a train held at
                        standstill under load keeps its load's direction, as a brake's holding torque would)
    speed, angle        w_{k+1} = w_k + alpha_k dt,  phi_{k+1} = phi_k + (w_k + w_{k+1}) dt / 2
(alpha is constant over a sample, so the angle is exact for it). The elastic structure sees this motion as today's
prescribed one: the engine's `accel` input alpha_k and `torque` input T_L,k d_k, which put T_m at the motor's DOF
and -sign(r_L) T_L at the load's (gear_rig.engine.core.reduction), and every angle-dependent input (unbalance, mesh
phase, tooth errors, bearing defects) follows the actual rigid angle.

The controller reads the rigid speed of the motor rotor (the rotation the loop controls). The torsional vibration
of the motor on its coupling reaches the encoders (gear_rig.engine.sensors.encoders, on rigid + elastic angle) and the
mesh, but not the controller's input: a model of a loop whose bandwidth lies well below the first torsional mode
(the condition under which its rigid-loop theory holds, docs/drive.md), which is the design rule of speed loops.

State (carried between calls, so any cut into blocks gives the same samples): w, the input angle increment since
the last anchor (anchors at multiples of ANCHOR_SAMPLES, where the wrapped shaft angles and mesh phases are
re-based), the controller state, the load fluctuation filter. Angles, phases and cos/sin per sample are computed
in the kernel from the anchored increments.
"""

from __future__ import annotations

import math

import numpy as np

from gear_rig.engine.base.jit import njit
from gear_rig.engine.drive.controller import controller_params, controller_state, controller_step, pi_gains
from gear_rig.engine.drive.kinematics import RESEED_SAMPLES, sincos_small
from gear_rig.engine.drive.signals import BandLimitedNoise, harmonic_arrays, harmonic_torque
from gear_rig.errors import ConfigError

ANCHOR_SAMPLES = 1 << 14
DIRECTION_BAND_RAD_S = 0.01     # the load's direction turns only once the speed is this far the other way
# carried state
S_W, S_DPHI, S_DIR, N_STATE = 0, 1, 2, 3


@njit(refcount=False)
def drive_run(k0, dt, inv_j, g, band, anchor, ratios, phi0, rates, theta0, periods, cp, cs, cmd, load_cmd, fluct,
              rip_o, rip_a, rip_p, lh_o, lh_a, lh_p, input_shaft, load_shaft, st, trig, out_w, out_acc, out_tm, out_tl,
              out_dir, out_phi, out_theta, out_cos, out_sin):
    """n = len(cmd) samples from index k0 (module docstring); phi0 [shafts], theta0 [phases] are the anchor's
    wrapped angles and phases, updated in place at anchors; st = (w, input angle since the anchor, the direction d
    the load opposes: it turns only when the speed is more than `band` the other way, so a train held at standstill
    under load does not see the load flip sign every sample); trig[shaft] =
    (angle, cos, sin) of the last sample: cos / sin follow a rotation recurrence on the angle increments, exact at
    multiples of RESEED_SAMPLES (as gear_rig.engine.drive.kinematics.kinematics)."""
    n = cmd.shape[0]
    two_pi = 2.0 * math.pi
    ns = ratios.shape[0]
    nph = rates.shape[0]
    w = st[0]
    dphi = st[1]
    sgn = st[2]
    for k in range(n):
        if (k0 + k) % anchor == 0 and dphi != 0.0:
            for s in range(ns):
                x = phi0[s] + ratios[s] * dphi
                phi0[s] = x - math.floor(x / two_pi) * two_pi
            for j in range(nph):
                x = theta0[j] + rates[j] * dphi
                theta0[j] = x - math.floor(x / periods[j]) * periods[j]
            dphi = 0.0
        for s in range(ns):
            x = phi0[s] + ratios[s] * dphi
            a = x - math.floor(x / two_pi) * two_pi
            if a >= two_pi:
                a -= two_pi
            out_phi[k, s] = a
            last = trig[s, 0]
            if (k0 + k) % RESEED_SAMPLES == 0 or math.isnan(last):
                c = math.cos(a)
                sn = math.sin(a)
            else:
                d = a - last
                if d > math.pi:
                    d -= two_pi
                elif d < -math.pi:
                    d += two_pi
                if abs(d) < 0.3:
                    cd, sd = sincos_small(d)
                else:
                    cd, sd = math.cos(d), math.sin(d)
                c0 = trig[s, 1]
                s0 = trig[s, 2]
                c, sn = c0 * cd - s0 * sd, s0 * cd + c0 * sd
            trig[s, 0] = a
            trig[s, 1] = c
            trig[s, 2] = sn
            out_cos[k, s] = c
            out_sin[k, s] = sn
        for j in range(nph):
            x = theta0[j] + rates[j] * dphi
            p = periods[j]
            a = x - math.floor(x / p) * p
            if a >= p:
                a -= p
            out_theta[k, j] = a
        u = controller_step(cp, cs, cmd[k], w)
        tm = u + harmonic_torque(out_phi[k, input_shaft], rip_o, rip_a, rip_p)
        tl = load_cmd[k] + fluct[k] + harmonic_torque(out_phi[k, load_shaft], lh_o, lh_a, lh_p)
        if w * sgn < -band:
            sgn = -sgn
        acc = (tm - g * tl * sgn) * inv_j
        out_w[k] = w
        out_acc[k] = acc
        out_tm[k] = tm
        out_tl[k] = tl
        out_dir[k] = sgn
        w_next = w + acc * dt
        dphi += 0.5 * (w + w_next) * dt
        w = w_next
    st[0] = w
    st[1] = dphi
    st[2] = sgn


class ControlledDrive:
    """The `kind: motor` drive with the interface of `gear_rig.engine.drive.ideal.Drive` (speed, acceleration, wrapped
    shaft angles and mesh phases per sample), plus the motor and load torques of the last block (`motor_torque`,
    `load_torque`, N m). inertia_kg_m2: J at the input shaft; load_ratio: the load shaft's speed ratio; load_shaft:
    its index among `ratios`; speed_rad_s: the speed at the first sample; command_rad_s: the speed command then (None:
    speed_rad_s; the set point is the command times `setpoint_factor` when that is set)."""

    def __init__(self, drive_cfg, ratios, sample_rate_hz: float, inertia_kg_m2: float, load_ratio: float,
                 load_shaft: int, speed_rad_s: float = 0.0, load_torque_n_m: float = 0.0, direction: float = 1.0,
                 seed=0, phase_rates=(), phase_periods=(), phase_offsets=(), input_shaft: int = 0,
                 command_rad_s: float | None = None):
        ctl = drive_cfg.controller
        if ctl.encoder is not None:
            raise ConfigError(f"drive.controller.encoder {ctl.encoder!r}: the engine's speed loop reads the motor "
                              "rotor's speed (an encoder in the loop is not modelled yet); remove the key")
        self.ratios = np.asarray(ratios, dtype=float)
        self.fs = float(sample_rate_hz)
        self.dt = 1.0 / self.fs
        self.inertia_kg_m2 = float(inertia_kg_m2)
        self.g = abs(float(load_ratio))
        self.load_shaft = int(load_shaft)
        self.input_shaft = int(input_shaft)
        self.dir0 = float(direction)
        if ctl.proportional_gain_n_m_s_per_rad is not None:
            kp, ki = ctl.proportional_gain_n_m_s_per_rad, ctl.integral_gain_n_m_per_rad or 0.0
        else:
            kp, ki = pi_gains(self.inertia_kg_m2, ctl.bandwidth_hz, ctl.damping_ratio)
        self.kp, self.ki = kp, ki
        self.params = controller_params(kp, ki, ctl.torque_limit_n_m, self.fs, ctl.speed_filter_time_constant_s,
                                        ctl.rate_limit_rad_s2, ctl.sample_divisor)
        steady = self.g * load_torque_n_m * (math.copysign(1.0, speed_rad_s) if speed_rad_s else self.dir0)
        self.cstate = controller_state(speed_rad_s, steady)
        motor, load = drive_cfg.motor, drive_cfg.load
        self.ripple = harmonic_arrays(motor.ripple)
        self.load_terms = harmonic_arrays(load.harmonics if load is not None else ())
        self.noise = None
        if load is not None and load.fluctuation_rms_n_m > 0:
            seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed, spawn_key=(12,))
            self.noise = BandLimitedNoise(load.fluctuation_rms_n_m, load.fluctuation_bandwidth_hz, self.fs, seq,
                                          what="drive.load.fluctuation")
        self.phase_rates = np.asarray(phase_rates, dtype=float)
        self.phase_periods = np.asarray(phase_periods, dtype=float)
        self.phi0 = np.zeros(len(self.ratios))
        self.theta0 = np.mod(np.asarray(phase_offsets, dtype=float), self.phase_periods) if len(phase_rates) \
            else np.zeros(0)
        self.st = np.array([float(speed_rad_s), 0.0, math.copysign(1.0, speed_rad_s) if speed_rad_s else self.dir0])
        command = float(speed_rad_s if command_rad_s is None else command_rad_s)   # the set point's command
        self.command = command
        self._cmd = (0, command, command, 0)      # (k0, from, to, samples)
        self.index = 0
        self.motor_torque = np.zeros(0)
        self.load_torque = np.zeros(0)
        self.direction = np.zeros(0)
        self._last_acc = 0.0
        self._trig = np.full((len(self.ratios), 3), np.nan)
        self.setpoint_factor = None     # callable(start, n) -> the set point over the command per sample, or None

    # -- commands -----------------------------------------------------------------------------------------------
    def command_at(self, index: int) -> float:
        k0, a, b, m = self._cmd
        if m == 0 or index >= k0 + m:
            return b
        return a + (b - a) * max(index - k0, 0) / m

    def set_command(self, index: int, speed_rad_s: float, ramp_s: float = 0.0) -> None:
        """From sample `index` on the set-point is speed_rad_s, reached by a linear ramp over ramp_s (0: a step)."""
        self._cmd = (index, self.command_at(index), float(speed_rad_s), round(ramp_s * self.fs) if ramp_s > 0 else 0)
        self.command = float(speed_rad_s)

    # -- state ----------------------------------------------------------------------------------------------------
    def _angles_now(self):
        dphi = self.st[1]
        return (np.mod(self.phi0 + self.ratios * dphi, 2 * math.pi),
                np.mod(self.theta0 + self.phase_rates * dphi, self.phase_periods) if len(self.phase_rates)
                else np.zeros(0))

    def state(self, index: int) -> tuple[float, float, np.ndarray]:
        """(speed, acceleration of the last sample, wrapped shaft angles) at the next sample (`index` must be it)."""
        if index != self.index:
            raise ValueError(f"the controlled drive is at sample {self.index}, not {index}")
        return float(self.st[0]), self._last_acc, self._angles_now()[0]

    def phases(self, index: int) -> np.ndarray:
        return self._angles_now()[1]

    def samples(self, start: int, n: int, out_phi: np.ndarray, out_theta: np.ndarray | None = None,
                out_cos: np.ndarray | None = None, out_sin: np.ndarray | None = None, load_torque=None):
        """(speed[n], accel[n]) of the input shaft for samples start .. start + n - 1 (consecutive calls only),
        angles, phases and cos / sin like `Drive.samples`; load_torque[n]: the load command per sample (N m).
        The actual motor and load torques are left in `motor_torque` and `load_torque`."""
        if start != self.index:
            raise ValueError(f"the controlled drive is at sample {self.index}, got {start}")
        if self._cmd[3]:
            k0, a, b, m = self._cmd
            cmd = a + (b - a) * np.clip((np.arange(start, start + n) - k0) / m, 0.0, 1.0)
        else:
            cmd = np.full(n, self._cmd[2])
        if self.setpoint_factor is not None:     # the set point the run holds (gear_rig/engine/core/unit.py)
            cmd = cmd * self.setpoint_factor(start, n)
        load_cmd = np.zeros(n) if load_torque is None else np.ascontiguousarray(load_torque, dtype=float)
        fluct = self.noise.samples(n) if self.noise is not None else np.zeros(n)
        w, acc, tm, tl, dirs = (np.empty(n) for _ in range(5))
        theta = out_theta if out_theta is not None else np.empty((n, 0))
        cos = out_cos if out_cos is not None else np.empty((n, len(self.ratios)))
        sin = out_sin if out_sin is not None else np.empty((n, len(self.ratios)))
        nph = theta.shape[1]
        drive_run(start, self.dt, 1.0 / self.inertia_kg_m2, self.g, DIRECTION_BAND_RAD_S, ANCHOR_SAMPLES,
                  self.ratios, self.phi0, self.phase_rates[:nph], self.theta0[:nph], self.phase_periods[:nph],
                  self.params, self.cstate, cmd, load_cmd, fluct, *self.ripple, *self.load_terms, self.input_shaft,
                  self.load_shaft, self.st, self._trig, w, acc, tm, tl, dirs, out_phi, theta, cos, sin)
        self.index = start + n
        self.motor_torque, self.load_torque, self.direction = tm, tl, dirs
        self._last_acc = float(acc[-1]) if n else self._last_acc
        return w, acc

"""The controlled drive in the engine (drive kind motor): the speed loop against its linear theory, torque ripple
as a speed line of the drive's torsional response, load fluctuation, encoders on the rigid-plus-elastic angle,
order tracking by an encoder through a fluctuating run-up; and the ideal drive unchanged."""

import copy
import math

import numpy as np
import pytest
import yaml

from gear_rig.cm.order import angular_resample
from gear_rig.cm.spectra import order_spectrum
from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.core.reduction import rigid_inertia_kg_m2, rigid_rotation, torque_dofs
from gear_rig.engine.drive.controller import discrete_prediction, speed_per_torque
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import parse_config

from rigs import DEFAULT_RIG

FS = 20_000.0
MOTOR = {"rotor_inertia_kg_m2": 0.04, "coupling_stiffness_n_m_per_rad": 3.0e4, "coupling_damping_n_m_s_per_rad": 2.0}
LOAD = {"inertia_kg_m2": 0.2, "coupling_stiffness_n_m_per_rad": 5.0e4}
CONTROLLER = {"bandwidth_hz": 6.0, "damping_ratio": 0.8, "torque_limit_n_m": 400.0}


def _rig(motor=None, load=None, controller=None, encoders=(), kind="motor"):
    d = yaml.safe_load(DEFAULT_RIG.read_text())
    d["drive"]["kind"] = kind
    if kind == "motor":
        d["drive"]["motor"] = copy.deepcopy(motor or MOTOR)
        d["drive"]["load"] = copy.deepcopy(load or LOAD)
        d["drive"]["controller"] = copy.deepcopy(controller or CONTROLLER)
    if encoders:
        d["drive"]["encoders"] = list(encoders)
    return assemble(parse_config(yaml.safe_dump(d)))


def _engine(model, speed=150.0, torque=100.0, fs=FS, seed=1, **kw):
    return Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed, initial_torque_n_m=torque,
                                        sensors=(), **kw), seed=seed)


def _low_pass(x, corner_hz=60.0):
    """Zero-phase low-pass below the drive's torsional modes (the load on its coupling at ~100 Hz rings on top of
    the loop's response) and well above the 6 Hz loop."""
    import scipy.signal
    return scipy.signal.sosfiltfilt(scipy.signal.butter(4, corner_hz, fs=FS, output="sos"), x)


def _ramped(model, n=3000):
    eng = _engine(model)
    eng.set_speed_command(200.0, ramp_s=0.05)
    return eng, eng.step(n)


def test_an_explicit_ideal_drive_is_the_drive_of_before_bit_for_bit():
    """`drive: {kind: ideal}` gives the matrices and the samples of a rig file without a drive kind, bit for bit:
    the two models are equal, so the engine runs the same arithmetic twice."""
    ideal = _rig(kind="ideal")
    plain = assemble(parse_config(DEFAULT_RIG.read_text()))
    for name in ("M", "K", "C", "G"):
        assert np.array_equal(getattr(ideal, name), getattr(plain, name)), name
    (_, da), (_, db) = _ramped(ideal), _ramped(plain)
    assert [c.name for c in da.channels] == [c.name for c in db.channels]
    assert np.array_equal(da.data, db.data)


def test_encoders_only_add_channels_to_the_ideal_drive():
    """An encoder adds output rows, so the engine's output and feed-through matrices are products of another
    shape, which BLAS may sum in another order (it does on AMD EPYC's OpenBLAS kernels): the shared channels then
    agree to the rounding of that arithmetic, not bit for bit.

    Tolerance from the problem's conditioning: each entry of the output and feed-through matrices is a sum over
    the n reduced states, so the two paths differ by at most ~n eps relative (Higham, Accuracy and Stability of
    Numerical Algorithms, 2nd ed., sec. 3.1); the mesh force feeds that difference back into the state, where the
    least damped mode amplifies a forcing perturbation by at most its quality factor Q = 1 / (2 zeta_min). Each
    physical quantity (metres, newtons, ...) is compared against its largest value in the block: 10 n eps Q, the
    10 a safety margin. A changed model or output (a real difference) is many orders of magnitude above it."""
    from gear_rig.analysis.modal import modal_analysis

    ideal = _rig(kind="ideal", encoders=[{"name": "enc", "location": "shaft1:0", "lines_per_rev": 256}])
    plain = assemble(parse_config(DEFAULT_RIG.read_text()))
    (ea, da), (_, db) = _ramped(ideal), _ramped(plain)
    names = [c.name for c in db.channels]
    assert [c.name for c in da.channels][:len(names)] == names
    assert all(c.name.startswith("enc.") for c in da.channels[len(names):])
    zeta = modal_analysis(plain, 150.0, n_modes=None).damping_ratios
    n_states = 2 * ea.n_modes    # modal displacements and velocities
    tol = 10 * n_states * np.finfo(float).eps / (2 * zeta.min())
    shared = da.data[:, :len(names)]
    units = [c.unit for c in db.channels]
    for unit in dict.fromkeys(units):
        cols = [i for i, u in enumerate(units) if u == unit]
        scale = np.max(np.abs(db.data[:, cols]))
        assert np.max(np.abs(shared[:, cols] - db.data[:, cols])) <= tol * scale, unit


def test_a_speed_step_rises_and_overshoots_as_the_loop_theory_predicts():
    """Set-point step 150 -> 160 rad/s, no ripple or fluctuation: rise time and overshoot of the measured speed
    (a 4096-line encoder on the motor: rigid rotation, twist on the coupling, M/T estimate; low-passed below the
    drive modes) against the sampled loop's prediction for the train's rigid inertia (motor and load included),
    within 5 %."""
    model = _rig(encoders=[{"name": "enc", "location": "motor", "lines_per_rev": 4096, "speed_window_s": 1e-3}])
    eng = _engine(model)
    eng.step(int(0.2 * FS))
    eng.set_speed_command(160.0)
    blk = eng.step(int(1.0 * FS))
    t = blk.column("time") - blk.column("time")[0]
    y = (_low_pass(blk.column("enc.speed")) - 150.0) / 10.0
    J = rigid_inertia_kg_m2(model)
    pred = discrete_prediction(J, eng.drive.params, FS, duration_s=1.0)
    rise = t[np.argmax(y >= 0.9)] - t[np.argmax(y >= 0.1)]
    assert rise == pytest.approx(pred.rise_time_s, rel=0.05)
    assert y.max() - 1.0 == pytest.approx(pred.overshoot, rel=0.05)
    assert np.mean(y[-2000:]) == pytest.approx(1.0, abs=0.002)


def test_a_load_step_dips_the_speed_as_the_linear_loop_predicts():
    """Load torque 100 -> 160 N m at the output: the input speed dips by g x 60 N m x the loop's dip per N m
    (g = |r_L|, the load's lever at the input) within 10 %, and recovers."""
    model = _rig(encoders=[{"name": "enc", "location": "motor", "lines_per_rev": 4096, "speed_window_s": 1e-3}])
    eng = _engine(model)
    eng.step(int(0.2 * FS))
    eng.set_torque_command(160.0)
    blk = eng.step(int(1.0 * FS))
    w = _low_pass(blk.column("enc.speed"))
    pred = discrete_prediction(rigid_inertia_kg_m2(model), eng.drive.params, FS, duration_s=1.0)
    dip = 150.0 - w.min()
    assert dip == pytest.approx(eng.drive.g * 60.0 * pred.load_dip_rad_s_per_n_m, rel=0.10)
    assert np.mean(w[-2000:]) == pytest.approx(150.0, abs=0.05)
    assert np.mean(blk.column("motor.torque")[-2000:]) == pytest.approx(eng.drive.g * 160.0, rel=0.01)


def test_torque_ripple_shows_as_a_speed_line_of_the_drives_torsional_response():
    """Ripple of order 12 (0.8 N m) over the rotor angle: the motor encoder's speed has a line at 12x whose
    amplitude is the drive's torsional response to a torque at the motor: the closed rigid loop's speed per torque
    plus the elastic twist rate of the motor on its coupling (frequency-domain solve of the model), within 5 %."""
    motor = dict(MOTOR, ripple=[{"order": 12, "amplitude_n_m": 0.8}])
    model = _rig(motor=motor, encoders=[{"name": "enc", "location": "motor", "lines_per_rev": 4096}])
    eng = _engine(model, mesh_physics="linear")
    eng.step(int(0.5 * FS))
    blk = eng.step(int(1.0 * FS))
    t = blk.column("time")
    f = 12 * 150.0 / (2 * math.pi)
    w = 2 * math.pi * f
    v = blk.column("enc.speed")
    cols = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
    amp = np.hypot(*np.linalg.lstsq(cols, v, rcond=None)[0][:2])
    J = rigid_inertia_kg_m2(model)
    d = eng.drive
    rigid = speed_per_torque(J, d.kp, d.ki, f, 0.0, 1.5 / FS)
    # elastic part: the structure sees T at the motor DOF minus the inertial load of the rigid acceleration
    u = rigid_rotation(model)
    motor_dof, _ = torque_dofs(model)
    s = 1j * w
    alpha = s * rigid                           # rigid acceleration per N m of ripple
    f_vec = -model.M @ u * alpha
    f_vec[motor_dof] += 1.0
    q = np.linalg.solve(model.K + s * model.C - w ** 2 * model.M, f_vec)
    total = rigid + s * q[motor_dof]
    assert amp == pytest.approx(0.8 * abs(total), rel=0.05)


def test_load_fluctuation_makes_the_speed_wander_by_the_loops_response():
    """A seeded 5 N m RMS load fluctuation below 20 Hz: the speed's RMS deviation is the loop's response to it
    (sqrt of the integral of |g W/T|^2 S_T), within 15 % (a 4 s record), and the same seed gives the same run."""
    load = dict(LOAD, fluctuation={"rms_n_m": 5.0, "bandwidth_hz": 20.0})
    model = _rig(load=load)
    runs = []
    for _ in range(2):
        eng = _engine(model, mesh_physics="linear", seed=7)
        eng.step(int(0.5 * FS))
        runs.append(eng.step(int(4.0 * FS)).column("shaft1.speed").copy())
    assert np.array_equal(runs[0], runs[1])
    from gear_rig.engine.drive.signals import enbw_factor
    d = eng.drive
    f = np.linspace(0.01, 400.0, 40000)
    s0 = 5.0 ** 2 / (enbw_factor() * 20.0)
    h_bw = 1.0 / (1.0 + (f / 20.0) ** 4)                # 2nd-order Butterworth |H|^2
    wt = np.abs(d.g * speed_per_torque(rigid_inertia_kg_m2(model), d.kp, d.ki, f, 0.0, 1.5 / FS)) ** 2
    expected = math.sqrt(np.trapezoid(s0 * h_bw * wt, f))
    assert np.std(runs[0]) == pytest.approx(expected, rel=0.15)


def test_encoders_read_the_rigid_angle_plus_the_twist_and_a_tacho_gives_one_pulse_per_turn():
    model = _rig(encoders=[{"name": "enc", "location": "shaft3:12", "lines_per_rev": 2048},
                           {"name": "tach3", "location": "shaft3:0", "lines_per_rev": 1, "index": False}])
    eng = _engine(model, speed=120.0)
    blk = eng.step(int(1.0 * FS))
    ratio = model.train.speed_ratio["shaft3"]
    rigid = blk.column("shaft3.angle")
    counted = blk.column("enc.angle")
    pitch = 2 * math.pi / 2048
    diff = np.angle(np.exp(1j * (counted - rigid)))
    assert np.abs(diff).max() < 2 * pitch          # a line's quantisation plus the (micro-radian) twist
    p = blk.column("tach3.pulse")
    pulses = np.flatnonzero((p[:-1] < 0.5) & (p[1:] >= 0.5))
    turns = abs(ratio) * 120.0 * 1.0 / (2 * math.pi)
    assert abs(len(pulses) - turns) <= 1


def test_order_tracking_by_the_encoder_keeps_the_mesh_order_sharp_through_a_fluctuating_run_up():
    """A run-up 200 -> 220 rad/s under a 60 N m RMS load fluctuation (the speed wanders by ~2.6 rad/s about the
    ramp): the mesh force resampled to the angle of a 128-line encoder on shaft1 (its edge times; 128 lines keep
    one edge per sample at most) has its mesh12 order-23 line 3x higher and twice as concentrated (energy within
    +-0.1 order of that within +-1) as when resampled with the commanded speed profile (what a tacho-less analysis
    would assume)."""
    load = dict(LOAD, fluctuation={"rms_n_m": 60.0, "bandwidth_hz": 5.0})
    model = _rig(load=load, encoders=[{"name": "enc", "location": "shaft1:0", "lines_per_rev": 128}])
    eng = _engine(model, speed=200.0, mesh_friction=False)    # a clean order-23 line (friction moves its level)
    eng.step(int(0.1 * FS))
    eng.set_speed_command(220.0, ramp_s=2.0)
    blk = eng.step(int(2.0 * FS))
    t = blk.column("time")
    x = blk.column("mesh12.force")
    stamps = blk.column("enc.edge_time")
    edges = np.unique(stamps[np.isfinite(stamps)])
    w_cmd = 200.0 + 20.0 * np.clip((t - t[0]) / 2.0, 0, 1)
    assert np.std(blk.column("shaft1.speed") - w_cmd) > 1.0             # the speed does wander
    phi_cmd = np.concatenate([[0.0], np.cumsum(0.5 * (w_cmd[1:] + w_cmd[:-1]) / FS)])
    pitch = 2 * math.pi / 128
    fake_edges = np.interp(np.arange(1, int(phi_cmd[-1] / pitch)) * pitch, phi_cmd, t)
    lines = []
    for e in (edges, fake_edges):
        sig = angular_resample(x, FS, e, pulses_per_rev=128, samples_per_rev=256, t0_s=t[0])
        o, a = order_spectrum(sig.samples, 256)
        near = np.abs(o - 23.0)
        lines.append((a[np.argmin(near)], np.sum(a[near < 0.1] ** 2) / np.sum(a[near < 1.0] ** 2)))
    (peak, conc), (peak_cmd, conc_cmd) = lines
    assert peak > 3 * peak_cmd, lines
    assert conc > 2 * conc_cmd, lines


def test_bad_drive_settings_are_refused_with_their_key():
    with pytest.raises(ConfigError, match="controller.encoder"):
        _engine(_rig(controller=dict(CONTROLLER, encoder="enc"),
                     encoders=[{"name": "enc", "location": "motor", "lines_per_rev": 64}]))


def test_held_at_standstill_under_load_the_gearbox_carries_the_load():
    """Speed command 0 under a 100 N m load: the speed loop holds the train near 0 and the load keeps its
    direction (it turns only once the speed is clearly the other way), so the meshes carry the static load as
    with the ideal drive instead of a load flipping sign every sample."""
    model = _rig()
    eng = _engine(model, speed=0.0, torque=100.0)
    blk = eng.step(int(0.5 * FS))
    w = blk.column("shaft1.speed")
    assert np.abs(w).max() < 0.1
    assert np.count_nonzero(np.diff(eng.drive.direction) != 0) == 0
    ideal = _engine(_rig(kind="ideal"), speed=0.0, torque=100.0).step(int(0.5 * FS))
    f, f_ideal = blk.column("mesh12.force")[-2000:].mean(), ideal.column("mesh12.force")[-2000:].mean()
    assert f == pytest.approx(f_ideal, rel=0.02)


def test_a_load_on_another_shaft_balances_the_motor_torque():
    """drive.load.shaft = shaft2: the torque input does no rigid-body work (u_rb . B = 0), and in steady state the
    motor delivers |r_2| x the load."""
    from gear_rig.engine.core.reduction import ReducedModel
    model = _rig(load=dict(LOAD, shaft="shaft2"))
    red = ReducedModel(model, 5000.0, [])
    assert abs(rigid_rotation(model) @ red.B[:, red.layout.slices["torque"].start]) < 1e-12
    eng = _engine(model, torque=100.0)
    blk = eng.step(int(0.3 * FS))
    assert np.mean(blk.column("motor.torque")[-2000:]) == pytest.approx(0.5 * 100.0, rel=0.01)


def test_ripple_follows_the_drive_shaft_whatever_its_place_in_the_file():
    """The rig's shafts listed with the input shaft second: ripple of order 12 is still a line at 12 x the input
    shaft's speed."""
    d = yaml.safe_load(DEFAULT_RIG.read_text())
    d["shafts"] = [d["shafts"][1], d["shafts"][0], d["shafts"][2]]
    d["drive"].update(kind="motor", motor=dict(MOTOR, ripple=[{"order": 12, "amplitude_n_m": 0.8}]), load=LOAD,
                      controller=CONTROLLER)
    model = assemble(parse_config(yaml.safe_dump(d)))
    eng = _engine(model, mesh_physics="linear")
    blk = eng.step(int(1.0 * FS))
    t, tm = blk.column("time"), blk.column("motor.torque")
    for order, expected in ((12.0, 0.8), (6.0, 0.0)):
        w = order * 150.0
        cols = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
        amp = np.hypot(*np.linalg.lstsq(cols, tm, rcond=None)[0][:2])
        assert amp == pytest.approx(expected, abs=0.05), order

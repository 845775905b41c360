"""Engine vs the direct frequency-domain steady state (unbalance, TE) and vs a full-order reference (speed step)."""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from gear_rig.analysis.response import forced_response
from gear_rig.engine import Engine, EngineSettings, Faults
from gear_rig.engine.core.inputs import InputBuilder
from gear_rig.engine.drive.ideal import Drive
from gear_rig.model.assembly import assemble, rigid_body_threshold_rad2_s2

from rigs import config_from_dict, mutated

FS = 50_000.0
SPEED = 2 * np.pi * 40.0   # input shaft 2400 rpm


def _model(te: bool):
    def mut(d):
        for m in d["meshes"]:
            m["mesh_model"] = "linear"      # the frequency-domain solution is of the linear model
        if te:
            for g in d["gears"]:
                g.pop("eccentricity_m", None)
            d["meshes"][0]["transmission_error"] = [{"order": 1, "amplitude_m": 2e-6, "phase_deg": 30.0},
                                                     {"order": 2, "amplitude_m": 0.5e-6, "phase_deg": 0.0}]
            d["meshes"][1]["transmission_error"] = [{"order": 1, "amplitude_m": 1e-6, "phase_deg": 0.0}]
    return assemble(config_from_dict(mutated(mut)))


def _direct(model, excitation):
    """Steady amplitude (0-peak) of each DOF and mesh force for every harmonic: list of (w, X[n], Fm[nm]).

    The frequency-domain solution with the rigid-body rotation prescribed (elastic subspace), as the engine
    models it; here it equals the 'free' one to round-off (the loads do no work on the rigid mode)."""
    r = forced_response(model, [SPEED], excitation, "direct", rigid_body="prescribed")
    free = forced_response(model, [SPEED], excitation, "direct")
    assert np.allclose(r.displacement, free.displacement, rtol=0, atol=1e-9 * np.abs(free.displacement).max())
    return [(w, r.displacement[0, h], r.mesh_force[0, h]) for h, w in enumerate(r.frequencies_rad_s[0])]


def _fit(t, y, ws):
    cols = [f(w * t) for w in ws for f in (np.cos, np.sin)] + [np.ones_like(t)]
    coef = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]
    return [np.hypot(coef[2 * i], coef[2 * i + 1]) for i in range(len(ws))]


@pytest.mark.parametrize("excitation", ["unbalance", "te"])
def test_steady_state_matches_direct_solution(excitation):
    model = _model(excitation == "te")
    # The TE case runs at 100 kHz: mesh12's 2nd order (1840 Hz) sits beside a lightly damped housing wall mode
    # (1808 Hz), where the mesh force is a near-cancelling difference and the first-order hold's amplitude error
    # ((w dt)^2 / 12 = 0.45 % at 50 kHz) shows as 1.2 %; it falls as dt^2 (0.3 % at 100 kHz).
    fs = 2 * FS if excitation == "te" else FS
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=SPEED, sensors=(),
                                       bearing_emission=False, mesh_friction=False), seed=0)    # the linear model only
    eng.step(int(0.3 * fs))
    blk = eng.step(int(0.25 * fs))
    t = blk.data[:, 0]
    ref = _direct(model, excitation)
    ws = [r[0] for r in ref]
    checked = 0
    for name, dof in (("gear1.x", model.gear_dofs("gear1")[0]), ("gear2.y", model.gear_dofs("gear2")[1]),
                      ("gear4.z", model.gear_dofs("gear4")[2])):
        amps = _fit(t, blk.column(name), ws)
        for (w, X, _), a in zip(ref, amps, strict=True):
            if abs(X[dof]) > 0.05 * max(abs(r[1][dof]) for r in ref):
                assert a == pytest.approx(abs(X[dof]), rel=0.01), (name, w)
                checked += 1
    for k, m in enumerate(model.train.meshes):
        amps = _fit(t, blk.column(f"{m.name}.force"), ws)
        for (w, _, Fm), a in zip(ref, amps, strict=True):
            if abs(Fm[k]) > 0.05 * max(abs(r[2][k]) for r in ref):
                assert a == pytest.approx(abs(Fm[k]), rel=0.01), (m.name, w)
                checked += 1
    assert checked >= 4


def _full_order_reference(model, n0, n1, fs, speed1, tau, outputs, start_speed=SPEED, ramp_s=0.0, max_accel=2000.0,
                          rediscretise_rad_s=2.0):
    """Independent full-order reference: every elastic mode (no truncation, no static correction), dense
    first-order-hold discretisation by scipy.linalg.expm (inputs known a sample ahead, offline), gyroscopics
    re-discretised whenever the speed moves rediscretise_rad_s; the same excitation functions (`InputBuilder`).
    The command goes from start_speed to speed1 at sample n0 (a ramp over ramp_s, or a step).
    outputs: (name, dof or None, mesh index or None). Returns {name: signal[n0 + n1]}."""
    w2, phi = scipy.linalg.eigh(model.K, model.M)
    el = w2 > rigid_body_threshold_rad2_s2(model)
    P, lam = phi[:, el], w2[el]
    m, N = len(lam), n0 + n1
    from gear_rig.engine.core.reduction import ReducedModel
    B = ReducedModel(model, 1.0, []).B
    ni = B.shape[1]
    drv = Drive([model.train.speed_ratio[s.name] for s in model.config.shafts], fs, tau, max_accel, start_speed)
    ph = np.empty((N + 1, len(model.config.shafts)))
    wa, aa = drv.samples(0, n0, ph[:n0])
    drv.set_command(n0, speed1, ramp_s)
    wb, ab = drv.samples(n0, n1 + 1, ph[n0:])
    w, a = np.concatenate([wa, wb]), np.concatenate([aa, ab])
    u = InputBuilder(model, Faults()).build(w, a, ph, 0.0, np.sign(w), np.empty((N + 1, ni)))
    Cm, Gm, Bm, dt, n = P.T @ model.C @ P, P.T @ model.G @ P, P.T @ B, 1.0 / fs, 2 * m

    def discretise(om):
        aug = np.zeros((n + 2 * ni, n + 2 * ni))
        aug[:m, m:n] = np.eye(m) * dt
        aug[m:n, :m] = -np.diag(lam) * dt
        aug[m:n, m:n] = -(Cm + om * Gm) * dt
        aug[m:n, n:n + ni] = Bm * dt
        aug[n:n + ni, n + ni:] = np.eye(ni)
        E = scipy.linalg.expm(aug)
        return E[:n, :n], E[:n, n:n + ni] - E[:n, n + ni:], E[:n, n + ni:]

    x, om_d, X = np.zeros(n), None, np.empty((N, n))
    for k in range(N):
        if om_d is None or abs(w[k] - om_d) > rediscretise_rad_s:
            om_d = w[k]
            Ad, B0, B1 = discretise(om_d)
        X[k] = x
        x = Ad @ x + B0 @ u[k] + B1 @ u[k + 1]
    q, dq = X[:, :m] @ P.T, X[:, m:] @ P.T
    nb, nm = len(model.config.rigid_bodies), len(model.train.meshes)
    out = {}
    for name, dof, k in outputs:
        if dof is not None:
            out[name] = q[:, dof]
        else:
            mesh, av = model.train.meshes[k], model.mesh_vectors[k]
            out[name] = mesh.stiffness_n_per_m * (q @ av - u[:N, 2 * nb + k]) \
                + mesh.damping_n_s_per_m * (dq @ av - u[:N, 2 * nb + nm + k])
    return out


def test_speed_step_matches_full_order_reference():
    """Reduced engine (modes below 6 kHz + static correction, gyroscopics rescheduled) vs an independent
    full-order reference through a speed step; both low-passed to the retained band before comparing."""
    model = _model(te=True)
    fs, tau, speed1 = FS, 0.01, 1.2 * SPEED
    settings = EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=SPEED, sensors=(), motor_time_constant_s=tau,
                              max_mode_frequency_hz=6000.0, schedule_interval_samples=256,
                              speed_tolerance_rad_s=5.0,   # reschedule often: the switches themselves are tested
                              start_at_equilibrium=False)     # both from rest: the start transient is compared too
    eng = Engine(model, settings, seed=0)
    n0, n1 = int(0.01 * fs), int(0.03 * fs)
    first = eng.step(n0).data.copy()
    eng.set_speed_command(speed1)
    blk = np.vstack([first, eng.step(n1).data])
    assert eng.n_modes < model.n_dof // 4 and eng._sys.input_speed_rad_s > SPEED + 20
    outputs = [("gear1.x", model.gear_dofs("gear1")[0], None), ("gear3.y", model.gear_dofs("gear3")[1], None),
               ("mesh12.force", None, 0), ("mesh34.force", None, 1)]
    ref = _full_order_reference(model, n0, n1, fs, speed1, tau, outputs)
    names = [c.name for c in eng.channels]
    sos = scipy.signal.butter(8, 5000.0, fs=fs, output="sos")
    keep = slice(int(0.002 * fs), None)
    for name, _, _ in outputs:
        e = scipy.signal.sosfiltfilt(sos, blk[:, names.index(name)])[keep]
        r = scipy.signal.sosfiltfilt(sos, ref[name])[keep]
        err = np.sqrt(np.mean((e - r) ** 2)) / np.sqrt(np.mean((r - r.mean()) ** 2))
        assert err < 0.02, (name, err)


def test_run_up_with_the_error_controlled_speed_grid_matches_a_full_order_reference():
    """A 0 -> 6000 rpm run-up in 0.6 s (mesh12's order crosses the first modes) at 20 kHz: the engine as it runs by
    default (modes below its cut-off plus static correction, gyroscopics on the automatic speed grid: a few systems
    for the whole run-up) against the full-order reference (every elastic mode, gyroscopics re-discretised every
    20 rad/s), both low-passed to 3 kHz; and the automatic grid costs little accuracy against a 5 rad/s grid."""
    model = _model(te=True)
    # 20 kHz: the default cut-off (0.4 fs = 8 kHz) stays well above mesh12's 2.3 kHz at 6000 rpm; at 10 kHz the
    # housing wall modes at 4-7 kHz fall to the static correction and cost 2 % of the mesh force.
    fs, tau = 20_000.0, 0.005
    n0, ramp_s = 400, 0.6
    n1 = int(ramp_s * fs) + 400
    speed1 = 6000 * 2 * np.pi / 60
    outputs = [("gear1.x", model.gear_dofs("gear1")[0], None), ("gear3.y", model.gear_dofs("gear3")[1], None),
               ("mesh12.force", None, 0), ("mesh34.force", None, 1)]
    ref = _full_order_reference(model, n0, n1, fs, speed1, tau, outputs, start_speed=0.0, ramp_s=ramp_s,
                                max_accel=2e4, rediscretise_rad_s=20.0)
    sos = scipy.signal.butter(8, 3000.0, fs=fs, output="sos")
    errors = {}
    for tolerance in (None, 5.0):
        settings = EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=0.0, sensors=(), motor_time_constant_s=tau,
                                  max_accel_rad_s2=2e4, start_at_equilibrium=False, speed_tolerance_rad_s=tolerance)
        eng = Engine(model, settings, seed=0)
        first = eng.step(n0).data.copy()
        eng.set_speed_command(speed1, ramp_s=ramp_s)
        blk = np.vstack([first, eng.step(n1).data])
        if tolerance is None:
            assert 2 <= eng._cache.built <= 10, eng._cache.built      # a few systems, not one per 5 rad/s
        names = [c.name for c in eng.channels]
        for name, _, _ in outputs:
            e = scipy.signal.sosfiltfilt(sos, blk[:, names.index(name)])[n0:]
            r = scipy.signal.sosfiltfilt(sos, ref[name])[n0:]
            errors[tolerance, name] = np.sqrt(np.mean((e - r) ** 2)) / np.sqrt(np.mean((r - r.mean()) ** 2))
    for name, _, _ in outputs:
        assert errors[None, name] < 0.015, (name, errors[None, name])
        assert errors[None, name] - errors[5.0, name] < 0.01, (name, errors[None, name], errors[5.0, name])

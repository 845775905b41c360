"""The harmonic balance of periodically varying meshes (gear_rig.analysis.harmonic_balance, .periodic): against a
time integration of the same parametric equation, its time-invariant limit, its convergence in the line set, the
reduced against the direct receptance, and the engine's steady state harmonic by harmonic (issue 20 item 2)."""

import math

import numpy as np
import pytest
import scipy.integrate

from gear_rig.analysis.harmonic_balance import MeshModulation, Receptance, solve_periodic
from gear_rig.analysis.periodic import line_set, parametric_meshes
from gear_rig.analysis.response import forced_response
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG

RPM = 2 * math.pi / 60
SPUR_RIG = DEFAULT_RIG.parent / "spur_pair_rig.yaml"


class _OneDof(Receptance):
    """m y'' + c y' + k y = f: the mesh coordinate of a gear pair (the structure is its mesh spring itself)."""

    def __init__(self, m, c, k):
        self.m, self.c, self.k = m, c, k

    def prepare(self, w, F, A):
        h = 1.0 / (self.k - self.m * w**2 + 1j * self.c * w)
        return (h * F[:, 0])[:, None], h[:, None, None] * (A.T @ A)[None], (h, F)

    def expand(self, state, dF):
        h, F = state
        return (h * (F[:, 0] - dF[:, 0]))[:, None]


def test_harmonic_balance_equals_a_time_integration_of_the_parametric_oscillator():
    """m y'' + c (K(t) / k) y' + K(t) y = F0 + F1 cos(w1 t): a mesh of mean stiffness k = 4e8 N/m fluctuating by 30 %
    and 8 % in its first two orders under a static load and a forcing at a third of the mesh frequency, driven near
    its resonance (the worst case for a first-order solution). The harmonic balance (to the 40th order) against
    scipy's DOP853 integrated to its steady state: every line within 1e-6 of the largest."""
    m, k, c = 0.5, 4e8, 1000.0
    wm = 0.9 * math.sqrt(k / m) / 2               # mesh frequency: its 2x line near the resonance
    a1, a2, psi1, psi2 = 0.15, 0.04, 0.3, -1.1   # K = k (1 + 2 a1 cos(wm t + psi1) + 2 a2 cos(2 wm t + psi2))
    F0, F1 = 1500.0, 40.0
    w0 = wm / 3                                   # the fundamental: the forcing at w0, the mesh at 3 w0
    orders = np.array([-6, -3, 3, 6])
    kappa = k * np.array([a2 * np.exp(-1j * psi2), a1 * np.exp(-1j * psi1), a1 * np.exp(1j * psi1),
                          a2 * np.exp(1j * psi2)])
    mod = MeshModulation(orders, kappa, np.zeros(4, complex), k, c)
    lines = line_set({0, 1}, {3, 6, -3, -6}, 40, 3 * 40)
    F = np.zeros((len(lines), 1), complex)
    F[list(lines).index(0), 0] = F0
    F[list(lines).index(1), 0] = F1 / 2
    F[list(lines).index(-1), 0] = F1 / 2
    sol = solve_periodic(_OneDof(m, c, k), lines, w0, F, np.ones((1, 1)), [mod], np.zeros((len(lines), 1)))

    def K(t):
        return k * (1 + 2 * a1 * np.cos(wm * t + psi1) + 2 * a2 * np.cos(2 * wm * t + psi2))

    def rhs(t, z):
        return [z[1], (F0 + F1 * np.cos(w0 * t) - K(t) * z[0] - c * K(t) / k * z[1]) / m]

    T = 2 * math.pi / w0
    t_end = 25 * T                                # 37 time constants 2 m / c of its 3.5 % damped mode
    res = scipy.integrate.solve_ivp(rhs, (0, t_end), [F0 / k, 0.0], method="DOP853", rtol=1e-12, atol=1e-18,
                                    dense_output=True, max_step=T / 200)
    n = 2048
    t = t_end - T + np.arange(n) * T / n
    y = res.sol(t)
    force = K(t) * y[0] + c * K(t) / k * y[1]                  # the tooth force
    spec = np.fft.fft(force) / n * np.exp(-1j * np.fft.fftfreq(n, 1.0 / n) * w0 * t[0])
    top = np.abs(sol.tooth_force).max()
    for i, order in enumerate(lines):
        assert abs(spec[order] - sol.tooth_force[i, 0]) < 1e-6 * top, order


def test_without_stiffness_fluctuation_the_harmonic_balance_is_the_time_invariant_solution():
    """A contact mesh whose pairs sum to a constant (tooth_stiffness constant) has no parametric term: the harmonic
    balance of the default rig's 1x unbalance and eccentricity lines equals the time-invariant direct solve."""
    import copy

    from rigs import config_from_dict, default_dict
    d = copy.deepcopy(default_dict())
    model = assemble(config_from_dict(d))
    assert parametric_meshes(model) == (0, 1)
    speeds = np.array([1500.0, 4000.0]) * RPM
    lti = forced_response(model, speeds, "unbalance", "direct", parametric=False, rigid_body="prescribed")

    class _Flat:
        def __init__(self, t):
            self.__dict__.update(t.__dict__)

        def pair_values(self, theta):
            k = np.full((len(np.atleast_1d(theta)), 1), self.stiffness_n_per_m)
            return k, np.zeros_like(k)

    from gear_rig.analysis.periodic import ideal_tables
    flat = [_Flat(t) for t in ideal_tables(model)]
    hb = forced_response(model, speeds, "unbalance", "direct", rigid_body="prescribed", mesh_tables=flat)
    for h, name in enumerate(lti.harmonic_names):
        i = hb.harmonic_names.index(name)
        np.testing.assert_allclose(hb.displacement[:, i], lti.displacement[:, h], rtol=0,
                                   atol=1e-9 * np.abs(lti.displacement[:, h]).max())
        np.testing.assert_allclose(hb.mesh_force[:, i], lti.mesh_force[:, h], rtol=0,
                                   atol=1e-9 * np.abs(lti.mesh_force[:, h]).max())


def _whole_period_rpm(model, rpm, fs):
    """The speed nearest `rpm` whose fundamental period (N input revolutions) is a whole number of samples."""
    from gear_rig.analysis.periodic import fundamental_revolutions, ideal_tables
    samples = 60.0 * float(fundamental_revolutions(model, ideal_tables(model))) * fs
    return samples / round(samples / rpm)


def _engine_lines(model, rpm, torque, fs, settle_s, tooth_errors, instance_seed=0):
    """The engine's steady state at constant speed (contact kept, the frequency domain's model): the complex
    mesh-force lines of a DFT over whole fundamental periods (N input revolutions), after `settle_s`; and the
    engine's own contact tables (its tooth errors)."""
    from gear_rig.analysis.periodic import fundamental_revolutions
    from gear_rig.engine import Engine, EngineSettings
    st = EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                        tooth_errors=tooth_errors, contact_loss=False, sensors=(), instance_seed=instance_seed,
                        bearing_emission=False, mesh_friction=False, variability=False)   # not in the model
    eng = Engine(model, st, seed=0)
    n_rev = fundamental_revolutions(model, eng.contact.tables)
    period = float(n_rev) * 60.0 / rpm
    per = period * fs
    assert abs(per - round(per)) < 1e-6
    repeat = max(1, int(round(0.05 / period)))
    eng.step(int(settle_s * fs))
    blk = eng.step(int(round(per)) * repeat)
    names = [c.name for c in eng.channels]
    t0 = blk.data[0, 0]
    lines = {}
    for k, mesh in enumerate(model.train.meshes):
        f = blk.data[:, names.index(f"{mesh.name}.force")]
        spec = np.fft.rfft(f) / len(f) * 2.0

        def line(order, spec=spec):
            b = order * repeat
            w = 2 * np.pi * order / period
            return spec[b] * np.exp(-1j * w * t0)

        lines[k] = line
    return lines, eng.contact.tables, n_rev


def _compare(model, rpm, torque, fs, settle_s, tooth_errors=False, mesh_orders=8, rel=0.01, strong=0.1,
             method="reduced", instance_seed=0):
    rpm = _whole_period_rpm(model, rpm, fs) if not tooth_errors else rpm
    lines, tables, n_rev = _engine_lines(model, rpm, torque, fs, settle_s, tooth_errors, instance_seed)
    # 'both': the engine always runs the unbalance and the eccentricities too (their 1x lines modulated by the mesh
    # stiffness are sidebands of every mesh harmonic)
    res = forced_response(model, [rpm * RPM], "both", method, load_torque_n_m=torque, rigid_body="prescribed",
                          mesh_tables=tables, tooth_errors=tooth_errors, mesh_orders=mesh_orders)
    checked = 0
    for k in range(len(model.train.meshes)):
        fd = res.mesh_force[0, :, k]
        top = np.abs(fd).max()
        for h in np.flatnonzero(np.abs(fd) > strong * top):
            order = int(round(res.frequency_ratios[h] * float(n_rev)))
            got = lines[k](order)
            assert abs(got - fd[h]) <= rel * abs(fd[h]), (model.train.meshes[k].name, res.harmonic_names[h],
                                                            abs(fd[h]), abs(got), np.angle(got / fd[h], deg=True))
            checked += 1
    return checked, res


@pytest.mark.parametrize("rpm", [300.0, 2576.0])
def test_spur_pair_steady_state_equals_the_engine_line_by_line(rpm):
    """The spur rig (single/double contact: K(t) fluctuates by 22 % in its first order and its lines decay slowly)
    at 100 N m, ideal teeth, quasi-static (300 rpm: the first-order loaded TE was 24-33 % low on these lines) and
    with its mesh frequency on its first mode (2576 rpm, 2147 Hz): every mesh-force line above 10 % of the largest,
    as a complex amplitude (magnitude and phase), within 1 % of the engine's steady state. The engine at 800 kHz:
    its contact feedback converges as dt (x9 at 300 rpm is 6 % off at 200 kHz, 0.5 % at 800 kHz). The lines reach
    24 kHz (96 and 12 mesh orders): the spur pair's stiffness lines decay as 1 / n, and its 24th line at 300 rpm is
    1.2 / 0.37 / 0.18 % off with 48 / 64 / 96 orders."""
    model = assemble(load_config(SPUR_RIG))
    checked, res = _compare(model, rpm, 100.0, 800_000.0, 0.15, mesh_orders=96 if rpm < 1000 else 12)
    assert checked >= 4


@pytest.mark.parametrize("rpm", [2097.0, 3000.0])
def test_default_rig_steady_state_equals_the_engine_line_by_line(rpm):
    """The default rig's two helical contact meshes at 100 N m, ideal teeth: 3000 rpm and 2097 rpm (mesh12's
    frequency on the first coupled mode, 804 Hz): every mesh-force line above 10 % of its mesh's largest, complex,
    within 1 % of the engine at 200 kHz."""
    model = assemble(load_config(DEFAULT_RIG))
    checked, _ = _compare(model, rpm, 100.0, 200_000.0, 0.3)
    assert checked >= 6


@pytest.mark.parametrize("instance_seed", [0, 7])
def test_tooth_errors_of_an_instance_give_the_engines_lines_around_each_mesh_frequency(instance_seed):
    """Issue 20 item 3: with the engine's own tables (its ISO 1328 class-5 errors of `instance_seed`, drawn by the
    engine's code) the harmonic balance has the lines the per-tooth errors make at shaft orders around each mesh
    frequency; without them the frequency domain was 0.56-2.6x off on the GMF lines. At 3000 rpm, 100 N m: every
    mesh-force line above 10 % of its mesh's largest, complex, within 1 % of the engine (200 kHz); the sidebands are
    among them (lines that are not a mesh harmonic)."""
    model = assemble(load_config(DEFAULT_RIG))
    checked, res = _compare(model, 3000.0, 100.0, 200_000.0, 0.3, tooth_errors=True, instance_seed=instance_seed)
    strong = [res.harmonic_names[h] for k in range(2) for h in
              np.flatnonzero(np.abs(res.mesh_force[0, :, k]) > 0.1 * np.abs(res.mesh_force[0, :, k]).max())]
    assert checked >= 8 and any(" x" not in name for name in strong), strong


def test_the_line_set_converges_with_the_mesh_orders():
    """'as many harmonics as converge': the change of the mesh-force lines when the line set widens (1.5x the
    frequency range, one more hop), relative to the largest line, falls with the mesh orders: on the spur rig at
    300 rpm 0.31 / 0.078 / 0.0072 / 0.0044 at 8 / 24 / 48 / 96 orders; on the default rig at 3000 rpm 5.5e-4 at 8."""
    spur = assemble(load_config(SPUR_RIG))
    change = [forced_response(spur, [300 * RPM], "te", load_torque_n_m=100.0, mesh_orders=o, convergence=True
                              ).convergence for o in (8, 24, 48, 96)]
    assert all(b < a for a, b in zip(change, change[1:], strict=False)) and change[-1] < 0.01, change
    default = assemble(load_config(DEFAULT_RIG))
    assert forced_response(default, [3000 * RPM], "te", load_torque_n_m=100.0, convergence=True).convergence < 1e-3


def test_reduced_harmonic_balance_equals_the_direct_one():
    """The Ritz receptance (kept modes below 1.5x the highest line, static vectors of the mesh vectors and loads)
    against the full model's, every line of both excitations at two speeds: mesh forces 1.7e-5, gear amplitudes
    1.3e-5 of their peaks measured."""
    model = assemble(load_config(DEFAULT_RIG))
    speeds = np.array([1000.0, 9000.0]) * RPM
    d = forced_response(model, speeds, "both", "direct", load_torque_n_m=100.0, rigid_body="prescribed")
    r = forced_response(model, speeds, "both", "reduced", load_torque_n_m=100.0, rigid_body="prescribed")
    assert r.harmonic_names == d.harmonic_names and d.parametric
    for k in range(2):
        assert np.abs(r.mesh_force[..., k] - d.mesh_force[..., k]).max() < 1e-4 * np.abs(d.mesh_force[..., k]).max()
    for body in model.config.rigid_bodies:
        for dof in model.gear_dofs(body.name)[:3]:
            err = np.abs(r.displacement[..., dof] - d.displacement[..., dof]).max()
            assert err < 1e-4 * np.abs(d.displacement[..., dof]).max()

"""What the mesh physics gives a condition-monitoring engineer: a healthy gearbox that is not a pure tone, unit-to-unit
scatter from the instance seed, tooth faults whose signature grows with their physical size without saturating, and
a spur pair's time-varying stiffness as the engine sees it."""

import math

import numpy as np
import pytest
import scipy.stats

from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.mesh.tables import build_mesh_tables
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG, REPO_ROOT

RPM = 2 * math.pi / 60
FS = 20_000.0
SPUR_RIG = REPO_ROOT / "config" / "spur_pair_rig.yaml"


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


def _run(model, seconds=2.0, rpm=3000.0, torque=100.0, faults=None, seed=1, **settings):
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=rpm * RPM, initial_torque_n_m=torque,
                                       **settings), seed=seed)
    if faults is not None:
        eng.set_faults(faults)
    eng.step(int(0.2 * FS))
    data = eng.step(int(seconds * FS)).data
    return {c.name: data[:, i].copy() for i, c in enumerate(eng.channels)}


def _spectrum(x):
    w = np.hanning(len(x))
    return np.fft.rfftfreq(len(x), 1 / FS), np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()


def _line(f, a, freq, half=2):
    k = int(round(freq / (f[1] - f[0])))
    return float(a[k - half:k + half + 1].max())


def _floor(f, a, freq):
    k = int(round(freq / (f[1] - f[0])))
    return float(np.median(np.r_[a[k - 60:k - 8], a[k + 8:k + 60]]))


def _tsa(x, angle, n=1024):
    """Time-synchronous average over the revolutions of a shaft (angle in rad, wrapped)."""
    un = np.unwrap(angle)
    revs = int((un[-1] - un[0]) // (2 * np.pi)) - 1
    grid = un[0] + 2 * np.pi * np.arange(revs * n) / n
    return np.interp(grid, un, x).reshape(revs, n).mean(axis=0)


def test_healthy_gearbox_has_mesh_harmonics_sidebands_and_is_not_a_tone(model):
    """3000 rpm, 100 N m, tooth errors of ISO class 5: GMF 2x and 3x harmonics and shaft-order sidebands stand
    above the floor, and the accelerometers' kurtosis is above 2 (a sine's is 1.5)."""
    sig = _run(model)
    f1 = 3000.0 / 60
    gmf = 23 * f1
    f, a = _spectrum(sig["mesh12.force"])
    for h in (1, 2, 3):
        assert _line(f, a, h * gmf) > 30 * _floor(f, a, h * gmf), h
    for sb in (-2, -1, 1, 2):   # shaft 1 orders around GMF (gear1's errors), and shaft 2 (gear2's)
        assert _line(f, a, gmf + sb * f1) > 10 * _floor(f, a, gmf + sb * f1), sb
        assert _line(f, a, gmf + sb * f1 / 2) > 10 * _floor(f, a, gmf + sb * f1 / 2), sb
    kurt = [scipy.stats.kurtosis(sig[c] - sig[c].mean(), fisher=False) for c in sig if c.startswith("acc_")]
    assert min(kurt) > 2.0, kurt


def test_instance_seed_is_one_gearbox_and_another_seed_another(model):
    """The tooth errors come from the instance seed, not the noise seed: the same instance seed gives the same
    gearbox (identical model outputs, whatever the noise seed, once the run's random mechanical content is off),
    another one another gearbox; with the run seed's tooth friction and bearing roughness the mechanical signals of
    two runs of one gearbox differ too (issue 21)."""
    quiet = dict(mesh_friction=False, bearing_emission=False)
    a = _run(model, 0.5, instance_seed=3, seed=1, **quiet)
    b = _run(model, 0.5, instance_seed=3, seed=2, **quiet)
    c = _run(model, 0.5, instance_seed=4, seed=1, **quiet)
    assert np.array_equal(a["mesh12.force"], b["mesh12.force"])
    assert not np.array_equal(a["acc_b1a.y"], b["acc_b1a.y"])
    day1, day2 = _run(model, 0.5, instance_seed=3, seed=1), _run(model, 0.5, instance_seed=3, seed=2)
    assert np.std(day1["mesh12.force"] - day2["mesh12.force"]) > 1e-3 * np.std(day1["mesh12.force"])
    ta, tc = (_tsa(s["mesh12.force"], s["shaft1.angle"]) for s in (a, c))
    assert np.std(ta - tc) > 0.2 * np.std(ta - ta.mean())


@pytest.mark.parametrize("kind, key, sizes", [("crack", "depth_fraction", (0.1, 0.3, 0.5)),
                                              ("chip", "size_mm", (0.5, 1.0, 2.0))])
def test_fault_signature_grows_with_its_physical_size(model, kind, key, sizes):
    """The fault's contribution (the time-synchronous average over gear1's revolutions minus the same gearbox's
    healthy one, same seeds) grows monotonically with the defect's size, and the smallest is not already at what
    the largest gives. Without tooth errors the GMF sideband energy itself grows the same way."""
    def faulted(size, **kw):
        return _run(model, faults={"tooth_defects": [{"gear": "gear1", "tooth": 3, "kind": kind, key: size}]}, **kw)

    healthy = _run(model)
    t0 = _tsa(healthy["acc_b1a.y"], healthy["shaft1.angle"])
    change = [np.std(_tsa(s["acc_b1a.y"], s["shaft1.angle"]) - t0) for s in (faulted(x) for x in sizes)]
    assert all(b > 1.2 * a for a, b in zip(change, change[1:], strict=False)), change
    assert change[0] < 0.5 * change[-1], change

    f1, gmf = 50.0, 23 * 50.0

    def sideband_energy(s):
        f, a = _spectrum(s["mesh12.force"])
        return sum(_line(f, a, h * gmf + j * f1) ** 2 for h in (1, 2, 3) for j in (-3, -2, -1, 1, 2, 3))

    e0 = sideband_energy(_run(model, tooth_errors=False))
    e = [sideband_energy(faulted(x, tooth_errors=False)) for x in sizes]
    assert e0 < e[0] < e[1] < e[2], (e0, e)
    # (a 0.1 crack's sideband energy is 0.50 of a 0.5 one's since the slices are coupled and the teeth rub: the
    # tooth's bending shares a crack's loss along the contact line, friction adds its own mesh-order content)
    assert e[0] < 0.6 * e[-1], (e0, e)


def test_spur_pair_switches_between_single_and_double_contact_at_the_contact_ratio():
    """The engine's stiffness of an ideal spur pair (50/50 teeth, contact ratio ~1.75) over a mesh cycle: two pairs
    for a share eps_alpha - 1 of the cycle, one pair for the rest, the double-contact level well above the single."""
    model = assemble(load_config(SPUR_RIG))
    t, = build_mesh_tables(model, EngineSettings(sample_rate_hz=FS, tooth_errors=False))
    from gear_rig.model.gears.pair import pair_of
    eps = pair_of(model.config, "pinion", "wheel").transverse_contact_ratio
    theta = np.linspace(0.0, 1.0, 4000, endpoint=False)
    k, _ = t.pair_values(theta)
    pairs = (k > 0).sum(axis=1)
    assert np.mean(pairs == 2) == pytest.approx(eps - 1.0, abs=2.0 / t.points_per_pitch)
    assert set(np.unique(pairs)) == {1, 2}
    K = k.sum(axis=1)
    assert np.median(K[pairs == 2]) > 1.3 * np.median(K[pairs == 1])
    assert K.mean() == pytest.approx(model.train.meshes[0].stiffness_n_per_m, rel=2e-3)


def _sweep(model, rpm_from, rpm_to, seconds, torque, fs=25_000.0):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=rpm_from * RPM, initial_torque_n_m=torque,
                                       tooth_errors=False, sensors=(), max_accel_rad_s2=1e4), seed=0)
    eng.step(int(0.1 * fs))
    eng.set_speed_command(rpm_to * RPM, ramp_s=seconds)
    data = eng.step(int((seconds + 0.02) * fs)).data
    names = [c.name for c in eng.channels]
    win = 500
    n = data.shape[0] // win
    speed = data[:n * win, names.index("input.speed")].reshape(n, win).mean(axis=1)
    force = data[:n * win, names.index("mesh.force")].reshape(n, win)
    return speed * 50 / (2 * math.pi), force.std(axis=1), (force <= 0.0).mean(axis=1)


def test_spur_pair_sweeps_through_the_mesh_resonance_show_the_softening_jump_and_hysteresis():
    """Kahraman & Blankenship (1997), Parker et al. (2000): under light load a spur pair driven through its primary
    mesh resonance loses contact and its resonance softens; a sweep up follows the low branch and jumps up late, a
    sweep down follows the separated high branch and jumps down at a lower frequency (hysteresis)."""
    model = assemble(load_config(SPUR_RIG))
    from gear_rig.analysis.modal import modal_analysis
    f_mesh_mode = modal_analysis(model, 0.0, 3).frequencies_hz[0]          # the mesh-coupled mode, ~2.15 kHz
    up = _sweep(model, 1500.0, 3300.0, 4.0, 20.0)
    down = _sweep(model, 3300.0, 1500.0, 4.0, 20.0)
    band = (0.75 * f_mesh_mode, 1.05 * f_mesh_mode)     # the down sweep jumps at ~0.79 f (1690 of 2147 Hz)

    def jump(curve, sign):
        g, a, _ = curve
        sel = (g > band[0]) & (g < band[1])
        da = sign * np.diff(a[sel])
        i = int(np.argmax(da))
        return 0.5 * (g[sel][i] + g[sel][i + 1]), da[i]

    f_up, rise = jump(up, +1)        # sweep up: the largest increase
    f_down, fall = jump(down, -1)    # sweep down (frequency falling in time): the largest drop
    assert f_down < f_up - 40.0, (f_down, f_up)
    grid = np.linspace(f_down + 10, f_up - 10, 20)
    a_up = np.interp(grid, up[0], up[1])
    a_down = np.interp(grid, down[0][::-1], down[1][::-1])
    # between the two jumps the down sweep rides the high branch; the up sweep mostly the low one (it may hop up
    # early where the branches coexist: which one it holds there depends on the perturbation, not on the model)
    assert a_down.mean() > 1.5 * a_up.mean(), (a_down, a_up)
    assert np.mean(a_down > 1.2 * a_up) >= 0.75, (a_down, a_up)
    sep_down = np.interp(grid, down[0][::-1], down[2][::-1])
    assert np.mean(sep_down) > 0.2                     # the high branch is the one where the teeth separate
    assert np.mean(np.interp(grid, up[0], up[2])) < 0.5 * np.mean(sep_down)

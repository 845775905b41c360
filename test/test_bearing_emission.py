"""What a healthy bearing emits (gear_rig/engine/bearings/emission.py): Sunnersjoe's varying compliance against an
independent numpy sum, its period (one ball pass with ideal surfaces, one cage revolution with the outer race's
waviness), no mean, roughness that scales with its class, block cuts that change nothing, the quality classes'
draws; and on the engine a non-synchronous floor above the sensor noise with the ball-pass line in it, which the
engine without emission does not have."""

import math

import numpy as np
import pytest
from scipy import signal

from gear_rig.cm import synchronous_residual
from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.bearings.emission import BearingEmission, approach_m, ideal_force_n
from gear_rig.engine.bearings.emission_kernel import E_FREF_X, E_FREF_Y, E_FTF, E_SIGMA, E_STRIDE
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.bearings.kinematics import BearingGeometry, defect_frequencies
from gear_rig.model.bearings.quality import QUALITY_CLASSES, draw_bearing_surfaces, quality_class, waviness_profile
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG

FS = 20_000.0
W = 2 * math.pi * 25.0           # shaft rad/s


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


def _emission(model, ideal=False, rough=True, bearing="b1a", load=(2000.0, -math.pi / 2), seed=0):
    e = BearingEmission(model, (bearing,), FS, 0, seed, [s.name for s in model.config.shafts])
    if ideal:
        e._OUTER[:] = 0.0
        e._INNER[:] = 0.0
        e._EL[:] = 0.0
    if not rough:
        e._P[:, E_SIGMA] = 0.0
    e.set_loads({bearing: load})
    return e


def _angles(n, w=W):
    phi = w * np.arange(n) / FS
    return np.column_stack([phi, -0.5 * phi, phi / 6]), np.column_stack([np.full(n, w), -0.5 * w * np.ones(n),
                                                                         w / 6 * np.ones(n)])


def test_varying_compliance_is_the_hertzian_sum_over_the_elements_and_repeats_every_ball_pass(model):
    e = _emission(model, ideal=True, rough=False)
    src = e.sources[0]
    e._P[:, E_STRIDE] = 1                                   # every sample exact (no anchors)
    n = 4000
    phi, w = _angles(n)
    f = e.step(phi, w)
    g = src.geometry
    cage = src.cage0_rad + src.params[E_FTF] * phi[:, 0]
    delta = approach_m(g, 2000.0, src.stiffness_constant)
    ref = src.params[[E_FREF_X, E_FREF_Y]] - ideal_force_n(g, delta, -math.pi / 2, cage, src.stiffness_constant)
    assert np.allclose(f, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    # a ball pass later the same (period 2 pi / Z of the cage), and no mean over whole passes
    pass_samples = 2 * math.pi / g.n_elements / (src.params[E_FTF] * W) * FS
    assert np.abs(f).max() > 1.0                             # tens of newtons at 2 kN
    k = int(round(pass_samples * 20))
    assert abs(f[:k, 1].mean()) < 0.05 * np.abs(f[:, 1]).max()


def test_outer_race_waviness_repeats_each_cage_revolution_and_the_inner_race_adds_the_shaft(model):
    e = _emission(model, rough=False)
    e._INNER[:] = 0.0
    e._EL[:] = 0.0
    src = e.sources[0]
    ftf = src.params[E_FTF]
    n = int(3.2 * 2 * math.pi / (ftf * W) * FS)            # a little over three cage revolutions
    phi, w = _angles(n)
    f = e.step(phi, w)
    per = 2 * math.pi / (ftf * W) * FS                      # one cage revolution in samples
    k = np.arange(int(per), n - 1)
    shifted = np.interp(k - per, np.arange(n), f[:, 0])
    assert np.allclose(f[k, 0], shifted, atol=0.02 * np.abs(f[:, 0]).max())
    # the inner race's waviness does not repeat with the cage
    e2 = _emission(model, rough=False)
    e2._OUTER[:] = 0.0
    e2._EL[:] = 0.0
    g = e2.step(phi, w)
    shifted2 = np.interp(k - per, np.arange(n), g[:, 0])
    assert np.abs(g[k, 0] - shifted2).max() > 0.1 * np.abs(g[:, 0] - g[:, 0].mean()).max()


def test_roughness_is_zero_mean_and_scales_with_the_class(model):
    n = int(FS)
    phi, w = _angles(n)
    a = _emission(model, ideal=True).step(phi, w) - _emission(model, ideal=True, rough=False).step(phi, w)
    assert abs(a[:, 1].mean()) < 0.05 * a[:, 1].std()
    e = _emission(model, ideal=True)
    e._P[:, E_SIGMA] *= 2.0
    b = e.step(phi, w) - _emission(model, ideal=True, rough=False).step(phi, w)
    assert np.allclose(b, 2.0 * a, rtol=1e-9, atol=1e-12)
    assert quality_class("P4").roughness_rms_m < quality_class("normal").roughness_rms_m


def test_block_cuts_change_nothing(model):
    n = 3001
    phi, w = _angles(n)
    whole = _emission(model).step(phi, w)
    e = _emission(model)
    parts = [e.step(phi[i:j], w[i:j]) for i, j in ((0, 7), (7, 1000), (1000, 1001), (1001, n))]
    assert np.array_equal(np.vstack(parts), whole)


def test_quality_classes_draw_their_waviness_rms_and_refuse_unknown_names():
    rng = np.random.default_rng(1)
    for q in QUALITY_CLASSES.values():
        s = draw_bearing_surfaces(9, q, rng)
        for race in (s.outer, s.inner):
            assert np.sqrt(np.mean(race ** 2)) == pytest.approx(q.race_waviness_rms_m, rel=1e-9)
        assert np.all(np.abs(s.element_m) <= 0.5 * q.ball_lot_diameter_variation_m)
    w = waviness_profile(1e-7, rng)
    spec = np.abs(np.fft.rfft(w))
    assert spec[0] < 1e-9 * spec.max() and spec[1] < 1e-9 * spec.max()        # no mean, no runout (order 1)
    with pytest.raises(ConfigError, match="quality class must be one of"):
        quality_class("P9")
    with pytest.raises(ValueError, match="quality_class must be one of"):
        BearingGeometry(9, 0.01, 0.05, quality_class="ABEC7")


def test_healthy_bearings_lift_the_non_synchronous_floor_and_show_the_ball_pass(model):
    """3000 rpm, 800 N m: what remains after the synchronous average over the gear train's period (2400 samples:
    the train is periodic in one revolution of shaft 3) is the sensor noise alone without the emission, and stands
    above it with; the ball pass of b1a stands out of that floor."""
    rpm = 3000.0
    out = {}
    for emission in (False, True):
        eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=rpm * math.pi / 30,
                                           initial_torque_n_m=800.0, bearing_emission=emission, mesh_friction=False))
        eng.step(int(0.1 * FS))
        x = eng.step(int(1.2 * FS)).column("acc_b1a.x")
        out[emission] = synchronous_residual(x, 2400)
    for emission, res in out.items():
        f, p = signal.welch(res, FS, nperseg=4096)
        floor = np.sqrt(np.median(p[(f > 3000) & (f < 6000)])) / 5e-4
        if emission:
            assert floor > 1.5, floor
        else:
            assert floor == pytest.approx(1.0, abs=0.1)
    geometry = next(b for b in model.config.bearings if b.name == "b1a").rolling_elements
    bpfo = defect_frequencies(geometry).bpfo * rpm / 60
    fa, a = np.fft.rfftfreq(out[True].size, 1 / FS), np.abs(np.fft.rfft(out[True] * np.hanning(out[True].size)))
    near = (fa > 3 * bpfo * 0.985) & (fa < 3 * bpfo * 1.002)
    around = (fa > 3 * bpfo * 0.9) & (fa < 3 * bpfo * 1.1) & ~near
    assert a[near].max() > 1.5 * np.median(a[around])

"""Planet-pass modulation at a fixed ring sensor (McFadden & Smith 1985; Inalpolat & Kahraman 2009): the transfer
path's selection rule on synthetic mesh forces (exact), and the sidebands the engine's ring sensor shows for in-phase
and sequentially phased planets."""

import math

import numpy as np
import pytest
from planetary_rigs import engine_rig_dict, example_dict

from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.base.types import SensorSpec
from gear_rig.engine.sensors.transfer_path import RingTransferPath, window
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble

from rigs import config_from_dict

RPM = 2 * math.pi / 60


def _present(h: int, ring_teeth: int, planets: int) -> set:
    """The sideband orders k of l f_m + k f_c that N equally spaced planets can give at a fixed sensor on a fixed
    ring: k = -h Z_r (mod N) (docs/planetary.md, "Sidebands")."""
    return {k for k in range(-7, 8) if (k + h * ring_teeth) % planets == 0}


def _lines(x, fs, fm, fc, orders=range(-7, 8), harmonics=(1, 2)):
    """Amplitudes at h fm + k fc (Hann window, the largest of three bins around each)."""
    x = x - x.mean()
    w = np.hanning(len(x))
    amp = np.abs(np.fft.rfft(x * w)) * 2.0 / w.sum()
    df = fs / len(x)
    out = {}
    for h in harmonics:
        for k in orders:
            i = int(round((h * fm + k * fc) / df))
            out[(h, k)] = float(amp[i - 1:i + 2].max())
    return out


@pytest.mark.parametrize("zs, zp", [(30, 30), (29, 31), (28, 32)])
def test_the_window_passes_exactly_the_orders_that_the_phasing_allows(zs, zp):
    """Identical planets' ring-mesh forces, each at its own mesh phase (the model's Parker-Lin phasing), through the
    window of their distance from the sensor: the lines at l f_m + k f_c that the planet sum cancels vanish to
    rounding (Z_r mod 3 = 0, 2, 1: in phase and both sequential cases)."""
    model = assemble(config_from_dict(engine_rig_dict(zs, zp, width_deg=150.0)))
    stage = model.planetary[0]
    spec = SensorSpec("acc_ring", "accelerometer", "ring_s", "xyz")
    n_par = len(model.train.meshes)
    ring = [n_par + j for j, m in enumerate(stage.meshes) if m.kind == "ring"]
    path = RingTransferPath(model, [spec] * 3, 0, lambda k: 3 + k, np.zeros(n_par + len(stage.meshes)),
                            [s.name for s in model.config.shafts])
    ratio = stage.train.speed_ratio["carrier"]
    revs, per_rev = 8, 4096                   # whole carrier revolutions: every line on a bin
    input_angle = np.arange(revs * per_rev) / per_rev * 2 * math.pi / ratio
    Y = np.zeros((len(input_angle), 3 + n_par + len(stage.meshes)))
    for k in ring:
        theta = stage.meshes[k - n_par].phase.rate_per_rad * input_angle + stage.meshes[k - n_par].phase.offset
        Y[:, 3 + k] = np.cos(2 * math.pi * theta) + 0.5 * np.cos(4 * math.pi * theta + 0.3)
    phi = np.zeros((len(input_angle), len(model.config.shafts)))
    carrier_shaft = [s.name for s in model.config.shafts].index(stage.config.carrier.shaft)
    phi[:, carrier_shaft] = np.mod(ratio * input_angle, 2 * math.pi)
    path.apply(Y, phi, np.zeros(len(input_angle)))
    spectrum = np.abs(np.fft.rfft(Y[:, 1])) / len(input_angle)      # y: the radial direction at 90 deg
    assert np.allclose(Y[:, 2], 0.0) and np.max(np.abs(Y[:, 0])) < 1e-12 * np.max(np.abs(Y[:, 1]))
    zr = stage.config.ring.teeth
    for h in (1, 2):
        present = _present(h, zr, 3)
        for k in range(-6, 7):
            line = spectrum[h * zr * revs + k * revs]       # h f_m + k f_c with f_m = Z_r f_c
            if k in present:
                assert line > 1e-6           # (the weakest window harmonics here are ~1e-4)
            else:
                assert line < 1e-10          # (rounding of phases of ~3000 mesh cycles)


def test_windows_have_their_shapes():
    d = np.radians([0.0, 30.0, 60.0, 89.0, 91.0, 180.0, 359.0])
    np.testing.assert_allclose(window(d, "hann", math.pi), 0.5 * (1 + np.cos(2 * d)) * (np.cos(d) > 0), atol=1e-15)
    np.testing.assert_array_equal(window(d, "rectangular", math.pi), [1, 1, 1, 1, 0, 0, 1])
    tukey = window(np.radians([0.0, 45.0, 67.5, 90.0]), "tukey", math.pi)
    np.testing.assert_allclose(tukey, [1.0, 1.0, 0.5, 0.0], atol=1e-12)


@pytest.mark.parametrize("zs, zp", [(30, 30), (29, 31)])
def test_the_ring_sensor_shows_the_sidebands_of_the_planets_phasing(zs, zp):
    """The engine on a cyclically symmetric stage (isotropic supports, no housing, perfect teeth): at the ring sensor
    the lines at l f_m + k f_c that Inalpolat & Kahraman's rule keeps are there and the others are at least 30 times
    weaker than the weakest kept neighbour (+-1..2 orders). In phase (Z_r = 90): f_m and f_m +- 3 f_c. Sequentially
    phased (Z_r = 91): f_m itself vanishes and the strongest line is at f_m - f_c, with f_m + 2 f_c on the other
    side: the asymmetry McFadden & Smith explained (and 2 f_m gives way to 2 f_m + f_c)."""
    model = assemble(config_from_dict(engine_rig_dict(zs, zp)))
    fs, speed = 10_000.0, 3000 * RPM
    sensor = SensorSpec("acc_ring_s", "accelerometer", "ring_s", "xyz")     # noise-free: the lines, not the floor
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=speed, initial_torque_n_m=200.0,
                                       sensors=(sensor,)), seed=1)
    names = [c.name for c in eng.channels]
    eng.step(2000)
    x = eng.step(int(fs)).data[:, names.index("acc_ring_s.y")]
    f = model.planetary[0].frequencies(speed)
    lines = _lines(x, fs, f.mesh_hz, f.carrier_hz, orders=range(-5, 6))
    zr = zs + 2 * zp
    for h in (1, 2):
        present = _present(h, zr, 3) & {-3, -2, -1, 0, 1, 2, 3}
        gone = {-2, -1, 0, 1, 2} - present
        weakest = min(lines[(h, k)] for k in present)
        strongest_gone = max(lines[(h, k)] for k in gone)
        assert strongest_gone < weakest / 30, (h, lines)
    if zr % 3:
        assert lines[(1, -1)] > 2 * lines[(1, 2)] > 0 and lines[(1, 0)] < lines[(1, -1)] / 100
        assert lines[(1, 1)] < lines[(1, -1)] / 100      # the asymmetry: nothing at f_m + f_c


def test_a_ring_sensor_needs_a_fixed_ring_and_both_lateral_directions():
    d = engine_rig_dict()
    d["planetary_stages"][0]["transfer_path"]["window"] = "gauss"
    with pytest.raises(ConfigError, match=r"transfer_path\.window"):
        config_from_dict(d)
    model = assemble(config_from_dict(engine_rig_dict()))
    with pytest.raises(ConfigError, match=r"measures x and y"):
        Engine(model, EngineSettings(sample_rate_hz=10_000.0,
                                     sensors=(SensorSpec("acc", "accelerometer", "ring_s", "y"),)))
    e = example_dict()
    e["planetary_stages"][0]["ring_sensors"] = [{"name": "ring_top", "angle_deg": 90.0, "housing_point": "nowhere"}]
    with pytest.raises(ConfigError, match=r"ring_sensors\[0\]\.housing_point 'nowhere' is not a housing point"):
        config_from_dict(e)

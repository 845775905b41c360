"""Planetary faults in the time domain: a local tooth fault on the sun, a planet (one flank or both) or the ring gives
envelope lines at its characteristic frequency (Feng & Zuo 2012); the planet TSA (McFadden 1991) puts a planet's fault
on that planet; a planet-bearing defect repeats at its exchanged-race frequency."""

import math

import numpy as np
import pytest
import scipy.signal
from planetary_rigs import engine_rig_dict
from scipy.interpolate import CubicSpline

from gear_rig.cm.planetary import planet_tsa
from gear_rig.engine import Engine, EngineSettings
from gear_rig.engine.base.types import SensorSpec
from gear_rig.engine.bearings.planet_defects import rates_per_planet_rev
from gear_rig.model.assembly import assemble

from rigs import config_from_dict

RPM = 2 * math.pi / 60
FS = 10_000.0
SPEED = 3000 * RPM
SENSOR = SensorSpec("acc_ring_s", "accelerometer", "ring_s", "xyz")      # noise-free


def _run(model, faults=None, seconds=1.0, channel="acc_ring_s.y", fs=FS):
    eng = Engine(model, EngineSettings(sample_rate_hz=fs, initial_speed_rad_s=SPEED, initial_torque_n_m=300.0,
                                       sensors=(SENSOR,)), seed=3)
    if faults:
        eng.set_faults(faults)
    names = [c.name for c in eng.channels]
    eng.step(2000)
    data = eng.step(int(seconds * fs)).data
    return data[:, names.index(channel)].copy(), data[:, names.index("carrier_shaft.angle")].copy()


def _envelope_spectrum(x, band):
    sos = scipy.signal.butter(4, band, "bandpass", fs=FS, output="sos")
    env = np.abs(scipy.signal.hilbert(scipy.signal.sosfiltfilt(sos, x - x.mean())))
    env -= env.mean()
    w = np.hanning(len(env))
    return np.abs(np.fft.rfft(env * w)) * 2.0 / w.sum()


def _at(spectrum, f_hz, n):
    i = int(round(f_hz / (FS / n)))
    return float(spectrum[i - 1:i + 2].max())


@pytest.fixture(scope="module")
def rig():
    model = assemble(config_from_dict(engine_rig_dict(21, 39, rolling_elements=True)))
    return model, _run(model)[0]


@pytest.mark.parametrize("gear, flank, which, multiple", [
    ("stage1.sun", None, "sun_fault_hz", 1), ("stage1.ring", None, "ring_fault_hz", 1),
    ("stage1.planet2", "sun", "planet_fault_hz", 1), ("stage1.planet2", "both", "planet_fault_hz", 2)])
def test_a_local_tooth_fault_repeats_at_its_characteristic_frequency(rig, gear, flank, which, multiple):
    """A 2 mm chip across one tooth: the ring sensor's envelope (1.5-3.5 f_m) gains lines at the Feng & Zuo frequency
    of the faulted gear (sun N f_m / Z_s, ring N f_m / Z_r, a planet's flank f_m / Z_p, both flanks 2 f_m / Z_p) and its
    harmonics, several times the healthy gearbox's there (the ring's first line is the planet-pass frequency, which
    the healthy gearbox has too), and not half-way between them. On both flanks the second line of one flank's rate
    is the strongest: the sun-side and ring-side impacts half a planet revolution apart."""
    model, healthy = rig
    f = model.planetary[0].frequencies(SPEED)
    band = (1.5 * f.mesh_hz, 3.5 * f.mesh_hz)
    defect = {"gear": gear, "tooth": 3, "kind": "chip", "size_mm": 2.0, "width_fraction": 1.0}
    if flank:
        defect["flank"] = flank
    x, _ = _run(model, {"tooth_defects": [defect]})
    h, e = _envelope_spectrum(healthy, band), _envelope_spectrum(x, band)
    ff = multiple * getattr(f, which)
    gains = [_at(e, j * ff, len(x)) / _at(h, j * ff, len(x)) for j in (1, 2, 3, 4)]
    assert max(gains) > 3.0 and sorted(gains)[-2] > 2.0, gains
    if multiple == 1:
        assert _at(e, 1.5 * ff, len(x)) / _at(h, 1.5 * ff, len(x)) < max(gains) / 3, gains
    else:
        assert gains[0] > 3 * _at(e, 0.5 * ff, len(x)) / _at(h, 0.5 * ff, len(x))


def test_the_planet_tsa_puts_a_planet_fault_on_its_planet():
    """McFadden's windowed averages of the ring sensor, one per planet: a chip on one planet's ring-side flank shows
    most in that planet's average (its deviation from the healthy gearbox's average, max over the revolution
    against the healthy average's RMS), for a fault on planet 1 and on planet 2. In this lumped model the other planets
    take up the faulted planet's load as it loses contact (their mesh forces change by about half as much), so they
    show the fault too, through their own windows; the faulted one shows it about twice as strongly."""
    model = assemble(config_from_dict(engine_rig_dict(21, 39, helix_deg=7.5, width_deg=120.0, local_mass_kg=1.0)))
    stage = model.planetary[0]
    seconds = 2.0

    def carrier_samples(x, angle, per_rev=512):
        a = np.unwrap(angle)
        t = np.arange(len(x))
        n = int((a[-1] - a[0]) / (2 * math.pi) * per_rev)
        return CubicSpline(t, x)(np.interp(a[0] + 2 * math.pi * np.arange(n) / per_rev, a, t)), a[0]

    xh, angle = _run(model, seconds=seconds, fs=20_000.0)
    healthy, a0 = carrier_samples(xh, angle)
    for planet in (1, 2):
        xf, _ = _run(model, {"tooth_defects": [{"gear": f"stage1.planet{planet}", "tooth": 5, "kind": "chip",
                                                "size_mm": 2.0, "flank": "ring"}]}, seconds=seconds,
                      fs=20_000.0)
        faulty, _ = carrier_samples(xf, angle)
        score = []
        for n in range(3):
            kw = dict(ring_teeth=99, planet_teeth=39, planet_angle_rad=stage.planet_angles_rad[n],
                      sensor_angle_rad=math.pi / 2, samples_per_rev=512, carrier_angle0_rad=a0)
            gh, gf = planet_tsa(healthy, 512, **kw), planet_tsa(faulty, 512, **kw)
            assert gh.complete and gf.complete
            score.append(np.max(np.abs(gf.samples - gh.samples)) / np.std(gh.samples))
        own = score[planet - 1]
        others = [s for n, s in enumerate(score) if n != planet - 1]
        assert own > 1.3 * max(others), score


@pytest.mark.parametrize("kind", ["inner", "outer"])
def test_a_planet_bearing_defect_repeats_at_its_exchanged_race_frequency(rig, kind):
    """A 0.5 mm spall on planet 1's pin (the stationary race: Z (1 + gamma) / 2 impacts per planet revolution
    relative to the carrier) or its bore (the turning race: Z (1 - gamma) / 2): the ring sensor's envelope (0.5-4 kHz)
    shows that line and its second harmonic well above the healthy gearbox's."""
    model, healthy = rig
    stage = model.planetary[0]
    geometry = stage.config.planets.bearing.rolling_elements
    f_rel = abs(stage.train.speed_ratio["planet_relative"]) * SPEED / (2 * math.pi)
    x, _ = _run(model, {"bearing_defects": [{"bearing": "stage1.planet1", "kind": kind, "size_mm": 0.5}]})
    band = (500.0, 4000.0)
    h, e = _envelope_spectrum(healthy, band), _envelope_spectrum(x, band)
    f0 = rates_per_planet_rev(kind, geometry) * f_rel
    assert _at(e, f0, len(x)) > 5 * _at(h, f0, len(x))
    assert _at(e, 2 * f0, len(x)) > 3 * _at(h, 2 * f0, len(x))

"""The planetary CM toolkit on signals built to a known answer: the planet and sun windowed TSAs (McFadden 1991,
1994) recover each gear's own periodic signal from a fixed sensor's mixture, and the fault frequencies are the
textbook ones."""

import math

import numpy as np
import pytest

from gear_rig.cm.planetary import fault_frequencies, planet_tsa, sun_tsa, window

ZS, ZP, ZR, N = 21, 39, 99, 3
PSI = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)
SENSOR = math.radians(75.0)
PER_REV = 2048          # samples per carrier revolution


def _planet_signal(n: int, theta_p: np.ndarray) -> np.ndarray:
    """Planet n's own vibration as a function of its angle relative to the carrier: its mesh (order Z_p), a low
    order, and a bump at a place of its own (a 'tooth fault' on a different tooth of each planet)."""
    bump = np.exp(-0.5 * ((np.mod(theta_p - 1.0 - n, 2 * math.pi) - math.pi) / 0.05) ** 2)
    return np.cos(ZP * theta_p + 0.3 * n) + 0.3 * np.cos(2 * theta_p) + (n + 1) * bump


def test_each_planets_windowed_average_is_its_own_signal():
    """A fixed sensor that sees planet n through its window only while it is within 60 deg: every planet's TSA is its
    own signal (the other planets' never overlap it), to the linear filing's interpolation error, and complete."""
    revs = 12
    theta_c = 2 * math.pi * np.arange(revs * PER_REV) / PER_REV
    theta_p = -(ZR / ZP) * theta_c
    x = sum(window(PSI[n] + theta_c - SENSOR, "rectangular", 2 * math.pi / 3) * _planet_signal(n, theta_p)
            for n in range(N))
    grid = 2 * math.pi * np.arange(512) / 512
    for n in range(N):
        avg = planet_tsa(x, PER_REV, ring_teeth=ZR, planet_teeth=ZP, planet_angle_rad=PSI[n], sensor_angle_rad=SENSOR,
                         samples_per_rev=512)
        assert avg.complete
        truth = _planet_signal(n, grid)
        assert np.max(np.abs(avg.samples - truth)) < 0.02 * np.max(np.abs(truth))
        assert np.argmax(avg.samples) == np.argmax(truth)


def test_the_sun_average_collects_every_planets_meshing_with_each_sun_tooth():
    """The sun's vibration reaches the sensor through whichever planet meshes with it there: the signal is the
    sun's periodic function of the sun tooth facing the planet nearest the sensor; the sun TSA recovers it."""
    revs = 12
    theta_c = 2 * math.pi * np.arange(revs * PER_REV) / PER_REV
    theta_s = (ZR / ZS) * theta_c

    def sun(beta):
        return np.cos(ZS * beta) + np.exp(-0.5 * ((np.mod(beta - 2.0, 2 * math.pi) - math.pi) / 0.05) ** 2)

    x = sum(window(p + theta_c - SENSOR, "rectangular", 2 * math.pi / 3) * sun(theta_s - p) for p in PSI)
    avg = sun_tsa(x, PER_REV, sun_teeth=ZS, ring_teeth=ZR, planet_angles_rad=PSI, sensor_angle_rad=SENSOR,
                  samples_per_rev=512)
    truth = sun(2 * math.pi * np.arange(512) / 512)
    assert avg.complete and np.max(np.abs(avg.samples - truth)) < 0.02 * np.max(np.abs(truth))


def test_a_short_record_leaves_points_unfilled_and_windows_check_their_arguments():
    x = np.ones(PER_REV // 8)       # an eighth of a carrier revolution: the planet shows part of its revolution
    avg = planet_tsa(x, PER_REV, ring_teeth=ZR, planet_teeth=ZP, planet_angle_rad=SENSOR, sensor_angle_rad=SENSOR)
    assert not avg.complete and np.isnan(avg.samples).any() and np.all(avg.coverage >= 0)
    assert np.all(avg.samples[avg.coverage > 0] == 1.0)
    with pytest.raises(ValueError, match="window must be one of"):
        window(0.0, "gauss")
    with pytest.raises(ValueError, match="width_rad"):
        window(0.0, "hann", 7.0)


def test_the_fault_frequencies_are_feng_and_zuos():
    """Ring fixed, sun in at f_s: f_c = f_s Z_s / (Z_s + Z_r), f_m = Z_r f_c, the sun's local fault N (f_s - f_c),
    a planet's f_m / Z_p, the ring's N f_c (= the planet-pass frequency)."""
    fs_hz = 25.0
    f = fault_frequencies(ZS, ZR, ZP, N, "ring", "sun", 2 * math.pi * fs_hz)
    fc = fs_hz * ZS / (ZS + ZR)
    assert f.carrier_hz == pytest.approx(fc) and f.mesh_hz == pytest.approx(ZR * fc)
    assert f.sun_fault_hz == pytest.approx(N * (fs_hz - fc))
    assert f.planet_fault_hz == pytest.approx(ZR * fc / ZP)
    assert f.ring_fault_hz == pytest.approx(N * fc) == pytest.approx(f.planet_pass_hz)

"""Discrete/random separation (gear_rig.cm.separation): cepstral pre-whitening flattens the spectrum exactly and lets
an impact train's rate through the gears' lines; the synchronous residual removes what repeats exactly."""

import numpy as np
import pytest

from gear_rig.cm import cepstral_prewhitening, envelope_spectrum, synchronous_residual

FS = 20_000.0


def test_prewhitening_has_unit_magnitude_and_keeps_the_phase():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(4096) * np.linspace(0.1, 3.0, 4096)
    w = cepstral_prewhitening(x)
    spec = np.fft.rfft(w)
    assert np.allclose(np.abs(spec[1:]), 1.0, rtol=1e-9)
    assert abs(spec[0]) < 1e-9
    ref = np.fft.rfft(x - x.mean())
    assert np.allclose(np.angle(spec[1:-1]), np.angle(ref[1:-1]), atol=1e-9)


def test_an_impact_train_under_strong_lines_shows_its_rate_after_prewhitening():
    """Impacts at 107 Hz ringing at 4 kHz, 40 dB under two mesh-like tones (the beat of 2.0 and 2.15 kHz is a 150 Hz
    envelope line): raw, the envelope's largest line is the tones' beat; whitened, the impact rate."""
    n = int(2 * FS)
    t = np.arange(n) / FS
    rng = np.random.default_rng(1)
    x = 10 * np.sin(2 * np.pi * 2000 * t) + 10 * np.sin(2 * np.pi * 2150 * t) + 0.01 * rng.standard_normal(n)
    ring = np.exp(-t[:200] * 800) * np.sin(2 * np.pi * 4000 * t[:200])
    impacts = np.zeros(n)
    impacts[(np.arange(0, 2, 1 / 107.0) * FS).astype(int)] = 1.0
    x += 0.3 * np.convolve(impacts, ring)[:n]
    def lines(sig):
        f, a = envelope_spectrum(sig, FS)
        sel = (f > 20) & (f < 400)
        return f[sel][np.argmax(a[sel])], a[np.argmin(np.abs(f - 107.0))], a[np.argmin(np.abs(f - 150.0))]

    peak, rate, beat = lines(x)
    assert peak == pytest.approx(150.0, abs=1.0) and rate < 0.1 * beat
    peak, rate, beat = lines(cepstral_prewhitening(x))
    assert min(abs(peak - h * 107.0) for h in (1, 2, 3)) <= 1.0 and rate > 2 * beat


def test_synchronous_residual_removes_the_periodic_part_exactly():
    rng = np.random.default_rng(2)
    period = 250
    pattern = rng.standard_normal(period)
    noise = 0.1 * rng.standard_normal(period * 40)
    r = synchronous_residual(np.tile(pattern, 40) + noise, period)
    expect = synchronous_residual(noise, period)
    assert np.allclose(r, expect, atol=1e-12)
    assert np.std(r) == pytest.approx(0.1 * np.sqrt(39 / 40), rel=0.05)
    with pytest.raises(ValueError, match="two periods"):
        synchronous_residual(np.zeros(300), period)

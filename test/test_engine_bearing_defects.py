"""Localized bearing defects as a CM engineer finds them: on a housing accelerometer of the default rig, the
kurtogram picks the resonance band the impacts excite, and the envelope spectrum of that band has its largest line
at the defect frequency computed from the bearing's geometry (McFadden & Smith 1984; Randall & Antoni 2011), with
the modulation sidebands of each kind; a healthy bearing shows none of it. Also: the fault takes effect at the
sample it is set, its label carries it, and the engine stays bit-identical for any block cut."""

import math

import numpy as np
import pytest

from gear_rig.cm.kurtogram import fast_kurtogram
from gear_rig.cm.spectra import amplitude_spectrum, envelope_spectrum
from gear_rig.engine import Engine, EngineSettings
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.bearings.kinematics import defect_frequencies
from gear_rig.model.config_load import load_config

from rigs import DEFAULT_RIG

FS = 50_000.0
F_SHAFT = 25.0                  # input shaft (shaft1) rev/s
SECONDS = 4.0
BEARING = "b1a"
CHANNEL = f"acc_{BEARING}.y"


@pytest.fixture(scope="module")
def model():
    return assemble(load_config(DEFAULT_RIG))


def _run(model, kind=None, size_mm=0.5, seconds=SECONDS, seed=3):
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=2 * math.pi * F_SHAFT,
                                       initial_torque_n_m=200.0), seed=seed)
    if kind is not None:
        eng.set_faults({"bearing_defects": [{"bearing": BEARING, "kind": kind, "size_mm": size_mm}]})
    return eng.step(int(seconds * FS)).column(CHANNEL).copy()


@pytest.fixture(scope="module")
def runs(model):
    return {kind: _run(model, kind) for kind in (None, "outer", "inner", "ball", "cage")}


@pytest.fixture(scope="module")
def rates(model):
    geometry = next(b for b in model.config.bearings if b.name == BEARING).rolling_elements
    f = defect_frequencies(geometry)
    return {"fr": F_SHAFT, "ftf": f.ftf * F_SHAFT, "bpfo": f.bpfo * F_SHAFT, "bpfi": f.bpfi * F_SHAFT,
            "bsf": f.bsf * F_SHAFT}


def _band(x):
    k = fast_kurtogram(x, FS)
    lo, hi = k.band_hz()
    return (max(lo, 50.0), min(hi, 0.49 * FS)), k


def _line(f, a, at, bins=1):
    i = int(round(at / (f[1] - f[0])))
    return a[max(i - bins, 0):i + bins + 1].max()


def _largest(f, a, lo, hi):
    sel = (f > lo) & (f < hi)
    return f[sel][np.argmax(a[sel])], np.median(a[sel])


@pytest.mark.parametrize("kind, line, lowest", [("outer", "bpfo", 2.0), ("inner", "bpfi", 1.5), ("ball", "2bsf", 1.5),
                                                ("cage", "ftf", 2.0)])
def test_envelope_spectrum_has_its_largest_line_at_the_defect_frequency(runs, rates, kind, line, lowest):
    """lowest: the search starts above `lowest` x the shaft rate for outer/inner/ball (an inner-race defect's load
    zone modulates at 1x, which shows as a 1x line as strong as BPFI), above `lowest` Hz for the cage."""
    x = runs[kind]
    band, _ = _band(x)
    f, a = envelope_spectrum(x, FS, band)
    target = 2 * rates["bsf"] if line == "2bsf" else rates[line]
    lo = lowest if kind == "cage" else lowest * rates["fr"]
    peak, median = _largest(f, a, lo, 5 * target if kind != "cage" else 60.0)
    bin_hz = f[1] - f[0]
    if kind == "cage":      # one knock per cage revolution: a train of short pulses, every FTF harmonic as strong
        harmonic = round(peak / target)
        assert 1 <= harmonic <= 6 and abs(peak - harmonic * target) <= 1.01 * harmonic * bin_hz, (peak, target)
    elif kind == "ball":    # its impacts land only while the defect is on the rolling track (the spin axis wanders):
        # the line or one of its load-zone sidebands is the largest, and it stands lower than a race defect's
        assert min(abs(peak - target - j * rates["ftf"]) for j in (-1, 0, 1)) <= 1.01 * bin_hz, (peak, target)
        assert 3 * median < _line(f, a, target) < 10 * median
        for side in (-1, 1):
            assert _line(f, a, target + side * rates["ftf"]) > 3 * median
        return
    else:
        assert abs(peak - target) <= 1.01 * bin_hz, (kind, peak, target, band)
    assert _line(f, a, target) > 10 * median
    if kind == "inner":     # amplitude-modulated at the shaft rate by the load zone: +-1x sidebands
        for side in (-1, 1):
            assert _line(f, a, target + side * rates["fr"]) > 5 * median


def test_a_healthy_bearing_shows_no_defect_line(runs, rates):
    x = runs[None]
    for kind, line in (("outer", "bpfo"), ("inner", "bpfi"), ("ball", "bsf")):
        band, _ = _band(runs[kind])          # the band the defect would be looked for in
        f, a = envelope_spectrum(x, FS, band)
        for target in (rates[line], 2 * rates[line]):
            sel = (f > 0.7 * target) & (f < 1.3 * target)
            assert _line(f, a, target) < 4 * np.median(a[sel]), (kind, target)
        fd, ad = envelope_spectrum(runs[kind], FS, band)
        t = 2 * rates["bsf"] if kind == "ball" else rates[line]
        assert _line(fd, ad, t) > 20 * _line(f, a, t)


def test_spectral_kurtosis_peaks_in_the_resonance_band_the_impacts_excite(runs):
    """The kurtogram's best band is where the defect run's spectrum rises above the healthy one (the structural
    and sensor resonances the impacts ring), and its kurtosis is far above the healthy record's best."""
    healthy_band, healthy = _band(runs[None])
    for kind in ("outer", "inner", "ball"):
        (lo, hi), k = _band(runs[kind])
        assert k.best_kurtosis > 3.0 and k.best_kurtosis > 2 * healthy.best_kurtosis, (kind, k.best_kurtosis)
        f, a_defect = amplitude_spectrum(runs[kind], FS)
        _, a_healthy = amplitude_spectrum(runs[None], FS)
        sel = (f > lo) & (f < hi)
        energy_ratio = np.sum(a_defect[sel] ** 2) / np.sum(a_healthy[sel] ** 2)
        outside = (f > 20.0) & ~sel
        assert energy_ratio > 3.0, (kind, (lo, hi), energy_ratio)
        assert energy_ratio > 3 * np.sum(a_defect[outside] ** 2) / np.sum(a_healthy[outside] ** 2)


def test_bigger_defects_ring_harder_without_saturating(model, rates):
    """The envelope line grows with the defect's width (the element's load drop grows with the sagitta w^2/8R)
    and stays finite well below the indicators' saturation."""
    lines = []
    for size in (0.1, 0.3, 1.0):
        x = _run(model, "outer", size, seconds=2.0)
        f, a = envelope_spectrum(x, FS, (5000.0, 12000.0))
        lines.append(_line(f, a, rates["bpfo"]))
    assert lines[0] < lines[1] < lines[2], lines


def test_the_defect_starts_at_the_sample_it_is_set_and_is_labelled(model):
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=2 * math.pi * F_SHAFT,
                                       initial_torque_n_m=200.0), seed=3)
    ref = Engine(model, eng.settings, seed=3)
    a = eng.step(1000).column(CHANNEL).copy()
    b = ref.step(1000).column(CHANNEL).copy()
    assert np.array_equal(a, b)
    eng.set_faults({"bearing_defects": [{"bearing": BEARING, "kind": "outer", "size_mm": 1.0}]})
    assert eng.faults.to_dict()["bearing_defects"] == [
        {"bearing": BEARING, "kind": "outer", "size_mm": 1.0, "angle_deg": 0.0, "slip_std": 0.0075}]
    a = eng.step(20000).column(CHANNEL)
    b = ref.step(20000).column(CHANNEL)
    first = int(np.flatnonzero(np.abs(a - b) > 1e-9 * np.abs(b).max())[0])
    assert first < 50 * 60      # the first impact comes within one BPFO period (~490 samples) plus the ring-up
    eng.set_faults({})
    assert eng.faults.bearing_defects == ()


def test_block_cuts_do_not_change_a_run_with_bearing_defects(model):
    faults = {"bearing_defects": [{"bearing": BEARING, "kind": "inner", "size_mm": 0.5},
                                  {"bearing": "b3b", "kind": "outer", "size_mm": 0.8}]}
    out = []
    for cut in ((6000,), (1000, 333, 4667)):
        eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=2 * math.pi * F_SHAFT,
                                           initial_torque_n_m=150.0), seed=5)
        eng.set_faults(faults)
        out.append(np.vstack([eng.step(n).data.copy() for n in cut]))
    np.testing.assert_allclose(out[1], out[0], rtol=1e-9, atol=1e-12 * np.abs(out[0]).max())


@pytest.mark.parametrize("faults, message", [
    ({"bearing_defects": [{"bearing": "nope", "kind": "outer", "size_mm": 0.5}]}, "is not a bearing"),
    ({"bearing_defects": [{"bearing": "b1a", "kind": "race", "size_mm": 0.5}]}, "kind must be one of"),
    ({"bearing_defects": [{"bearing": "b1a", "kind": "outer", "size_mm": 9.0}]}, "half the element diameter"),
    ({"bearing_defects": [{"bearing": "b1a", "kind": "outer"}]}, "size_mm"),
])
def test_bad_bearing_defects_are_refused_and_the_engine_keeps_its_faults(model, faults, message):
    eng = Engine(model, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=100.0), seed=0)
    eng.set_faults({"bearing_defects": [{"bearing": "b2a", "kind": "ball", "size_mm": 0.3}]})
    with pytest.raises(ConfigError, match=message):
        eng.set_faults(faults)
    assert [d.bearing for d in eng.faults.bearing_defects] == ["b2a"]
    assert np.isfinite(eng.step(500).data).all()


def test_block_cuts_do_not_change_a_defect_under_a_fluctuating_load_and_a_torque_ramp():
    """The load zone follows the commanded load at fixed sample indices: with a motor drive's load fluctuation and
    a torque ramp, any cut into blocks gives the same samples."""
    from gear_rig.resources import default_config_path
    motor = assemble(load_config(default_config_path().parent / "motor_rig.yaml"))
    out = []
    for cut in ((100, 600, 1300), (100, 137, 463, 1, 1299)):
        eng = Engine(motor, EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=150.0, initial_torque_n_m=100.0,
                                           sensors=()), seed=4)
        eng.set_faults({"bearing_defects": [{"bearing": BEARING, "kind": "outer", "size_mm": 1.0}]})
        blocks = [eng.step(cut[0]).data.copy()]
        eng.set_torque_command(160.0, ramp_s=0.02)
        blocks += [eng.step(n).data.copy() for n in cut[1:]]
        out.append(np.vstack(blocks))
    np.testing.assert_allclose(out[1], out[0], rtol=1e-9, atol=1e-12 * np.abs(out[0]).max())


def test_adding_a_defect_on_another_bearing_leaves_the_first_ones_impacts():
    eng = Engine(assemble(load_config(DEFAULT_RIG)), EngineSettings(sample_rate_hz=FS, initial_speed_rad_s=2 * math.pi
                                                                    * F_SHAFT, initial_torque_n_m=200.0), seed=3)
    first = {"bearing": BEARING, "kind": "outer", "size_mm": 0.5}
    eng.set_faults({"bearing_defects": [first]})
    eng.step(1500)
    src = eng.bearing_defects.sources[0][1]
    eng.set_faults({"bearing_defects": [first, {"bearing": "b3b", "kind": "inner", "size_mm": 0.5}]})
    assert eng.bearing_defects.sources[0][1] is src          # the same source: its state and slip stream go on
    eng.step(500)
    assert src.sample_index == 2000

"""Localized bearing defects as impact trains (gear_rig/engine/bearings/defects.py): the envelope spectrum's lines at
the kinematic defect frequencies, the load-zone sidebands, the slip's statistics, closed forms of the amplitude,
depth and transit time, the impulse at any sample rate, block-size invariance, seeds, and the per-sample kernel
against the independent numpy reference."""

import functools
import math
import types

import numpy as np
import pytest

from gear_rig.cm.spectra import amplitude_spectrum, envelope
from gear_rig.engine.bearings.defects import (
    BearingDefectSet,
    BearingDefectSource,
    defect_depths_m,
    defect_model,
    defect_seed,
    load_loss_n,
    load_zone,
    reference_force,
    surface_speed_m_s,
)
from gear_rig.engine.bearings.impact_kernel import E_DIR, E_DQ, E_Q, E_T, E_TIME, S_EVENTS, defect_scan
from gear_rig.engine.faults.bearing import DEFAULT_SLIP_STD, BearingDefect
from gear_rig.model.bearings.hertz import element_stiffness_constant
from gear_rig.model.bearings.kinematics import BearingGeometry, defect_frequencies, defect_rates
from gear_rig.model.bearings.load_zone import load_zone_factor

from rigs import bearing, config_from_dict, single_shaft_dict

GEOM = BearingGeometry(10, 0.014288, 0.0775)          # 6211-class deep-groove ball bearing, zero clearance
FS = 20_000.0
FR_HZ = 40.0                                          # 2400 rpm
DURATION_S = 12.0
LOAD_N = 2000.0
LOAD_DIR = -math.pi / 2                               # the shaft presses down on the bearing
TWO_PI = 2.0 * math.pi


def constant_speed(fs=FS, duration_s=DURATION_S, fr_hz=FR_HZ, phase=0.3):
    n = int(round(fs * duration_s))
    omega = TWO_PI * fr_hz
    return np.mod(phase + omega * np.arange(n) / fs, TWO_PI), np.full(n, omega)


def ramp(fs=FS, duration_s=2.0, f0_hz=5.0, f1_hz=60.0):
    """A run-up from f0 to f1 (shaft Hz): wrapped angle and speed."""
    t = np.arange(int(round(fs * duration_s))) / fs
    omega = TWO_PI * (f0_hz + (f1_hz - f0_hz) * t / duration_s)
    angle = TWO_PI * (f0_hz * t + 0.5 * (f1_hz - f0_hz) * t * t / duration_s) + 1.0
    return np.mod(angle, TWO_PI), omega


@functools.cache
def run(kind, size_mm=0.2, seed=1, load_n=LOAD_N, slip=DEFAULT_SLIP_STD, angle_deg=0.0, geometry=GEOM, fs=FS,
        duration_s=DURATION_S, fr_hz=FR_HZ):
    """(force [n, 2], events) of one defect at constant speed (cached: do not modify the arrays)."""
    src = BearingDefectSource(BearingDefect("b", kind, size_mm, angle_deg, slip), geometry, fs, seed,
                              record_events=True)
    src.set_load(load_n, LOAD_DIR)
    angle, speed = constant_speed(fs, duration_s, fr_hz)
    return src.step(angle, speed), src.event_table()


def envelope_lines(x, fs=FS, band_hz=None):
    """Squared-envelope spectrum with a flat-top window (no scalloping bias between lines on and off a bin)."""
    return amplitude_spectrum(envelope(x, fs, band_hz), fs, window="flattop")


def line(f, a, freq_hz):
    i = int(round(freq_hz / f[1]))
    return a[i - 1:i + 2].max()


def largest_line_hz(f, a, above_hz=2.0):
    sel = f > above_hz
    return f[sel][np.argmax(a[sel])]


# -- spectra ------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("kind", ["outer", "inner", "ball"])
def test_envelope_spectrum_has_its_largest_line_at_the_defect_frequency(kind, seed):
    force, _ = run(kind, seed=seed)
    f, a = envelope_lines(force[:, 1])                           # along the load direction
    target = defect_rates(kind, GEOM).impact_rate * FR_HZ        # BPFO, BPFI, 2 x BSF
    assert abs(largest_line_hz(f, a) - target) <= f[1]


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_cage_defect_gives_a_comb_of_lines_at_ftf(seed):
    """One impact per cage revolution, unmodulated: lines at FTF and its harmonics. With 0.75 % slip the k-th line
    smears over ~2 pi k^2 s^2 FTF = 0.006 k^2 Hz, under a bin of this 12 s record for the first few, so they are about
    equally strong and any of them can be the largest in one record (the largest is at 2 x FTF for three of these
    four seeds): the comb's spacing is the defect frequency, and the FTF line is within 5 % of the largest."""
    force, _ = run("cage", seed=seed)
    f, a = envelope_lines(force[:, 1])
    ftf = defect_frequencies(GEOM).ftf * FR_HZ
    peak = a[f > 2.0].max()
    assert line(f, a, ftf) > 0.95 * peak
    top = largest_line_hz(f, a)
    k = round(top / ftf)
    assert 1 <= k <= 4 and abs(top - k * ftf) <= max(f[1], 0.01 * k * ftf)      # a harmonic, within the slip
    midway = [line(f, a, (k + 0.5) * ftf) / peak for k in (1, 2, 3)]
    assert max(midway) < 0.05


def _predicted_sideband_ratio(kind):
    """|c_1| / c_0 of the squared impact amplitude along the load direction over the carrier's angle (shaft for the
    inner race, cage for an element): McFadden & Smith's sidebands of the (squared) envelope, from the closed-form
    load zone, the load loss and the projection, independent of the kernel."""
    psi = np.linspace(0.0, TWO_PI, 4096, endpoint=False)
    m = defect_model(BearingDefect("b", kind, 0.2), GEOM)
    q_max, eps = load_zone(GEOM, LOAD_N, m.stiffness_constant)
    q = q_max * load_zone_factor(psi, eps, m.exponent)
    depths = [m.depth_inner_m] if kind == "inner" else [m.depth_outer_m, m.depth_inner_m]
    a2 = np.mean([(load_loss_n(q, h, m.stiffness_constant, m.exponent) * np.sin(psi + LOAD_DIR)) ** 2
                  for h in depths], axis=0)
    return abs(np.mean(a2 * np.exp(-1j * psi))) / np.mean(a2)


@pytest.mark.parametrize("kind", ["inner", "ball"])
def test_inner_race_shows_1x_and_rolling_element_ftf_sidebands_of_the_load_zone(kind):
    force, _ = run(kind, seed=1)
    f, a = envelope_lines(force[:, 1], band_hz=(1000.0, 8000.0))   # the pulses' band, above the modulation
    rates = defect_rates(kind, GEOM)
    centre, mod = rates.impact_rate * FR_HZ, rates.modulation_rate * FR_HZ
    expected = _predicted_sideband_ratio(kind)
    assert 0.8 < expected < 0.95
    for sign in (-1, 1):
        assert line(f, a, centre + sign * mod) / line(f, a, centre) == pytest.approx(expected, rel=0.05)
    # the modulation itself: lines at 1x (inner) / FTF (element) of the same order as the defect line
    assert line(f, a, mod) / line(f, a, centre) > 0.5 * expected


def test_outer_race_defect_has_no_shaft_rate_sidebands():
    force, _ = run("outer", seed=1)
    f, a = envelope_lines(force[:, 1], band_hz=(1000.0, 8000.0))
    bpfo = defect_frequencies(GEOM).bpfo * FR_HZ
    for sign in (-1, 1):
        assert line(f, a, bpfo + sign * FR_HZ) < 0.05 * line(f, a, bpfo)


# -- healthy, load zone, amplitude ---------------------------------------------------------------------------------

def test_healthy_bearings_unloaded_bearings_and_defects_outside_the_load_zone_give_zero_force():
    model = types.SimpleNamespace(config=config_from_dict(single_shaft_dict(
        elements=4, bearings=[bearing("b0", 0, 2e8, rolling_elements={"count": 10, "element_diameter_m": 0.014288,
                                                                      "pitch_diameter_m": 0.0775})])))
    angle, speed = constant_speed(duration_s=1.0)
    healthy = BearingDefectSet(model, (), FS, 1, ["rotor"])
    assert healthy.bearings == () and healthy.step(angle[:, None], speed[:, None]).shape == (angle.size, 0, 2)
    unloaded, ev = run("inner", load_n=0.0, duration_s=1.0)
    assert not unloaded.any() and len(ev) > 100 and not ev[:, E_DQ].any()
    # zero clearance: the load zone ends at +-90 deg from the load direction
    outside, ev = run("outer", angle_deg=100.0, duration_s=1.0)
    assert not outside.any() and len(ev) > 100
    inside, _ = run("outer", angle_deg=80.0, duration_s=1.0)
    assert np.abs(inside).max() > 0


def test_outer_race_impacts_carry_the_load_of_the_element_at_the_defect():
    """Stribeck's Q_max = 4.37 F_r / Z at zero clearance, Q(psi) = Q_max cos(psi)^1.5, and the load loss of the
    sagitta depth through Hertz's law; the force points from the bearing centre to the defect."""
    q_max, eps = load_zone(GEOM, LOAD_N)
    assert q_max * GEOM.n_elements / LOAD_N == pytest.approx(4.37, abs=0.01) and eps == pytest.approx(0.5)
    k_n = element_stiffness_constant(GEOM)
    h_out, _ = defect_depths_m(0.2e-3, GEOM)
    for angle_deg in (0.0, 30.0, -60.0):
        force, ev = run("outer", angle_deg=angle_deg, duration_s=1.0)
        psi = math.radians(angle_deg)
        q = q_max * math.cos(psi) ** 1.5
        delta = (q / k_n) ** (2.0 / 3.0)
        assert ev[:, E_Q] == pytest.approx(np.full(len(ev), q), rel=1e-12)
        assert ev[:, E_DQ] == pytest.approx(np.full(len(ev), q - k_n * (delta - h_out) ** 1.5), rel=1e-9)
        beta = LOAD_DIR + psi
        assert np.allclose(force[:, 0] * math.sin(beta), force[:, 1] * math.cos(beta), atol=1e-9 * np.abs(force).max())
        assert np.all(force[:, 0] * math.cos(beta) + force[:, 1] * math.sin(beta) >= 0.0)


def test_load_loss_has_the_linear_hertz_limit_and_saturates_at_the_whole_load():
    k_n, q = element_stiffness_constant(GEOM), 800.0
    delta = (q / k_n) ** (2.0 / 3.0)
    h = 1e-4 * delta
    assert load_loss_n(q, h, k_n, 1.5) / h == pytest.approx(1.5 * k_n * delta ** 0.5, rel=1e-3)   # dQ/d(delta)
    assert load_loss_n(q, 2.0 * delta, k_n, 1.5) == q and load_loss_n(0.0, delta, k_n, 1.5) == 0.0


def test_amplitude_grows_with_defect_size_and_load():
    impulses, peaks = [], []
    for size in (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0):
        force, ev = run("outer", size_mm=size, duration_s=0.5)
        impulses.append(np.sum(ev[:, E_DQ] * ev[:, E_T] / 2.0))
        peaks.append(np.abs(force).max())
    assert np.all(np.diff(impulses) > 0) and np.all(np.diff(peaks) >= 0)
    q_max, _ = load_zone(GEOM, LOAD_N)
    assert peaks[-1] == pytest.approx(q_max, rel=0.01)                 # a large spall unloads the element entirely
    by_load = [np.abs(run("inner", size_mm=0.5, load_n=load, duration_s=0.5)[0]).max()
               for load in (100.0, 500.0, 2000.0, 8000.0)]
    assert np.all(np.diff(by_load) > 0)


def test_depth_is_the_sagitta_over_the_relative_curvature():
    w = 0.3e-3
    flat = BearingGeometry(10, 0.01, 1000.0)                           # a huge pitch circle: flat races
    h_out, h_in = defect_depths_m(w, flat)
    assert h_out == pytest.approx(w * w / (4 * 0.01), rel=1e-4) and h_in == pytest.approx(w * w / (4 * 0.01), rel=1e-4)
    h_out, h_in = defect_depths_m(w, GEOM)
    assert h_out < w * w / (4 * GEOM.element_diameter_m) < h_in        # concave outer race, convex inner race
    r_out = 1.0 / (2.0 / GEOM.element_diameter_m - 2.0 / (GEOM.pitch_diameter_m + GEOM.element_diameter_m))
    assert h_out == pytest.approx(r_out - math.sqrt(r_out ** 2 - w * w / 4), rel=(w / r_out) ** 2)


def test_pulse_lasts_the_transit_time_at_the_rolling_contact_speed():
    omega = TWO_PI * FR_HZ
    v = surface_speed_m_s(omega, GEOM)
    f = defect_frequencies(GEOM)
    ca_d = GEOM.element_diameter_m * math.cos(GEOM.contact_angle_rad)
    assert v == pytest.approx(f.ftf * omega * (GEOM.pitch_diameter_m + ca_d) / 2, rel=1e-12)       # cage x r_outer
    assert v == pytest.approx((1 - f.ftf) * omega * (GEOM.pitch_diameter_m - ca_d) / 2, rel=1e-12)  # rel. inner
    assert v == pytest.approx(f.bsf * omega * GEOM.element_diameter_m / 2, rel=1e-12)              # spin x radius
    for kind in ("outer", "inner", "ball", "cage"):
        _, ev = run(kind, size_mm=1.0, duration_s=0.5)
        assert ev[:, E_T] == pytest.approx(np.full(len(ev), 1.0e-3 / v), rel=1e-9)


# -- rates and slip -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["outer", "inner", "ball", "cage"])
def test_mean_impact_rate_is_the_kinematic_defect_frequency(kind):
    _, ev = run(kind, seed=4)
    intervals = np.diff(ev[:, E_TIME]) / FS
    nominal = 1.0 / (defect_rates(kind, GEOM).impact_rate * FR_HZ)
    assert np.mean(intervals) == pytest.approx(nominal, abs=6 * DEFAULT_SLIP_STD * nominal / math.sqrt(len(intervals)))


@pytest.mark.parametrize("slip", [0.0, 0.0075, 0.015])
def test_slip_jitters_each_interval_by_its_standard_deviation(slip):
    _, ev = run("outer", slip=slip, seed=5)
    intervals = np.diff(ev[:, E_TIME]) / FS * defect_rates("outer", GEOM).impact_rate * FR_HZ    # nominal = 1
    if slip == 0.0:
        assert np.ptp(intervals) < 1e-9
        return
    n = len(intervals)
    assert n > 1900
    assert np.std(intervals, ddof=1) == pytest.approx(slip, rel=5 / math.sqrt(2 * n))
    assert np.mean(intervals) == pytest.approx(1.0, abs=6 * slip / math.sqrt(n))
    e = (intervals - 1.0) / slip
    assert abs(np.mean(e ** 4) / np.mean(e ** 2) ** 2 - 3.0) < 0.5                      # Gaussian
    assert abs(np.corrcoef(e[:-1], e[1:])[0, 1]) < 5 / math.sqrt(n)                  # independent intervals


# -- sample rate, blocks, seeds, reference -------------------------------------------------------------------------

def test_impulse_of_a_short_pulse_is_the_same_at_any_sample_rate():
    """A 0.05 mm defect's pulse (~11 us) is shorter than 4 samples at all these rates: it is stretched with its
    impulse dQ T / 2 kept exactly."""
    totals = []
    for fs in (10_000.0, 40_000.0, 160_000.0):
        force, ev = run("outer", size_mm=0.05, fs=fs, duration_s=0.25)
        assert len(ev) > 30 and ev[-1, E_TIME] + 6 < force.shape[0]          # the last pulse ends in the record
        impulse = np.sum(ev[:, E_DQ] * ev[:, E_T] / 2.0 * np.sin(ev[:, E_DIR]))
        assert np.sum(force[:, 1]) / fs == pytest.approx(impulse, rel=1e-12)
        assert np.abs(force[:, 1]).max() < 0.5 * ev[0, E_DQ]                 # stretched: peak below dQ
        totals.append(impulse)
    assert np.ptp(totals) < 1e-12 * abs(totals[0])


def test_spectrum_below_the_pulse_bandwidth_does_not_depend_on_the_sample_rate():
    spectra = []
    for fs in (25_000.0, 100_000.0):
        force, _ = run("outer", size_mm=2.0, fs=fs, duration_s=1.0)
        spec = np.abs(np.fft.rfft(force[:, 1])) / fs                   # Fourier transform estimate (N s)
        spectra.append(spec[:1501])                                    # 0 .. 1.5 kHz in 1 Hz bins
    big = spectra[0] > 0.01 * spectra[0].max()
    assert big.sum() > 30
    assert np.allclose(spectra[1][big], spectra[0][big], rtol=0.02)


@pytest.mark.parametrize("kind", ["outer", "inner", "ball", "cage"])
def test_blocks_of_any_size_give_the_same_samples(kind):
    angle, speed = ramp(duration_s=1.0)
    defect = BearingDefect("b", kind, 1.5)
    whole = BearingDefectSource(defect, GEOM, FS, 7)
    whole.set_load(LOAD_N, LOAD_DIR)
    reference = whole.step(angle, speed).copy()
    rng = np.random.default_rng(0)
    for sizes in ([1] * 3000, rng.integers(1, 700, 200)):
        cut = BearingDefectSource(defect, GEOM, FS, 7)
        cut.set_load(LOAD_N, LOAD_DIR)
        parts, i = [], 0
        for m in sizes:
            parts.append(cut.step(angle[i:i + m], speed[i:i + m]).copy())
            i += m
        parts.append(cut.step(angle[i:], speed[i:]).copy())
        assert np.array_equal(np.concatenate(parts), reference)


def test_seeds_reproduce_and_each_defect_has_its_own_stream():
    a, _ = run.__wrapped__("inner", seed=11, duration_s=1.0)           # fresh sources, not the cache
    b, _ = run.__wrapped__("inner", seed=11, duration_s=1.0)
    c, _ = run.__wrapped__("inner", seed=12, duration_s=1.0)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    cfg = config_from_dict(single_shaft_dict(elements=4, bearings=[
        bearing(n, node, 2e8, rolling_elements={"count": 10, "element_diameter_m": 0.014288,
                                                "pitch_diameter_m": 0.0775}) for n, node in (("b0", 0), ("b4", 4))]))
    model = types.SimpleNamespace(config=cfg)
    angle, speed = constant_speed(duration_s=0.5)
    one = BearingDefect("b0", "outer", 0.5)
    alone = BearingDefectSet(model, (one,), FS, 3, ["rotor"])
    both = BearingDefectSet(model, (BearingDefect("b4", "ball", 0.5), one), FS, 3, ["rotor"])
    for s in (alone, both):
        s.set_loads({"b0": (LOAD_N, LOAD_DIR), "b4": (500.0, LOAD_DIR)})
    fa = alone.step(angle[:, None], speed[:, None])
    fb = both.step(angle[:, None], speed[:, None])
    assert both.bearings == ("b0", "b4")
    assert np.array_equal(fa[:, 0], fb[:, 0]) and np.abs(fb[:, 1]).max() > 0
    assert defect_seed(3, one).spawn_key != defect_seed(3, BearingDefect("b4", "outer", 0.5)).spawn_key


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("kind", ["outer", "inner", "ball", "cage"])
def test_kernel_agrees_with_the_numpy_reference(kind, direction):
    """Different bookkeeping (per-sample subtraction vs cumulative sums and a sorted search): they agree to the
    rounding of the cumulative phase (~1e-8 of a sample in impact time), in both directions of rotation."""
    geometry = BearingGeometry(9, 0.0127, 0.060, radial_clearance_m=7e-6)
    angle, speed = ramp()
    angle, speed = np.mod(direction * angle, TWO_PI), direction * speed
    defect = BearingDefect("b", kind, 1.0, 25.0)
    src = BearingDefectSource(defect, geometry, FS, 21, record_events=True)
    src.set_load(1500.0, 0.4)
    got = src.step(angle, speed)
    want, ev = reference_force(defect, geometry, FS, 21, angle, speed, 1500.0, 0.4)
    mine = src.event_table()
    assert len(mine) == len(ev) > 20
    revolutions = np.abs(np.diff(np.unwrap(angle))).sum() / TWO_PI
    assert abs(len(ev) - defect_rates(kind, geometry).impact_rate * revolutions) <= 2     # slip walk << 1 impact
    assert np.abs(mine[:, E_TIME] - ev[:, E_TIME]).max() < 1e-6
    assert np.allclose(mine[:, E_DQ], ev[:, E_DQ], rtol=1e-6, atol=1e-9 * ev[:, E_DQ].max())
    assert np.abs(np.angle(np.exp(1j * (mine[:, E_DIR] - ev[:, E_DIR])))).max() < 1e-6
    assert np.abs(got - want).max() < 1e-6 * np.abs(want).max()


def oscillation(fs=FS, duration_s=2.0, amplitude_rad=40.0, f_hz=1.3):
    """The shaft swinging back and forth through several reversals: wrapped angle and speed."""
    t = np.arange(int(round(fs * duration_s))) / fs
    w = TWO_PI * f_hz
    return np.mod(0.7 + amplitude_rad * np.sin(w * t), TWO_PI), amplitude_rad * w * np.cos(w * t)


@pytest.mark.parametrize("kind", ["outer", "inner", "ball", "cage"])
def test_through_reversals_impacts_stay_where_an_element_meets_the_defect_and_kernel_equals_reference(kind):
    """At a reversal the next impact is the one just passed: with no slip every outer-race impact falls where an
    element is over the defect, Z (c - beta_d) / 2 pi an integer (c the cage angle), before and after each
    reversal; the kernel, cut into blocks, agrees with the numpy reference through them."""
    angle, speed = oscillation()
    defect = BearingDefect("b", kind, 1.0, 25.0, slip_std=0.0 if kind == "outer" else DEFAULT_SLIP_STD)
    src = BearingDefectSource(defect, GEOM, FS, 5, record_events=True)
    src.set_load(LOAD_N, LOAD_DIR)
    got = np.vstack([src.step(angle[a:b], speed[a:b]) for a, b in ((0, 7001), (7001, 7002), (7002, angle.size))])
    want, ev = reference_force(defect, GEOM, FS, 5, angle, speed, LOAD_N, LOAD_DIR)
    mine = src.event_table()
    assert len(mine) == len(ev) > 20
    assert np.abs(mine[:, E_TIME] - ev[:, E_TIME]).max() < 1e-6
    assert np.abs(got - want).max() < 1e-6 * np.abs(want).max()
    if kind == "outer":
        rates = defect_frequencies(GEOM)
        unwrapped = np.unwrap(angle)
        phi = np.interp(mine[:, E_TIME], np.arange(angle.size), unwrapped)
        x = GEOM.n_elements * (rates.ftf * phi - mine[:, E_DIR]) / TWO_PI
        assert np.abs(x - np.round(x)).max() < 1e-6, np.abs(x - np.round(x)).max()


@pytest.mark.parametrize("direction", [1, -1])
def test_inner_race_impacts_point_at_the_defect_turning_with_the_shaft(direction):
    angle, speed = ramp(duration_s=1.0)
    angle, speed = np.mod(direction * angle, TWO_PI), direction * speed
    defect = BearingDefect("b", "inner", 0.5, 40.0)
    src = BearingDefectSource(defect, GEOM, FS, 2, record_events=True)
    src.set_load(LOAD_N, LOAD_DIR)
    src.step(angle, speed)
    ev = src.event_table()
    unwrapped = np.unwrap(angle)
    at = np.interp(ev[:, E_TIME], np.arange(angle.size), unwrapped)
    assert np.abs(np.angle(np.exp(1j * (ev[:, E_DIR] - at - math.radians(40.0))))).max() < 1e-9


def test_compiled_kernel_and_its_python_form_give_the_same_samples():
    if not hasattr(defect_scan, "py_func"):
        pytest.skip("numba is not available: the kernel is the Python function already")
    angle, speed = ramp(duration_s=0.2)
    src = BearingDefectSource(BearingDefect("b", "ball", 1.0), GEOM, FS, 9)
    src.set_load(LOAD_N, LOAD_DIR)
    src.step(angle[:10], speed[:10])                  # set up the state and the slip draws
    args = dict(p=src._p, q_max=src.q_max_n, eps=src.epsilon, load_dir=src.load_direction_rad,
                defect_dir=src.defect_direction_rad, jitter=np.random.default_rng(1).standard_normal(200))
    outs = []
    for fn in (defect_scan, defect_scan.py_func):
        state, tail, out, ev = src._state.copy(), src._tail.copy(), np.empty((angle.size - 10, 2)), np.zeros((200, 5))
        fn(angle[10:], speed[10:], args["p"], args["q_max"], args["eps"], args["load_dir"], args["defect_dir"],
           args["jitter"], state, tail, out, ev)
        outs.append((out, state, tail, ev))
    assert outs[0][1][S_EVENTS] > 10
    for x, y in zip(outs[0], outs[1], strict=True):
        assert np.allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(outs[0][0]).max())


def test_bad_loads_and_inputs_are_refused_with_a_clear_message():
    src = BearingDefectSource(BearingDefect("b1a", "outer", 0.5), GEOM, FS, 1)
    for load, direction in ((-1.0, 0.0), (float("nan"), 0.0), (100.0, float("inf"))):
        with pytest.raises(ValueError, match="bearing 'b1a': static load must be finite and >= 0"):
            src.set_load(load, direction)
    with pytest.raises(ValueError, match=r"got shapes \(10,\) and \(9,\)"):
        src.step(np.zeros(10), np.zeros(9))


def test_a_ball_defect_lands_only_while_it_is_on_the_rolling_track():
    """The ball's track offset is a stationary Gaussian sequence (std BALL_WANDER d, correlated over
    BALL_WANDER_IMPACTS impacts): the share of loaded impacts that carry any load loss is P(|offset| < band), the
    mean share of the loss 2 int_0^band (1 - x / band) phi(x) dx; a race defect loses the same at every pass."""
    from scipy.stats import norm

    from gear_rig.engine.bearings.defects import BALL_BAND, BALL_WANDER, defect_model
    m = defect_model(BearingDefect("b", "ball", 0.2), GEOM)
    assert m.wander_m == pytest.approx(BALL_WANDER * GEOM.element_diameter_m)
    _, ev = run("ball", duration_s=60.0)
    loaded = ev[:, E_Q] > 0
    full = ev[loaded, E_DQ]
    k = load_loss_n(ev[loaded, E_Q], np.where(np.arange(ev.shape[0])[loaded] % 2 == 1, m.depth_inner_m,
                                              m.depth_outer_m), m.stiffness_constant, m.exponent)
    share = full / k
    z = m.band_m / m.wander_m
    assert np.mean(share > 0) == pytest.approx(2 * norm.cdf(z) - 1, abs=0.08)
    expect = 2 * (norm.cdf(z) - 0.5 - (norm.pdf(0) - norm.pdf(z)) / z)
    assert np.mean(share) == pytest.approx(expect, abs=0.06)
    assert m.band_m == pytest.approx(BALL_BAND * GEOM.element_diameter_m + 0.1e-3)
    _, outer = run("outer")
    assert np.all(outer[:, E_DQ] > 0)

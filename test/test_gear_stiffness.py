"""Tooth-pair and mesh stiffness: single/double contact phases, ISO 6336-1, Tian's published integrals, helical
smoothing, cracks, contact loss, separations, and convergence of slices, quadrature and tables."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from gear_rig.model.config_load import load_config
from gear_rig.model.gears.errors import FlankDeviation, draw_gear_errors, pair_deviation_m
from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.stiffness import (
    QUADRATURE_NODES,
    TABLE_NODES,
    ContactLoss,
    RootCrack,
    Tooth,
    _pair_table,  # the cached table itself, to check its accuracy
    iso6336_stiffness,
    mean_mesh_stiffness_n_per_m,
    mesh_stiffness_n_per_m,
    normal_stiffness_n_per_m,
    pair_stiffness_n_per_m,
    pair_tables,
    slice_stiffness_per_width,
)
from gear_rig.model.gears.tooth_compliance import (
    STEEL,
    fillet_foundation_compliance_per_width,
    hertz_compliance_per_width,
    max_crack_depth_fraction,
    tooth_compliance_per_width,
)

from rigs import DEFAULT_RIG

A20 = math.radians(20.0)
SPUR = PairGeometry(20, 40, 0.003, A20, 0.0, 0.020)                       # eps_alpha = 1.635
HELICAL = PairGeometry(23, 46, 0.0025, A20, math.radians(20.0), 0.020)    # the default rig's mesh12
UNIT = 1e9                                                                # N/m per m of face width -> N/(mm um)


def _path(pair, n=401):
    return np.linspace(0.0, pair.total_contact_ratio, n)


def test_spur_pair_alternates_double_and_single_contact_at_the_contact_ratio_phases():
    eps = SPUR.transverse_contact_ratio
    assert 1.6 < eps < 1.7
    phase = np.linspace(0.0, 1.0, 2000, endpoint=False)
    k = mesh_stiffness_n_per_m(SPUR, phase).k_n_per_m
    double = phase < eps - 1.0
    assert k[double].min() > 1.3 * k[~double].max()          # two pairs clearly stiffer than one
    drop = np.argmax(-np.diff(k))                             # the largest fall: the second pair leaves
    assert phase[drop + 1] == pytest.approx(eps - 1.0, abs=1.0 / 2000 + 1e-12)
    assert np.mean(double) == pytest.approx(eps - 1.0, abs=1e-3)   # double contact for eps - 1 of the cycle
    # a single pair carries load on [0, eps_alpha) only
    s = np.array([-0.01, 0.0, eps - 1e-9, eps, eps + 0.1])
    k_pair = pair_stiffness_n_per_m(SPUR, s)
    assert k_pair[0] == 0.0 and k_pair[1] > 0 and k_pair[2] > 0 and k_pair[3] == 0.0 and k_pair[4] == 0.0


@pytest.mark.parametrize("z1,z2,module", [(18, 36, 0.003), (20, 40, 0.003), (23, 46, 0.0025), (30, 60, 0.002),
                                          (25, 75, 0.004), (40, 80, 0.002)])
def test_mean_mesh_stiffness_of_steel_spur_gears_is_within_10_percent_of_iso6336(z1, z2, module):
    p = PairGeometry(z1, z2, module, A20, 0.0, 0.020)
    iso = iso6336_stiffness(p)
    # ISO's own values for standard steel spur gears: c' ~ 14, c_gamma ~ 20 N/(mm um) (ISO 6336-1, method B)
    assert 12.0 < iso.c_prime < 15.0
    assert 17.5 < iso.c_gamma_alpha < 23.0
    mean = mean_mesh_stiffness_n_per_m(p) / p.face_width_m / UNIT
    single_max = pair_stiffness_n_per_m(p, np.linspace(0, p.transverse_contact_ratio, 400)).max() / p.face_width_m
    assert mean == pytest.approx(iso.c_gamma_alpha, rel=0.10)
    assert single_max / UNIT == pytest.approx(iso.c_prime, rel=0.10)


HELICAL_PAIRS = [(z1, z2, m, beta) for z1, z2, m in ((18, 36, 0.003), (23, 46, 0.0025), (21, 63, 0.0025),
                                                     (30, 60, 0.002), (40, 80, 0.002)) for beta in (10.0, 20.0, 30.0)]


@pytest.mark.parametrize("z1,z2,module,beta_deg", HELICAL_PAIRS)
def test_mean_mesh_stiffness_of_steel_helical_gears_is_within_the_spur_band_of_iso6336(z1, z2, module, beta_deg):
    """Issue 20 item 5: helical pairs against ISO 6336-1 c_gamma_alpha (method B: virtual teeth z / cos^3(beta), the
    factor cos(beta), eps_alpha of the transverse section) in the band of the spur test above (10 %); with the
    helical calibration (cos^2(beta) on every slice) the helical pair's ratio to ISO is its spur pair's within 2 %.
    The uncorrected thin slices were 1 / cos^2(beta) high: 11-14 % at 20 deg, 31-35 % at 30 deg."""
    p = PairGeometry(z1, z2, module, A20, math.radians(beta_deg), 0.030)
    iso = iso6336_stiffness(p).c_gamma_alpha
    mean = mean_mesh_stiffness_n_per_m(p) / p.face_width_m / UNIT
    assert mean == pytest.approx(iso, rel=0.10)
    spur = PairGeometry(z1, z2, module, A20, 0.0, 0.030)
    spur_ratio = mean_mesh_stiffness_n_per_m(spur) / spur.face_width_m / UNIT / iso6336_stiffness(spur).c_gamma_alpha
    assert mean / iso == pytest.approx(spur_ratio, abs=0.02)


def test_the_default_rigs_helical_meshes_use_their_bodies_bores_and_agree_with_iso6336():
    """The rig's gears carry their bores into the fillet-foundation term (Sainsot h_f = root radius / bore radius:
    gear2 on shaft2's 42.6 mm has h_f = 2.73, gear4 on 80 mm 2.02; gear1's root circle, 54.95 mm, lies inside its
    55 mm shaft: a pinion cut on its shaft). A deeper body is more compliant, so the means fall below those of
    bodies cut on their shafts, and they stay in the ISO band of the spur test (10 %)."""
    from gear_rig.model.gears.pair import pair_of
    cfg = load_config(DEFAULT_RIG)
    expected_bores = {"mesh12": (None, 0.0213), "mesh34": (0.0213, 0.040)}
    for mesh in cfg.meshes:
        p = pair_of(cfg, mesh.gear_a, mesh.gear_b)
        assert (p.bore_radius_1_m, p.bore_radius_2_m) == pytest.approx(expected_bores[mesh.name])
        iso = iso6336_stiffness(p).c_gamma_alpha
        real = mean_mesh_stiffness_n_per_m(p) / p.face_width_m / UNIT
        on_shaft = dataclasses.replace(p, bore_radius_1_m=None, bore_radius_2_m=None)
        cut = mean_mesh_stiffness_n_per_m(on_shaft) / p.face_width_m / UNIT
        assert real < 0.97 * cut
        assert real == pytest.approx(iso, rel=0.10) and cut == pytest.approx(iso, rel=0.10)


def test_potential_energy_terms_reproduce_the_published_integrals_of_tian_2004():
    """Tian 2004 / Wu, Zuo & Parey 2008 give the tooth compliances as integrals over the involute parameter for a
    tooth whose root circle is its base circle; choose the dedendum so that it is, and compare."""
    z = 40
    p = PairGeometry(z, 60, 0.003, A20, 0.0, 0.02, dedendum_coefficient=z * (1 - math.cos(A20)) / 2)
    assert p.root_radius_m(1) == pytest.approx(p.base_radius_m(1), rel=1e-12)
    e, nu = STEEL.youngs_modulus_pa, STEEL.poisson_ratio
    a2 = math.pi / (2 * z) + math.tan(A20) - A20
    s = np.linspace(0.0, p.transverse_contact_ratio, 6)
    got = tooth_compliance_per_width(p, 1, s, n_quad=48)
    for i, si in enumerate(s):
        a1 = float(p.roll_angle_rad(1, si)) - a2

        def den(a):
            return math.sin(a) + (a2 - a) * math.cos(a)

        def bend(a, a1=a1):
            return 3 * (1 + math.cos(a1) * ((a2 - a) * math.sin(a) - math.cos(a))) ** 2 * (a2 - a) * math.cos(a) \
                / (2 * e * den(a) ** 3)

        def shear(a, a1=a1):
            return 1.2 * (1 + nu) * (a2 - a) * math.cos(a) * math.cos(a1) ** 2 / (e * den(a))

        def axial(a, a1=a1):
            return (a2 - a) * math.cos(a) * math.sin(a1) ** 2 / (2 * e * den(a))

        for f, val in ((bend, got.bending[i]), (shear, got.shear[i]), (axial, got.axial[i])):
            ref = scipy.integrate.quad(f, -a1, a2, epsabs=0, epsrel=1e-12)[0]
            assert val == pytest.approx(ref, rel=1e-8)
    assert hertz_compliance_per_width(STEEL) == pytest.approx(4 * (1 - 0.09) / (math.pi * 2.07e11))


def test_foundation_compliance_grows_with_the_body_depth_and_is_clamped_to_the_fit():
    s = np.array([0.3, 0.8, 1.3])
    rf = SPUR.root_radius_m(1)
    c = [fillet_foundation_compliance_per_width(SPUR, 1, s, bore_radius_m=rf / h) for h in (1.4, 2.5, 4.0, 7.0)]
    assert all(np.all(b > a) for a, b in zip(c[:-1], c[1:], strict=True))
    assert np.array_equal(fillet_foundation_compliance_per_width(SPUR, 1, s, bore_radius_m=rf / 1.1),
                          fillet_foundation_compliance_per_width(SPUR, 1, s, bore_radius_m=None))
    with pytest.raises(ValueError, match="bore_radius_m of gear 1 must be in"):
        fillet_foundation_compliance_per_width(SPUR, 1, s, bore_radius_m=rf * 1.01)


def _helical_ratio(eps_beta):
    beta = math.radians(20.0)
    p = PairGeometry(23, 46, 0.0025, A20, beta, eps_beta * math.pi * 0.0025 / math.sin(beta))
    assert p.overlap_ratio == pytest.approx(eps_beta)
    return mesh_stiffness_n_per_m(p).peak_to_peak_ratio


def test_helical_fluctuation_falls_with_overlap_and_vanishes_at_whole_numbers():
    below_one = [_helical_ratio(e) for e in (0.125, 0.25, 0.5, 0.75, 0.9)]
    assert all(b < a for a, b in zip(below_one[:-1], below_one[1:], strict=True))
    for whole in (1.0, 2.0):
        assert _helical_ratio(whole) < 1e-9        # every base pitch of path is covered exactly once
    for frac in (0.25, 0.5, 0.75):                 # one more whole overlap always helps
        assert _helical_ratio(frac + 1.0) < _helical_ratio(frac)


def test_helical_mesh_is_smoother_than_the_spur_pair_of_the_same_transverse_profile():
    spur = PairGeometry(23, 46, 0.0025, A20, 0.0, 0.02)
    assert mesh_stiffness_n_per_m(HELICAL).peak_to_peak_ratio < 0.25 * mesh_stiffness_n_per_m(spur).peak_to_peak_ratio


@pytest.mark.parametrize("pair", [SPUR, HELICAL], ids=["spur", "helical"])
def test_exact_mean_equals_the_average_over_a_mesh_cycle(pair):
    ms = mesh_stiffness_n_per_m(pair, np.linspace(0, 1, 20000, endpoint=False))
    assert ms.k_n_per_m.mean() == pytest.approx(ms.mean_n_per_m, rel=2e-4)


@pytest.mark.parametrize("pair", [SPUR, HELICAL], ids=["spur", "helical"])
def test_zero_crack_is_healthy_exactly_and_a_crack_softens_only_while_its_tooth_is_loaded(pair):
    s = _path(pair)
    healthy = pair_stiffness_n_per_m(pair, s)
    assert np.array_equal(pair_stiffness_n_per_m(pair, s, Tooth(crack=RootCrack(0.0))), healthy)
    assert np.array_equal(pair_stiffness_n_per_m(pair, s, Tooth(), Tooth()), healthy)
    for tooth_1, tooth_2 in ((Tooth(crack=RootCrack(0.3)), None), (None, Tooth(crack=RootCrack(0.3)))):
        cracked = pair_stiffness_n_per_m(pair, s, tooth_1, tooth_2)
        loaded = healthy > 0
        assert np.all(cracked[~loaded] == 0.0)
        assert np.all(cracked[loaded] < healthy[loaded])


def test_crack_through_part_of_the_face_acts_only_while_those_slices_are_in_contact():
    s = _path(HELICAL, 801)
    healthy = pair_stiffness_n_per_m(HELICAL, s, n_slices=40)
    half = pair_stiffness_n_per_m(HELICAL, s, Tooth(crack=RootCrack(0.4, width_fraction=0.5)), n_slices=40)
    # the cracked half of the face (w < b/2) carries load for s in [0, eps_alpha + eps_beta / 2)
    end = HELICAL.transverse_contact_ratio + 0.5 * HELICAL.overlap_ratio
    after = s >= end + 1e-9
    assert np.array_equal(half[after], healthy[after])
    during = (s > 0.01) & (s < end - 0.01)
    assert np.all(half[during] < healthy[during])


def test_crack_lowers_the_stiffness_monotonically_with_depth():
    s = np.linspace(0.05, SPUR.transverse_contact_ratio - 0.05, 30)
    depths = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    ks = [pair_stiffness_n_per_m(SPUR, s, Tooth(crack=RootCrack(d))) for d in depths]
    for a, b in zip(ks[:-1], ks[1:], strict=True):
        # never stiffer (to the tables' 1e-6); equal where the load sits below both cracks' tips (the same crack
        # line bounds the sections there)
        assert np.all(b <= a * (1 + 1e-6)) and b.mean() < a.mean() and b[-1] < a[-1]
    # the 'parallel' limiting line of Tian / Chen & Shao: also monotonic, and not softer than 'tip' (its
    # stress-free region is smaller)
    par = [pair_stiffness_n_per_m(SPUR, s, Tooth(crack=RootCrack(d, limiting_line="parallel")))
           for d in (0.1, 0.3, 0.5)]
    assert np.all(par[1] < par[0]) and np.all(par[2] < par[1])
    assert np.all(par[1] >= ks[3] * (1 - 1e-12))
    # a 10 % crack does not saturate: it costs far less than a 50 % one
    loss = [1 - ks[i].min() / ks[0].min() for i in (1, 5)]
    assert loss[0] < 0.5 * loss[1]


def test_contact_loss_zeroes_exactly_the_slices_and_profile_part_it_covers():
    eps = SPUR.transverse_contact_ratio
    s = (np.arange(500) + 0.5) / 500 * eps
    healthy = pair_stiffness_n_per_m(SPUR, s)
    tip_chip = Tooth(contact_loss=[ContactLoss(0.0, 1.0, 0.8, 1.0)])        # gear 1's tip: s in [0.8 eps, eps)
    k = pair_stiffness_n_per_m(SPUR, s, tip_chip)
    lost = s >= 0.8 * eps
    assert np.all(k[lost] == 0.0) and np.array_equal(k[~lost], healthy[~lost])
    k2 = pair_stiffness_n_per_m(SPUR, s, None, tip_chip)                        # gear 2's tip: s in [0, 0.2 eps)
    lost2 = s < 0.2 * eps
    assert np.all(k2[lost2] == 0.0) and np.array_equal(k2[~lost2], healthy[~lost2])
    half_face = Tooth(contact_loss=[ContactLoss(0.0, 0.5, 0.8, 1.0)])
    k3 = pair_stiffness_n_per_m(SPUR, s, half_face, n_slices=40, coupling_length_m=0.0)     # independent slices
    assert np.allclose(k3[lost], 0.5 * healthy[lost], rtol=1e-12)
    # helical: the chip on the tip of half the face removes load only where those slices reach gear 1's tip
    sh = _path(HELICAL, 801)
    kh = pair_stiffness_n_per_m(HELICAL, sh)
    kc = pair_stiffness_n_per_m(HELICAL, sh, half_face)
    e_h, e_b = HELICAL.transverse_contact_ratio, HELICAL.overlap_ratio
    untouched = (sh < 0.8 * e_h - 1e-9) | (sh > e_h + 0.5 * e_b + 1e-9)
    assert np.array_equal(kc[untouched], kh[untouched])
    assert np.all(kc[~untouched & (sh > 0.8 * e_h + 0.01) & (sh < e_h + 0.5 * e_b - 0.01)]
                  < kh[~untouched & (sh > 0.8 * e_h + 0.01) & (sh < e_h + 0.5 * e_b - 0.01)])
    assert np.all(kc <= kh * (1 + 1e-12))          # the slices' coupling never makes a damaged tooth stiffer


def test_an_elliptical_pit_takes_out_its_chord_of_the_contact_line_below_the_slice_width():
    # spur, independent slices: at profile position xi the pit removes the share of the face its chord covers,
    # W sqrt(1 - ((xi - xi_c) / (L / 2))^2) / b, resolved to 1 / (slices x SUBLINES) of the face
    from gear_rig.model.gears.stiffness import SUBLINES
    eps = SPUR.transverse_contact_ratio
    s = (np.arange(2000) + 0.5) / 2000 * eps
    healthy = pair_stiffness_n_per_m(SPUR, s)
    for f0, f1 in ((0.3, 0.7), (0.49, 0.51)):                # 16 slices wide, and narrower than one slice (0.4)
        pit = Tooth(contact_loss=[ContactLoss(f0, f1, 0.4, 0.6, shape="ellipse")])
        k = pair_stiffness_n_per_m(SPUR, s, pit, n_slices=40, coupling_length_m=0.0)
        x = (s / eps - 0.5) / 0.1
        chord = (f1 - f0) * np.sqrt(np.clip(1.0 - x * x, 0.0, None))
        assert np.allclose(1.0 - k / healthy, chord, atol=2.0 / (40 * SUBLINES))
    # the broken corner: a quarter ellipse from the tip at the face end
    corner = Tooth(contact_loss=[ContactLoss(0.0, 0.5, 0.8, 1.0, shape="corner")])
    k = pair_stiffness_n_per_m(SPUR, s, corner, n_slices=40, coupling_length_m=0.0)
    y = np.clip((1.0 - s / eps) / 0.2, 0.0, 1.0)
    assert np.allclose(1.0 - k / healthy, np.where(s / eps > 0.8, 0.5 * np.sqrt(1.0 - y * y), 0.0),
                       atol=2.0 / (40 * SUBLINES))


def test_coupled_slices_share_a_small_gap_and_lose_a_long_one():
    # the tooth's bending spreads a lost contact's load along the line (Wellauer & Seireg): a gap much shorter than
    # the coupling window loses only its Hertzian part, c_h k' of what independent slices lose; one much longer
    # loses nearly all of it; healthy teeth are unchanged; the loss grows with the gap
    from gear_rig.model.gears.stiffness import coupling_length_m
    wide = PairGeometry(20, 40, 0.003, A20, 0.0, 0.120)                 # a face of 36 coupling lengths
    eps = wide.transverse_contact_ratio
    s = np.array([0.25, 0.5]) * eps                                   # single and double contact
    healthy = pair_stiffness_n_per_m(wide, s)
    assert np.array_equal(pair_stiffness_n_per_m(wide, s, Tooth(), coupling_length_m=1e-3), healthy)
    hertz_share = hertz_compliance_per_width(STEEL) * slice_stiffness_per_width(wide, s)
    losses = []
    for half in (0.00025, 0.0005, 0.005, 0.03, 0.1, 0.45):
        gap = Tooth(contact_loss=[ContactLoss(0.5 - half, 0.5 + half, 0.0, 1.0)])
        free = healthy - pair_stiffness_n_per_m(wide, s, gap, n_slices=480, coupling_length_m=0.0)
        coupled = healthy - pair_stiffness_n_per_m(wide, s, gap, n_slices=480)
        losses.append(coupled / free)
        assert np.all(coupled > 0) and np.all(coupled <= free * (1 + 1e-12))
    # the excess over the Hertzian share is of the order of the gap over the window: it halves with the gap
    excess = [losses[i] / hertz_share - 1.0 for i in (0, 1)]
    assert np.all(excess[0] < 0.05) and np.allclose(excess[1] / excess[0], 2.0, rtol=0.1)
    assert 2 * 0.45 * wide.face_width_m > 30 * coupling_length_m(wide)
    assert np.all(losses[-1] > 0.95)
    assert np.all(np.diff(np.array(losses), axis=0) > 0)
    # on the rig's narrower face the same holds in between: never stiffer, never more than the free slices lose
    for half in (0.01, 0.1):
        gap = Tooth(contact_loss=[ContactLoss(0.5 - half, 0.5 + half, 0.0, 1.0, shape="ellipse")])
        free = pair_stiffness_n_per_m(SPUR, s, gap, coupling_length_m=0.0)
        coupled = pair_stiffness_n_per_m(SPUR, s, gap)
        assert np.all(free <= coupled) and np.all(coupled <= pair_stiffness_n_per_m(SPUR, s))


def test_separation_is_the_stiffness_weighted_mean_deviation():
    eps = SPUR.transverse_contact_ratio
    s = np.linspace(-0.2, eps + 0.2, 300)
    t1 = Tooth(deviation=FlankDeviation(offset_m=2e-6))
    t2 = Tooth(deviation=FlankDeviation(offset_m=-0.5e-6))
    k, e = pair_tables(SPUR, s, t1, t2)
    on = k > 0
    assert np.allclose(e[on], 1.5e-6, rtol=1e-12) and np.all(e[~on] == 0.0)
    # spur: the contact line sits at one profile position; a helix slope averages out over the face
    slope = Tooth(deviation=FlankDeviation(profile_slope_m=4e-6, helix_slope_m=3e-6))
    k, e = pair_tables(SPUR, s, slope)
    assert np.allclose(e[on], 4e-6 * (s[on] / eps - 0.5), rtol=1e-9, atol=1e-15)
    # helical, constant offsets: exact; and a profile slope converges with the slice count
    sh = _path(HELICAL)
    k, e = pair_tables(HELICAL, sh, t1, t2)
    assert np.allclose(e[k > 0], 1.5e-6, rtol=1e-12)
    prof = Tooth(deviation=FlankDeviation(profile_slope_m=5e-6, profile_form_m=(1e-6, -0.5e-6)))
    ref = pair_tables(HELICAL, sh, prof, None, 1280)[1]
    errs = [np.abs(pair_tables(HELICAL, sh, prof, None, n)[1] - ref).max() for n in (10, 40, 160)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-9


def test_separation_of_drawn_gear_errors_on_a_spur_pair_is_their_deviation_at_the_contact_line():
    g1 = draw_gear_errors(23, 0.0306, 0.0025, 0.02, 6, np.random.default_rng(3))
    g2 = draw_gear_errors(46, 0.0612, 0.0025, 0.02, 6, np.random.default_rng(4))
    p = PairGeometry(23, 46, 0.0025, A20, 0.0, 0.02)
    s = np.linspace(0, p.transverse_contact_ratio, 50, endpoint=False)
    d1, d2 = g1.deviation(5), g2.deviation(17)
    k, e = pair_tables(p, s, Tooth(deviation=d1), Tooth(deviation=d2))
    # the helix slopes average out over the face of a spur pair; the rest is the deviation at the contact
    assert np.allclose(e, pair_deviation_m(p, d1, d2, s, zeta=0.5), rtol=1e-9)


def test_slice_count_convergence_with_a_partial_width_crack():
    s = _path(HELICAL)
    tooth = Tooth(crack=RootCrack(0.5, width_fraction=0.37))
    ref = pair_stiffness_n_per_m(HELICAL, s, tooth, n_slices=2560)
    scale = ref.max()
    errs = [np.abs(pair_stiffness_n_per_m(HELICAL, s, tooth, n_slices=n) - ref).max() / scale
            for n in (10, 40, 160, 640)]
    assert all(b < a for a, b in zip(errs[:-1], errs[1:], strict=True))
    assert errs[2] < 5e-3
    # healthy: exact strip integration, independent of the slice count
    assert np.allclose(pair_stiffness_n_per_m(HELICAL, s, n_slices=3), pair_stiffness_n_per_m(HELICAL, s, n_slices=97),
                       rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("crack", [None, RootCrack(0.35), RootCrack(0.7), RootCrack(0.3, limiting_line="parallel")])
def test_quadrature_converges(crack):
    s = np.linspace(0.0, SPUR.transverse_contact_ratio, 9)
    ref = tooth_compliance_per_width(SPUR, 1, s, crack=crack, n_quad=128).tooth
    errs = [np.abs(tooth_compliance_per_width(SPUR, 1, s, crack=crack, n_quad=n).tooth / ref - 1).max()
            for n in (3, 6, 12, 24)]
    assert all(b < a for a, b in zip(errs[:-1], errs[1:], strict=True))
    assert errs[-1] < 1e-8


@pytest.mark.parametrize("pair", [SPUR, HELICAL], ids=["spur", "helical"])
@pytest.mark.parametrize("crack", [None, RootCrack(0.45), RootCrack(0.75), RootCrack(0.3, limiting_line="parallel")])
def test_cached_tables_match_direct_evaluation(pair, crack):
    u = np.linspace(0.0, pair.transverse_contact_ratio, 1001)
    for t1, t2 in ((Tooth(crack=crack), None), (None, Tooth(crack=crack))):
        direct = slice_stiffness_per_width(pair, u, t1, t2)
        table, _ = _pair_table(pair, t1 and t1.effective_crack, t2 and t2.effective_crack, STEEL, (None, None),
                               TABLE_NODES, QUADRATURE_NODES)
        assert np.allclose(table(u), direct, rtol=1e-5, atol=0)
    # the spur pair's stiffness is b times the table
    if pair.helix_angle_rad == 0.0:
        assert np.allclose(pair_stiffness_n_per_m(pair, u[:-1], Tooth(crack=crack)),
                           pair.face_width_m * slice_stiffness_per_width(pair, u[:-1], Tooth(crack=crack)), rtol=1e-6)


def test_deepest_crack_keeps_a_sound_tooth():
    for gear in (1, 2):
        limit = max_crack_depth_fraction(HELICAL, gear)
        assert 0.6 < limit < 0.95
        tooth_compliance_per_width(HELICAL, gear, [0.2, 1.2], crack=RootCrack(limit * 0.999))
        with pytest.raises(ValueError, match="cuts through this tooth"):
            tooth_compliance_per_width(HELICAL, gear, [0.2, 1.2], crack=RootCrack(min(limit * 1.01, 0.999)))


def test_normal_stiffness_conversion():
    assert normal_stiffness_n_per_m(SPUR, 1e8) == pytest.approx(1e8)
    assert normal_stiffness_n_per_m(HELICAL, 1e8) == pytest.approx(1e8 / math.cos(HELICAL.base_helix_angle_rad) ** 2)


BAD = [
    (lambda: RootCrack(1.0), r"RootCrack.depth_fraction must be in \[0, 1\), got 1.0"),
    (lambda: RootCrack(0.2, angle_rad=0.0), r"RootCrack.angle_rad must be in \(0, pi/2\)"),
    (lambda: RootCrack(0.6, limiting_line="parallel"), "passes the centre line"),
    (lambda: RootCrack(0.2, limiting_line="curved"), "RootCrack.limiting_line must be one of"),
    (lambda: ContactLoss(0.5, 0.2, 0.0, 1.0), "ContactLoss needs 0 <= face_from < face_to <= 1"),
    (lambda: ContactLoss(0.0, 1.0, 0.9, 1.2), "ContactLoss needs 0 <= path_from < path_to <= 1"),
    (lambda: ContactLoss(0.0, 1.0, 0.5, 1.0, shape="star"), "ContactLoss.shape must be one of"),
    (lambda: Tooth(crack=0.3), "Tooth.crack must be a RootCrack or None, got 0.3"),
    (lambda: pair_tables(SPUR, [0.1], n_slices=0), "n_slices must be an integer >= 1, got 0"),
    (lambda: pair_tables(SPUR, [0.1], "cracked"), "tooth_1 must be a Tooth or None, got 'cracked'"),
    (lambda: tooth_compliance_per_width(SPUR, 1, [2.0]), r"path positions must be within \[0, eps_alpha"),
    (lambda: iso6336_stiffness(PairGeometry(40, 80, 0.003, A20, 0.0, 0.02, profile_shift_1=1.2,
                                            profile_shift_2=1.0)), r"outside ISO 6336-1's \[-0.5, 2.0\]"),
    (lambda: tooth_compliance_per_width(HELICAL, 2, [0.5], crack=RootCrack(0.9)),
     r"RootCrack depth_fraction 0.9 at 45.0 deg cuts through this tooth \(z = 46\)"),
]


@pytest.mark.parametrize("call,msg", BAD)
def test_bad_input_is_refused(call, msg):
    with pytest.raises(ValueError, match=msg):
        call()

"""The planet-ring (internal) tooth pair's stiffness: the generic involute-tooth energy model against the parallel
meshes' external one, its internal tooth against the rack limit, the pair's mean against ISO 6336-1, and its tables
(path direction, slices, damage, errors)."""

import math

import numpy as np
import pytest

from gear_rig.model.gears import tooth_compliance as external
from gear_rig.model.gears.errors import FlankDeviation
from gear_rig.model.gears.geometry import PairGeometry
from gear_rig.model.gears.stiffness import ContactLoss, RootCrack, Tooth
from gear_rig.model.gears.tooth_compliance import Material
from gear_rig.model.planetary.geometry import InternalPairGeometry, iso6336_internal
from gear_rig.model.planetary.internal_mesh import (
    internal_pair_tables,
    mean_internal_mesh_stiffness_n_per_m,
    pair_teeth,
    slice_stiffness_per_width,
)
from gear_rig.model.planetary.tooth_energy import (
    InvoluteTooth,
    beam_compliance_per_width,
    foundation_compliance_per_width,
    max_crack_depth_fraction,
    tooth_compliance_per_width,
)

ALPHA = math.radians(20.0)


def _pair(z1, z2, helix_deg=0.0):
    return PairGeometry(teeth_1=z1, teeth_2=z2, normal_module_m=0.003, normal_pressure_angle_rad=ALPHA,
                        helix_angle_rad=math.radians(helix_deg), face_width_m=0.03)


def _internal(zp=39, zr=99, helix_deg=7.5, width=0.06, ring_addendum=0.8):
    return InternalPairGeometry(zp, zr, 0.003, ALPHA, math.radians(helix_deg), width,
                                ring_addendum_coefficient=ring_addendum)


@pytest.mark.parametrize("z1, z2, helix", [(21, 39, 7.5), (30, 30, 0.0), (40, 90, 12.0)])
@pytest.mark.parametrize("depth", [0.0, 0.3, 0.6])
def test_the_external_tooth_is_the_parallel_meshes_model(z1, z2, helix, depth):
    """Two implementations of Yang & Lin's cantilever with Sainsot's foundation, one in centre-line coordinates from
    the gear's centre, one from the root: the same compliance, with and without a root crack, for teeth whose root
    circle lies inside (21, 30 teeth) and outside (90 teeth) the base circle."""
    pair = _pair(z1, z2, helix)
    s = np.linspace(0.0, pair.transverse_contact_ratio, 9)
    crack = RootCrack(depth) if depth else None
    for gear, z in ((1, z1), (2, z2)):
        bore = 0.012 if gear == 2 else None
        tooth = InvoluteTooth.standard(z, pair.pitch_radius_m(gear), pair.transverse_pressure_angle_rad, 0.003, 1.0,
                                       1.25, False, bore)
        ref = external.tooth_compliance_per_width(pair, gear, s, crack=crack, bore_radius_m=bore).total
        mine = tooth_compliance_per_width(tooth, pair.roll_length_m(gear, s), crack=crack)
        np.testing.assert_allclose(mine, ref, rtol=1e-12)
    planet = InvoluteTooth.standard(z2, pair.pitch_radius_m(2), pair.transverse_pressure_angle_rad, 0.003, 1.0, 1.25,
                                    False)
    assert max_crack_depth_fraction(planet) == pytest.approx(external.max_crack_depth_fraction(pair, 2), abs=1e-9)


def test_an_internal_tooth_tends_to_the_rack_tooth_as_an_external_one_does():
    """Both kinds of teeth become the basic rack's as z grows, from either side: the bending compliances at the
    same distance from the pitch line differ by O(1 / z) (the difference quarters with each fourfold z)."""
    d = np.linspace(-0.002, 0.0025, 5)
    gaps = []
    for z in (400, 1600, 6400):
        r = z * 0.003 / 2
        ext = InvoluteTooth.standard(z, r, ALPHA, 0.003, 1.0, 1.25, False)
        ring = InvoluteTooth.standard(z, r, ALPHA, 0.003, 0.8, 1.25, True)
        at_pitch = r * math.cos(ALPHA) * math.tan(ALPHA)
        ratio = beam_compliance_per_width(ext, at_pitch + d) / beam_compliance_per_width(ring, at_pitch - d)
        gaps.append(np.max(np.abs(ratio - 1.0)))
    assert gaps[-1] < 3e-3
    assert gaps[0] / gaps[1] == pytest.approx(4.0, rel=0.1) and gaps[1] / gaps[2] == pytest.approx(4.0, rel=0.1)


def test_the_internal_tooth_is_thicker_at_the_root_and_stiffer_than_an_external_one():
    pair = _internal()
    planet, ring = pair_teeth(pair)
    assert ring.root[1] > ring.tip[1] > 0.0
    # at the pitch point the ring's tooth bends less than an external tooth of the same count would
    ext = InvoluteTooth.standard(99, pair.pitch_radius_m(2), pair.transverse_pressure_angle_rad, 0.003, 0.8, 1.25,
                                 False)
    at_pitch = pair.base_radius_m(2) * math.tan(pair.transverse_pressure_angle_rad)
    assert beam_compliance_per_width(ring, at_pitch)[0] < beam_compliance_per_width(ext, at_pitch)[0]
    assert float(foundation_compliance_per_width(ring, at_pitch)) > 0.0


@pytest.mark.parametrize("zs, zp, helix", [(21, 39, 7.5), (21, 39, 0.0), (30, 30, 0.0), (20, 40, 0.0)])
def test_the_internal_pairs_mean_stiffness_is_near_iso_6336(zs, zp, helix):
    """The potential-energy model (ring tooth and foundation included) against ISO 6336-1 method B for the internal
    pair (z_n2 infinite, as the stage's `geometry` stiffness): within 12 % (ISO's regression is for external pairs;
    the parallel meshes' model agrees with it within 5 % there)."""
    pair = _internal(zp, zs + 2 * zp, helix)
    pe = mean_internal_mesh_stiffness_n_per_m(pair, planet_bore_radius_m=0.0225)
    iso = iso6336_internal(pair, Material()).c_gamma_alpha * pair.face_width_m * 1e9
    assert pe == pytest.approx(iso, rel=0.12)


def test_the_tables_sum_to_the_exact_mean_for_any_slicing_and_either_driver():
    """Summed over the pairs in contact, a mesh cycle's mean is b * int k' du, for spur and helical, any slice count,
    the planet or the ring driving (a driving ring runs the same path backwards)."""
    for helix in (0.0, 7.5):
        pair = _internal(helix_deg=helix)
        mean = mean_internal_mesh_stiffness_n_per_m(pair)
        phase = (np.arange(2048) + 0.5) / 2048
        for slices, drives in ((40, True), (7, True), (40, False)):
            s = (phase[:, None] + np.arange(4)[None, :]).ravel()
            k = internal_pair_tables(pair, s, n_slices=slices, planet_drives=drives)[0].reshape(2048, 4).sum(axis=1)
            assert k.mean() == pytest.approx(mean, rel=2e-3 if helix else 1e-4)
    spur = _internal(helix_deg=0.0)
    s = np.linspace(0.001, spur.transverse_contact_ratio - 0.001, 50)
    forward = internal_pair_tables(spur, s, planet_drives=True)[0]
    backward = internal_pair_tables(spur, spur.transverse_contact_ratio - s, planet_drives=False)[0]
    np.testing.assert_allclose(forward, backward, rtol=1e-12)
    np.testing.assert_allclose(forward, spur.face_width_m * slice_stiffness_per_width(spur, s), rtol=1e-6)
    assert np.all(internal_pair_tables(spur, [-0.1, spur.transverse_contact_ratio + 0.01])[0] == 0.0)


def test_damage_acts_on_its_tooth_and_errors_separate_the_flanks():
    pair = _internal(helix_deg=0.0)
    eps = pair.transverse_contact_ratio
    s = np.linspace(0.01, eps - 0.01, 200)
    healthy = internal_pair_tables(pair, s)[0]
    for which in ("planet", "ring"):
        crack = {which: Tooth(crack=RootCrack(0.4))}
        assert np.all(internal_pair_tables(pair, s, **crack)[0] < healthy)
    # a chip of the ring's tip: no contact at the start of the path (u = 0 is A, the ring's tip)
    chip = Tooth(contact_loss=(ContactLoss(0.0, 1.0, 0.8, 1.0),))
    k = internal_pair_tables(pair, s, ring=chip, planet_drives=True)[0]
    assert np.all(k[s < 0.2 * eps - 1e-9] == 0.0) and np.all(k[s > 0.2 * eps + 1e-9] == healthy[s > 0.2 * eps + 1e-9])
    # a planet's tip chip is at E, the end of the path when the planet drives
    k = internal_pair_tables(pair, s, planet=chip, planet_drives=True)[0]
    assert np.all(k[s > 0.8 * eps + 1e-9] == 0.0)
    # a pitch offset separates by the offset; the two teeth's deviations add
    e = internal_pair_tables(pair, s, Tooth(deviation=FlankDeviation(offset_m=2e-6)),
                             Tooth(deviation=FlankDeviation(offset_m=1e-6)))[1]
    np.testing.assert_allclose(e, 3e-6, rtol=1e-12)
    # a profile slope on the ring is read along the ring's own profile (0 root at E, 1 tip at A)
    e = internal_pair_tables(pair, s, ring=Tooth(deviation=FlankDeviation(profile_slope_m=1e-6)))[1]
    np.testing.assert_allclose(e, 1e-6 * ((1.0 - s / eps) - 0.5), atol=1e-15)

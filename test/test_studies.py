"""The seed's studies on the default rig: working conditions, stiffness sweep, mesh damping, calibration."""

import dataclasses

import numpy as np
import pytest

from gear_rig.analysis.modal import modal_analysis
from gear_rig.analysis.studies import (
    PAPER_TABLE2,
    apply_condition,
    damping_levels,
    stiffness_sweep,
    working_conditions,
)
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.config_load import load_config
from gear_rig.model.housing import rigid_housing
from gear_rig.resources import PAPER_RIG, default_config_path

PAPER_TABLE3_HZ = np.array([808.33, 1345.6, 1468.0])


@pytest.fixture(scope="module")
def model():
    """The paper's rig as the seed paper models it: its housing rigid (the studies do this themselves; the
    calibration checks below call modal_analysis directly). test_housing_studies.py checks the equivalence."""
    return assemble(rigid_housing(load_config(default_config_path(PAPER_RIG))))


def test_calibration_within_five_percent_of_paper(model):
    f = modal_analysis(model, 0.0, 3).frequencies_hz
    assert np.all(np.abs(f / PAPER_TABLE3_HZ - 1) < 0.05), f


def test_third_mode_is_first_bending_of_shaft1(model):
    res = modal_analysis(model, 0.0, 3)
    assert res.kinds[2] == "lateral" and res.dominant_shafts[2] == "shaft1"


@pytest.fixture(scope="module")
def conditions(model):
    return working_conditions(model)


def test_conditions_reproduce_table2_parameters(conditions):
    """beta from the driving gears' hands and alpha from the drive shaft come out as the seed tabulates."""
    for row in conditions:
        b12, b34, a12, a34, sgn = PAPER_TABLE2[row.condition]
        assert row.helix_deg == pytest.approx((b12, b34))
        assert row.azimuth_deg == pytest.approx((a12, a34))
        assert row.sgn == sgn


def test_conditions_physical_signs_follow_rotation(model, conditions):
    """Each mesh's sgn is its own driving gear's direction: the two meshes differ when the idler is between."""
    for row in conditions:
        variant = assemble(apply_condition(model.config, row.condition))
        for mesh, sign in zip(variant.train.meshes, row.mesh_signs, strict=False):
            shaft = variant.config.gear(mesh.driving_gear).shaft
            assert sign == np.sign(variant.train.speed_ratio[shaft] * row.sgn)


def test_conditions_move_coupled_modes_but_not_shaft1_bending(conditions):
    f = np.array([r.frequencies_hz for r in conditions])
    assert np.ptp(f[:, 2]) < 1e-3 * f[0, 2]          # the uncoupled mode stays put (seed, sec. 4.1.1)
    assert np.ptp(f[:, 0]) > 1.0 and np.ptp(f[:, 1]) > 1.0


def _with(model, convention, element):
    cfg = model.config
    meshes = tuple(dataclasses.replace(m, element=element) for m in cfg.meshes)
    return assemble(dataclasses.replace(cfg, meshes=meshes, drive=dataclasses.replace(
        cfg.drive, mesh_sign_convention=convention)))


@pytest.mark.parametrize("convention", ["physical", "paper"])
@pytest.mark.parametrize("element", ["consistent", "paper"])
def test_mirror_image_conditions_have_identical_spectra(model, convention, element):
    """Mirroring the rig in the plane of its three shaft axes (y -> -y) flips every hand and every rotation: condition
    pairs (beta, sgn) <-> (-beta, -sgn) are the same machine, for either element and sign convention."""
    rows = working_conditions(_with(model, convention, element))
    f = {r.condition: np.array(r.frequencies_hz) for r in rows}
    for a, b in ((1, 4), (2, 3), (5, 8), (6, 7), (9, 12), (10, 11)):
        np.testing.assert_allclose(f[a], f[b], rtol=1e-7)


def test_one_sgn_per_condition_gives_no_spread_only_with_the_paper_element(model):
    """With one sgn for all meshes (the seed's Table 2 as printed) the seed's element gives all 12 conditions
    identical spectra: its lever arms sit at each gear's own tangent point, and that element has a mirror symmetry
    (hand flip) that the rig itself lacks. The consistent element (one contact point) sees the hand on this
    axially asymmetric rig: a spread of tens of Hz in the first mode (docs/mesh-element.md)."""
    f_paper = np.array([r.frequencies_hz for r in working_conditions(_with(model, "paper", "paper"))])
    assert np.max(np.ptp(f_paper, axis=0)) < 1e-6 * np.max(f_paper)
    f_consistent = np.array([r.frequencies_hz for r in working_conditions(_with(model, "paper", "consistent"))])
    assert np.ptp(f_consistent[:, 0]) > 10.0
    assert np.ptp(f_consistent[:, 2]) < 1e-3 * f_consistent[0, 2]     # shaft 1's bending stays put


def test_condition_out_of_range_is_refused(model):
    with pytest.raises(ConfigError, match="1..12, got 13"):
        apply_condition(model.config, 13)


def test_stiffness_sweep_saturates_and_leaves_bending_mode(model):
    ks = np.geomspace(1e6, 1e10, 9)
    f = stiffness_sweep(model, ks)
    assert np.all(np.diff(f[:, 0]) > 0) and np.all(np.diff(f[:, 1]) > 0)
    assert np.ptp(f[:, 2]) < 1e-3 * f[0, 2]
    growth = np.diff(f[:, 0]) / f[:-1, 0]
    assert growth[-1] < 0.1 * growth[0]                 # levels off at high stiffness


def test_heavy_mesh_damping_raises_coupled_frequencies(model):
    f = damping_levels(model, (1.0, 10.0, 100.0))
    assert np.allclose(f[1], f[0], rtol=1e-3)            # light damping: little effect (Table 3)
    assert f[2, 0] > f[0, 0] + 5 and f[2, 1] > f[0, 1] + 5

"""Rolling-element geometry in the rig file (`bearings[i].rolling_elements`) and the `bearing_defects` fault
descriptors: what they parse to, and a clear error naming the key path for every bad input."""

import copy
import math
import re
import types

import numpy as np
import pytest

from gear_rig.engine.faults.bearing import (
    DEFAULT_SLIP_STD,
    BearingDefect,
    max_size_mm,
    parse_bearing_defects,
    validate_bearing_defects,
)
from gear_rig.errors import ConfigError
from gear_rig.model.assembly import assemble
from gear_rig.model.bearings.kinematics import BearingGeometry, defect_frequencies

from rigs import bearing, config_from_dict, default_dict, single_shaft_dict

# The geometry docs/bearing-defects.md proposes for the default rig (62-series-class deep-groove ball bearings)
PROPOSED = {
    "shaft1": {"kind": "ball", "count": 10, "element_diameter_m": 0.014288, "pitch_diameter_m": 0.0775,
               "radial_clearance_m": 1.0e-5},                                       # 6211 on the 55 mm shaft
    "shaft2": {"kind": "ball", "count": 9, "element_diameter_m": 0.0127, "pitch_diameter_m": 0.065,
               "radial_clearance_m": 7.0e-6},                                       # 6209 on the 42.6 mm shaft
    "shaft3": {"kind": "ball", "count": 10, "element_diameter_m": 0.01905, "pitch_diameter_m": 0.110,
               "radial_clearance_m": 1.2e-5},                                       # 6216 on the 80 mm shaft
}
SIX211 = dict(PROPOSED["shaft1"])


def _rig_with(rolling: dict | None, shaft_diameter_m: float = 0.05):
    extra = {} if rolling is None else {"rolling_elements": rolling}
    return config_from_dict(single_shaft_dict(outer_diameter_m=shaft_diameter_m, elements=4,
                                              bearings=[bearing("b0", 0, 2e8, **extra), bearing("b4", 4, 2e8)]))


def test_rolling_elements_parse_to_the_bearing_geometry():
    b = _rig_with(dict(SIX211, contact_angle_deg=15.0)).bearings[0]
    g = b.rolling_elements
    assert isinstance(g, BearingGeometry)
    assert (g.n_elements, g.element_diameter_m, g.pitch_diameter_m) == (10, 0.014288, 0.0775)
    assert g.contact_angle_rad == pytest.approx(math.radians(15.0), rel=1e-15)
    assert (g.element_kind, g.radial_clearance_m) == ("ball", 1.0e-5)
    assert b.kxx_n_per_m == 2e8                                     # the linear stiffness stays the mean stiffness


def test_a_roller_bearing_takes_its_roller_length():
    g = _rig_with({"kind": "roller", "count": 14, "element_diameter_m": 0.011, "pitch_diameter_m": 0.0775,
                   "roller_length_m": 0.012}).bearings[0].rolling_elements
    assert (g.element_kind, g.roller_length_m) == ("roller", 0.012)


def test_without_the_group_a_bearing_is_todays_linear_bearing_and_the_model_is_unchanged():
    plain = _rig_with(None)
    assert plain.bearings[0].rolling_elements is None
    with_geometry = _rig_with(SIX211)
    a, b = assemble(plain), assemble(with_geometry)
    assert np.array_equal(a.K, b.K) and np.array_equal(a.M, b.M) and np.array_equal(a.C, b.C)


def test_the_proposed_default_rig_geometry_is_valid_and_gives_its_documented_frequencies():
    d = default_dict()
    for b in d["bearings"]:
        b["rolling_elements"] = dict(PROPOSED[b["shaft"]])
    cfg = config_from_dict(d)
    f = {b.shaft: defect_frequencies(b.rolling_elements) for b in cfg.bearings}
    # the table of docs/bearing-defects.md (orders of the shaft rate)
    expected = {"shaft1": (0.4078, 4.0782, 5.9218, 2.6199), "shaft2": (0.4023, 3.6208, 5.3792, 2.4614),
                "shaft3": (0.4134, 4.1341, 5.8659, 2.8005)}
    for shaft, (ftf, bpfo, bpfi, bsf) in expected.items():
        assert (f[shaft].ftf, f[shaft].bpfo, f[shaft].bpfi, f[shaft].bsf) == pytest.approx((ftf, bpfo, bpfi, bsf),
                                                                                           abs=1e-4)


# Catalogue boundary dimensions (bore d, outside diameter D, m) of the 62-series deep-groove ball bearings, keyed by
# (element count, element diameter, pitch diameter): SKF's general catalogue, the pitch diameter taken as (d + D) / 2
CATALOGUE_62 = {(10, 0.014288, 0.0775): ("6211", 0.055, 0.100), (9, 0.0127, 0.065): ("6209", 0.045, 0.085),
                (10, 0.01905, 0.110): ("6216", 0.080, 0.140)}


def test_the_default_rigs_bearings_are_catalogue_bearings_that_go_over_their_journals():
    """Every bearing of the default rig is a 62-series bearing of the catalogue (pitch circle half-way between bore
    and outside diameter) whose bore is the smallest of the series that goes over its shaft's journal (the bores
    step by 5 mm): shaft2's 42.6 mm takes a 6209 (45 mm), not a 6208 (40 mm)."""
    cfg = config_from_dict(default_dict())
    for b in cfg.bearings:
        g = b.rolling_elements
        key = (g.n_elements, g.element_diameter_m, g.pitch_diameter_m)
        assert key in CATALOGUE_62, (b.name, key)
        _, bore, outside = CATALOGUE_62[key]
        assert g.pitch_diameter_m == pytest.approx(0.5 * (bore + outside), rel=1e-12)
        journal = cfg.shaft(b.shaft).segments[0].outer_diameter_m
        assert bore >= journal and bore - 0.005 < journal, (b.name, bore, journal)


def _with(**changes):
    out = dict(SIX211)
    for k, v in changes.items():
        if v is None:
            out.pop(k, None)
        else:
            out[k] = v
    return out


P = "bearings[0].rolling_elements"
BAD = [
    (_with(count=2), f"{P}.count must be >= 3, got 2"),
    (_with(count=10.0), f"{P}.count must be an integer, got 10.0 (float)"),
    (_with(count=300), f"{P}.count must be <= 200, got 300"),
    (_with(count=None), f"{P}.count is required"),
    (_with(element_diameter_m=0.0), f"{P}.element_diameter_m must be > 0, got 0.0"),
    (_with(element_diameter_m=-0.01), f"{P}.element_diameter_m must be > 0, got -0.01"),
    (_with(element_diameter_m="big"), f"{P}.element_diameter_m must be a number, got 'big' (str)"),
    (_with(pitch_diameter_m=0.01), f"{P}.pitch_diameter_m must be > 0.014288, got 0.01"),
    (_with(pitch_diameter_m=float("nan")), f"{P}.pitch_diameter_m must be finite, got nan"),
    (_with(contact_angle_deg=-1.0), f"{P}.contact_angle_deg must be >= 0, got -1.0"),
    (_with(contact_angle_deg=75.0), f"{P}.contact_angle_deg must be <= 60, got 75.0"),
    (_with(kind="needle"), f"{P}.kind must be one of ball, roller, got 'needle'"),
    (_with(kind="roller"), f"{P}.roller_length_m is required"),
    (_with(roller_length_m=0.01), f"{P}.roller_length_m is for rollers; this bearing has kind ball"),
    (_with(radial_clearance_m=-1e-6), f"{P}.radial_clearance_m must be >= 0, got -1e-06"),
    (_with(radial_clearance_m=0.002), f"{P}.radial_clearance_m must be <= 0.001, got 0.002"),
    (_with(inner_groove_curvature=0.5), f"{P}.inner_groove_curvature must be > 0.5, got 0.5"),
    (_with(count=18), f"{P}.count: 18 elements of 0.014288 m do not fit on a pitch circle of 0.0775 m (at most 16), "
                      "got 18"),
    (_with(pitch_diameter_m=0.06), f"{P}.pitch_diameter_m: the inner raceway (pitch minus element diameter x "
                                   "cos(contact angle), 0.045712 m) must be larger than the shaft's diameter 0.05 m "
                                   "at the bearing, got pitch_diameter_m 0.06"),
    (_with(balls=10), f"{P}.balls is not a known key"),
    ("6211", f"{P} must be a mapping, got '6211' (str)"),
]


@pytest.mark.parametrize(("rolling", "message"), BAD, ids=[m.split(" ", 1)[0] + "-" + str(i) for i, (_, m) in
                                                           enumerate(BAD)])
def test_bad_rolling_element_geometry_is_refused_with_its_key_path(rolling, message):
    with pytest.raises(ConfigError, match="^<string>: " + re.escape(message)):
        _rig_with(rolling)


def test_a_roller_bearing_refuses_groove_curvature():
    with pytest.raises(ConfigError, match=re.escape(f"{P}.outer_groove_curvature is for balls")):
        _rig_with({"kind": "roller", "count": 14, "element_diameter_m": 0.011, "pitch_diameter_m": 0.0775,
                   "roller_length_m": 0.012, "outer_groove_curvature": 0.53})


# -- fault descriptors -------------------------------------------------------------------------------------------

def test_bearing_defects_parse_with_defaults():
    got = parse_bearing_defects({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 0.5},
                                                     {"bearing": "b0", "kind": "inner", "size_mm": 1,
                                                      "angle_deg": 30, "slip_std": 0.01}]})
    assert got == (BearingDefect("b0", "outer", 0.5, 0.0, DEFAULT_SLIP_STD), BearingDefect("b0", "inner", 1.0, 30.0,
                                                                                             0.01))
    assert parse_bearing_defects({}) == () and parse_bearing_defects({"bearing_defects": None}) == ()
    assert got[1].to_dict() == {"bearing": "b0", "kind": "inner", "size_mm": 1.0, "angle_deg": 30.0, "slip_std": 0.01}


F = "faults.bearing_defects"
BAD_FAULTS = [
    ({"bearing_defects": {"bearing": "b0"}}, f"{F} must be a list, got dict"),
    ({"bearing_defects": ["b0"]}, f"{F}[0] must be a mapping"),
    ({"bearing_defects": [{"kind": "outer", "size_mm": 1.0}]}, f"{F}[0].bearing is required"),
    ({"bearing_defects": [{"bearing": 3, "kind": "outer", "size_mm": 1.0}]}, f"{F}[0].bearing must be a bearing name"),
    ({"bearing_defects": [{"bearing": "b0", "size_mm": 1.0}]}, f"{F}[0].kind is required"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "race", "size_mm": 1.0}]},
     f"{F}[0].kind must be one of outer, inner, ball, cage, got 'race'"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer"}]}, f"{F}[0].size_mm is required"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 0.0}]}, f"{F}[0].size_mm must be in (0, 1000]"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": True}]},
     f"{F}[0].size_mm must be a finite number, got True"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 1.0, "angle_deg": 400}]},
     f"{F}[0].angle_deg must be in [-360, 360], got 400"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 1.0, "slip_std": 0.2}]},
     f"{F}[0].slip_std must be in [0, 0.05], got 0.2"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 1.0, "depth_mm": 1.0}]},
     f"{F}[0] has unknown key(s) ['depth_mm']"),
    ({"bearing_defects": [{"bearing": "b0", "kind": "outer", "size_mm": 1.0},
                          {"bearing": "b0", "kind": "outer", "size_mm": 2.0, "angle_deg": 20}]},
     f"{F}[1] is a second bearing defect of that kind on ('b0', 'outer') (after {F}[0])"),
]


@pytest.mark.parametrize(("faults", "message"), BAD_FAULTS)
def test_bad_bearing_defects_are_refused_with_their_key_path(faults, message):
    with pytest.raises(ConfigError, match="^" + re.escape(message)):
        parse_bearing_defects(faults)


def test_bearing_defects_are_checked_against_the_model():
    model = types.SimpleNamespace(config=_rig_with(SIX211))
    largest = max_size_mm(model.config.bearings[0].rolling_elements)
    assert largest == pytest.approx(7.144)
    validate_bearing_defects((BearingDefect("b0", "ball", largest),), model)
    cases = [(BearingDefect("b9", "outer", 1.0), f"{F}[0].bearing 'b9' is not a bearing; have ['b0', 'b4']"),
             (BearingDefect("b4", "outer", 1.0), f"{F}[0].bearing 'b4' has no rolling-element geometry (give it a "
                                                 "rolling_elements group in the rig file); bearings with one: ['b0']"),
             (BearingDefect("b0", "inner", 7.2), f"{F}[0].size_mm must be <= 7.144 (half the element diameter of "
                                                 "'b0'), got 7.2")]
    for defect, message in cases:
        with pytest.raises(ConfigError, match="^" + re.escape(message) + "$"):
            validate_bearing_defects((defect,), model)


def test_parsing_does_not_change_its_input():
    d = {"bearing_defects": [{"bearing": "b0", "kind": "cage", "size_mm": 0.3}]}
    before = copy.deepcopy(d)
    parse_bearing_defects(d)
    assert d == before

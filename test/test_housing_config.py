"""The rig file's housing section: defaults, which point each bearing sits in, and a table of bad input with the
error each must give (key path and value)."""

import copy
import re

import pytest

from gear_rig.errors import ConfigError
from gear_rig.model.config_load import parse_config
from gear_rig.model.housing.spec import LumpedHousing, ModalHousing, RigidHousing

from housing_rigs import modal_dict
from rigs import config_from_dict, default_dict, mutated, to_yaml
from rigs import set_at as _set

E = re.escape


def _housing(**changes):
    """Replace whole entries of the default rig's housing section."""
    def mutate(d):
        d["housing"].update(copy.deepcopy(changes))
    return mutate


def _modal(mutation=None):
    def mutate(d):
        d.clear()
        d.update(modal_dict())
        if mutation:
            mutation(d)
    return mutate


def _add_point(point):
    def mutate(d):
        d["housing"]["points"].append(point)
    return mutate


def _point_rename(index, name):
    return _set(["housing", "points", index, "name"], name)


BAD = [
    (_set(["housing", "kind"], "flexible"), E("housing.kind must be one of rigid, lumped, modal, got 'flexible'")),
    (_set(["housing"], {"bodies": []}), E("housing.kind is required")),
    (_set(["housing"], {"kind": "rigid", "bodies": []}), E("housing.bodies is not a known key")),
    (_set(["housing", "lid"], 1.0), E("housing.lid is not a known key")),
    (_set(["housing", "bodies", 0, "colour"], "grey"), E("housing.bodies[0].colour is not a known key")),
    (_set(["housing", "bodies", 1, "mass_kg"], 0.0), E("housing.bodies[1].mass_kg must be > 0, got 0.0")),
    (_set(["housing", "bodies", 0, "position_m"], [0.1, 0.2]),
     E("housing.bodies[0].position_m must be a list of 3 numbers [x, y, z], got [0.1, 0.2]")),
    (_set(["housing", "bodies", 0, "centre_of_mass_m"], [0.1, "a", 0.0]),
     E("housing.bodies[0].centre_of_mass_m[1] must be a finite number, got 'a'")),
    (_set(["housing", "bodies", 0, "inertia_kg_m2"], [0.44, -0.7, 0.61]),
     E("housing.bodies[0].inertia_kg_m2 must be positive definite (an inertia tensor)")),
    (_set(["housing", "bodies", 0, "inertia_kg_m2"], [0.1, 0.1, 0.5]),
     E("housing.bodies[0].inertia_kg_m2: principal moments 0.1, 0.1, 0.5 kg m^2 break the triangle inequality")),
    (_set(["housing", "bodies", 0, "inertia_kg_m2"], [[0.4, 0.1, 0], [0, 0.5, 0], [0, 0, 0.6]]),
     E("housing.bodies[0].inertia_kg_m2 must be symmetric (an inertia tensor), got [0][1] = 0.1 and [1][0] = 0.0")),
    (_set(["housing", "bodies", 0, "inertia_kg_m2"], [[0.4, 0], [0, 0.5]]),
     E("housing.bodies[0].inertia_kg_m2 must be a list of 3 rows of 3 numbers")),
    (_set(["housing", "bodies", 2, "name"], "wall_a"), E("housing.bodies[2].name 'wall_a' is used twice")),
    (_set(["housing", "points", 0, "body"], "lid"),
     E("housing.points[0].body refers to unknown housing body 'lid' (known: casing, wall_a, wall_b)")),
    (_point_rename(1, "b1a"), E("housing.points[1].name 'b1a' is used twice")),
    (_point_rename(10, "shaft1:0"), E("housing.points[10].name must not contain ':' (reserved for 'shaft:node'), "
                                      "got 'shaft1:0'")),
    (_set(["housing", "springs", 0, "point_b"], "nowhere"),
     E("housing.springs[0].point_b refers to unknown housing point 'nowhere' (known: b1a, b2a")),
    (_set(["housing", "springs", 0, "point_b"], "b1a"),
     E("housing.springs[0] ('joint_a') joins points 'wall_a_joint' and 'b1a' of the same body 'wall_a'")),
    (_set(["housing", "springs", 0, "point_b"], "casing_b"),
     E("housing.springs[0] ('joint_a'): points 'wall_a_joint' [0.11, 0.0, 0.03] and 'casing_b' [0.11, 0.0, 0.245] "
       "are 0.215 m apart; a spring joins two bodies at one place")),
    (_set(["housing", "springs", 1, "kzz_n_per_m"], -1.0), E("housing.springs[1].kzz_n_per_m must be >= 0, got -1.0")),
    (_set(["housing", "springs", 1, "stiffness_matrix"], [[1.0] * 6] * 6),
     E("housing.springs[1]: give either stiffness_matrix or kxx_n_per_m")),
    (_set(["housing", "mounts", 0], {"name": "m", "point": "foot1",
                                     "stiffness_matrix": [[1e6] * 6 for i in range(5)]}),
     E("housing.mounts[0].stiffness_matrix must be a list of 6 rows of 6 numbers")),
    (_set(["housing", "mounts", 0], {"name": "m", "point": "foot1",
                                     "stiffness_matrix": [[1e6 if i == j else (5e5 if (i, j) == (0, 1) else 0.0)
                                                           for j in range(6)] for i in range(6)]}),
     E("housing.mounts[0].stiffness_matrix must be symmetric (a stiffness), got [0][1] = 500000.0 and [1][0] = 0.0")),
    (_set(["housing", "mounts", 0], {"name": "m", "point": "foot1",
                                     "stiffness_matrix": [[1e6 if i == j else (2e6 if {i, j} == {0, 1} else 0.0)
                                                           for j in range(6)] for i in range(6)]}),
     E("housing.mounts[0].stiffness_matrix must be positive semidefinite (a stiffness: a passive element), got an "
       "eigenvalue -1e+06")),
    (_set(["housing", "mounts", 0], {"name": "m0", "point": "foot1"}),
     E("housing.mounts[0] ('m0') has neither stiffness nor damping")),
    (_set(["housing", "mounts", 1, "point"], "foot9"), E("housing.mounts[1].point refers to unknown housing point "
                                                         "'foot9'")),
    (_set(["housing", "mounts", 3, "name"], "mount1"), E("housing.mounts[3].name 'mount1' is used twice")),
    (_housing(mounts=[]), E("housing: its springs and mounts leave 6 rigid-body motion(s) free (the first mostly "
                            "body")),
    (_housing(springs=[]), E("housing: its springs and mounts leave 12 rigid-body motion(s) free")),
    (_housing(mounts=[{"name": "m1", "point": "foot1", "kxx_n_per_m": 1e6, "kyy_n_per_m": 1e6, "kzz_n_per_m": 1e6}]),
     E("housing: its springs and mounts leave 3 rigid-body motion(s) free")),
    # which point each bearing sits in
    (_set(["bearings", 0, "housing_point"], "nowhere"),
     E("bearings[0] ('b1a') names 'nowhere', which is not a housing point (housing points: b1a, b2a")),
    (_point_rename(0, "seat1a"),
     E("bearings[0] ('b1a') has no housing_point, so it sits in the point named after it, 'b1a', which is not a "
       "housing point")),
    (_set(["bearings", 0, "housing_point"], 7), E("bearings[0].housing_point must be a non-empty string, got 7 (int)")),
    (_set(["bearings", 0, "housing_point"], "b1b"),
     E("housing point 'b1a' has the name of bearing 'b1a', which sits in point 'b1b'; a point may share a name only "
       "with a bearing that sits in it")),
    (_add_point({"name": "gear1", "body": "casing", "position_m": [0.0, 0.0, 0.0]}),
     E("housing point 'gear1' has the name of a gear or disk")),
    # modal housing
    (_modal(_set(["housing", "modes", 0, "frequency_hz"], 0.0)), E("housing.modes[0].frequency_hz must be > 0, "
                                                                   "got 0.0")),
    (_modal(_set(["housing", "modes", 1, "damping_ratio"], 1.0)), E("housing.modes[1].damping_ratio must be < 1, "
                                                                    "got 1.0")),
    (_modal(_set(["housing", "modes"], [])), E("housing.modes needs at least 1 item(s), got 0")),
    (_modal(_set(["housing", "points", 2, "translation_per_sqrt_kg"], [[0.1, 0.2, 0.3]])),
     E("housing.points[2].translation_per_sqrt_kg must be a list of 2 rows of 3 numbers, got [[0.1, 0.2, 0.3]]")),
    (_modal(_set(["housing", "points", 2, "rotation_rad_per_m_sqrt_kg"], [[0.1, 0.2], [0.1, 0.2]])),
     E("housing.points[2].rotation_rad_per_m_sqrt_kg[0] must be a list of 3 numbers, got [0.1, 0.2]")),
    (_modal(_set(["housing", "points", 0, "shape"], [])), E("housing.points[0].shape is not a known key")),
    (_modal(_set(["housing", "bodies"], [])), E("housing.bodies is not a known key")),
    (_modal(_set(["bearings", 1, "ktx_n_m_per_rad"], 1e5)),
     E("bearings[1] ('b1b') has tilt stiffness (ktx/kty), but housing point 'b1b' gives no "
       "rotation_rad_per_m_sqrt_kg")),
    (_modal(_set(["housing", "mounts"], [{"name": "m", "point": "b1a", "kxx_n_per_m": 1e6, "ktz_n_m_per_rad": 1e3}])),
     E("housing.mounts[0] ('m') resists rotation, but point 'b1a' gives no rotation_rad_per_m_sqrt_kg")),
]


def _id(pattern):
    return pattern.replace("\\", "")[:70]


@pytest.mark.parametrize("mutation,pattern", BAD, ids=[_id(p) for _, p in BAD])
def test_bad_housing_is_rejected_with_key_path_and_value(mutation, pattern):
    with pytest.raises(ConfigError, match=pattern):
        parse_config(to_yaml(mutated(mutation)))


def test_the_table_starts_from_valid_rigs():
    assert isinstance(config_from_dict(default_dict()).housing, LumpedHousing)
    assert isinstance(config_from_dict(modal_dict()).housing, ModalHousing)


def test_no_housing_section_is_a_rigid_housing_and_rigid_keeps_the_bearing_points_unused():
    d = default_dict()
    d.pop("housing")
    assert config_from_dict(d).housing == RigidHousing()
    d["housing"] = {"kind": "rigid"}
    d["bearings"][0]["housing_point"] = "anything"   # a rig switched to rigid keeps its bearing keys
    cfg = config_from_dict(d)
    assert cfg.housing == RigidHousing() and cfg.housing.point_names == ()
    assert cfg.bearings[0].housing_point == "anything" and cfg.bearings[1].housing_point is None


def test_bearings_sit_in_the_point_of_their_name_unless_they_name_one():
    d = default_dict()
    cfg = config_from_dict(d)
    assert [b.housing_point for b in cfg.bearings] == [b.name for b in cfg.bearings]
    d["housing"]["points"][0]["name"] = "seat_b1a"   # no longer a point named b1a, so b1a must name its point
    d["bearings"][0]["housing_point"] = "b2a"         # two bearings may share a point
    cfg = config_from_dict(d)
    assert cfg.bearings[0].housing_point == cfg.bearings[2].housing_point == "b2a"


def test_inertia_as_a_full_tensor_and_a_stiffness_matrix_are_accepted():
    d = default_dict()
    d["housing"]["bodies"][0]["inertia_kg_m2"] = [[0.44, 0.01, 0.0], [0.01, 0.70, 0.0], [0.0, 0.0, 0.61]]
    spring = d["housing"]["springs"][0]
    keys = ("kxx_n_per_m", "kyy_n_per_m", "kzz_n_per_m", "ktx_n_m_per_rad", "kty_n_m_per_rad", "ktz_n_m_per_rad")
    diagonal = [spring.pop(k) for k in keys]
    spring["stiffness_matrix"] = [[diagonal[i] if i == j else 0.0 for j in range(6)] for i in range(6)]
    cfg = config_from_dict(d)
    assert cfg.housing.bodies[0].inertia_kg_m2[0][1] == 0.01
    assert cfg.housing.springs[0].stiffness[2][2] == 3.0e8

"""Helpers for tests: small rig YAML documents built in code, and mutations of the default rig.

Everything goes through the real reader (`parse_config`), so a helper never builds a `RigConfig` that
the YAML path could not produce.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import yaml

from gear_rig.model.config_load import load_yaml, parse_config

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_RIG = REPO_ROOT / "config" / "three_shaft_rig.yaml"
LINEAR_RIG = REPO_ROOT / "test" / "data" / "three_shaft_rig_d325442.yaml"
"""The default rig with the seed's linear meshes (1 um TE, 20 % loaded TE): the rig of the linear-engine tests."""

STEEL = {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3, "density_kg_per_m3": 7800.0}


def steel_shear_modulus_pa() -> float:
    return STEEL["youngs_modulus_pa"] / (2.0 * (1.0 + STEEL["poisson_ratio"]))


def to_yaml(data: dict) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def config_from_dict(data: dict, source: str = "<string>"):
    return parse_config(to_yaml(data), source=source)


def default_dict() -> dict:
    """The default rig file as a plain dict (read with the package's float-friendly loader)."""
    return load_yaml(DEFAULT_RIG.read_text(encoding="utf-8"), str(DEFAULT_RIG))


def linear_dict() -> dict:
    """LINEAR_RIG as a plain dict."""
    return load_yaml(LINEAR_RIG.read_text(encoding="utf-8"), str(LINEAR_RIG))


def mutated(mutation) -> dict:
    """A deep copy of the default rig dict after `mutation(d)` (which edits in place) has run."""
    d = copy.deepcopy(default_dict())
    mutation(d)
    return d



def set_at(path, value):
    """A mutation (for `mutated`) that sets d[...][...] = value along `path` (keys and list indices)."""
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return mutate

def unexcited_dict() -> dict:
    """The default rig with no unbalance, no transmission error and no mesh-stiffness fluctuation."""
    d = default_dict()
    for g in d["gears"]:
        g.pop("eccentricity_m", None)
    for m in d["meshes"]:
        m.pop("transmission_error", None)
        m.pop("stiffness_ratio_pp", None)
        m["tooth_stiffness"] = "constant"     # a contact mesh's geometric stiffness fluctuation is an excitation
    return d


def single_shaft_dict(length_m: float = 1.0, outer_diameter_m: float = 0.05, inner_diameter_m: float = 0.0,
                      elements: int = 20, shear: bool = True, rotary_inertia: bool = True,
                      bearings: list | None = None, disks: list | None = None,
                      material: dict | None = None, direction: str = "ccw") -> dict:
    """One uniform shaft 'rotor' (nodes 0..elements), optional bearings/disks, driven on itself."""
    seg = {"length_m": length_m, "outer_diameter_m": outer_diameter_m, "elements": elements}
    if inner_diameter_m:
        seg["inner_diameter_m"] = inner_diameter_m
    d = {
        "name": "single_shaft",
        "materials": {"steel": dict(material or STEEL)},
        "shafts": [{"name": "rotor", "material": "steel", "segments": [seg],
                    "shear": shear, "rotary_inertia": rotary_inertia}],
        "drive": {"shaft": "rotor", "direction": direction},
    }
    if bearings:
        d["bearings"] = bearings
    if disks:
        d["disks"] = disks
    return d


def single_shaft_config(**kw):
    return config_from_dict(single_shaft_dict(**kw))


def bearing(name: str, node: int, k_n_per_m: float, shaft: str = "rotor", **extra) -> dict:
    return {"name": name, "shaft": shaft, "node": node, "kxx_n_per_m": k_n_per_m, "kyy_n_per_m": k_n_per_m,
            **extra}


def gear(name: str, shaft: str, node: int, teeth: int, hand: str = "spur", helix_deg: float = 0.0,
         module_m: float = 0.003, face_width_m: float = 0.02) -> dict:
    g = {"name": name, "shaft": shaft, "node": node, "teeth": teeth, "normal_module_m": module_m,
         "face_width_m": face_width_m}
    if helix_deg:
        g["helix_angle_deg"] = helix_deg
        g["hand"] = hand
    return g


def triangle_dict() -> dict:
    """Three shafts joined in a closed loop of three external meshes (the loop's speed ratios disagree).

    Tooth counts are equal so that the centre distances close the triangle (equilateral, 60 deg apart);
    only the speed ratios (three sign reversals around an odd loop) are inconsistent.
    """
    names = ("s1", "s2", "s3")
    shafts = [{"name": n, "material": "steel", "segments": [{"length_m": 0.2, "outer_diameter_m": 0.03,
                                                              "elements": 4}]} for n in names]
    gears = []
    for n in names:
        gears.append(gear(f"{n}_g1", n, 1, 30))
        gears.append(gear(f"{n}_g2", n, 3, 30))
    meshes = [
        {"name": "m12", "gear_a": "s1_g1", "gear_b": "s2_g1", "stiffness_n_per_m": 2e8, "azimuth_deg": 0.0},
        {"name": "m23", "gear_a": "s2_g2", "gear_b": "s3_g1", "stiffness_n_per_m": 2e8, "azimuth_deg": 120.0},
        {"name": "m31", "gear_a": "s3_g2", "gear_b": "s1_g2", "stiffness_n_per_m": 2e8, "azimuth_deg": 240.0},
    ]
    bearings = [bearing(f"b_{n}_{e}", e, 1e8, shaft=n) for n in names for e in (0, 4)]
    return {"name": "triangle", "materials": {"steel": dict(STEEL)}, "shafts": shafts, "gears": gears,
            "bearings": bearings, "meshes": meshes, "drive": {"shaft": "s1"}}


def gear_pair_dict(teeth_a: int = 20, teeth_b: int = 35, helix_deg: float = 15.0, azimuth_deg: float = 30.0,
                   direction: str = "ccw") -> dict:
    """Two short shafts on bearings with one helical mesh (gear_a left-handed, gear_b right-handed)."""
    shafts = [{"name": n, "material": "steel", "segments": [{"length_m": 0.2, "outer_diameter_m": 0.04,
                                                              "elements": 4}]} for n in ("sa", "sb")]
    hand_a, hand_b = ("left", "right") if helix_deg else ("spur", "spur")
    gears = [gear("ga", "sa", 2, teeth_a, hand_a, helix_deg), gear("gb", "sb", 2, teeth_b, hand_b, helix_deg)]
    bearings = [bearing(f"b_{n}_{e}", e, 2e8, shaft=n, kzz_n_per_m=1e8 if e == 0 else 0.0)
                for n in ("sa", "sb") for e in (0, 4)]
    meshes = [{"name": "mab", "gear_a": "ga", "gear_b": "gb", "stiffness_n_per_m": 3e8,
               "azimuth_deg": azimuth_deg}]
    return {"name": "pair", "materials": {"steel": dict(STEEL)}, "shafts": shafts, "gears": gears,
            "bearings": bearings, "meshes": meshes, "drive": {"shaft": "sa", "direction": direction}}


def rpm_to_rad_s(rpm: float) -> float:
    return rpm * 2.0 * math.pi / 60.0

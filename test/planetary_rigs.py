"""Helpers for the planetary tests: stage descriptions built in code (for the stage-alone model) and small planetary
rig files as dicts (read through the real config reader)."""

from __future__ import annotations

import copy
import math

from gear_rig.model.planetary.kinematics import assembly_angles_rad
from gear_rig.model.planetary.spec import (
    CentralMember,
    PlanetaryStage,
    PlanetBearing,
    Planets,
    StageMeshSpec,
    Support,
)
from gear_rig.model.planetary.standalone import isotropic_support

from rigs import REPO_ROOT, STEEL, config_from_dict, load_yaml

EXAMPLE_RIG = REPO_ROOT / "config" / "planetary_rig.yaml"

# Central-member supports of the stage alone, Lin & Parker's kind: bearings 1e8 N/m, torsion held by the shafts.
SUPPORTS = {"sun": isotropic_support(1e8, 2e8, 1e6, 1e6),
            "ring": isotropic_support(1e8, 2e8, 1e6, 1e9),
            "carrier": isotropic_support(1e8, 2e8, 1e6, 1e7)}


def stage_spec(count: int = 4, sun_teeth: int = 30, planet_teeth: int = 30, helix_deg: float = 0.0,
               fixed: str = "ring", k_sun_planet: float = 5e8, k_ring_planet: float = 5e8,
               angles_rad=None, bearing: PlanetBearing | None = None) -> PlanetaryStage:
    """A stage of Lin & Parker's (1999) sizes (masses 0.4 / 2.35 / 5.43 / 0.66 kg for sun / ring / carrier / planet,
    their inertias from their I/r^2), 3 mm module, equally spaced planets unless `angles_rad` is given."""
    ring_teeth = sun_teeth + 2 * planet_teeth
    angles = angles_rad if angles_rad is not None else assembly_angles_rad(sun_teeth, ring_teeth, count)

    def member(role, teeth, mass, inertia):
        held = role == fixed
        return CentralMember(role, teeth, mass, inertia, inertia / 2.0, shaft=None if held else role,
                             node=None if held else 0, support=Support((1e9,) * 6) if held else None)

    planets = Planets(count, planet_teeth, tuple(angles), 0.66, 0.61 * 0.035**2, 0.33 * 0.035**2,
                      bearing or PlanetBearing(1e8, 5e7, 1e5))
    hand = "spur" if helix_deg == 0 else "left"
    return PlanetaryStage("stage", member("sun", sun_teeth, 0.4, 0.39 * 0.024**2),
                          member("ring", ring_teeth, 2.35, 3.0 * 0.089**2),
                          member("carrier", 0, 5.43, 6.29 * 0.057**2), planets, 0.003, math.radians(20.0),
                          math.radians(helix_deg), hand, 0.03, StageMeshSpec(k_sun_planet, 0.0),
                          StageMeshSpec(k_ring_planet, 0.0), ring_addendum_coefficient=0.8)


def rig_dict(count: int = 3, fixed: str = "ring", helix_deg: float = 0.0, sun_teeth: int = 30,
             planet_teeth: int = 30, drive: str | None = None, direction: str = "ccw") -> dict:
    """A planetary rig without housing or parallel stage, isotropic everywhere (so the stage's symmetry holds): the
    sun on an input shaft, the carrier (and a turning ring) on shafts of their own, one member fixed. drive: the
    member whose shaft is the input (default: the first turning one of sun, ring, carrier)."""
    shaft = lambda name: {"name": name, "material": "steel",  # noqa: E731
                          "segments": [{"length_m": 0.12, "outer_diameter_m": 0.04, "elements": 4}]}
    bearing = lambda name, s, node: {"name": name, "shaft": s, "node": node, "kxx_n_per_m": 5e8,  # noqa: E731
                                     "kyy_n_per_m": 5e8, "kzz_n_per_m": 2e8, "ktx_n_m_per_rad": 1e5,
                                     "kty_n_m_per_rad": 1e5}
    turning = [r for r in ("sun", "ring", "carrier") if r != fixed]
    members = {}
    for role in ("sun", "ring", "carrier"):
        m = {} if role == "carrier" else {"teeth": sun_teeth if role == "sun" else sun_teeth + 2 * planet_teeth}
        if role == "ring":
            m.update(addendum_coefficient=0.8, rim_outer_diameter_m=0.34)
        if role == "carrier":
            m.update(mass_kg=5.0, polar_inertia_kg_m2=0.04, diametral_inertia_kg_m2=0.025)
        if role == fixed:
            m.update(fixed=True, support={k: 1e9 for k in ("kxx_n_per_m", "kyy_n_per_m", "kzz_n_per_m",
                                                          "ktx_n_m_per_rad", "kty_n_m_per_rad",
                                                          "ktz_n_m_per_rad")})
        else:
            m.update(shaft=f"{role}_shaft", node=4 if role == "sun" else 0)
        members[role] = m
    stage = {"name": "stage1", "material": "steel", "normal_module_m": 0.003, "helix_angle_deg": helix_deg,
             "face_width_m": 0.03, **members,
             "planets": {"count": count, "teeth": planet_teeth, "bore_diameter_m": 0.03,
                         "bearing": {"radial_n_per_m": 2e8, "axial_n_per_m": 1e8, "tilt_n_m_per_rad": 1e5}},
             "sun_planet_mesh": {"stiffness_n_per_m": 5e8}, "ring_planet_mesh": {"stiffness_n_per_m": 6e8}}
    if helix_deg:
        stage["sun_hand"] = "left"
    shafts = [shaft(f"{r}_shaft") for r in turning]
    bearings = [b for r in turning for b in (bearing(f"{r}_a", f"{r}_shaft", 1), bearing(f"{r}_b", f"{r}_shaft", 3))]
    return {"name": "planetary_test_rig", "materials": {"steel": dict(STEEL)}, "shafts": shafts,
            "bearings": bearings, "planetary_stages": [stage],
            "drive": {"shaft": f"{drive or turning[0]}_shaft", "direction": direction}}


def rig_config(**kw):
    return config_from_dict(rig_dict(**kw))


def example_dict() -> dict:
    return copy.deepcopy(load_yaml(EXAMPLE_RIG.read_text(encoding="utf-8"), str(EXAMPLE_RIG)))


def engine_rig_dict(sun_teeth: int = 30, planet_teeth: int = 30, helix_deg: float = 0.0, count: int = 3,
                    window: str = "hann", width_deg: float = 180.0, local_mass_kg: float | None = None,
                    rolling_elements: bool = False, grade: int | None = None) -> dict:
    """`rig_dict` for the time domain: damped (3 % at 0.5 and 4 kHz, mesh dampers), a ring sensor `ring_s` at 90 deg
    on the ring body (no housing: the stage keeps its cyclic symmetry) seeing the ring meshes through `window`;
    optionally rolling-element geometry on the planet bearings and an accuracy grade (tooth errors)."""
    d = rig_dict(count=count, sun_teeth=sun_teeth, planet_teeth=planet_teeth, helix_deg=helix_deg)
    st = d["planetary_stages"][0]
    st["ring_sensors"] = [{"name": "ring_s", "angle_deg": 90.0}]
    st["transfer_path"] = {"window": window, "width_deg": width_deg}
    if local_mass_kg is not None:
        st["transfer_path"]["local_mass_kg"] = local_mass_kg
    st["sun_planet_mesh"]["damping_n_s_per_m"] = 1e3
    st["ring_planet_mesh"]["damping_n_s_per_m"] = 1e3
    if grade is not None:
        st["accuracy_grade"] = grade
    if rolling_elements:
        st["planets"]["bearing"]["rolling_elements"] = {"kind": "roller", "count": 11, "element_diameter_m": 0.005,
                                                        "pitch_diameter_m": 0.022, "roller_length_m": 0.008}
    d["damping"] = {"damping_ratio": 0.03, "frequencies_hz": [500.0, 4000.0]}
    return d

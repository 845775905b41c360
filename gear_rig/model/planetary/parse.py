"""Read the rig file's `planetary_stages:` list (docs/rig-format.md, "planetary_stages[i]") into `PlanetaryStage`s;
every error names its key path and value. Cross-checks with the gear train (speeds, the drive) are in
`gear_rig.model.geartrain`; the housing points of fixed members are resolved in `resolve_member_points`."""

from __future__ import annotations

import dataclasses
import math

from gear_rig.errors import ConfigError
from gear_rig.model.planetary.kinematics import assembly_defect
from gear_rig.model.planetary.spec import (
    ROLES,
    WINDOWS,
    CentralMember,
    PlanetaryStage,
    PlanetBearing,
    Planets,
    RingSensor,
    StageMeshSpec,
    Support,
    TransferPath,
)
from gear_rig.model.schema import Section, quote

MIN_PLANETS, MAX_PLANETS = 3, 7
MAX_TEETH = 10_000
MAX_STIFFNESS = 1e18
SUPPORT_KEYS = ("kxx_n_per_m", "kyy_n_per_m", "kzz_n_per_m", "ktx_n_m_per_rad", "kty_n_m_per_rad", "ktz_n_m_per_rad")
SUPPORT_DAMPING_KEYS = ("cxx_n_s_per_m", "cyy_n_s_per_m", "czz_n_s_per_m", "ctx_n_m_s_per_rad", "cty_n_m_s_per_rad",
                        "ctz_n_m_s_per_rad")


def _annulus(mass_density: float, outer_m: float, inner_m: float, width_m: float) -> tuple[float, float, float]:
    """Mass, polar and diametral inertia of a solid annular disk (the gears' rule in config_load)."""
    ro, ri = outer_m / 2.0, inner_m / 2.0
    m = mass_density * math.pi * (ro**2 - ri**2) * width_m
    return m, 0.5 * m * (ro**2 + ri**2), m * (3.0 * (ro**2 + ri**2) + width_m**2) / 12.0


def _given_inertias(sec: Section) -> tuple[float, float, float]:
    m = sec.number("mass_kg", gt=0)
    ip = sec.number("polar_inertia_kg_m2", gt=0)
    return m, ip, sec.number("diametral_inertia_kg_m2", ip / 2.0, gt=0)


def _support(sec: Section) -> Support:
    k = tuple(sec.number(key, gt=0, le=MAX_STIFFNESS) for key in SUPPORT_KEYS)
    c = tuple(sec.number(key, 0.0, ge=0, le=MAX_STIFFNESS) for key in SUPPORT_DAMPING_KEYS)
    sec.finish()
    return Support(k, c)


def _placement(sec: Section, role: str, stage: str, shafts: dict) -> dict:
    """shaft/node of a turning member, or support/housing_point of the fixed one."""
    fixed = sec.boolean("fixed", False)
    if fixed:
        for key in ("shaft", "node"):
            if sec.has(key):
                raise ConfigError(f"{sec.key_path(key)}: a fixed {role} is held by the housing, not on a shaft; "
                                  "remove the key or fixed: true")
        support = sec.section("support")
        return {"support": _support(support), "housing_point": sec.string("housing_point", f"{stage}_{role}")}
    for key in ("support", "housing_point"):
        if sec.has(key):
            raise ConfigError(f"{sec.key_path(key)} is for a fixed member (fixed: true); this {role} turns with "
                              "its shaft")
    shaft = sec.string("shaft")
    if shaft not in shafts:
        raise ConfigError(f"{sec.key_path('shaft')} refers to unknown shaft {quote(shaft)} "
                          f"(known: {', '.join(shafts) or 'none'})")
    node = sec.integer("node")
    n = shafts[shaft].n_nodes
    if not 0 <= node < n:
        raise ConfigError(f"{sec.key_path('node')} must be in 0..{n - 1} for shaft {shaft!r}, got {node}")
    return {"shaft": shaft, "node": node}


def _gear_member(sec: Section, role: str, stage: str, shafts: dict, pitch_d: float, width: float, rho: float,
                 teeth: int) -> CentralMember:
    place = _placement(sec, role, stage, shafts)
    if sec.has("mass_kg"):
        m, ip, idm = _given_inertias(sec)
    elif role == "sun":
        bore_default = shafts[place["shaft"]].outer_diameter_at_node_m(place["node"]) if "shaft" in place else 0.0
        bore = sec.number("bore_diameter_m", bore_default, ge=0)
        if bore >= pitch_d:
            raise ConfigError(f"{sec.key_path('bore_diameter_m')} must be smaller than the sun's pitch diameter "
                              f"({pitch_d:g} m), got {bore!r}")
        m, ip, idm = _annulus(rho, pitch_d, bore, width)
    else:   # ring: an annulus from the pitch circle to the rim
        rim = sec.number("rim_outer_diameter_m", gt=0)
        if rim <= pitch_d:
            raise ConfigError(f"{sec.key_path('rim_outer_diameter_m')} must be larger than the ring's pitch diameter "
                              f"({pitch_d:g} m), got {rim!r}")
        m, ip, idm = _annulus(rho, rim, pitch_d, width)
    sec.finish()
    return CentralMember(role, teeth, m, ip, idm, **place)


def _carrier(sec: Section, stage: str, shafts: dict) -> CentralMember:
    place = _placement(sec, "carrier", stage, shafts)
    m, ip, idm = _given_inertias(sec)
    sec.finish()
    return CentralMember("carrier", 0, m, ip, idm, **place)


def _mesh(sec: Section | None, path: str) -> StageMeshSpec:
    if sec is None:
        raise ConfigError(f"{path} is required")
    from_geometry = sec.has("stiffness_n_per_m") and sec.raw("stiffness_n_per_m") == "geometry"
    k = float("nan") if from_geometry else sec.number("stiffness_n_per_m", gt=0, le=MAX_STIFFNESS)
    spec = StageMeshSpec(k, sec.number("damping_n_s_per_m", 0.0, ge=0, le=MAX_STIFFNESS), from_geometry,
                         sec.string("mesh_model", "contact", choices=("contact", "linear")),
                         sec.string("tooth_stiffness", "potential_energy", choices=("potential_energy", "constant")),
                         sec.number("backlash_m", ge=0, le=0.01) if sec.has("backlash_m") else None)
    sec.finish()
    return spec


def _bearing(sec: Section, rolling_elements=None, bore_m: float | None = None) -> PlanetBearing:
    geometry = None
    rolling = sec.section("rolling_elements", None)
    if rolling is not None:
        if rolling_elements is None:
            raise ConfigError(f"{sec.key_path('rolling_elements')}: not read here")
        geometry = rolling_elements(rolling, 0.0)     # the pin: no journal to clear
        outer = geometry.pitch_diameter_m + geometry.element_diameter_m * math.cos(geometry.contact_angle_rad)
        if bore_m is not None and outer >= bore_m:
            raise ConfigError(f"{sec.key_path('rolling_elements')}: the outer raceway ({outer:g} m) must be inside "
                              f"the planets' bore ({bore_m:g} m)")
    b = PlanetBearing(sec.number("radial_n_per_m", gt=0, le=MAX_STIFFNESS),
                      sec.number("axial_n_per_m", gt=0, le=MAX_STIFFNESS),
                      sec.number("tilt_n_m_per_rad", gt=0, le=MAX_STIFFNESS),
                      sec.number("radial_damping_n_s_per_m", 0.0, ge=0, le=MAX_STIFFNESS),
                      sec.number("axial_damping_n_s_per_m", 0.0, ge=0, le=MAX_STIFFNESS),
                      sec.number("tilt_damping_n_m_s_per_rad", 0.0, ge=0, le=MAX_STIFFNESS), geometry)
    sec.finish()
    return b


def _angles(sec: Section, count: int) -> tuple[float, ...]:
    if sec.has("angles_deg"):
        if sec.has("first_angle_deg"):
            raise ConfigError(f"{sec.path}: give angles_deg or first_angle_deg, not both")
        angles = sec.numbers("angles_deg", count)
        if not all(0.0 <= a < 360.0 for a in angles) or list(angles) != sorted(set(angles)):
            raise ConfigError(f"{sec.key_path('angles_deg')} must be {count} increasing angles in [0, 360), "
                              f"got {list(angles)}")
        return tuple(math.radians(a) for a in angles)
    first = sec.number("first_angle_deg", 0.0, ge=0, lt=360)
    return tuple(math.radians(first + 360.0 * n / count) for n in range(count))


def _planets(sec: Section, pitch_d: float, width: float, rho: float, rolling_elements=None) -> Planets:
    count = sec.integer("count", ge=MIN_PLANETS, le=MAX_PLANETS)
    teeth = sec.integer("teeth", ge=5, le=MAX_TEETH)
    angles = _angles(sec, count)
    bore = None
    if sec.has("mass_kg"):
        m, ip, idm = _given_inertias(sec)
    else:
        bore = sec.number("bore_diameter_m", ge=0)
        if bore >= pitch_d:
            raise ConfigError(f"{sec.key_path('bore_diameter_m')} must be smaller than the planets' pitch diameter "
                              f"({pitch_d:g} m), got {bore!r}")
        m, ip, idm = _annulus(rho, pitch_d, bore, width)
    bearing = _bearing(sec.section("bearing"), rolling_elements, bore)
    sec.finish()
    return Planets(count, teeth, angles, m, ip, idm, bearing, bore)


def _ring_sensors(sec: Section, ring: CentralMember) -> tuple[tuple[RingSensor, ...], TransferPath]:
    """`ring_sensors` (accelerometer positions on a fixed ring) and the `transfer_path` they see the meshes through."""
    sensors = []
    for item in sec.sections("ring_sensors", []):
        name = item.string("name")
        if any(s.name == name for s in sensors):
            raise ConfigError(f"{item.key_path('name')} {quote(name)} is already a ring sensor of this stage")
        angle = math.radians(item.number("angle_deg", ge=-360, le=360))
        point = item.string("housing_point") if item.has("housing_point") else None
        item.finish()
        sensors.append(RingSensor(name, angle, point))
    if sensors and not ring.fixed:
        raise ConfigError(f"{sec.key_path('ring_sensors')}: a ring sensor sits on a fixed ring (the planets pass it); "
                          "this ring turns")
    path = TransferPath()
    tp = sec.section("transfer_path", None)
    if tp is not None:
        if not sensors:
            raise ConfigError(f"{sec.key_path('transfer_path')} is for the ring_sensors; give some, or remove it")
        path = TransferPath(tp.string("window", "hann", choices=WINDOWS),
                            math.radians(tp.number("width_deg", 180.0, gt=0, le=360)),
                            tp.number("local_mass_kg", gt=0, le=1e7) if tp.has("local_mass_kg") else None)
        tp.finish()
    return tuple(sensors), path


def _check_spacing(sec: Section, stage: PlanetaryStage) -> None:
    """Planets must not touch (tip circles apart) and must assemble (Parker & Lin 2004)."""
    p = stage.planets
    r_c, r_a = stage.carrier_radius_m, stage.pitch_radius_m(p.teeth) + stage.addendum_coefficient * \
        stage.normal_module_m
    for n in range(p.count):
        gap = (p.angles_rad[(n + 1) % p.count] - p.angles_rad[n]) % (2.0 * math.pi)
        if 2.0 * r_c * math.sin(gap / 2.0) <= 2.0 * r_a:
            raise ConfigError(f"{sec.key_path('planets')}: planets {n + 1} and {(n + 1) % p.count + 1} are "
                              f"{math.degrees(gap):.4g} deg apart, so their tip circles (radius {r_a:.4g} m on a "
                              f"{r_c:.4g} m carrier radius) overlap")
    bad = assembly_defect(stage.sun.teeth, stage.ring.teeth, p.angles_rad)
    if bad is not None:
        n, turns = bad
        zsum = stage.sun.teeth + stage.ring.teeth
        what = (f"(Z_s + Z_r) / N = {zsum}/{p.count} is not an integer" if p.equally_spaced else
                f"(Z_s + Z_r) psi / 360 deg = {turns:.6g} is not an integer for planet {n + 1}")
        raise ConfigError(f"{sec.key_path('planets')}: the planets cannot be assembled (Parker & Lin 2004): {what}; "
                          f"with Z_s + Z_r = {zsum} a planet may sit only at multiples of {360.0 / zsum:.6g} deg "
                          "from planet 1")


def parse_stage(sec: Section, shafts: dict, materials: dict, rolling_elements=None) -> PlanetaryStage:
    name = sec.string("name")
    material_name = sec.string("material")
    if material_name not in materials:
        raise ConfigError(f"{sec.key_path('material')} refers to unknown material {quote(material_name)} "
                          f"(known: {', '.join(materials) or 'none'})")
    rho = materials[material_name].density_kg_per_m3
    module = sec.number("normal_module_m", gt=0, le=1.0)
    pressure = math.radians(sec.number("normal_pressure_angle_deg", 20.0, gt=0, lt=45))
    helix = math.radians(sec.number("helix_angle_deg", 0.0, ge=0, lt=45))
    hand = sec.string("sun_hand", *(("spur",) if helix == 0 else ()), choices=("left", "right", "spur"))
    if (hand == "spur") != (helix == 0):
        raise ConfigError(f"{sec.key_path('sun_hand')} must be 'spur' exactly when helix_angle_deg is 0, "
                          f"got {hand!r}")
    width = sec.number("face_width_m", gt=0, le=10.0)
    tooth = dict(addendum_coefficient=sec.number("addendum_coefficient", 1.0, gt=0, le=2),
                 dedendum_coefficient=sec.number("dedendum_coefficient", 1.25, gt=0, le=2.5),
                 root_radius_coefficient=sec.number("root_radius_coefficient", 0.38, ge=0, le=0.6))
    grade = sec.raw("accuracy_grade", None)
    if grade is not None and (isinstance(grade, bool) or not isinstance(grade, int) or not 1 <= grade <= 11):
        raise ConfigError(f"{sec.key_path('accuracy_grade')} must be an ISO 1328-1:2013 flank tolerance class, an "
                          f"integer 1..11 (or omitted: perfect teeth), got {grade!r}")
    m_t = module / math.cos(helix)
    sun_sec, ring_sec = sec.section("sun"), sec.section("ring")
    zs = sun_sec.integer("teeth", ge=5, le=MAX_TEETH)
    zr = ring_sec.integer("teeth", ge=5, le=MAX_TEETH)
    planet_sec = sec.section("planets")
    zp = planet_sec.raw("teeth")
    if isinstance(zp, int) and not isinstance(zp, bool) and zr != zs + 2 * zp:
        raise ConfigError(f"{ring_sec.key_path('teeth')} must be Z_s + 2 Z_p = {zs + 2 * zp} (standard teeth, no "
                          f"profile shift: the sun, planets and ring are coaxial only then), got {zr}")
    ring_ha = ring_sec.number("addendum_coefficient", None, gt=0, le=2) if ring_sec.has("addendum_coefficient") \
        else None
    sun = _gear_member(sun_sec, "sun", name, shafts, zs * m_t, width, rho, zs)
    ring = _gear_member(ring_sec, "ring", name, shafts, zr * m_t, width, rho, zr)
    carrier = _carrier(sec.section("carrier"), name, shafts)
    planets = _planets(planet_sec, (zp if isinstance(zp, int) else 0) * m_t, width, rho, rolling_elements)
    fixed = [m.role for m in (sun, ring, carrier) if m.fixed]
    if len(fixed) != 1:
        raise ConfigError(f"{sec.path}: exactly one of sun, ring and carrier must be fixed (fixed: true), got "
                          f"{', '.join(fixed) or 'none'} (a differential with no fixed member is not modelled)")
    on = [(m.role, m.shaft) for m in (sun, ring, carrier) if not m.fixed]
    if on[0][1] == on[1][1]:
        raise ConfigError(f"{sec.path}: the {on[0][0]} and the {on[1][0]} are both on shaft {on[0][1]!r}, which "
                          "would lock the stage; put them on two shafts")
    sp = _mesh(sec.section("sun_planet_mesh", None), sec.key_path("sun_planet_mesh"))
    rp = _mesh(sec.section("ring_planet_mesh", None), sec.key_path("ring_planet_mesh"))
    sensors, path = _ring_sensors(sec, ring)
    sec.finish()
    stage = PlanetaryStage(name, sun, ring, carrier, planets, module, pressure, helix, hand, width, sp, rp, **tooth,
                           accuracy_grade=grade, ring_addendum_coefficient=ring_ha,
                           material=materials[material_name], ring_sensors=sensors, transfer_path=path)
    _check_spacing(sec, stage)
    return _geometry_stiffness(sec, stage, materials[material_name])


def _geometry_stiffness(sec: Section, stage: PlanetaryStage, material) -> PlanetaryStage:
    """Check the tooth geometry; meshes with `stiffness_n_per_m: geometry` get their mean stiffness from it."""
    from gear_rig.model.gears.tooth_compliance import Material as ToothMaterial
    from gear_rig.model.planetary.geometry import mean_stiffness_n_per_m, stage_pairs
    try:
        stage_pairs(stage)
    except ValueError as exc:
        raise ConfigError(f"{sec.path}: tooth geometry: {exc}") from None
    if not (stage.sun_planet.from_geometry or stage.ring_planet.from_geometry):
        return stage
    nu = material.youngs_modulus_pa / (2.0 * material.shear_modulus_pa) - 1.0
    try:
        k_sp, k_rp = mean_stiffness_n_per_m(stage, ToothMaterial(material.youngs_modulus_pa, nu),
                                            stage.planets.bore_diameter_m)
    except ValueError as exc:
        raise ConfigError(f"{sec.path}: stiffness_n_per_m: geometry: {exc}") from None
    sp = dataclasses.replace(stage.sun_planet, stiffness_n_per_m=k_sp) if stage.sun_planet.from_geometry else \
        stage.sun_planet
    rp = dataclasses.replace(stage.ring_planet, stiffness_n_per_m=k_rp) if stage.ring_planet.from_geometry else \
        stage.ring_planet
    return dataclasses.replace(stage, sun_planet=sp, ring_planet=rp)


def parse_stages(doc: Section, shafts: dict, materials: dict, taken: set,
                 rolling_elements=None) -> tuple[PlanetaryStage, ...]:
    """All stages of the document; `taken`: names of gears, disks, bearings and shafts (a stage needs its own);
    rolling_elements(section, journal_diameter_m): the reader of a bearing's rolling-element group (the planet
    bearings' optional geometry, for their defects)."""
    stages = []
    for item in doc.sections("planetary_stages", []):
        stage = parse_stage(item, shafts, materials, rolling_elements)
        if stage.name in taken or any(s.name == stage.name for s in stages):
            raise ConfigError(f"{item.key_path('name')} {quote(stage.name)} is already used")
        for sensor in stage.ring_sensors:
            if sensor.name in taken or any(r.name == sensor.name for s in stages for r in s.ring_sensors):
                raise ConfigError(f"{item.key_path('ring_sensors')}: {quote(sensor.name)} is already used (a "
                                  "sensor location names one place)")
        stages.append(stage)
    used = {}
    for i, stage in enumerate(stages):
        for m in stage.members:
            if not m.fixed and (m.shaft, m.node) in used:
                raise ConfigError(f"planetary_stages[{i}].{m.role}: node {m.node} of shaft {m.shaft!r} already "
                                  f"carries {used[(m.shaft, m.node)]}")
            if not m.fixed:
                used[(m.shaft, m.node)] = f"{stage.name}'s {m.role}"
    return tuple(stages)


def resolve_member_points(stages: tuple[PlanetaryStage, ...], housing) -> tuple[PlanetaryStage, ...]:
    """Each fixed member's housing point must exist in a lumped or modal housing (a rigid housing is ground), and a
    modal housing's point must give rotations (the support holds tilt and torsion)."""
    names = housing.point_names
    for i, stage in enumerate(stages):
        for j, sensor in enumerate(stage.ring_sensors):
            where = f"planetary_stages[{i}].ring_sensors[{j}]"
            if names and sensor.housing_point is not None and sensor.housing_point not in names:
                raise ConfigError(f"{where}.housing_point {sensor.housing_point!r} is not a housing point (housing "
                                  f"points: {', '.join(names)}); with a rigid housing the sensor sits on the ring")
            if sensor.name in names and sensor.name != sensor.housing_point:
                raise ConfigError(f"{where}.name {sensor.name!r} is a housing point's name (a sensor location "
                                  "must name one place; it may be its own housing_point)")
    if not names:
        return stages
    for i, stage in enumerate(stages):
        for m in stage.members:
            if not m.fixed:
                continue
            where = f"planetary_stages[{i}].{m.role}.housing_point"
            if m.housing_point not in names:
                raise ConfigError(f"{where} {m.housing_point!r} is not a housing point (housing points: "
                                  f"{', '.join(names)})")
            points = {p.name: p for p in housing.points}
            if getattr(points[m.housing_point], "rotations", True) is None:
                raise ConfigError(f"{where} {m.housing_point!r} gives no rotation_rad_per_m_sqrt_kg, but the fixed "
                                  f"{m.role}'s support holds tilt and torsion")
    return stages


__all__ = ["ROLES", "parse_stages", "resolve_member_points"]

"""Read a rig YAML file into a validated `RigConfig`; every error names its key path and value."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.resolver import Resolver

from gear_rig.errors import ConfigError
from gear_rig.model.bearings.kinematics import ELEMENT_KINDS, BearingGeometry
from gear_rig.model.config import (
    Bearing,
    Damping,
    Disk,
    Gear,
    Material,
    Mesh,
    RigConfig,
    Shaft,
    ShaftSegment,
    TEHarmonic,
)
from gear_rig.model.config_drive import parse_drive
from gear_rig.model.geartrain import resolve_gear_train
from gear_rig.model.housing.load import parse_housing, resolve_bearing_points
from gear_rig.model.planetary.parse import parse_stages, resolve_member_points
from gear_rig.model.schema import Section, quote
from gear_rig.model.variability.spec import check_variability, parse_variability

# Bounds of every YAML/JSON document gear_rig reads (rig files, scenarios, params files, the `faults` and
# `sensors` parameters, configs inside recordings): real ones are a few KB, 5 levels deep; these stop alias bombs,
# deep nesting and huge files before they cost memory or a RecursionError.
MAX_DOCUMENT_BYTES = 1_000_000
MAX_DEPTH = 32
MAX_NODES = 200_000  # scalars and collections after alias expansion (an alias counts as what it stands for)
MAX_INT_TEXT = 70  # characters of an integer scalar; its value must also fit in 64 bits

# Physical bounds of rig-file numbers (a value outside is a typo, and would overflow the assembly): shaft
# segment lengths and diameters, elements per segment, and stiffness / damping of bearings and meshes.
# 1e18 N/m is a million times stiffer than a real bearing, so it still models a rigid support.
MIN_LENGTH_M, MAX_LENGTH_M = 1e-4, 100.0
MAX_ELEMENTS = 1000
MAX_TEETH = 10_000
MAX_STIFFNESS = 1e18  # N/m, N m/rad, and N s/m for the dampers

# Names of rig parts (shafts, disks, gears, bearings, meshes) end up in channel names (acc_<bearing>.y), labels,
# file names of `gear-rig score` and ROS parameters: letters, digits, '_' and '-' only, at most 64 characters.
PART_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]{0,63}$")

MESH_MODELS = ("contact", "linear")
TOOTH_STIFFNESS_MODELS = ("potential_energy", "constant")


class _Loader(yaml.SafeLoader):
    """Safe loader that also reads 2.07e11 and 1e5 as floats (YAML 1.2), which PyYAML leaves as strings.

    It is bounded: nesting deeper than MAX_DEPTH, more than MAX_NODES nodes once aliases are expanded, integers
    beyond 64 bits and duplicate mapping keys are refused (PyYAML would recurse, expand, or let the last key win).
    """

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._bounds()

    def _bounds(self) -> None:
        self._depth = 0
        self._expanded = 0
        self._sizes: dict = {}  # anchored node -> its size after expansion

    def _count(self, n: int, mark) -> None:
        self._expanded += n
        if self._expanded > MAX_NODES:
            raise _Bound(f"more than {MAX_NODES} values once aliases are expanded", mark)

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            node = Composer.compose_node(self, parent, index)
            self._count(self._sizes.get(node, 1), event.start_mark)
            return node
        if self._depth >= MAX_DEPTH:
            raise _Bound(f"nested deeper than {MAX_DEPTH} levels", event.start_mark)
        self._depth += 1
        before = self._expanded
        self._count(1, event.start_mark)
        node = Composer.compose_node(self, parent, index)
        self._depth -= 1
        if event.anchor is not None:
            self._sizes[node] = self._expanded - before
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:  # unhashable: PyYAML refuses it below
                    continue
                if duplicate:
                    raise _Bound(f"duplicate key {quote(key)}", key_node.start_mark)
                seen.add(key)
        return SafeConstructor.construct_mapping(self, node, deep=deep)

    def construct_yaml_int(self, node):
        if len(node.value) > MAX_INT_TEXT:  # before int() builds it (base-60 forms grow fast)
            raise _Bound(f"an integer written with {len(node.value)} characters (at most 64-bit integers)",
                         node.start_mark)
        value = SafeConstructor.construct_yaml_int(self, node)
        if not -(2**63) <= value < 2**64:
            raise _Bound(f"an integer beyond 64 bits: {quote(value)}", node.start_mark)
        return value


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


try:
    from yaml.cyaml import CParser as _CParser  # libyaml's scanner and parser, when PyYAML was built with it
except ImportError:  # pragma: no cover - a PyYAML without libyaml
    _CParser = None

if _CParser is not None:
    class _FastLoader(_CParser, Composer, SafeConstructor, Resolver):
        """`_Loader` with libyaml's C scanner and parser (5-8x faster on a fault list): the events come from C, the
        composition and construction are `_Loader`'s own, with the same bounds (libyaml's messages for syntax errors
        differ in wording from PyYAML's)."""

        def __init__(self, stream) -> None:
            _CParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._bounds()

        # the Python composer over C events (CParser's own composer would bypass the bounds)
        get_single_node, get_node, check_node = Composer.get_single_node, Composer.get_node, Composer.check_node
        compose_document = Composer.compose_document
        _bounds, _count, compose_node = _Loader._bounds, _Loader._count, _Loader.compose_node
        construct_mapping, construct_yaml_int = _Loader.construct_mapping, _Loader.construct_yaml_int
        yaml_constructors = _Loader.yaml_constructors
        yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers
else:  # pragma: no cover
    _FastLoader = _Loader


class _Bound(yaml.YAMLError):
    """A document beyond the loader's bounds (reported like a syntax error, with its line and column)."""

    def __init__(self, problem: str, mark) -> None:
        super().__init__(problem)
        self.problem, self.problem_mark = problem, mark


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line from a PyYAML error: the problem and where (PyYAML's own text spans several lines)."""
    problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    if mark is None and getattr(exc, "position", None) is not None:
        where = f" (character {exc.position})"
    return f"{' '.join(str(problem).split())}{where}"


def load_yaml(text: str, source: str = "<string>", fast: bool = False):
    """Parse YAML (or JSON) text with the bounded, float-friendly safe loader: the single entry point for every
    document gear_rig reads. ConfigError naming ``source`` on a syntax error or a document beyond the bounds
    (MAX_DOCUMENT_BYTES, MAX_DEPTH, MAX_NODES after alias expansion, 64-bit integers, no duplicate keys).
    ``fast``: scan and parse with libyaml where PyYAML has it (same bounds and values; syntax errors worded by
    libyaml), as the sim node does for live fault sets."""
    if not isinstance(text, str):
        raise ConfigError(f"{source} must be text, got {type(text).__name__}")
    if len(text) > MAX_DOCUMENT_BYTES:
        raise ConfigError(f"{source} is {len(text)} characters long; at most {MAX_DOCUMENT_BYTES} are read")
    try:
        return yaml.load(text, Loader=_FastLoader if fast else _Loader)  # noqa: S506 - bounded safe loaders
    except _Bound as exc:
        raise ConfigError(f"{source}: {_yaml_problem(exc)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source} is not valid YAML: {_yaml_problem(exc)}") from None
    except RecursionError:  # not expected below MAX_DEPTH; never a traceback
        raise ConfigError(f"{source} is nested too deeply") from None


def read_document(path: str | Path, what: str) -> str:
    """The text of a YAML/JSON file named by the user, checked before it is parsed: a regular file (a FIFO or
    device would block or never end), at most MAX_DOCUMENT_BYTES, UTF-8. ``what`` names it in the ConfigError,
    e.g. "rig file"."""
    name = str(path)
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens without waiting for a writer
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {quote(name)}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file (a FIFO, socket or device)"
            raise ConfigError(f"cannot read {what} {quote(name)}: it is {kind}")
        if info.st_size > MAX_DOCUMENT_BYTES:
            raise ConfigError(f"{what} {quote(name)} is {info.st_size} bytes; at most {MAX_DOCUMENT_BYTES} are read")
        with os.fdopen(fd, "rb", closefd=True) as stream:
            fd = -1
            data = stream.read(MAX_DOCUMENT_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {quote(name)}: {exc.strerror or exc}") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > MAX_DOCUMENT_BYTES:
        raise ConfigError(f"{what} {quote(name)} is more than {MAX_DOCUMENT_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {quote(name)} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                          f"{exc.start})") from None


def load_config(path: str | Path) -> RigConfig:
    """Load and validate a rig file; raises ConfigError (also for a missing or unparsable file)."""
    return parse_config(read_document(path, "rig file"), source=str(path))


def parse_config(text: str, source: str = "<string>") -> RigConfig:
    data = load_yaml(text, source)
    try:
        return _parse(Section(data, ""), text)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def _unique(items, what: str) -> dict:
    out = {}
    for i, item in enumerate(items):
        if item.name in out:
            raise ConfigError(f"{what}[{i}].name {quote(item.name)} is used twice")
        out[item.name] = item
    return out


def _unique_bodies(disks: list, gears: list) -> None:
    """Disks and gears share one name space (sensors and faults refer to either by name)."""
    seen: dict[str, str] = {}
    for what, items in (("disks", disks), ("gears", gears)):
        for i, item in enumerate(items):
            if item.name in seen:
                raise ConfigError(f"{what}[{i}].name {quote(item.name)} is already used by {seen[item.name]}")
            seen[item.name] = f"{what}[{i}]"


def _part_name(sec: Section) -> str:
    """The part's `name`: PART_NAME's character set (ConfigError naming the key otherwise)."""
    name = sec.string("name")
    if not PART_NAME.match(name):
        raise ConfigError(f"{sec.key_path('name')} must be 1-64 letters, digits, '_' or '-' (not starting with '-'), "
                          f"got {quote(name)}")
    return name


def _ref(sec: Section, key: str, known: dict, what: str) -> str:
    name = sec.string(key)
    if name not in known:
        raise ConfigError(f"{sec.key_path(key)} refers to unknown {what} {quote(name)} "
                          f"(known: {', '.join(known) or 'none'})")
    return name


def _material(sec: Section, name: str) -> Material:
    e = sec.number("youngs_modulus_pa", gt=0)
    rho = sec.number("density_kg_per_m3", gt=0)
    if sec.has("shear_modulus_pa"):
        g = sec.number("shear_modulus_pa", gt=0)
    else:
        nu = sec.number("poisson_ratio", gt=-1, lt=0.5)
        g = e / (2.0 * (1.0 + nu))
    sec.finish()
    return Material(name, e, g, rho)


def _shaft(sec: Section, materials: dict) -> Shaft:
    name = _part_name(sec)
    material = materials[_ref(sec, "material", materials, "material")]
    segments = []
    for seg in sec.sections("segments", min_items=1):
        outer = seg.number("outer_diameter_m", ge=MIN_LENGTH_M, le=MAX_LENGTH_M)
        inner = seg.number("inner_diameter_m", 0.0, ge=0)
        if inner >= outer:
            raise ConfigError(f"{seg.key_path('inner_diameter_m')} must be < outer_diameter_m ({outer:g}), "
                              f"got {inner!r}")
        segments.append(ShaftSegment(seg.number("length_m", ge=MIN_LENGTH_M, le=MAX_LENGTH_M), outer, inner,
                                     seg.integer("elements", 1, ge=1, le=MAX_ELEMENTS)))
        seg.finish()
    shaft = Shaft(name, material, tuple(segments), sec.boolean("shear", True), sec.boolean("rotary_inertia", True))
    sec.finish()
    return shaft


def _node(sec: Section, shafts: dict) -> tuple[str, int]:
    shaft = _ref(sec, "shaft", shafts, "shaft")
    node = sec.integer("node")
    n = shafts[shaft].n_nodes
    if not 0 <= node < n:
        raise ConfigError(f"{sec.key_path('node')} must be in 0..{n - 1} for shaft {shaft!r}, got {node}")
    return shaft, node


def _inertias(sec: Section, outer_d: float, bore_d: float, width: float, rho: float) -> tuple[float, float, float]:
    """Mass, polar and diametral inertia: given, or those of a solid annular disk."""
    if sec.has("mass_kg"):
        m = sec.number("mass_kg", ge=0)
        ip = sec.number("polar_inertia_kg_m2", ge=0)
        idm = sec.number("diametral_inertia_kg_m2", ip / 2.0, ge=0)
        return m, ip, idm
    ro, ri = outer_d / 2.0, bore_d / 2.0
    if ri >= ro:
        raise ConfigError(f"{sec.key_path('bore_diameter_m')} must be smaller than the outer diameter "
                          f"({outer_d:g} m), got {bore_d!r}")
    m = rho * math.pi * (ro**2 - ri**2) * width
    return m, 0.5 * m * (ro**2 + ri**2), m * (3.0 * (ro**2 + ri**2) + width**2) / 12.0


_BALANCE_GRADE = re.compile(r"^G?\s*([0-9]+(?:\.[0-9]+)?)$")


def _balance_grade_mm_s(sec: Section) -> float:
    raw = sec.raw("balance_grade")
    text = str(raw).strip().upper() if not isinstance(raw, bool) else ""
    match = _BALANCE_GRADE.match(text)
    if not match or float(match.group(1)) <= 0:
        raise ConfigError(f"{sec.key_path('balance_grade')} must be an ISO 21940-11 grade such as G6.3 or 2.5, "
                          f"got {quote(raw)}")
    return float(match.group(1))


def _unbalance(sec: Section, mass_kg: float) -> tuple[float, float]:
    """Eccentricity (m) and phase (rad) from eccentricity_m, unbalance_g_mm or balance_grade.

    ISO 21940-11: permissible unbalance U = 9549 G m / n (g mm, G in mm/s, m in kg, n in rpm), so the
    eccentricity is e = U / m = 9549 G / n micrometres.
    """
    given = [k for k in ("eccentricity_m", "unbalance_g_mm", "balance_grade") if sec.has(k)]
    if len(given) > 1:
        raise ConfigError(f"{sec.path}: give one of eccentricity_m, unbalance_g_mm and balance_grade, "
                          f"got {', '.join(given)}")
    if sec.has("balance_speed_rpm") and not sec.has("balance_grade"):
        raise ConfigError(f"{sec.key_path('balance_speed_rpm')} needs balance_grade")
    if sec.has("unbalance_g_mm"):
        u = sec.number("unbalance_g_mm", ge=0)
        e = (u * 1e-6 / mass_kg) if mass_kg > 0 else 0.0
    elif sec.has("balance_grade"):
        e = 9549.0 * _balance_grade_mm_s(sec) / sec.number("balance_speed_rpm", gt=0) * 1e-6
    else:
        e = sec.number("eccentricity_m", 0.0, ge=0)
    return e, math.radians(sec.number("eccentricity_phase_deg", 0.0))


def _disk(sec: Section, shafts: dict) -> Disk:
    name = _part_name(sec)
    shaft, node = _node(sec, shafts)
    width = sec.number("width_m", 0.0, ge=0)
    outer = sec.number("outer_diameter_m", 1.0, gt=0) if not sec.has("mass_kg") else 0.0
    bore = sec.number("bore_diameter_m", shafts[shaft].outer_diameter_at_node_m(node), ge=0)
    m, ip, idm = _inertias(sec, outer, bore, width, shafts[shaft].material.density_kg_per_m3)
    e, phase = _unbalance(sec, m)
    sec.finish()
    return Disk(name, shaft, node, m, ip, idm, e, phase)


def _gear(sec: Section, shafts: dict) -> Gear:
    name = _part_name(sec)
    shaft, node = _node(sec, shafts)
    teeth = sec.integer("teeth", ge=3, le=MAX_TEETH)
    helix = math.radians(sec.number("helix_angle_deg", 0.0, ge=0, lt=60))
    # a helical gear must name its hand (it was silently taken as right-handed)
    hand = sec.string("hand", *(("spur",) if helix == 0 else ()), choices=("left", "right", "spur"))
    if (hand == "spur") != (helix == 0):
        raise ConfigError(f"{sec.key_path('hand')} must be 'spur' exactly when helix_angle_deg is 0, got {hand!r}")
    if sec.has("normal_module_m") == sec.has("pitch_radius_m"):
        raise ConfigError(f"{sec.path}: give exactly one of normal_module_m and pitch_radius_m")
    if sec.has("normal_module_m"):
        module = sec.number("normal_module_m", gt=0)
    else:
        module = 2.0 * sec.number("pitch_radius_m", gt=0) * math.cos(helix) / teeth
    if not sec.has("face_width_m") and not sec.has("mass_kg"):
        raise ConfigError(f"{sec.key_path('face_width_m')} is required unless mass_kg and polar_inertia_kg_m2 "
                          "are given")
    width = sec.number("face_width_m", None, gt=0)  # None: not given (mass and inertias are)
    pressure = math.radians(sec.number("normal_pressure_angle_deg", 20.0, gt=0, lt=45))
    pitch_d = teeth * module / math.cos(helix)
    bore = sec.number("bore_diameter_m", shafts[shaft].outer_diameter_at_node_m(node), ge=0)
    m, ip, idm = _inertias(sec, pitch_d, bore, width, shafts[shaft].material.density_kg_per_m3)
    e, phase = _unbalance(sec, m)
    tooth = dict(addendum_coefficient=sec.number("addendum_coefficient", 1.0, gt=0, le=2),
                 dedendum_coefficient=sec.number("dedendum_coefficient", 1.25, gt=0, le=2.5),
                 root_radius_coefficient=sec.number("root_radius_coefficient", 0.38, ge=0, le=0.6),
                 profile_shift=sec.number("profile_shift", 0.0, ge=-1, le=1.5))
    grade = sec.raw("accuracy_grade", None)
    if grade is not None and (isinstance(grade, bool) or not isinstance(grade, int) or not 1 <= grade <= 11):
        raise ConfigError(f"{sec.key_path('accuracy_grade')} must be an ISO 1328-1:2013 flank tolerance class, an "
                          f"integer 1..11 (or omitted: perfect teeth), got {grade!r}")
    sec.finish()
    return Gear(name, shaft, node, m, ip, idm, e, phase, teeth, module, width, pressure, helix, hand, **tooth,
                accuracy_grade=grade, bore_diameter_m=bore)


def _bearing(sec: Section, shafts: dict) -> Bearing:
    name = _part_name(sec)
    shaft, node = _node(sec, shafts)
    kw = {key: sec.number(key, gt=0, le=MAX_STIFFNESS) for key in ("kxx_n_per_m", "kyy_n_per_m")}
    for key in ("kzz_n_per_m", "ktx_n_m_per_rad", "kty_n_m_per_rad", "cxx_n_s_per_m", "cyy_n_s_per_m",
                "czz_n_s_per_m"):
        kw[key] = sec.number(key, 0.0, ge=0, le=MAX_STIFFNESS)
    for key in ("kxy_n_per_m", "kyx_n_per_m", "cxy_n_s_per_m", "cyx_n_s_per_m"):
        kw[key] = sec.number(key, 0.0, ge=-MAX_STIFFNESS, le=MAX_STIFFNESS)
    rolling = sec.section("rolling_elements", None)
    if rolling is not None:
        kw["rolling_elements"] = _rolling_elements(rolling, shafts[shaft].outer_diameter_at_node_m(node))
    kw["housing_point"] = sec.string("housing_point", None)   # resolved against the housing in _parse
    sec.finish()
    return Bearing(name, shaft, node, **kw)


MAX_CONTACT_ANGLE_DEG = 60.0     # beyond this a bearing is a thrust bearing: a radial load has no load zone
MAX_RADIAL_CLEARANCE_M = 1e-3    # C5 clearance of a 1 m bore is ~0.5 mm diametral


def _rolling_elements(sec: Section, journal_diameter_m: float) -> BearingGeometry:
    """The optional rolling-element group of a bearing (docs/bearing-defects.md): all geometry keys together."""
    kind = sec.string("kind", "ball", choices=ELEMENT_KINDS)
    count = sec.integer("count", ge=3)
    if count > 200:
        raise ConfigError(f"{sec.key_path('count')} must be <= 200, got {count}")
    d = sec.number("element_diameter_m", gt=0, le=0.3)
    pitch = sec.number("pitch_diameter_m", gt=d, le=5.0)
    angle = sec.number("contact_angle_deg", 0.0, ge=0, le=MAX_CONTACT_ANGLE_DEG)
    clearance = sec.number("radial_clearance_m", 0.0, ge=0, le=MAX_RADIAL_CLEARANCE_M)
    opt = {}
    if kind == "roller":
        opt["roller_length_m"] = sec.number("roller_length_m", gt=0, le=1.0)
    elif sec.has("roller_length_m"):
        raise ConfigError(f"{sec.key_path('roller_length_m')} is for rollers; this bearing has kind ball")
    for key in ("inner_groove_curvature", "outer_groove_curvature"):
        if sec.has(key):
            if kind == "roller":
                raise ConfigError(f"{sec.key_path(key)} is for balls; this bearing has kind roller")
            opt[key] = sec.number(key, gt=0.5, lt=1.0)
    from gear_rig.model.bearings.quality import QUALITY_CLASSES
    opt["quality_class"] = sec.string("quality_class", "normal", choices=tuple(QUALITY_CLASSES))
    sec.finish()
    inner_race_m = pitch - d * math.cos(math.radians(angle))
    if inner_race_m <= journal_diameter_m:
        raise ConfigError(f"{sec.key_path('pitch_diameter_m')}: the inner raceway (pitch minus element diameter "
                          f"x cos(contact angle), {inner_race_m:g} m) must be larger than the shaft's diameter "
                          f"{journal_diameter_m:g} m at the bearing, got pitch_diameter_m {pitch!r}")
    most = math.floor(math.pi / math.asin(d / pitch) + 1e-12)   # elements touching: 2 asin(d / D) apart
    if count > most:
        raise ConfigError(f"{sec.key_path('count')}: {count} elements of {d:g} m do not fit on a pitch circle of "
                          f"{pitch:g} m (at most {most}), got {count}")
    return BearingGeometry(count, d, pitch, math.radians(angle), kind, clearance, **opt)


def _mesh(sec: Section, gears: dict) -> Mesh:
    name = _part_name(sec)
    a, b = _ref(sec, "gear_a", gears, "gear"), _ref(sec, "gear_b", gears, "gear")
    harmonics = []
    for h in sec.sections("transmission_error", []):
        harmonics.append(TEHarmonic(h.integer("order", ge=1), h.number("amplitude_m", ge=0),
                                    math.radians(h.number("phase_deg", 0.0))))
        h.finish()
    model = sec.string("mesh_model", "contact", choices=MESH_MODELS)
    tooth_stiffness = sec.string("tooth_stiffness", "potential_energy", choices=TOOTH_STIFFNESS_MODELS)
    ratio = sec.number("stiffness_ratio_pp", 0.0, ge=0, lt=2)
    if ratio and model == "contact" and tooth_stiffness != "constant":
        raise ConfigError(f"{sec.key_path('stiffness_ratio_pp')} is the linear mesh's stand-in for the stiffness "
                          f"fluctuation; a contact mesh with tooth_stiffness {tooth_stiffness!r} computes it from the "
                          "tooth geometry (remove the key, or use mesh_model: linear)")
    from_geometry = sec.has("stiffness_n_per_m") and sec.raw("stiffness_n_per_m") == "geometry"
    stiffness = float("nan") if from_geometry else sec.number("stiffness_n_per_m", gt=0, le=MAX_STIFFNESS)
    backlash = sec.number("backlash_m", None, ge=0, le=0.01) if sec.has("backlash_m") else None
    hunting = sec.boolean("hunting_tooth", False)
    if hunting:
        za, zb = gears[a].teeth, gears[b].teeth
        if math.gcd(za, zb) != 1:
            raise ConfigError(f"{sec.key_path('hunting_tooth')}: {a} has {za} and {b} {zb} teeth, with the common "
                              f"factor {math.gcd(za, zb)}; a hunting-tooth pair needs tooth counts without one")
    mesh = Mesh(name, a, b, stiffness, sec.number("damping_n_s_per_m", 0.0, ge=0, le=MAX_STIFFNESS),
                math.radians(sec.number("azimuth_deg", ge=0, lt=360)), tuple(harmonics), ratio,
                sec.string("element", "consistent", choices=("consistent", "paper")), model, tooth_stiffness,
                from_geometry, backlash, hunting)
    sec.finish()
    return mesh


def _damping(sec: Section | None) -> Damping:
    if sec is None:
        return Damping()
    if sec.has("alpha_per_s") or sec.has("beta_s"):
        d = Damping(alpha_per_s=sec.number("alpha_per_s", 0.0, ge=0), beta_s=sec.number("beta_s", 0.0, ge=0))
    else:
        ratio = sec.number("damping_ratio", ge=0, lt=1)
        if sec.has("frequencies_hz") == sec.has("modes"):
            raise ConfigError(f"{sec.path}: give exactly one of frequencies_hz and modes with damping_ratio")
        if sec.has("frequencies_hz"):
            f = sec.numbers("frequencies_hz", 2, gt=0)
            if not f[0] < f[1]:
                raise ConfigError(f"{sec.key_path('frequencies_hz')} must be increasing, got {list(f)}")
            d = Damping(damping_ratio=ratio, frequencies_hz=f)
        else:
            modes = sec.raw("modes")
            if (not isinstance(modes, list) or len(modes) != 2 or not all(type(m) is int and m >= 1 for m in modes)
                    or modes[0] >= modes[1]):
                raise ConfigError(f"{sec.key_path('modes')} must be two increasing elastic mode numbers "
                                  f"(1-based), got {quote(modes)}")
            d = Damping(damping_ratio=ratio, modes=tuple(modes))
    sec.finish()
    return d


def _parse(doc: Section, text: str) -> RigConfig:
    name = doc.string("name", "rig")
    mat_sec = doc.section("materials")
    materials = {}
    for key in mat_sec.keys():
        materials[key] = _material(mat_sec.section(key), key)
    mat_sec.finish()
    shafts = _unique([_shaft(s, materials) for s in doc.sections("shafts", min_items=1)], "shafts")
    disks = [_disk(s, shafts) for s in doc.sections("disks", [])]
    gears = _unique([_gear(s, shafts) for s in doc.sections("gears", [])], "gears")
    _unique_bodies(disks, list(gears.values()))
    bearings = _unique([_bearing(s, shafts) for s in doc.sections("bearings", [])], "bearings")
    meshes = _unique([_mesh(s, gears) for s in doc.sections("meshes", [])], "meshes")
    stages = parse_stages(doc, shafts, materials, set(shafts) | set(gears) | {d.name for d in disks} | set(bearings),
                          rolling_elements=_rolling_elements)
    bodies = {b.name: b for b in disks} | gears
    drive = parse_drive(doc.section("drive"), shafts, bodies, bearings)
    damping = _damping(doc.section("damping", None))
    housing = parse_housing(doc.section("housing", None))
    variability = parse_variability(doc.section("variability", None))
    doc.finish()
    body_names = {b.name for b in disks} | set(gears)
    cfg = RigConfig(name, tuple(shafts.values()), tuple(disks), tuple(gears.values()),
                    resolve_bearing_points(tuple(bearings.values()), housing, body_names),
                    tuple(meshes.values()), drive, damping, tuple(materials.values()), text, housing,
                    resolve_member_points(stages, housing), variability)
    resolve_gear_train(cfg)  # raises if the train cannot turn
    check_variability(variability, cfg)
    return _geometry_stiffness(cfg)


def _geometry_stiffness(cfg: RigConfig) -> RigConfig:
    """Meshes with `stiffness_n_per_m: geometry` get the potential-energy model's mean mesh stiffness."""
    if not any(m.stiffness_from_geometry for m in cfg.meshes):
        return cfg
    import dataclasses

    from gear_rig.model.gears.pair import mean_mesh_stiffness_of
    meshes = []
    for k, m in enumerate(cfg.meshes):
        if m.stiffness_from_geometry:
            try:
                m = dataclasses.replace(m, stiffness_n_per_m=mean_mesh_stiffness_of(cfg, m))
            except ValueError as exc:
                raise ConfigError(f"meshes[{k}].stiffness_n_per_m: geometry: {exc}") from None
        meshes.append(m)
    return dataclasses.replace(cfg, meshes=tuple(meshes))

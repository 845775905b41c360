"""Fault descriptors of localized rolling-element-bearing defects (`bearing_defects` in the faults mapping).

  bearing_defects: [{bearing: b1a, kind: outer | inner | ball | cage, size_mm: 0.5, angle_deg: 0.0, slip_std: 0.0075}]

  bearing   a bearing of the rig that has rolling-element geometry (the rig file's `rolling_elements` group)
  kind      outer  a spall on the outer race (fixed in the housing)
            inner  a spall on the inner race (turns with the shaft)
            ball   a spall on one rolling element (ball or roller)
            cage   a worn or broken cage pocket
  size_mm   the defect's width along the rolling direction (mm; for a cage pocket, its extra clearance along the
            pitch circle), 0 < size_mm <= half the element diameter: a wider defect than that lets the element
            bottom out or two elements share it, which the single-point defect model (McFadden & Smith 1984) does
            not describe. (Real spalls grow from ~0.1 mm; the CWRU seeded faults are 0.18-1.0 mm on 7.9 mm balls.)
  angle_deg outer: the defect's position from the load direction (the centre of the load zone), positive
            counter-clockwise about the shaft's +z axis; default 0 = at the load direction, where the elements
            carry most. inner: its position on the inner race from the shaft's angle 0. ball: the defective
            element's position on the cage from element 0 (which starts at the cage's angle 0). cage: the damaged
            pocket's position from element 0. In [-360, 360].
  slip_std  the random slip: the standard deviation of each inter-impact interval as a fraction of its nominal
            length (Randall & Antoni 2011: real bearings slip 1-2 %; default 0.0075, so +-1.5 % at 2 sigma);
            0 <= slip_std <= 0.05.

At most one entry per (bearing, kind). The physics is in gear_rig/engine/bearings/defects.py and
docs/bearing-defects.md. The lead merges `BearingDefect` into `gear_rig.engine.faults.Faults` as
`bearing_defects`; `parse_bearing_defects` reads the list from the faults mapping and `validate_bearing_defects`
checks it against a model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from gear_rig.engine.faults.checks import entries, number, required, short, unique
from gear_rig.errors import ConfigError
from gear_rig.model.bearings.kinematics import DEFECT_KINDS, BearingGeometry

DEFAULT_SLIP_STD = 0.0075
MAX_SLIP_STD = 0.05
MAX_SIZE_FRACTION = 0.5          # size_mm <= this x the element diameter
KEYS = {"bearing", "kind", "size_mm", "angle_deg", "slip_std"}


@dataclass(frozen=True)
class BearingDefect:
    """A localized defect of `kind` on `bearing`: see the module docstring (sizes in mm, angles in degrees)."""

    bearing: str
    kind: str
    size_mm: float
    angle_deg: float = 0.0
    slip_std: float = DEFAULT_SLIP_STD

    def to_dict(self) -> dict:
        return asdict(self)


def parse_bearing_defects(d: dict, path: str = "faults") -> tuple[BearingDefect, ...]:
    """The `bearing_defects` list of the faults mapping `d` (absent or empty: none); ConfigError naming the key path
    of the first bad entry."""
    out = []
    for i, e in enumerate(entries(d, "bearing_defects", path, KEYS)):
        p = f"{path}.bearing_defects[{i}]"
        bearing = required(e, "bearing", p)
        if not isinstance(bearing, str) or not bearing:
            raise ConfigError(f"{p}.bearing must be a bearing name, got {short(bearing)}")
        kind = required(e, "kind", p)
        if kind not in DEFECT_KINDS:
            raise ConfigError(f"{p}.kind must be one of {', '.join(DEFECT_KINDS)}, got {short(kind)}")
        size = number(required(e, "size_mm", p), f"{p}.size_mm", 0.0, 1000.0, lo_open=True)
        angle = number(e.get("angle_deg", 0.0), f"{p}.angle_deg", -360.0, 360.0)
        slip = number(e.get("slip_std", DEFAULT_SLIP_STD), f"{p}.slip_std", 0.0, MAX_SLIP_STD)
        out.append(BearingDefect(bearing, kind, size, angle, slip))
    unique(out, lambda e: (e.bearing, e.kind), f"{path}.bearing_defects", "bearing defect of that kind")
    return tuple(out)


def max_size_mm(geometry: BearingGeometry) -> float:
    """The largest defect the model takes on a bearing of this geometry: half the element diameter (mm)."""
    return MAX_SIZE_FRACTION * geometry.element_diameter_m * 1e3


def validate_bearing_defects(defects: tuple[BearingDefect, ...], model, path: str = "faults") -> None:
    """ConfigError if a defect names a bearing the model does not have, one without rolling-element geometry, or is
    larger than that bearing takes (`max_size_mm`)."""
    bearings = {b.name: b for b in model.config.bearings}
    planets = planet_bearing_geometries(model)
    for i, e in enumerate(defects):
        p = f"{path}.bearing_defects[{i}]"
        if e.bearing not in bearings and e.bearing not in planets:
            raise ConfigError(f"{p}.bearing {e.bearing!r} is not a bearing; have {sorted(bearings) + list(planets)}")
        if e.bearing in planets:        # a planet bearing (gear_rig/engine/bearings/planet_defects.py)
            geometry = planets[e.bearing]
            if geometry is None:
                raise ConfigError(f"{p}.bearing {e.bearing!r}: the planets' bearing has no rolling-element geometry "
                                  "(give planets.bearing a rolling_elements group in the rig file)")
            largest = max_size_mm(geometry)
            if e.size_mm > largest:
                raise ConfigError(f"{p}.size_mm must be <= {largest:g} (half the element diameter of {e.bearing!r}), "
                                  f"got {e.size_mm!r}")
            continue
        geometry = bearings[e.bearing].rolling_elements
        if geometry is None:
            with_geometry = sorted(n for n, b in bearings.items() if b.rolling_elements is not None)
            raise ConfigError(f"{p}.bearing {e.bearing!r} has no rolling-element geometry (give it a "
                              f"rolling_elements group in the rig file); bearings with one: {with_geometry or 'none'}")
        largest = max_size_mm(geometry)
        if e.size_mm > largest:
            raise ConfigError(f"{p}.size_mm must be <= {largest:g} (half the element diameter of {e.bearing!r}), "
                              f"got {e.size_mm!r}")


def planet_bearing_geometries(model) -> dict:
    """{'<stage>.planet<n>': the planets' rolling-element geometry or None} of the model's planetary stages."""
    cfg = getattr(model, "config", model)
    return {f"{stage.name}.planet{n + 1}": stage.planets.bearing.rolling_elements
            for stage in getattr(cfg, "planetary_stages", ()) for n in range(stage.planets.count)}


def defect_bearing_names(model, defects) -> tuple[str, ...]:
    """The bearings with a localized defect, in the engine's order: the rig's bearings in rig order, then the planet
    bearings in stage and planet order (the input columns of the defect forces follow it)."""
    named = {d.bearing for d in defects}
    return tuple(b.name for b in model.config.bearings if b.name in named) + tuple(
        n for n in planet_bearing_geometries(model) if n in named)

"""Faults of planetary stages (docs/planetary.md, "Faults"): what they name and their bounds.

Tooth faults on a stage's gears are `ToothDefect`s (gear_rig/engine/faults/state.py) whose `gear` is a stage gear:
`<stage>.sun`, `<stage>.ring` or `<stage>.planet<n>` (n = 1..N, the planets' order in the rig file). A planet's teeth
are loaded on one flank by the sun and on the other by the ring: `flank: sun` or `flank: ring` puts a planet tooth's
damage on that flank only, `both` (the default) on both (Feng & Zuo 2012: a fault on one flank of a planet tooth
repeats at f_m / Z_p, on both at 2 f_m / Z_p). The sun's and the ring's faults have no `flank` (one loaded flank each).

Planet position error (`planet_position_errors`): planet n's pin is off its nominal place on the carrier by
`tangential_um` (along the carrier's rotation sense, counter-clockwise positive) and `radial_um` (outwards), a
manufacturing error of the carrier's pin holes; it changes the load sharing between the planets (the most common
cause of unequal load sharing: Bodas & Kahraman 2004, JSME Int. J. C 47, 908-915). In the engine it
shifts the planet's two meshes by the error's projection on their lines of action (a constant separation).
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass

from gear_rig.engine.faults.checks import entries, number, required, short, unique
from gear_rig.errors import ConfigError

FLANKS = ("sun", "ring", "both")
MAX_POSITION_ERROR_UM = 1000.0
_PLANET = re.compile(r"planet([1-9][0-9]*)$")


@dataclass(frozen=True)
class PlanetPositionError:
    """Planet `planet` (1-based) of `stage` sits tangential_um / radial_um off its nominal pin position."""

    stage: str
    planet: int
    tangential_um: float = 0.0
    radial_um: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class StageGear:
    """A stage gear named by a fault: the stage's index, 'sun' / 'ring' / 'planet', the planet (0-based) or None."""

    stage: int
    role: str
    planet: int | None
    teeth: int


def stage_gear(cfg, name: str) -> StageGear | None:
    """The stage gear `name` of the rig configuration (`<stage>.sun|ring|planet<n>`), None if it names none."""
    if not isinstance(name, str) or "." not in name:
        return None
    stage_name, member = name.rsplit(".", 1)
    for i, stage in enumerate(cfg.planetary_stages):
        if stage.name != stage_name:
            continue
        if member in ("sun", "ring"):
            return StageGear(i, member, None, stage.member(member).teeth)
        match = _PLANET.match(member)
        if match and 1 <= int(match.group(1)) <= stage.planets.count:
            return StageGear(i, "planet", int(match.group(1)) - 1, stage.planets.teeth)
    return None


def stage_gear_names(cfg) -> list[str]:
    """Every stage gear a tooth fault may name."""
    return [f"{s.name}.{m}" for s in cfg.planetary_stages
            for m in ("sun", "ring") + tuple(f"planet{n + 1}" for n in range(s.planets.count))]


def parse_position_errors(d: dict, path: str = "faults") -> tuple[PlanetPositionError, ...]:
    out = []
    for i, e in enumerate(entries(d, "planet_position_errors", path, {"stage", "planet", "tangential_um",
                                                                      "radial_um"})):
        p = f"{path}.planet_position_errors[{i}]"
        stage = required(e, "stage", p)
        if not isinstance(stage, str):
            raise ConfigError(f"{p}.stage must be a stage name, got {short(stage)}")
        planet = required(e, "planet", p)
        if isinstance(planet, bool) or not isinstance(planet, int) or planet < 1:
            raise ConfigError(f"{p}.planet must be an integer >= 1 (planets count from 1), got {short(planet)}")
        lim = MAX_POSITION_ERROR_UM
        out.append(PlanetPositionError(stage, planet, number(e.get("tangential_um", 0.0), f"{p}.tangential_um",
                                                             -lim, lim),
                                       number(e.get("radial_um", 0.0), f"{p}.radial_um", -lim, lim)))
    unique(out, lambda e: (e.stage, e.planet), f"{path}.planet_position_errors", "position error")
    return tuple(out)


def validate_position_errors(errors, cfg, path: str = "faults") -> None:
    stages = {s.name: s for s in cfg.planetary_stages}
    for i, e in enumerate(errors):
        p = f"{path}.planet_position_errors[{i}]"
        if e.stage not in stages:
            raise ConfigError(f"{p}.stage {e.stage!r} is not a planetary stage; have {sorted(stages)}")
        count = stages[e.stage].planets.count
        if e.planet > count:
            raise ConfigError(f"{p}.planet must be <= {count} (planets of {e.stage!r}), got {e.planet}")


def check_flank(flank, gear: StageGear | None, path: str) -> None:
    """A `flank` belongs to a planet tooth only."""
    if flank is None:
        return
    if flank not in FLANKS:
        raise ConfigError(f"{path}.flank must be one of {FLANKS}, got {short(flank)}")
    if gear is None or gear.role != "planet":
        raise ConfigError(f"{path}.flank is for a planet's tooth (loaded by the sun on one flank and by the ring on "
                          "the other); a sun, ring or parallel gear has one loaded flank")


def tooth_size_limits(model, name: str) -> tuple[dict, float]:
    """({'depth_fraction', 'size_mm'}: the deepest crack and the longest profile loss a tooth of stage gear `name`
    takes in its meshes, the length (m) of the path of contact that sizes a severity)."""
    from gear_rig.model.gears.tooth_compliance import max_crack_depth_fraction
    from gear_rig.model.planetary.geometry import stage_pairs
    from gear_rig.model.planetary.internal_mesh import pair_teeth
    from gear_rig.model.planetary.tooth_energy import max_crack_depth_fraction as internal_depth
    gear = stage_gear(model.config, name)
    stage = model.config.planetary_stages[gear.stage]
    external, internal = stage_pairs(stage)
    if gear.role == "sun":
        return ({"depth_fraction": max_crack_depth_fraction(external, 1),
                 "size_mm": external.length_of_path_of_contact_m * 1e3}, external.length_of_path_of_contact_m)
    if gear.role == "ring":
        return ({"depth_fraction": internal_depth(pair_teeth(internal)[1]),
                 "size_mm": internal.length_of_path_of_contact_m * 1e3}, internal.length_of_path_of_contact_m)
    size = min(external.length_of_path_of_contact_m, internal.length_of_path_of_contact_m)
    return {"depth_fraction": max_crack_depth_fraction(external, 2), "size_mm": size * 1e3}, size

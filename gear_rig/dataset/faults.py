"""The fault vocabulary of dataset specs: ONE table from a fault kind's name to how a size becomes an engine
fault, with its unit and bounds. Extend it here when the engine learns a new fault (nothing else needs to
change: specs, the index and `gear-rig score` read the kind, target, size and unit from this table).

The engine's faults (gear_rig.engine.faults) are physical sizes: a root crack's depth as a fraction of the tooth
thickness at the root, a chip's or spall's length along the profile in mm (on a contact mesh: geometry of the
tooth, acting while it is in contact), added unbalance on a disk or gear in g mm, a bearing's stiffness loss
(distributed wear) as a fraction in [0, 1), a bearing's localized defect (outer, inner, ball, cage) by its
width in mm, and the drive coupling's misalignment by its parallel offset in mm (docs/variability.md). A rig with
planetary stages adds its stage gears to the tooth faults' targets (`<stage>.sun`,
`<stage>.ring`, `<stage>.planet<n>`: a planet tooth's damage on both its flanks), its planet bearings to the
bearing defects' (`<stage>.planet<n>`, when the planets' bearing has rolling-element geometry), and a planet's
position error on the carrier (target `<stage>.planet<n>`, tangential, in um; docs/planetary.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

HEALTHY = "healthy"


@dataclass(frozen=True)
class FaultKind:
    """target: what the fault sits on ("gear", "body" = disk or gear, "bearing", "coupling", "planet" = a stage's
    planet); unit: of the size;
    size range [size_min, size_max] (size_max excluded when max_open); to_faults(target, size, tooth) -> the
    `Faults.from_dict` mapping; uses_tooth: whether a `tooth` number applies."""

    name: str
    target: str
    unit: str
    size_min: float
    size_max: float
    to_faults: Callable[[str, float, int], dict]
    uses_tooth: bool = False
    max_open: bool = False
    description: str = ""

    def check_size(self, size: float, path: str) -> str | None:
        """None if `size` is allowed, else a one-line reason naming `path`."""
        hi = ")" if self.max_open else "]"
        if size < self.size_min or size > self.size_max or (self.max_open and size == self.size_max):
            return (f"{path} must be in [{self.size_min:g}, {self.size_max:g}{hi} ({self.unit}) for {self.name}, "
                    f"got {size!r}")
        return None


def _bearing_defect(kind: str):
    return lambda bearing, size, tooth: {"bearing_defects": [{"bearing": bearing, "kind": kind,
                                                              "size_mm": float(size)}]}


def _tooth(kind: str, key: str):
    return lambda gear, size, tooth: {"tooth_defects": [{"gear": gear, "tooth": int(tooth), "kind": kind,
                                                        key: float(size)}]}


FAULT_KINDS: dict[str, FaultKind] = {k.name: k for k in (
    FaultKind("tooth_crack", "gear", "1", 1e-6, 0.75, _tooth("crack", "depth_fraction"), uses_tooth=True,
              description="root crack on one tooth through the face width: depth as a fraction of the tooth "
                          "thickness at the root (engine ToothDefect kind crack, depth_fraction)"),
    FaultKind("tooth_chip", "gear", "mm", 1e-6, 5.0, _tooth("chip", "size_mm"), uses_tooth=True,
              description="tip chip on one tooth over half the face: profile lost from the tip, mm along the path "
                          "of contact (engine ToothDefect kind chip, size_mm)"),
    FaultKind("tooth_spall", "gear", "mm", 1e-6, 10.0, _tooth("spall", "size_mm"), uses_tooth=True,
              description="spall at the pitch line of one tooth over 30 % of the face: pit length along the profile, "
                          "mm (engine ToothDefect kind spall, size_mm)"),
    FaultKind("unbalance", "body", "g mm", 0.0, 1e6,
              lambda body, size, tooth: {"added_unbalance": [{"body": body, "unbalance_g_mm": float(size),
                                                              "phase_deg": 0.0}]},
              description="added unbalance on a disk or gear at phase 0, g mm"),
    FaultKind("bearing_stiffness_loss", "bearing", "1", 0.0, 1.0,
              lambda bearing, size, tooth: {"bearing_stiffness_loss": [{"bearing": bearing, "fraction": float(size)}]},
              max_open=True, description="all stiffness terms of a bearing scaled by (1 - size)"),
    FaultKind("planet_position_error", "planet", "um", -1000.0, 1000.0,
              lambda planet, size, tooth: {"planet_position_errors": [{"stage": planet.rsplit(".", 1)[0],
                                                                       "planet": int(planet.rsplit("planet", 1)[1]),
                                                                       "tangential_um": float(size)}]},
              description="a planet's pin off its place on the carrier, tangentially (um, positive counter-clockwise): "
                          "unequal load sharing (engine planet_position_errors, tangential_um)"),
    *(FaultKind(f"bearing_{kind}", "bearing", "mm", 1e-3, 10.0, _bearing_defect(kind),
                description=f"localized {what} of a rolling-element bearing, its width in mm along the rolling "
                            f"direction (engine bearing_defects kind {kind}; at most half the element diameter, "
                            "docs/bearing-defects.md)")
      for kind, what in (("outer", "outer-race spall"), ("inner", "inner-race spall"),
                         ("ball", "rolling-element spall"), ("cage", "worn cage pocket"))),
    FaultKind("misalignment", "coupling", "mm", 1e-3, 10.0,
              lambda coupling, size, tooth: {"coupling_misalignment": [{"coupling": coupling,
                                                                         "parallel_mm": float(size)}]},
              description="parallel misalignment of the drive coupling (target motor), mm at the coupling centre "
                          "(engine coupling_misalignment, parallel_mm: its 2x, docs/variability.md)"),
)}


def target_names(config, target: str) -> list[str]:
    """The names a fault of this target kind may name in a rig (gear_rig.model RigConfig)."""
    stages = getattr(config, "planetary_stages", ())
    planets = [f"{s.name}.planet{n + 1}" for s in stages for n in range(s.planets.count)]
    if target == "gear":
        return [g.name for g in config.gears] + [f"{s.name}.{m}" for s in stages for m in ("sun", "ring")] + planets
    if target == "body":
        return [b.name for b in config.rigid_bodies]
    if target == "bearing":
        return [b.name for b in config.bearings] + [f"{s.name}.planet{n + 1}" for s in stages
                                                    if s.planets.bearing.rolling_elements is not None
                                                    for n in range(s.planets.count)]
    if target == "coupling":
        return ["motor"]
    if target == "planet":
        return planets
    raise ValueError(f"unknown fault target kind {target!r}")


def target_shaft(config, kind: str, target: str) -> str | None:
    """The shaft that carries a fault's target (None for healthy or an unknown target)."""
    if kind == HEALTHY or kind not in FAULT_KINDS:
        return None
    what = FAULT_KINDS[kind].target
    if what == "coupling":
        return config.drive.shaft if target == "motor" else None
    for stage in getattr(config, "planetary_stages", ()):   # a stage gear or planet: the shaft its member turns on
        if target.startswith(stage.name + "."):
            role = target[len(stage.name) + 1:]
            member = stage.sun if role == "sun" else stage.ring if role == "ring" else stage.carrier
            return member.shaft
    items = config.gears if what == "gear" else config.rigid_bodies if what == "body" else config.bearings
    return next((x.shaft for x in items if x.name == target), None)

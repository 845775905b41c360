"""Fault state of the rig: tooth damage (root crack, chip, spall) sized physically, added unbalance, bearing
stiffness loss (distributed wear), localized bearing defects (spalls on a race or element, a worn cage
pocket: gear_rig/engine/faults/bearing.py, docs/bearing-defects.md) and a misaligned drive coupling
(gear_rig/engine/faults/coupling.py), validated and bounded.

Tooth damage on a contact mesh (gear_rig/engine/mesh/contact.py) is geometry, acting only while the tooth is in
contact (gear_rig.model.gears.stiffness):
  crack  a root crack of depth `depth_fraction` of the tooth thickness at the root (0 < d < the deepest crack the
         tooth takes, ~0.8; Chen & Shao 2011 / Mohammed et al. 2013), through `width_fraction` of the face from
         the face end (1 = the whole face), at 45 deg to the tooth centre line: a loss of that tooth's stiffness;
  chip   the tip corner broken off at the face end: `size_mm` of profile lost at the face end (measured along the
         path of contact from the tip), the fracture line running as a quarter ellipse to the tip at
         `width_fraction` of the face (default 0.5): that part of the flank carries no load;
  spall  an elliptical pit `size_mm` long along the profile, centred on the pitch line, `width_fraction` of the
         face wide (centred; default: SPALL_ASPECT x its length, at most the face: pits spread along the pitch line
         as they grow): that part of the flank carries no load.
The tooth's bending shares a lost contact's load along the contact line (gear_rig.model.gears.stiffness,
`coupling_length_m`), so a pit much smaller than the tooth depth costs little more than its Hertzian contact.
`severity` in [0, 1] is the dimensionless size of earlier versions; a defect given only a severity gets the
physical size it maps to (documented in docs/engine.md): crack depth_fraction = 0.75 severity; chip size_mm =
severity x the addendum; spall size_mm = severity x half the path of contact. `Faults.resolved(model)` fills in
the physical sizes, so fault labels carry them. On a linear mesh (mesh_model: linear) a tooth defect is the
earlier additive displacement pulse of that severity.

Merging: at most one entry per target (tooth, body, bearing); a second entry on the same target is refused with
the key path of both, and each list holds at most MAX_ENTRIES entries.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace

from gear_rig.engine.faults.bearing import parse_bearing_defects, validate_bearing_defects
from gear_rig.engine.faults.checks import entries, number, required, short, unique
from gear_rig.engine.faults.coupling import parse_coupling_misalignment
from gear_rig.engine.faults.planetary import (
    FLANKS,
    check_flank,
    parse_position_errors,
    stage_gear,
    stage_gear_names,
    validate_position_errors,
)
from gear_rig.engine.faults.planetary import tooth_size_limits as stage_tooth_size_limits
from gear_rig.errors import ConfigError

TOOTH_DEFECT_KINDS = ("crack", "chip", "spall")
DEFAULT_WIDTH = {"crack": 1.0, "chip": 0.5, "spall": None}     # None: SPALL_ASPECT x the spall's length
SPALL_ASPECT = 2.0
CRACK_DEPTH_PER_SEVERITY = 0.75


@dataclass(frozen=True)
class ToothDefect:
    """Damage on tooth `tooth` (0-based, tooth 0 at the gear's angle 0) of `gear`: see the module docstring."""

    gear: str
    tooth: int
    severity: float = 0.0
    kind: str = "crack"
    depth_fraction: float | None = None
    size_mm: float | None = None
    width_fraction: float | None = None
    flank: str | None = None         # a planet tooth only: 'sun', 'ring' or 'both' (engine/faults/planetary.py)


@dataclass(frozen=True)
class AddedUnbalance:
    """Extra unbalance on a rigid body: g mm (1 g mm = 1e-6 kg m) at phase_deg from the body's angle 0."""

    body: str
    unbalance_g_mm: float
    phase_deg: float = 0.0


@dataclass(frozen=True)
class BearingStiffnessLoss:
    """All stiffness terms of `bearing` scaled by (1 - fraction), 0 <= fraction < 1 (distributed wear)."""

    bearing: str
    fraction: float


@dataclass(frozen=True)
class Faults:
    """The complete fault state; an empty Faults() is a healthy rig."""

    tooth_defects: tuple[ToothDefect, ...] = ()
    added_unbalance: tuple[AddedUnbalance, ...] = ()
    bearing_stiffness_loss: tuple[BearingStiffnessLoss, ...] = ()
    bearing_defects: tuple = ()          # gear_rig.engine.faults.bearing.BearingDefect (localized spalls)
    coupling_misalignment: tuple = ()    # gear_rig.engine.faults.coupling.CouplingMisalignment
    planet_position_errors: tuple = ()   # gear_rig.engine.faults.planetary.PlanetPositionError

    @classmethod
    def from_dict(cls, d: dict | None, path: str = "faults") -> Faults:
        d = d or {}
        if not isinstance(d, dict):
            raise ConfigError(f"{path} must be a mapping, got {type(d).__name__}")
        extra = set(d) - {"tooth_defects", "added_unbalance", "bearing_stiffness_loss", "bearing_defects",
                          "coupling_misalignment", "planet_position_errors"}
        if extra:
            raise ConfigError(f"{path} has unknown key(s) {short(sorted(map(str, extra)))}")
        teeth = []
        allowed = {"gear", "tooth", "severity", "kind", "depth_fraction", "size_mm", "width_fraction", "flank"}
        for i, t in enumerate(entries(d, "tooth_defects", path, allowed)):
            p = f"{path}.tooth_defects[{i}]"
            tooth = required(t, "tooth", p)
            if isinstance(tooth, bool) or not isinstance(tooth, int) or tooth < 0:
                raise ConfigError(f"{p}.tooth must be an integer >= 0, got {short(tooth)}")
            kind = t.get("kind", "crack")
            if kind not in TOOTH_DEFECT_KINDS:
                raise ConfigError(f"{p}.kind must be one of {TOOTH_DEFECT_KINDS}, got {short(kind)}")
            sizes = [k for k in ("severity", "depth_fraction", "size_mm") if t.get(k) is not None]
            if not sizes:
                raise ConfigError(f"{p} needs a size: depth_fraction (crack), size_mm (chip, spall) or severity")
            if "depth_fraction" in sizes and kind != "crack":
                raise ConfigError(f"{p}.depth_fraction sizes a crack; a {kind} takes size_mm")
            if "size_mm" in sizes and kind == "crack":
                raise ConfigError(f"{p}.size_mm sizes a chip or spall; a crack takes depth_fraction")
            opt = {}
            if t.get("depth_fraction") is not None:
                opt["depth_fraction"] = number(t["depth_fraction"], f"{p}.depth_fraction", 0.0, 0.95, lo_open=True)
            if t.get("size_mm") is not None:
                opt["size_mm"] = number(t["size_mm"], f"{p}.size_mm", 0.0, 1000.0, lo_open=True)
            if t.get("width_fraction") is not None:
                opt["width_fraction"] = number(t["width_fraction"], f"{p}.width_fraction", 0.0, 1.0, lo_open=True)
            if t.get("flank") is not None:
                opt["flank"] = t["flank"]
                if opt["flank"] not in FLANKS:
                    raise ConfigError(f"{p}.flank must be one of {FLANKS}, got {short(opt['flank'])}")
            severity = number(t.get("severity", 0.0), f"{p}.severity", 0.0, 1.0)
            gear = required(t, "gear", p)
            if not isinstance(gear, str):
                raise ConfigError(f"{p}.gear must be a gear name, got {short(gear)}")
            teeth.append(ToothDefect(gear, tooth, severity, kind, **opt))
        unique(teeth, lambda e: (e.gear, e.tooth), f"{path}.tooth_defects", "tooth defect")
        unb = []
        for i, u in enumerate(entries(d, "added_unbalance", path, {"body", "unbalance_g_mm", "phase_deg"})):
            p = f"{path}.added_unbalance[{i}]"
            unb.append(AddedUnbalance(str(required(u, "body", p)),
                                      number(required(u, "unbalance_g_mm", p), f"{p}.unbalance_g_mm", 0.0, 1e7),
                                      number(u.get("phase_deg", 0.0), f"{p}.phase_deg", -1e6, 1e6)))
        unique(unb, lambda e: e.body, f"{path}.added_unbalance", "added unbalance")
        brg = []
        for i, b in enumerate(entries(d, "bearing_stiffness_loss", path, {"bearing", "fraction"})):
            p = f"{path}.bearing_stiffness_loss[{i}]"
            brg.append(BearingStiffnessLoss(str(required(b, "bearing", p)),
                                            number(required(b, "fraction", p), f"{p}.fraction", 0.0, 0.99)))
        unique(brg, lambda e: e.bearing, f"{path}.bearing_stiffness_loss", "stiffness loss")
        return cls(tuple(teeth), tuple(unb), tuple(brg), parse_bearing_defects(d, path),
                   parse_coupling_misalignment(d, path), parse_position_errors(d, path))

    def to_dict(self) -> dict:
        out = {"tooth_defects": [_tooth_dict(t) for t in self.tooth_defects],
               "added_unbalance": [asdict(u) for u in self.added_unbalance],
               "bearing_stiffness_loss": [asdict(b) for b in self.bearing_stiffness_loss],
               "bearing_defects": [b.to_dict() for b in self.bearing_defects]}
        if self.coupling_misalignment:      # (only when set: labels of other faults keep their earlier form)
            out["coupling_misalignment"] = [c.to_dict() for c in self.coupling_misalignment]
        if self.planet_position_errors:     # only when set: a parallel rig's labels stay as they were
            out["planet_position_errors"] = [e.to_dict() for e in self.planet_position_errors]
        return out

    def resolved(self, model) -> Faults:
        """The same faults with every tooth defect's physical size and width filled in (from its severity where
        the size was not given; module docstring), checked against the model's gears."""
        from gear_rig.model.gears.pair import contact_face_width_m, path_of_contact_m, tooth_size_limits
        self.validate_for(model)
        out = []
        for i, t in enumerate(self.tooth_defects):
            width = t.width_fraction if t.width_fraction is not None else DEFAULT_WIDTH[t.kind]
            p = f"faults.tooth_defects[{i}]"
            if stage_gear(model.config, t.gear) is not None:     # a planetary stage's sun, ring or planet
                limits, path_m = stage_tooth_size_limits(model, t.gear)
                sg = stage_gear(model.config, t.gear)
                stage = model.config.planetary_stages[sg.stage]
                addendum_m = (stage.ring_addendum if sg.role == "ring" else stage.addendum_coefficient) \
                    * stage.normal_module_m
                face_m = stage.face_width_m
            else:
                gear = model.config.gear(t.gear)
                addendum_m = gear.addendum_coefficient * gear.normal_module_m
                try:
                    limits = tooth_size_limits(model, t.gear)
                    path_m = path_of_contact_m(model, t.gear)
                    face_m = contact_face_width_m(model, t.gear)
                except ValueError:      # no tooth geometry (a gear given by mass and inertias): sizes as given
                    limits, path_m, face_m = {"depth_fraction": 0.95, "size_mm": math.inf}, 0.0, math.inf
            if t.kind == "crack":
                depth = t.depth_fraction if t.depth_fraction is not None else CRACK_DEPTH_PER_SEVERITY * t.severity
                deepest = limits["depth_fraction"]
                if depth > deepest:
                    raise ConfigError(f"{p}.depth_fraction {depth:g} is deeper than a straight 45 deg root crack "
                                      f"can go in a tooth of {t.gear!r} ({deepest:.3f})")
                out.append(replace(t, depth_fraction=depth, width_fraction=width))
                continue
            if t.size_mm is not None:
                size = t.size_mm
            elif t.kind == "chip":
                size = t.severity * addendum_m * 1e3
            else:
                size = t.severity * 0.5 * path_m * 1e3
            longest = limits["size_mm"]
            if size > longest:
                raise ConfigError(f"{p}.size_mm {size:g} is longer than the active profile of {t.gear!r} "
                                  f"({longest:.3f} mm along the path of contact)")
            if width is None:
                width = min(1.0, SPALL_ASPECT * size * 1e-3 / face_m) if math.isfinite(face_m) else 1.0
            out.append(replace(t, size_mm=size, width_fraction=width))
        return replace(self, tooth_defects=tuple(out))

    def validate_for(self, model) -> None:
        """ConfigError if a fault names a gear, tooth, body or bearing the model does not have."""
        cfg = model.config
        gears = {g.name: g for g in cfg.gears}
        for i, t in enumerate(self.tooth_defects):
            staged = stage_gear(cfg, t.gear)
            if t.gear not in gears and staged is None:
                raise ConfigError(f"faults.tooth_defects[{i}].gear {t.gear!r} is not a gear; have "
                                  f"{sorted(gears) + stage_gear_names(cfg)}")
            teeth = staged.teeth if staged is not None else gears[t.gear].teeth
            if t.tooth >= teeth:
                raise ConfigError(f"faults.tooth_defects[{i}].tooth must be < {teeth} "
                                  f"(teeth of {t.gear!r}), got {t.tooth}")
            check_flank(t.flank, staged, f"faults.tooth_defects[{i}]")
        bodies = {b.name for b in cfg.rigid_bodies}
        for i, u in enumerate(self.added_unbalance):
            if u.body not in bodies:
                raise ConfigError(f"faults.added_unbalance[{i}].body {u.body!r} is not a disk or gear; "
                                  f"have {sorted(bodies)}")
        bearings = {b.name for b in cfg.bearings}
        for i, b in enumerate(self.bearing_stiffness_loss):
            if b.bearing not in bearings:
                raise ConfigError(f"faults.bearing_stiffness_loss[{i}].bearing {b.bearing!r} is not a bearing; "
                                  f"have {sorted(bearings)}")
        if self.bearing_defects:
            validate_bearing_defects(tuple(self.bearing_defects), model)
        if self.planet_position_errors:
            validate_position_errors(self.planet_position_errors, cfg)


def _tooth_dict(t: ToothDefect) -> dict:
    d = asdict(t)
    if d["flank"] is None:      # only planet teeth have one (a parallel rig's labels stay as they were)
        del d["flank"]
    return d


def fault_label_json(faults_dict: dict, sim_time_s: float, sample_index: int) -> str:
    """The ground-truth fault label: JSON ``{"faults", "sample_index", "sim_time_s"}`` (sorted keys), the faults in
    force from that sample on. The sim node's `fault_state` topic and `gear-rig simulate` recordings carry it."""
    return json.dumps({"sim_time_s": sim_time_s, "sample_index": int(sample_index), "faults": faults_dict},
                      sort_keys=True)

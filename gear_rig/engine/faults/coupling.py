"""The `coupling_misalignment` fault: the drive coupling (between the motor and the input shaft's drive-end node)
installed with a given parallel offset and angular misalignment, in place of the instance's healthy alignment
(docs/variability.md; the loads: gear_rig/model/coupling_misalignment.py).

    {"coupling_misalignment": [{"coupling": "motor", "parallel_mm": 0.3, "angular_mrad": 1.0,
                                "parallel_deg": 0.0, "angular_deg": 90.0, "flex_plane_spacing_m": 0.1}]}

parallel_mm in [0, 10], angular_mrad in [0, 50] (at least one > 0), directions in degrees from +x towards +y
(default 0), flex_plane_spacing_m in (0, 10] (default: the rig's `variability.coupling`, else 0.1 m).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from gear_rig.engine.faults.checks import entries, number, short, unique
from gear_rig.errors import ConfigError

COUPLINGS = ("motor",)
DEFAULT_SPACING_M = 0.1


@dataclass(frozen=True)
class CouplingMisalignment:
    coupling: str = "motor"
    parallel_mm: float = 0.0
    angular_mrad: float = 0.0
    parallel_deg: float = 0.0
    angular_deg: float = 0.0
    flex_plane_spacing_m: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def misalignment(self, config):
        """The `gear_rig.model.coupling_misalignment.Misalignment` of this fault on a rig."""
        from gear_rig.model.coupling_misalignment import Misalignment
        spacing = self.flex_plane_spacing_m
        if spacing is None:
            v = config.variability
            spacing = v.coupling.flex_plane_spacing_m if v is not None and v.coupling is not None \
                else DEFAULT_SPACING_M
        return Misalignment(self.parallel_mm * 1e-3, math.radians(self.parallel_deg), self.angular_mrad * 1e-3,
                            math.radians(self.angular_deg), spacing)


def parse_coupling_misalignment(d: dict, path: str) -> tuple[CouplingMisalignment, ...]:
    out = []
    allowed = {"coupling", "parallel_mm", "angular_mrad", "parallel_deg", "angular_deg", "flex_plane_spacing_m"}
    for i, c in enumerate(entries(d, "coupling_misalignment", path, allowed)):
        p = f"{path}.coupling_misalignment[{i}]"
        name = c.get("coupling", "motor")
        if name not in COUPLINGS:
            raise ConfigError(f"{p}.coupling must be one of {COUPLINGS}, got {short(name)}")
        par = number(c.get("parallel_mm", 0.0), f"{p}.parallel_mm", 0.0, 10.0)
        ang = number(c.get("angular_mrad", 0.0), f"{p}.angular_mrad", 0.0, 50.0)
        if par == 0.0 and ang == 0.0:
            raise ConfigError(f"{p} needs parallel_mm or angular_mrad > 0 (a coupling without misalignment is the "
                              "healthy rig: leave the entry out)")
        spacing = c.get("flex_plane_spacing_m")
        if spacing is not None:
            spacing = number(spacing, f"{p}.flex_plane_spacing_m", 0.0, 10.0, lo_open=True)
        out.append(CouplingMisalignment(name, par, ang, number(c.get("parallel_deg", 0.0), f"{p}.parallel_deg",
                                                               -1e6, 1e6),
                                        number(c.get("angular_deg", 0.0), f"{p}.angular_deg", -1e6, 1e6), spacing))
    unique(out, lambda e: e.coupling, f"{path}.coupling_misalignment", "coupling misalignment")
    return tuple(out)

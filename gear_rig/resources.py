"""Where the installed data lives: the built-in rig configurations.

Two built-in rigs (docs/variability.md, "Which rig"): the condition-monitoring gearbox (`cm_rig.yaml`: hunting-tooth
gear sets, a motor drive, the variability of a real unit) is the default of the virtual rig (`gear-rig sim`,
`simulate`, `dataset`, the monitor node, the demo); the seed paper's rig (`three_shaft_rig.yaml`) is the default of
the rotordynamics analyses (`modal`, `campbell`, `response` and the paper's studies), which reproduce the paper."""

from __future__ import annotations

import os
import sys
from pathlib import Path

CM_RIG = "cm_rig.yaml"
PAPER_RIG = "three_shaft_rig.yaml"
DEFAULT_RIG = CM_RIG


def config_dirs() -> list[Path]:
    """Candidate config directories, most specific first: $GEAR_RIG_CONFIG_DIR, the source tree
    (editable installs do not install data files), <prefix>/share/gear_rig/config (pip and colcon)."""
    dirs = []
    if os.environ.get("GEAR_RIG_CONFIG_DIR"):
        dirs.append(Path(os.environ["GEAR_RIG_CONFIG_DIR"]))
    dirs.append(Path(__file__).resolve().parent.parent / "config")
    for prefix in [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]:
        dirs.append(Path(prefix) / "share" / "gear_rig" / "config")
    return dirs


def default_config_path(name: str = DEFAULT_RIG) -> Path:
    """The path of a built-in rig file; FileNotFoundError lists where it was looked for."""
    for d in config_dirs():
        if (d / name).is_file():
            return d / name
    raise FileNotFoundError(f"built-in rig {name!r} not found in: {', '.join(map(str, config_dirs()))}")

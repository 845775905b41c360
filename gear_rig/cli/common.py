"""Helpers shared by the subcommands: config argument, model loading, JSON output, units."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from gear_rig import limits
from gear_rig.resources import CM_RIG, PAPER_RIG, default_config_path

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
MAX_RPM = limits.MAX_SPEED_RAD_S / RPM_TO_RAD_S
MAX_COUNT = 100_000  # the largest --modes, --points, --block: more would run for hours or exhaust memory

# Physical ranges of float options, by argparse dest, in every subcommand (`bound_options` applies them);
# any other float option must be finite. (lo, hi, lo excluded)
FLOAT_RANGES: dict[str, tuple[float, float, bool]] = {
    "speed_rpm": (-MAX_RPM, MAX_RPM, False),
    "max_rpm": (-MAX_RPM, MAX_RPM, False),
    "orbits": (-MAX_RPM, MAX_RPM, False),
    "torque": (-limits.MAX_TORQUE_N_M, limits.MAX_TORQUE_N_M, False),
    "duration": (0.0, limits.MAX_EVENT_TIME_S, True),
    "sample_rate": (1_000.0, 1_000_000.0, False),
    "block_duration": (1e-4, 1.0, False),
    "factors": (0.0, 1e6, False),
    "start": (-limits.MAX_EVENT_TIME_S, limits.MAX_EVENT_TIME_S, False),
    "end": (-limits.MAX_EVENT_TIME_S, limits.MAX_EVENT_TIME_S, False),
    "max_frequency": (0.0, 1e7, True),
}
INT_RANGES: dict[str, tuple[int, int]] = {"seed": (0, 2**63 - 1)}


def add_config_argument(parser: argparse.ArgumentParser, rig: str = "paper") -> None:
    """The optional rig file argument; `rig` names the built-in default: 'paper' (the seed paper's three-shaft rig,
    for the analyses) or 'cm' (the condition-monitoring gearbox, for runs; gear_rig.resources)."""
    text = ("the built-in three-shaft rig of the seed paper" if rig == "paper" else
            "the built-in condition-monitoring gearbox, config/cm_rig.yaml")
    parser.add_argument("config", nargs="?", default=None, help=f"rig YAML file (default: {text})")
    parser.set_defaults(builtin_rig=PAPER_RIG if rig == "paper" else CM_RIG)


def load_model(args: argparse.Namespace):
    """Load and assemble the rig named by args.config, else the subcommand's built-in rig (ConfigError propagates
    to main)."""
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import load_config
    path = args.config or default_config_path(getattr(args, "builtin_rig", PAPER_RIG))
    return assemble(load_config(path))


def emit_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=1)
    sys.stdout.write("\n")


def positive_int(text: str) -> int:
    value = int(text)
    if not 1 <= value <= MAX_COUNT:
        raise argparse.ArgumentTypeError(f"must be an integer in 1..{MAX_COUNT}, got {value}")
    return value


def _short(text: str) -> str:
    return text if len(text) <= 40 else text[:37] + "..."


def bounded_float(lo: float | None = None, hi: float | None = None, lo_open: bool = False):
    """An argparse type: a finite float, within [lo, hi] (lo excluded with lo_open) when given."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {_short(text)!r}") from None
        ok = math.isfinite(value) and (lo is None or (value > lo if lo_open else value >= lo)) and (
            hi is None or value <= hi)
        if not ok:
            where = "" if lo is None else f" in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"must be a finite number{where}, got {_short(text)}")
        return value

    parse.__name__ = "number"  # argparse names the type in its messages
    return parse


def bounded_int(lo: int, hi: int):
    """An argparse type: an integer in lo..hi."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {_short(text)!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer in {lo}..{hi}, got {_short(text)}")
        return value

    parse.__name__ = "integer"
    return parse


def bound_options(parser: argparse.ArgumentParser) -> None:
    """Give every float option of ``parser`` and its subcommands a finite, physically bounded type (FLOAT_RANGES
    by dest, else finite only) and the integer options of INT_RANGES their range: NaN, inf or 1e308 rpm stop at
    the command line with one line instead of deep in a solver."""
    for action in parser._actions:  # argparse has no public walk over its actions
        if action.type is float:
            lo, hi, lo_open = FLOAT_RANGES.get(action.dest, (None, None, False))
            action.type = bounded_float(lo, hi, lo_open)
        elif action.type is int and action.dest in INT_RANGES:
            action.type = bounded_int(*INT_RANGES[action.dest])
        for sub in getattr(action, "choices", None) or {}:
            if isinstance(action.choices, dict) and isinstance(action.choices[sub], argparse.ArgumentParser):
                bound_options(action.choices[sub])


def save_figure(fig, path: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    print(f"wrote {path}", file=sys.stderr)

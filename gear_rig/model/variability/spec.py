"""The rig file's `variability:` section: how one gearbox of a drawing differs from the next (the instance) and one
run of it from the next (its day). Every value is a tolerance, a quality grade or a spread, not a draw: the draws come
from the instance seed and the run seed (`gear_rig.model.variability.instance`, `.run`; docs/variability.md).

A rig without the section has no variability: its samples are those of earlier versions, bit for bit (the seed
paper's rig keeps it so). Every error names its key path (`variability.coupling.parallel_tolerance_mm must be ...`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from gear_rig.errors import ConfigError
from gear_rig.model.schema import Section, quote

_GRADE = re.compile(r"^G?\s*([0-9]+(?:\.[0-9]+)?)$")


@dataclass(frozen=True)
class BalanceSpec:
    """Residual unbalance per instance (ISO 21940-11): every rotor balanced to `grade_mm_s` (G) at its maximum
    service speed (the input shaft at `speed_rpm`, every other shaft at its speed ratio); the residual is a uniform
    fraction in [fraction_low, fraction_high] of the permissible unbalance, at a uniform random phase."""

    grade_mm_s: float
    speed_rpm: float
    fraction_low: float = 0.3
    fraction_high: float = 1.0


@dataclass(frozen=True)
class CouplingSpec:
    """The motor coupling's alignment (a double-flex coupling between the motor and the input shaft's drive-end
    node): the installed parallel offset and angular misalignment of an instance are uniform in [0.2, 1] x the
    tolerance, in uniform random directions. flex_plane_spacing_m: the distance between its two flex planes."""

    parallel_tolerance_m: float
    angular_tolerance_rad: float
    flex_plane_spacing_m: float


@dataclass(frozen=True)
class RunoutSpec:
    """Proximity-probe runout per instance (API 670): the combined mechanical and electrical runout of each probe
    track, peak to peak, uniform in [0.3, 1] x `max_total_m`; `electrical_share` of it electrical."""

    max_total_m: float
    electrical_share: float = 0.4


@dataclass(frozen=True)
class BearingSpec:
    """Bearing quality per instance: each rolling-element bearing's radial clearance uniform within
    [1 - clearance_spread, 1 + clearance_spread] x its nominal (the spread of a clearance class); the linear stiffness
    follows the clearance through the load-zone model at `reference_load_n`."""

    clearance_spread: float = 0.4
    reference_load_n: float = 2000.0


@dataclass(frozen=True)
class OilSpec:
    """The lubricant and its temperature over a day: ISO VG grade (kinematic viscosity at 40 C, cSt) with its
    viscosity at 100 C; a run starts at a temperature drawn N(start_mean_c, start_sd_c) and warms towards an
    equilibrium N(equilibrium_mean_c, equilibrium_sd_c) with the time constant warm_time_constant_s, plus a slow
    wander of RMS wander_rms_k. reference_c: the temperature at which the rig file's mesh and bearing values hold."""

    viscosity_40_cst: float = 220.0
    viscosity_100_cst: float = 19.4
    reference_c: float = 40.0
    start_mean_c: float = 35.0
    start_sd_c: float = 6.0
    equilibrium_mean_c: float = 55.0
    equilibrium_sd_c: float = 4.0
    warm_time_constant_s: float = 1200.0
    wander_rms_k: float = 0.3
    mesh_damping_exponent: float = 0.3


@dataclass(frozen=True)
class SetPointSpec:
    """The set points a run actually holds: the commanded speed and load times (1 + offset + wander(t)), offset
    drawn per run N(0, *_offset_rms), wander a slow Gaussian process of RMS *_wander_rms with periods between
    wander_min_period_s and wander_max_period_s."""

    speed_offset_rms: float = 0.002
    speed_wander_rms: float = 0.0005
    load_offset_rms: float = 0.02
    load_wander_rms: float = 0.005
    wander_min_period_s: float = 5.0
    wander_max_period_s: float = 300.0


@dataclass(frozen=True)
class Variability:
    """The `variability:` section (each part None when absent: that mechanism is off)."""

    balance: BalanceSpec | None = None
    coupling: CouplingSpec | None = None
    runout: RunoutSpec | None = None
    bearings: BearingSpec | None = None
    oil: OilSpec | None = None
    set_points: SetPointSpec | None = None


def _grade(sec: Section, key: str) -> float:
    raw = sec.raw(key)
    text = str(raw).strip().upper() if not isinstance(raw, bool) else ""
    match = _GRADE.match(text)
    if not match or not 0 < float(match.group(1)) <= 4000:
        raise ConfigError(f"{sec.key_path(key)} must be an ISO 21940-11 grade such as G2.5 or 6.3, got {quote(raw)}")
    return float(match.group(1))


def _balance(sec: Section) -> BalanceSpec:
    grade = _grade(sec, "grade")
    speed = sec.number("speed_rpm", gt=0, le=1e6)
    lo = sec.number("fraction_low", 0.3, ge=0, le=1)
    hi = sec.number("fraction_high", 1.0, ge=0, le=1)
    if hi < lo:
        raise ConfigError(f"{sec.key_path('fraction_high')} must be >= fraction_low ({lo:g}), got {hi!r}")
    sec.finish()
    return BalanceSpec(grade, speed, lo, hi)


def _coupling(sec: Section) -> CouplingSpec:
    out = CouplingSpec(sec.number("parallel_tolerance_mm", ge=0, le=10) * 1e-3,
                       sec.number("angular_tolerance_mrad", ge=0, le=50) * 1e-3,
                       sec.number("flex_plane_spacing_m", gt=0, le=10))
    sec.finish()
    return out


def _runout(sec: Section) -> RunoutSpec:
    out = RunoutSpec(sec.number("max_total_um", ge=0, le=1000) * 1e-6,
                     sec.number("electrical_share", 0.4, ge=0, le=1))
    sec.finish()
    return out


def _bearings(sec: Section) -> BearingSpec:
    out = BearingSpec(sec.number("clearance_spread", 0.4, ge=0, lt=1), sec.number("reference_load_n", 2000.0, gt=0,
                                                                                    le=1e8))
    sec.finish()
    return out


def _oil(sec: Section) -> OilSpec:
    d = OilSpec()
    v40 = sec.number("viscosity_40_cst", d.viscosity_40_cst, gt=1, le=1e5)
    v100 = sec.number("viscosity_100_cst", d.viscosity_100_cst, gt=1, le=1e5)
    if not v100 < v40:
        raise ConfigError(f"{sec.key_path('viscosity_100_cst')} must be < viscosity_40_cst ({v40:g}), got {v100!r}")
    kw = dict(viscosity_40_cst=v40, viscosity_100_cst=v100)
    for key, lo, hi in (("reference_c", -40, 150), ("start_mean_c", -40, 150), ("equilibrium_mean_c", -40, 150)):
        kw[key] = sec.number(key, getattr(d, key), ge=lo, le=hi)
    for key, hi in (("start_sd_c", 50), ("equilibrium_sd_c", 50), ("wander_rms_k", 20), ("mesh_damping_exponent", 3)):
        kw[key] = sec.number(key, getattr(d, key), ge=0, le=hi)
    kw["warm_time_constant_s"] = sec.number("warm_time_constant_s", d.warm_time_constant_s, gt=0, le=1e6)
    sec.finish()
    return OilSpec(**kw)


def _set_points(sec: Section) -> SetPointSpec:
    d = SetPointSpec()
    kw = {key: sec.number(key, getattr(d, key), ge=0, le=0.2)
          for key in ("speed_offset_rms", "speed_wander_rms", "load_offset_rms", "load_wander_rms")}
    lo = sec.number("wander_min_period_s", d.wander_min_period_s, gt=0, le=1e6)
    hi = sec.number("wander_max_period_s", d.wander_max_period_s, gt=0, le=1e6)
    if not lo < hi:
        raise ConfigError(f"{sec.key_path('wander_max_period_s')} must be > wander_min_period_s ({lo:g}), got {hi!r}")
    sec.finish()
    return SetPointSpec(**kw, wander_min_period_s=lo, wander_max_period_s=hi)


def parse_variability(sec: Section | None) -> Variability | None:
    """The `variability` section of a rig file (None when absent)."""
    if sec is None:
        return None
    parts = {}
    for key, parse in (("balance", _balance), ("coupling", _coupling), ("probe_runout", _runout),
                       ("bearings", _bearings), ("oil", _oil), ("set_points", _set_points)):
        sub = sec.section(key, None)
        parts[key] = parse(sub) if sub is not None else None
    sec.finish()
    return Variability(parts["balance"], parts["coupling"], parts["probe_runout"], parts["bearings"], parts["oil"],
                       parts["set_points"])


def check_variability(variability: Variability | None, config) -> None:
    """Cross-checks against the rest of the rig: a coupling needs a motor drive (the coupling is the motor's)."""
    if variability is None:
        return
    if variability.coupling is not None and config.drive.kind != "motor":
        raise ConfigError("variability.coupling needs drive.kind: motor (the coupling joins the motor to the input "
                          "shaft)")
    if variability.balance is not None and not math.isfinite(variability.balance.speed_rpm):
        raise ConfigError("variability.balance.speed_rpm must be finite")

"""Indicators of one shaft over consecutive windows of whole revolutions: the detector that `gear-rig score`
and the monitor node share.

A window is `window_revs` revolutions of the analysed shaft, resampled to the angle domain
(`gear_rig.cm.order`); its TSA gives FM0, FM4, M6A, M8A, NA4 and SER (`tsa_indicators`), its angle-domain samples
RMS, kurtosis and crest factor (`signal_indicators`; at near-constant speed the angle-domain samples are a
uniform resampling of the time samples). NA4 uses the running mean of the residual variance over the windows so
far (Zakrajsek et al. 1993), so a detector's NA4 depends on the windows before it, as in a trend monitor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.cm.indicators import NA4Trend, signal_indicators, tsa_indicators
from gear_rig.cm.order import angular_resample
from gear_rig.cm.tsa import DEFAULT_SHAFT_HARMONICS, residual_signal


@dataclass(frozen=True)
class ShaftRecord:
    """Indicators of one window: revolutions first_rev .. first_rev + n_revs - 1 of the shaft (counted from its
    angle 0 at the first tacho pulse), between start_s and end_s (s)."""

    first_rev: int
    n_revs: int
    start_s: float
    end_s: float
    values: dict


def window_indicators(revolutions: np.ndarray, mesh_orders, na4_trend: NA4Trend | None = None,
                      shaft_harmonics: int = DEFAULT_SHAFT_HARMONICS, moments: bool = False) -> dict[str, float]:
    """All indicators of one window given as [revolution, angle sample]; `na4_trend` (if given) is updated.
    moments: also the residual signal's variance and fourth central moment ("residual_var", "residual_m4"), from
    which a frozen-baseline NA4* is m4 / var_ref^2 for any healthy reference variance var_ref (Decker 2002)."""
    revs = np.asarray(revolutions, dtype=float)
    avg = revs.mean(axis=0)
    reference = None
    if na4_trend is not None:
        na4_trend.update(avg)
        reference = na4_trend.reference_variance
    values = tsa_indicators(avg, mesh_orders, reference, shaft_harmonics)
    values.update(signal_indicators(revs.ravel()))
    if moments:
        r = residual_signal(avg, mesh_orders, shaft_harmonics)
        r = r - r.mean()
        values["residual_var"] = float(np.mean(r * r))
        values["residual_m4"] = float(np.mean(r ** 4))
    return values


def shaft_records(x, fs: float, pulse_times_s, *, ratio: float, mesh_orders, window_revs: int,
                  samples_per_rev: int, pulses_per_rev: int = 1, t0_s: float = 0.0, step_revs: int | None = None,
                  shaft_harmonics: int = DEFAULT_SHAFT_HARMONICS, moments: bool = False) -> list[ShaftRecord]:
    """Indicators over windows of `window_revs` revolutions, one every `step_revs` (default: back to back), of
    the shaft turning `ratio` times per tacho-shaft revolution; [] when the record holds fewer revolutions.
    moments: add the residual's moments to each window (`window_indicators`)."""
    if window_revs < 1:
        raise ValueError(f"window_revs must be >= 1, got {window_revs!r}")
    step = window_revs if step_revs is None else int(step_revs)
    if step < 1:
        raise ValueError(f"step_revs must be >= 1, got {step_revs!r}")
    try:
        sig = angular_resample(x, fs, pulse_times_s, pulses_per_rev=pulses_per_rev, ratio=ratio,
                               samples_per_rev=samples_per_rev, t0_s=t0_s)
    except ValueError:
        return []
    revs = sig.revolutions()
    trend = NA4Trend(mesh_orders, shaft_harmonics)
    out = []
    for j in range(0, sig.n_revs - window_revs + 1, step):
        values = window_indicators(revs[j:j + window_revs], mesh_orders, trend, shaft_harmonics, moments)
        out.append(ShaftRecord(sig.first_rev + j, window_revs, float(sig.rev_times_s[j]),
                               float(sig.rev_times_s[j + window_revs]), values))
    return out

"""Scoring against baselines (gear_rig.dataset.scoring): NA4* is the residual's fourth moment over the square of the
unit's own healthy residual variance (Decker 2002), and detection against a unit's own healthy runs differs from
detection against the fleet exactly where units differ from each other."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gear_rig.cm import residual_signal
from gear_rig.cm.records import window_indicators
from gear_rig.dataset.scoring import add_na4_star, score_table


def test_window_moments_are_the_residuals_and_give_na4_with_its_own_variance():
    rng = np.random.default_rng(0)
    revs = rng.standard_normal((8, 256)) + np.sin(2 * np.pi * 23 * np.arange(256) / 256)
    v = window_indicators(revs, (23,), moments=True)
    r = residual_signal(revs.mean(axis=0), (23,))
    r = r - r.mean()
    assert v["residual_var"] == pytest.approx(np.mean(r ** 2), rel=1e-12)
    assert v["residual_m4"] == pytest.approx(np.mean(r ** 4), rel=1e-12)
    assert v["residual_m4"] / v["residual_var"] ** 2 == pytest.approx(v["na4"], rel=1e-12)   # first record
    assert "residual_var" not in window_indicators(revs, (23,))      # the monitor's layout is unchanged


def _rows(units_offset: float, fault_shift: float, runs_per_unit: int = 3, windows_per_run: int = 30):
    """Units whose healthy level differs by units_offset x their index; faulty runs shifted by fault_shift; an
    indicator 'fm4' of N(level, 0.1) per window; residual moments for NA4*."""
    rng = np.random.default_rng(7)
    rows, windows = [], {}
    for u in range(3):
        for kind in ("healthy", "tooth_crack"):
            for s in range(runs_per_unit):
                rid = f"{kind}-{u}-{s}"
                rows.append({"run_id": rid, "operating_point": "op", "fault_kind": kind,
                             "fault_target": "" if kind == "healthy" else "gear1",
                             "fault_size": None if kind == "healthy" else 0.3, "onset_s": None,
                             "instance_seed": u, "noise_seed": s, "healthy": kind == "healthy"})
                level = units_offset * u + (fault_shift if kind != "healthy" else 0.0)
                windows[rid] = [{"shaft": "shaft1", "start_s": 0.1 * k, "end_s": 0.1 * (k + 1),
                                 "fm4": level + 0.1 * rng.standard_normal(),
                                 "residual_var": (1.0 + u) * (1.0 + 0.01 * rng.standard_normal()),
                                 "residual_m4": 3.0 * (1.0 + u) ** 2 * (1.5 if kind != "healthy" else 1.0)}
                                for k in range(windows_per_run)]
    return rows, windows


def test_na4_star_is_frozen_on_the_units_own_healthy_variance():
    rows, windows = _rows(0.0, 0.0)
    add_na4_star(rows, windows)
    for r in rows:
        ref = np.mean([w["residual_var"] for h in rows if h["healthy"] and h["instance_seed"] == r["instance_seed"]
                       for w in windows[h["run_id"]]])
        for w in windows[r["run_id"]]:
            assert w["na4_star"] == pytest.approx(w["residual_m4"] / ref ** 2, rel=1e-12)
    healthy = [w["na4_star"] for r in rows if r["healthy"] for w in windows[r["run_id"]]]
    faulty = [w["na4_star"] for r in rows if not r["healthy"] for w in windows[r["run_id"]]]
    assert np.mean(healthy) == pytest.approx(3.0, rel=0.01) and np.mean(faulty) == pytest.approx(4.5, rel=0.01)
    # a unit without healthy runs falls back to the fleet's healthy windows
    lone = [dict(rows[-1], run_id="lonely", instance_seed=99)]
    windows["lonely"] = [dict(windows[rows[-1]["run_id"]][0])]
    add_na4_star(rows + lone, windows)
    assert math.isfinite(windows["lonely"][0]["na4_star"])


def test_own_unit_detection_sees_a_shift_that_the_spread_between_units_hides():
    """Units 1.0 apart, a fault that shifts a unit by 0.5: against the fleet the faulty windows overlap the other
    units' healthy ones (AUC well below 1), against the unit's own healthy runs they separate (AUC 1, detection 1,
    no false alarms beyond the held-out runs' spread)."""
    rows, windows = _rows(1.0, 0.5)
    by_ind = {r["indicator"]: r for r in score_table(rows, windows, indicators=("fm4", "na4_star"))}
    fm4 = by_ind["fm4"]
    assert fm4["auc"] < 0.8
    assert fm4["auc_own"] == 1.0 and fm4["detection_rate_own"] == 1.0 and fm4["units_own"] == 3
    assert fm4["false_alarm_rate_own"] < 0.1
    assert by_ind["na4_star"]["auc_own"] == 1.0          # the faulty residual's fourth moment is 1.5x
    # no fault, no separation either way
    rows0, windows0 = _rows(1.0, 0.0)
    (r0,) = score_table(rows0, windows0, indicators=("fm4",))
    assert abs(r0["auc_own"] - 0.5) < 0.15

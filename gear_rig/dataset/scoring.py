"""Scoring a CM method on a dataset: the toolkit's indicators per shaft window, then ROC AUC, false alarms and
detection delay per fault kind and size against the healthy runs of the same operating point.

Per run (`run_windows`, a Dask task): for each shaft, the vibration channel is order-tracked from the tacho
and cut into back-to-back windows of `window_revs` revolutions of that shaft (`gear_rig.cm.shaft_records`):
FM0, FM4, M6A, M8A, NA4 (running reference), SER, RMS, kurtosis and crest factor per window, and the residual
signal's variance and fourth moment. From those, `add_na4_star` gives every window its NA4* (Decker & Lewicki
2003; Decker 2002, NASA TM-2002-211492): NA4 with the reference frozen at the mean residual variance of the same
unit's healthy windows at that operating point and shaft (the fleet's healthy windows where the unit has none), the
trend monitor's "healthy baseline" instead of the running mean of the record so far.

Then (`score_table`), for every operating point (rig, speed profile, load) and fault (kind, target, size):

- ``auc``: ROC AUC of the indicator between the faulty windows (those after the onset) and the windows of the
  healthy runs at that operating point (Mann-Whitney: P(faulty > healthy), ties 1/2). 0.5 = no separation;
  below 0.5 the indicator *falls* with the fault.
- ``direction``: "rises" (AUC >= 0.5) or "falls"; the thresholds below are upper or lower ones accordingly.
- ``false_alarm_rate``: held-out healthy units. For each instance seed u, the threshold is the largest healthy
  window value (the lowest, for a falling indicator) of the *other* instances; the rate is the share of u's
  healthy windows beyond it, averaged over u. With a single instance the runs' noise seeds take the place of
  units.
- ``detection_rate``: share of faulty windows above that threshold (units held out the same way).
- ``delay_s`` (runs with an onset > 0): from the onset to the end of the first window after it that exceeds
  the threshold set on the healthy units other than the run's own; the median over runs, with the share of
  runs detected at all.

The same detection against the unit's own healthy runs (its own baseline, as a CM system that learns each machine
does; ``*_own``), for every instance seed with healthy and faulty runs at the operating point:
- ``auc_own``: the mean over those units of the AUC between the unit's faulty windows and its healthy windows;
- ``false_alarm_rate_own``: per healthy run of the unit, the threshold is the largest window of the unit's other
  healthy runs (other run seeds), the rate the share of the held-out run's windows beyond it; averaged;
- ``detection_rate_own``: the share of the unit's faulty windows beyond the largest of all its healthy windows.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from gear_rig.cm import SIGNAL_INDICATORS, TSA_INDICATORS, samples_per_rev_for, shaft_records, tacho_pulse_times
from gear_rig.dataset.faults import HEALTHY, target_shaft
from gear_rig.errors import GearRigError
from gear_rig.model.schema import one_line

INDICATORS = TSA_INDICATORS + ("na4_star",) + SIGNAL_INDICATORS
DEFAULT_WINDOW_REVS = 4


def default_channel(config, shaft: str, channels) -> str | None:
    """The horizontal (x, across the shaft plane) accelerometer of the shaft's first bearing, else its y one, else
    any accelerometer channel of the run. On the default rig's housing the x direction carries a gear fault's
    signature best (docs/cm.md)."""
    for axis in ("x", "y"):
        for b in config.bearings:
            if b.shaft == shaft and f"acc_{b.name}.{axis}" in channels:
                return f"acc_{b.name}.{axis}"
    return next((c for c in channels if c.startswith("acc_")), None)


def shaft_layout(config_yaml: str, settings: dict) -> dict:
    """{shaft: (ratio to the tacho shaft, mesh orders)} and the tacho's pulses per revolution."""
    from gear_rig.model.config_load import parse_config
    from gear_rig.model.geartrain import resolve_gear_train
    cfg = parse_config(config_yaml, "<run config>")
    train = resolve_gear_train(cfg)
    tacho = settings.get("tacho_shaft") or cfg.drive.shaft
    shafts = {}
    for s in cfg.shafts:
        orders = tuple(g.teeth for g in cfg.gears if g.shaft == s.name)
        shafts[s.name] = (abs(train.speed_ratio[s.name] / train.speed_ratio[tacho]), orders)
    return {"config": cfg, "shafts": shafts, "pulses_per_rev": int(settings.get("tacho_pulses_per_rev", 1))}


def load_checked_run(row: dict, root: str):
    """(run, problem) of an index row: the run file inside root/runs/ (`check.run_path`), loaded with its damage
    collected, and checked against the row (`check.compare`); problem "" when the run can be scored."""
    from gear_rig.dataset import check
    from gear_rig.recording import load_run
    from gear_rig.recording.npz_run import load_npz_run
    path = check.run_path(Path(root), row)
    damage: list = []
    run = load_npz_run(path) if path.suffix == ".npz" else load_run(path, on_damage=damage.append)
    if damage:
        return run, f"damaged: {damage[0].describe()}" + (f" (and {len(damage) - 1} more)" if len(damage) > 1 else "")
    from gear_rig.recording.run import parameters_of
    facts = check.facts_of(path, parameters_of(run.metadata, path.name), run.channel_names, run.channel_units,
                         run.sample_rate_hz)
    differ = check.compare(row, facts)
    if differ:
        return run, f"the index disagrees with the run file: {'; '.join(differ[:4])}"
    return run, ""


def run_windows(row: dict, root: str, channel: str | None = None, window_revs: int = DEFAULT_WINDOW_REVS) -> dict:
    """The indicator windows of one run: {"run_id", "windows": [{shaft, channel, start_s, end_s, first_rev,
    <indicators>}], "problem": ""}. Pure function of the file; runs as a Dask task. A run whose file is damaged
    or disagrees with its row gives no windows and says why in "problem"."""
    from threadpoolctl import threadpool_limits

    out = {"run_id": row["run_id"], "windows": [], "problem": ""}
    with threadpool_limits(limits=1):
        try:
            run, problem = load_checked_run(row, root)
        except GearRigError as exc:
            out["problem"] = one_line(exc, 300)
            return out
        if problem:
            out["problem"] = problem
            return out
        names = run.channel_names
        if "tacho" not in names:
            out["problem"] = "no tacho channel"
            return out
        meta = run.metadata
        settings = json.loads(meta.get("engine_settings_json") or "{}") if hasattr(meta, "get") else {}
        layout = shaft_layout(run.config_yaml, settings)
        fs = run.sample_rate_hz
        data = run.samples
        pulses = tacho_pulse_times(data[:, names.index("tacho")], fs, t0_s=float(data[0, 0]))
        if len(pulses) < 3:
            out["problem"] = f"{len(pulses)} tacho pulses: the shafts hardly turn"
            return out
        rev_hz = (len(pulses) - 1) / (pulses[-1] - pulses[0]) / layout["pulses_per_rev"]
        for shaft, (ratio, orders) in layout["shafts"].items():
            if not orders:
                continue
            ch = channel or default_channel(layout["config"], shaft, names)
            if ch is None or ch not in names:
                out["problem"] = f"channel {ch!r} not in the run"
                continue
            spr = samples_per_rev_for(fs, rev_hz * ratio)
            recs = shaft_records(data[:, names.index(ch)], fs, pulses, ratio=ratio, mesh_orders=orders,
                                 window_revs=window_revs, samples_per_rev=spr,
                                 pulses_per_rev=layout["pulses_per_rev"], t0_s=float(data[0, 0]), moments=True)
            for r in recs:
                out["windows"].append({"shaft": shaft, "channel": ch, "start_s": r.start_s, "end_s": r.end_s,
                                       "first_rev": r.first_rev, **r.values})
    return out


def add_na4_star(rows: list[dict], windows: dict) -> None:
    """Every window's NA4* = residual_m4 / var_ref^2 (module docstring), in place; var_ref: the mean residual_var of
    the healthy windows of the same operating point, shaft and instance seed, else of that operating point and
    shaft; NaN for windows without the moments."""
    healthy: dict[tuple, list[float]] = {}
    for r in rows:
        if r["fault_kind"] != HEALTHY:
            continue
        for w in windows.get(r["run_id"], []):
            if "residual_var" in w:
                for key in ((r["operating_point"], w["shaft"], r.get("instance_seed")),
                            (r["operating_point"], w["shaft"], None)):
                    healthy.setdefault(key, []).append(w["residual_var"])
    for r in rows:
        for w in windows.get(r["run_id"], []):
            ref = (healthy.get((r["operating_point"], w["shaft"], r.get("instance_seed")))
                   or healthy.get((r["operating_point"], w["shaft"], None)))
            w["na4_star"] = (float(w["residual_m4"] / np.mean(ref) ** 2) if ref and "residual_m4" in w
                             and np.mean(ref) > 0 else math.nan)


# -- statistics ----------------------------------------------------------------------------------------------------
def auc(positive, negative) -> float:
    """ROC AUC = P(positive > negative) + P(equal) / 2 (the Mann-Whitney U statistic / (n_p n_n))."""
    from scipy.stats import mannwhitneyu
    p = np.asarray([v for v in positive if np.isfinite(v)])
    n = np.asarray([v for v in negative if np.isfinite(v)])
    if p.size == 0 or n.size == 0:
        return float("nan")
    return float(mannwhitneyu(p, n, alternative="two-sided").statistic / (p.size * n.size))


def roc_curve(positive, negative) -> tuple[np.ndarray, np.ndarray]:
    """(false-positive rate, true-positive rate) over every threshold, from (0, 0) to (1, 1)."""
    p = np.sort(np.asarray([v for v in positive if np.isfinite(v)]))
    n = np.sort(np.asarray([v for v in negative if np.isfinite(v)]))
    thresholds = np.unique(np.concatenate([p, n]))[::-1]
    tpr = [0.0] + [float(np.mean(p >= t)) for t in thresholds]
    fpr = [0.0] + [float(np.mean(n >= t)) for t in thresholds]
    return np.array(fpr), np.array(tpr)


def _units(rows: list[dict]) -> tuple[str, list]:
    """The held-out unit label: instance seeds, or noise seeds when there is one instance."""
    inst = sorted({r["instance_seed"] for r in rows})
    if len(inst) > 1:
        return "instance_seed", inst
    return "noise_seed", sorted({r["noise_seed"] for r in rows})


def score_table(rows: list[dict], windows: dict, indicators=INDICATORS) -> list[dict]:
    """One row per (operating point, fault kind, target, size, shaft, indicator); see the module docstring.
    rows: index rows; windows: run_id -> list of window dicts (run_windows; NA4* is added to them here)."""
    if "na4_star" in indicators:
        add_na4_star(rows, windows)
    by_op: dict[str, list[dict]] = {}
    for r in rows:
        by_op.setdefault(r["operating_point"], []).append(r)
    out = []
    for op, op_rows in sorted(by_op.items()):
        healthy = [r for r in op_rows if r["fault_kind"] == HEALTHY]
        if not healthy:
            continue
        unit_key, units = _units(healthy)
        faults = sorted({(r["fault_kind"], r["fault_target"], r["fault_size"]) for r in op_rows
                         if r["fault_kind"] != HEALTHY}, key=lambda k: (k[0], k[1], k[2]))
        shafts = sorted({w["shaft"] for r in op_rows for w in windows.get(r["run_id"], [])})
        for kind, target, size in faults:
            faulty = [r for r in op_rows
                      if (r["fault_kind"], r["fault_target"], r["fault_size"]) == (kind, target, size)]
            for shaft in shafts:
                for ind in indicators:
                    out.append(_score_one(op, kind, target, size, shaft, ind, healthy, faulty, windows, unit_key,
                                          units))
    return out


def _vals(rws, windows, shaft, ind, after_onset: bool):
    vals = []
    for r in rws:
        onset = r["onset_s"] if after_onset and r.get("onset_s") is not None else -math.inf
        vals += [w[ind] for w in windows.get(r["run_id"], []) if w["shaft"] == shaft and w["start_s"] >= onset]
    return vals


def _score_one(op, kind, target, size, shaft, ind, healthy, faulty, windows, unit_key, units) -> dict:
    h_all = _vals(healthy, windows, shaft, ind, False)
    f_all = _vals(faulty, windows, shaft, ind, True)
    a = auc(f_all, h_all)
    sign = -1.0 if a < 0.5 else 1.0      # an indicator that falls with the fault alarms below a lower threshold

    def signed(rws, after):
        return [sign * v for v in _vals(rws, windows, shaft, ind, after) if np.isfinite(v)]

    far, det = [], []
    thresholds = {}
    for u in units:
        train = signed([r for r in healthy if r[unit_key] != u], False)
        if not train:
            continue
        thr = max(train)
        thresholds[u] = thr
        held = signed([r for r in healthy if r[unit_key] == u], False)
        fv = signed([r for r in faulty if r[unit_key] == u], True)
        if held:
            far.append(float(np.mean(np.asarray(held) > thr)))
        if fv:
            det.append(float(np.mean(np.asarray(fv) > thr)))
    delays, detected, with_onset = [], 0, 0
    for r in faulty:
        onset = r.get("onset_s")
        if onset is None or onset <= 0 or r[unit_key] not in thresholds:
            continue
        with_onset += 1
        thr = thresholds[r[unit_key]]
        hits = [w["end_s"] for w in windows.get(r["run_id"], [])
                if w["shaft"] == shaft and w["end_s"] > onset and np.isfinite(w[ind]) and sign * w[ind] > thr]
        if hits:
            detected += 1
            delays.append(min(hits) - onset)
    return {"operating_point": op, "fault_kind": kind, "fault_target": target, "fault_size": size, "shaft": shaft,
            "indicator": ind, "auc": a, "direction": "falls" if sign < 0 else "rises",
            "false_alarm_rate": float(np.mean(far)) if far else math.nan,
            "detection_rate": float(np.mean(det)) if det else math.nan,
            "delay_s": float(np.median(delays)) if delays else math.nan,
            "detected_runs": f"{detected}/{with_onset}" if with_onset else "",
            "healthy_windows": len(h_all), "faulty_windows": len(f_all),
            "healthy_mean": float(np.nanmean(h_all)) if h_all else math.nan,
            "faulty_mean": float(np.nanmean(f_all)) if f_all else math.nan,
            **own_unit_scores(healthy, faulty, windows, shaft, ind)}


def own_unit_scores(healthy: list[dict], faulty: list[dict], windows: dict, shaft: str, ind: str) -> dict:
    """auc_own, false_alarm_rate_own, detection_rate_own and the units they cover (module docstring): each unit
    (instance seed) against its own healthy runs."""
    aucs, far, det, units = [], [], [], 0
    for unit in sorted({r["instance_seed"] for r in faulty}):
        own_h = [r for r in healthy if r["instance_seed"] == unit]
        own_f = [r for r in faulty if r["instance_seed"] == unit]
        h = _vals(own_h, windows, shaft, ind, False)
        f = _vals(own_f, windows, shaft, ind, True)
        a = auc(f, h)
        if not np.isfinite(a):
            continue
        units += 1
        aucs.append(a)
        sign = -1.0 if a < 0.5 else 1.0
        hv = np.array([sign * v for v in h if np.isfinite(v)])
        fv = np.array([sign * v for v in f if np.isfinite(v)])
        if hv.size and fv.size:
            det.append(float(np.mean(fv > hv.max())))
        for r in own_h:
            rest = [sign * v for v in _vals([o for o in own_h if o["run_id"] != r["run_id"]], windows, shaft, ind,
                                             False) if np.isfinite(v)]
            held = [sign * v for v in _vals([r], windows, shaft, ind, False) if np.isfinite(v)]
            if rest and held:
                far.append(float(np.mean(np.asarray(held) > max(rest))))
    return {"auc_own": float(np.mean(aucs)) if aucs else math.nan,
            "false_alarm_rate_own": float(np.mean(far)) if far else math.nan,
            "detection_rate_own": float(np.mean(det)) if det else math.nan, "units_own": units}


def fault_shaft(rows: list[dict], config_yaml: str) -> dict:
    """{(kind, target): shaft carrying the target} from a run's config."""
    from gear_rig.model.config_load import parse_config
    cfg = parse_config(config_yaml, "<run config>")
    return {(r["fault_kind"], r["fault_target"]): target_shaft(cfg, r["fault_kind"], r["fault_target"])
            for r in rows if r["fault_kind"] != HEALTHY}


# -- summary ---------------------------------------------------------------------------------------------------
SUMMARY_INDICATORS = ("fm4", "na4", "na4_star", "m6a", "ser", "fm0", "rms", "kurtosis", "crest_factor")
TRIVIAL_SEPARATION = 0.99
NO_SEPARATION = 0.65


def separation(a: float) -> float:
    """max(AUC, 1 - AUC): how well an indicator separates, whichever way it moves."""
    return max(a, 1.0 - a) if np.isfinite(a) else math.nan


def summarise(table: list[dict], shaft_of: dict) -> list[dict]:
    """One row per (fault kind, target, size) on the target's shaft: AUC of each summary indicator (mean over
    operating points, with min and max), the best indicator (largest worst-case separation) with its false-alarm
    rate, detection rate and delay, and a verdict (trivial / partial / not detectable here)."""
    groups: dict[tuple, list[dict]] = {}
    for r in table:
        if r["shaft"] != shaft_of.get((r["fault_kind"], r["fault_target"])):
            continue
        groups.setdefault((r["fault_kind"], r["fault_target"], r["fault_size"]), []).append(r)
    out = []
    for (kind, target, size), rs in sorted(groups.items()):
        row = {"fault_kind": kind, "fault_target": target, "fault_size": size, "shaft": rs[0]["shaft"],
               "operating_points": len({r["operating_point"] for r in rs})}
        worst = {}
        for ind in SUMMARY_INDICATORS:
            aucs = [r["auc"] for r in rs if r["indicator"] == ind and np.isfinite(r["auc"])]
            row[f"auc_{ind}"] = float(np.mean(aucs)) if aucs else math.nan
            row[f"auc_{ind}_min"] = float(np.min(aucs)) if aucs else math.nan
            row[f"auc_{ind}_max"] = float(np.max(aucs)) if aucs else math.nan
            worst[ind] = min((separation(a) for a in aucs), default=math.nan)
        best = max(worst, key=lambda k: -1.0 if not np.isfinite(worst[k]) else worst[k])
        br = [r for r in rs if r["indicator"] == best]
        row["best_indicator"] = best
        row["best_worst_separation"] = worst[best]
        row["false_alarm_rate"] = float(np.nanmean([r["false_alarm_rate"] for r in br]))
        row["detection_rate"] = float(np.nanmean([r["detection_rate"] for r in br]))
        delays = [r["delay_s"] for r in br if np.isfinite(r["delay_s"])]
        row["delay_s"] = float(np.median(delays)) if delays else math.nan
        own = [r["auc_own"] for r in br if np.isfinite(r.get("auc_own", math.nan))]
        row["auc_own"] = float(np.mean(own)) if own else math.nan
        for key in ("false_alarm_rate_own", "detection_rate_own"):
            vals = [r[key] for r in br if np.isfinite(r.get(key, math.nan))]
            row[key] = float(np.mean(vals)) if vals else math.nan
        best_any = max((separation(r["auc"]) for r in rs if np.isfinite(r["auc"])), default=math.nan)
        if worst[best] >= TRIVIAL_SEPARATION:
            row["verdict"] = f"trivial: {best} separates every operating point"
        elif best_any <= NO_SEPARATION:
            row["verdict"] = "not detectable with these indicators (AUC near 0.5 everywhere)"
        else:
            row["verdict"] = "partial: depends on the operating point"
        out.append(row)
    return out

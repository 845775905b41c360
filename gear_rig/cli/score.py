"""`gear-rig score DIR`: score the reference CM toolkit on a dataset (on the same Dask cluster as `dataset`).

For every run, each shaft's indicators over windows of whole revolutions (gear_rig.dataset.scoring); then per
fault kind and size: ROC AUC against the healthy runs of the same operating point, the false-alarm rate at a
threshold set on held-out healthy units, detection rate and delay. Writes into --out (default DIR/score):
scores.csv (every operating point, shaft and indicator), summary.csv and scores.md (the fault's own shaft),
windows.parquet (every window's indicators), indicator_vs_size.png and roc_<fault>.png.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from pathlib import Path

from gear_rig.cli.common import positive_int
from gear_rig.errors import ConfigError

EPILOG = """\
examples:
  gear-rig score out/example                     # embedded cluster, one worker per core
  gear-rig score out/example --scheduler tls://head:8786 --channel acc_b2a.x --window-revs 8
"""


def register(sub) -> None:
    p = sub.add_parser("score", help="score the CM toolkit on a dataset: ROC AUC, false alarms, detection delay",
                       description="Compute the toolkit's indicators for every run of a dataset on Dask and score "
                                   "them per fault kind and size against healthy runs.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dataset", metavar="DIR", help="a `gear-rig dataset` output directory")
    p.add_argument("--out", metavar="DIR", default=None, help="where to write the tables and figures (DIR/score)")
    p.add_argument("--channel", default=None,
                   help="vibration channel for every shaft (default: the x accelerometer on each shaft's first "
                        "bearing, else its y one)")
    p.add_argument("--window-revs", type=positive_int, default=None,
                   help="revolutions of each shaft per indicator window (default 4)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None, help="an existing Dask scheduler")
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_score)


def _fmt(v, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def markdown(summary: list[dict], n_runs: int, window_revs: int) -> str:
    from gear_rig.dataset.scoring import SUMMARY_INDICATORS
    head = ["fault", "size", "shaft"] + [f"AUC {i}" for i in SUMMARY_INDICATORS] + [
        "best", "false alarms", "detected", "delay s", "own: AUC", "own: false alarms", "own: detected", "verdict"]
    lines = [f"Scores of {n_runs} runs, windows of {window_revs} shaft revolutions. AUC = P(faulty window > healthy "
             f"window) at the same operating point, mean over the operating points (below 0.5: the indicator "
             f"falls). Best = the indicator with the largest worst-case separation max(AUC, 1 - AUC); its false-alarm "
             f"and detection rates use a threshold set on held-out healthy units; delay = median from the onset. "
             f"own: the best indicator against each unit's own healthy runs (thresholds on its other run seeds).",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in summary:
        cells = [f"{r['fault_kind']} {r['fault_target']}", _fmt(r["fault_size"], 3), r["shaft"]]
        cells += [_fmt(r[f"auc_{i}"]) for i in SUMMARY_INDICATORS]
        cells += [r["best_indicator"], _fmt(r["false_alarm_rate"]), _fmt(r["detection_rate"]), _fmt(r["delay_s"], 3),
                  _fmt(r.get("auc_own")), _fmt(r.get("false_alarm_rate_own")), _fmt(r.get("detection_rate_own")),
                  r["verdict"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _write(path: Path, data: bytes) -> None:
    """Every output of `score`: written to a temporary file beside `path`, then renamed over it (a symlink at the
    name is replaced, never written through; a directory or device there is refused)."""
    from gear_rig.recording.files import output_file
    with output_file(path, overwrite=True) as fh:
        fh.write(data)


def safe_name(text: str, limit: int = 64) -> str:
    """A file-name part from a name found in the data: letters, digits, '_', '-', '.' kept, anything else '_';
    no leading dot, at most `limit` characters (so a name of '..' and '/' cannot leave the output directory)."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", str(text))[:limit].lstrip(".")
    return name or "_"


def _csv(path: Path, rows: list[dict]) -> None:
    import csv
    import io
    buf = io.StringIO(newline="")
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    _write(path, buf.getvalue().encode("utf-8"))


def _windows_table(path: Path, rows: list[dict], windows: dict) -> None:
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq
    keep = ("run_id", "operating_point", "fault_kind", "fault_target", "fault_size", "onset_s", "instance_seed",
            "noise_seed")
    flat = [{**{k: r.get(k) for k in keep}, **w} for r in rows for w in windows.get(r["run_id"], [])]
    if flat:
        buf = io.BytesIO()
        pq.write_table(pa.Table.from_pylist(flat), buf)
        _write(path, buf.getvalue())


def _save_figure(fig, path: Path) -> None:
    import io

    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    _write(path, buf.getvalue())
    print(f"wrote {path}", file=sys.stderr)


def _figure_indicator(table: list[dict], srows: list[dict]) -> str:
    """The indicator with the largest worst-case separation summed over the fault's sizes (on its shaft)."""
    from gear_rig.dataset.scoring import SUMMARY_INDICATORS, separation
    kind, target, shaft = srows[0]["fault_kind"], srows[0]["fault_target"], srows[0]["shaft"]
    score = {}
    for ind in SUMMARY_INDICATORS:
        total = 0.0
        for s in srows:
            want = (kind, target, s["fault_size"], shaft, ind)
            seps = [separation(r["auc"]) for r in table
                    if (r["fault_kind"], r["fault_target"], r["fault_size"], r["shaft"], r["indicator"]) == want]
            seps = [x for x in seps if math.isfinite(x)]
            total += min(seps) if seps else 0.0
        score[ind] = total
    return max(score, key=score.get)


def _figures(out: Path, rows: list[dict], windows: dict, summary: list[dict], table: list[dict]) -> None:
    import numpy as np

    from gear_rig.dataset.scoring import roc_curve
    from gear_rig.plots import score as plots

    def vals(rs, shaft, ind, after):
        v = []
        for r in rs:
            onset = r["onset_s"] if after and r.get("onset_s") is not None else -math.inf
            v += [w[ind] for w in windows.get(r["run_id"], []) if w["shaft"] == shaft and w["start_s"] >= onset]
        return np.array([x for x in v if np.isfinite(x)])

    ops = sorted({r["operating_point"] for r in rows})
    kinds = sorted({(s["fault_kind"], s["fault_target"]) for s in summary})
    curves = {op: {} for op in ops}
    for kind, target in kinds:
        srows = [s for s in summary if (s["fault_kind"], s["fault_target"]) == (kind, target)]
        ind = _figure_indicator(table, srows)
        shaft = srows[0]["shaft"]
        roc = {op: {} for op in ops}
        for op in ops:
            healthy = vals([r for r in rows if r["operating_point"] == op and r["healthy"]], shaft, ind, False)
            if healthy.size == 0:
                continue
            sizes, means, lows, highs = [0.0], [healthy.mean()], [np.percentile(healthy, 5)], [np.percentile(healthy,
                                                                                                             95)]
            unit = ""
            for s in sorted({r["fault_size"] for r in rows if (r["fault_kind"], r["fault_target"]) == (kind, target)}):
                f = vals([r for r in rows if r["operating_point"] == op and r["fault_kind"] == kind
                          and r["fault_target"] == target and r["fault_size"] == s], shaft, ind, True)
                unit = next(r["fault_unit"] for r in rows if r["fault_kind"] == kind)
                if f.size == 0:
                    continue
                sizes.append(s)
                means.append(f.mean())
                lows.append(np.percentile(f, 5))
                highs.append(np.percentile(f, 95))
                fpr, tpr = roc_curve(f, healthy)
                from gear_rig.dataset.scoring import auc
                roc[op][f"size {s:g}" + ("" if unit == "1" else f" {unit}")] = (fpr, tpr, auc(f, healthy))
            curves[op][f"{kind} {target}: {ind} on {shaft}"] = (sizes, means, lows, highs, unit)
        _save_figure(plots.roc_curves(roc, f"ROC of {ind} on {shaft}: {kind} {target} vs healthy"),
                     out / f"roc_{safe_name(kind)}_{safe_name(target)}.png")
    _save_figure(plots.indicator_vs_size(curves, "indicator vs fault size (mean, 5-95 % of windows)"),
                 out / "indicator_vs_size.png")


def run_score(args) -> int:
    """The command; Ctrl-C stops it with one line (exit 130)."""
    try:
        return _run_score(args)
    except KeyboardInterrupt:
        print("gear-rig score: interrupted", file=sys.stderr)
        return 130


def _run_score(args) -> int:
    from gear_rig.dataset import load_index
    from gear_rig.dataset.cluster import dask_client
    from gear_rig.dataset.scoring import DEFAULT_WINDOW_REVS, fault_shaft, run_windows, score_table, summarise

    root = Path(args.dataset)
    ds = load_index(root)
    rows = checked_rows(root, ds.rows)
    window_revs = args.window_revs or DEFAULT_WINDOW_REVS
    out = output_dir(root, args.out)
    from distributed import as_completed
    from tqdm import tqdm
    windows, problems = {}, []
    with dask_client(args.scheduler, args.workers) as client:
        futures = client.map(run_windows, rows, root=str(root.resolve()), channel=args.channel,
                             window_revs=window_revs, key=[f"gear_rig-score-{r['run_id']}-{window_revs}-{args.channel}"
                                                           for r in rows])
        bar = tqdm(total=len(rows), unit="run", file=sys.stderr, desc="score",
                   disable=args.no_progress or not sys.stderr.isatty())
        for future in as_completed(futures):
            try:
                res = future.result()
            except Exception as exc:  # noqa: BLE001 - a damaged run is reported, the rest is scored
                problems.append(f"{future.key}: {type(exc).__name__}: {exc}")
            else:
                windows[res["run_id"]] = res["windows"]
                if res["problem"]:
                    problems.append(f"{res['run_id']}: {res['problem']}")
            future.release()
            bar.update(1)
        bar.close()
    table = score_table(rows, windows)
    shaft_of = {}
    for rig in sorted({r["rig_sha256"] for r in rows}):      # each rig's faults from its own config
        first = next(i for i, r in enumerate(rows) if r["rig_sha256"] == rig)
        for key, shaft in fault_shaft([r for r in rows if r["rig_sha256"] == rig], ds[first].config_yaml).items():
            shaft_of.setdefault(key, shaft)
    summary = summarise(table, shaft_of)
    _csv(out / "scores.csv", table)
    _csv(out / "summary.csv", summary)
    _write(out / "scores.md", markdown(summary, len(rows), window_revs).encode("utf-8"))
    _windows_table(out / "windows.parquet", rows, windows)
    _write(out / "score.json", (json.dumps({"runs": len(rows), "window_revs": window_revs, "channel": args.channel,
                                            "problems": problems}, indent=1) + "\n").encode("utf-8"))
    if not args.no_plots:
        _figures(out, rows, windows, summary, table)
    print(markdown(summary, len(rows), window_revs))
    for p in problems[:10]:
        print(f"problem: {p}", file=sys.stderr)
    print(f"wrote {out}/scores.csv, summary.csv, scores.md, windows.parquet" + ("" if args.no_plots else
                                                                                ", figures"))
    if problems:
        print(f"gear-rig score: {len(problems)} run(s) could not be scored (listed in {out / 'score.json'}): "
              "the scores leave them out", file=sys.stderr)
        return 1
    return 0


def checked_rows(root: Path, rows: list[dict]) -> list[dict]:
    """The index rows, after `gear_rig.dataset.check.check_rows`; ConfigError (one line) on the first problem,
    on an empty index, or when the healthy or the faulty class is empty (nothing to score)."""
    from gear_rig.dataset import check
    from gear_rig.dataset.index import COLUMNS
    if not rows:
        raise ConfigError(f"{root}: the index lists no runs")
    problems = check.check_rows(rows, COLUMNS)
    if problems:
        more = f" (and {len(problems) - 1} more; gear-rig dataset --verify lists them)" if len(problems) > 1 else ""
        raise ConfigError(f"{root}: {problems[0]}{more}")
    for healthy, word in ((True, "healthy"), (False, "faulty")):
        if not any(r["healthy"] is healthy for r in rows):
            raise ConfigError(f"{root}: the index lists no {word} run: nothing to score "
                              f"({len(rows)} runs, all {'faulty' if healthy else 'healthy'})")
    return rows


def output_dir(root: Path, out: str | None) -> Path:
    """--out, or DIR/score (which must not be a symlink: score writes inside the dataset). Created (0755)."""
    from gear_rig.recording.files import make_dirs
    path = Path(out) if out else root / "score"
    if not out and os.path.islink(path):
        raise ConfigError(f"{path} is a symlink: refused (score writes inside the dataset; give --out to write "
                          "elsewhere)")
    make_dirs(path)
    if not path.is_dir():
        raise ConfigError(f"--out {path} is not a directory")
    return path

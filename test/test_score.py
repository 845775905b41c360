"""gear_rig.dataset.scoring and `gear-rig score`: statistics with closed forms, then the command on a small dataset
generated on a two-worker Dask cluster (loopback)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy.stats import norm

from gear_rig.dataset.scoring import auc, roc_curve, score_table, separation


def test_auc_of_known_samples():
    assert auc([2, 3, 4], [0, 1]) == 1.0
    assert auc([0, 1], [2, 3, 4]) == 0.0
    assert auc([1, 1], [1, 1]) == 0.5                       # ties count one half
    assert auc([1, 2, 3], [2]) == pytest.approx((0 + 0.5 + 1) / 3)
    assert math.isnan(auc([], [1.0]))
    fpr, tpr = roc_curve([2, 3], [0, 1])
    assert (fpr[0], tpr[0], fpr[-1], tpr[-1]) == (0.0, 0.0, 1.0, 1.0)
    assert separation(0.1) == pytest.approx(0.9)


def test_auc_of_two_gaussians_is_the_binormal_closed_form():
    rng = np.random.default_rng(3)
    d = 1.0
    a = auc(rng.normal(d, 1.0, 4000), rng.normal(0.0, 1.0, 4000))
    assert a == pytest.approx(norm.cdf(d / math.sqrt(2.0)), abs=0.015)   # 0.760


def _rows_and_windows(shift: float, n_units: int = 3, windows_per_run: int = 40, onset: float = 1.0):
    """Healthy runs (one per unit) and faulty runs with an onset: indicator N(0, 1) per window, plus `shift` after
    the onset; windows of 0.1 s from t = 0."""
    rng = np.random.default_rng(5)
    rows, windows = [], {}
    for u in range(n_units):
        for kind in ("healthy", "tooth_crack"):
            rid = f"{kind}-{u}"
            rows.append({"run_id": rid, "operating_point": "op", "fault_kind": kind,
                         "fault_target": "" if kind == "healthy" else "gear1",
                         "fault_size": None if kind == "healthy" else 0.5,
                         "onset_s": None if kind == "healthy" else onset, "instance_seed": u, "noise_seed": 0,
                         "healthy": kind == "healthy"})
            ws = []
            for k in range(windows_per_run):
                start = 0.1 * k
                v = rng.standard_normal() + (shift if kind != "healthy" and start >= onset else 0.0)
                ws.append({"shaft": "shaft1", "start_s": start, "end_s": start + 0.1, "fm4": v})
            windows[rid] = ws
    return rows, windows


def test_score_table_on_synthetic_windows_gives_auc_false_alarms_and_delay():
    rows, windows = _rows_and_windows(shift=20.0)
    (row,) = score_table(rows, windows, indicators=("fm4",))
    assert row["auc"] == 1.0 and row["direction"] == "rises"
    assert row["detection_rate"] == 1.0
    assert row["false_alarm_rate"] <= 0.05                    # threshold = max of the other units' healthy windows
    assert row["delay_s"] == pytest.approx(0.1)               # the first window after the onset ends 0.1 s later
    assert row["detected_runs"] == "3/3"
    assert row["faulty_windows"] == 3 * 30 and row["healthy_windows"] == 3 * 40
    rows, windows = _rows_and_windows(shift=0.0)
    (row,) = score_table(rows, windows, indicators=("fm4",))
    assert abs(row["auc"] - 0.5) < 0.12                       # no fault signature: chance
    rows, windows = _rows_and_windows(shift=-20.0)
    (row,) = score_table(rows, windows, indicators=("fm4",))
    assert row["auc"] == 0.0 and row["direction"] == "falls" and row["detection_rate"] == 1.0


def test_gear_rig_score_on_a_generated_dataset(tmp_path):
    pytest.importorskip("distributed")
    from distributed import Client
    from fleet_helpers import tls_config

    from gear_rig.cli import main
    from gear_rig.dataset import parse_spec
    from gear_rig.dataset.cluster import local_cluster
    from gear_rig.dataset.generate import generate
    from gear_rig.resources import default_config_path
    spec = parse_spec({"rigs": [str(default_config_path())], "duration_s": 1.5, "sample_rate_hz": 5000.0,
                       "channels": ["tacho", "acc_b1a.y", "acc_b2a.y"],
                       "design": {"speeds": [{"rpm": 3000}], "loads_n_m": [800.0],
                                  "faults": [{"kind": "healthy"},
                                             {"kind": "tooth_spall", "target": "gear1", "sizes": [0.2, 8.0]}],
                                  "onsets_s": [0.5], "instances": 2, "noise_seeds": 1}}, "score.yaml")
    out = tmp_path / "ds"
    with local_cluster(2) as cluster, Client(cluster) as client:
        generate(spec, out, client, progress=False)
        with tls_config(client, tmp_path):
            assert main(["score", str(out), "--scheduler", client.scheduler.address, "--no-progress"]) == 0
    score = out / "score"
    for name in ("scores.csv", "summary.csv", "scores.md", "windows.parquet", "indicator_vs_size.png",
                 "roc_tooth_spall_gear1.png"):
        assert (score / name).is_file(), name
    summary = {float(r["fault_size"]): r for r in csv.DictReader(open(score / "summary.csv", encoding="utf-8"))}
    # an 8 mm spall on the pinion at 800 N m (an elliptical pit across much of the contact path, its width growing
    # with its length: docs/mesh-physics.md) stands out of every unit's tooth-error signature; a 0.2 mm one is
    # buried in it
    big = summary[8.0]
    assert big["shaft"] == "shaft1" and float(big["auc_fm4"]) > 0.95 and big["verdict"].startswith("trivial")
    assert float(summary[0.2]["auc_fm4"]) < float(big["auc_fm4"])   # AUC rises with the spall's size
    assert "| tooth_spall gear1 | 8.000 | shaft1 |" in (score / "scores.md").read_text(encoding="utf-8")

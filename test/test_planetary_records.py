"""A planetary rig through the recording and dataset paths: `gear-rig simulate` records its stage channels and
planetary fault labels, `--from` re-runs it bit for bit, and dataset specs vary planetary faults."""

import subprocess
import sys

import numpy as np
import pytest
from planetary_rigs import EXAMPLE_RIG

from gear_rig.dataset import expand, parse_spec
from gear_rig.dataset.faults import target_names, target_shaft
from gear_rig.dataset.runner import write_run
from gear_rig.dataset.spec import check_against_rigs
from gear_rig.errors import ConfigError
from gear_rig.model.config_load import load_config
from gear_rig.recording import load_run
from gear_rig.recording.npz_run import load_npz_run

SCENARIO = """\
events:
  - {time_s: 0.0, speed_rpm: 1500, torque_n_m: 4000}
  - time_s: 0.05
    faults:
      tooth_defects: [{gear: stage1.planet2, tooth: 7, kind: chip, size_mm: 1.0, flank: ring}]
      planet_position_errors: [{stage: stage1, planet: 1, tangential_um: -3.0}]
      bearing_defects: [{bearing: stage1.planet3, kind: inner, size_mm: 0.5}]
"""


def _gear_rig(*args):
    proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_simulate_records_a_planetary_run_that_from_repeats_bit_for_bit(tmp_path):
    scenario = tmp_path / "planetary.yaml"
    scenario.write_text(SCENARIO, encoding="utf-8")
    rec, again = tmp_path / "p.mcap", tmp_path / "again.npz"
    _gear_rig("simulate", EXAMPLE_RIG, "--scenario", scenario, "--duration", "0.12", "--sample-rate", "10000",
              "--seed", "4", "--instance-seed", "1", "--out", rec)
    _gear_rig("simulate", "--from", rec, "--out", again)
    run, rerun = load_run(rec), load_npz_run(again)
    assert np.array_equal(run.samples, rerun.samples)
    names = list(run.channel_names)
    for name in ("stage1.sun-planet1.force", "stage1.ring-planet3.force", "acc_ring_top.y"):
        assert name in names
    label = run.fault_timeline[-1][1]["faults"]
    assert label["tooth_defects"][0] == {"gear": "stage1.planet2", "tooth": 7, "kind": "chip", "size_mm": 1.0,
                                         "severity": 0.0, "depth_fraction": None, "width_fraction": 0.5,
                                         "flank": "ring"}
    assert label["planet_position_errors"] == [{"stage": "stage1", "planet": 1, "tangential_um": -3.0,
                                                "radial_um": 0.0}]
    assert label["bearing_defects"][0]["bearing"] == "stage1.planet3"
    assert run.fault_timeline[0][1]["faults"].get("planet_position_errors") is None     # healthy: no planetary keys


def _spec(faults):
    return {"name": "p", "rigs": [str(EXAMPLE_RIG)], "duration_s": 0.1, "sample_rate_hz": 5000.0,
            "channels": ["tacho", "acc_ring_top.y", "stage1.ring-planet1.force"], "format": "npz",
            "design": {"speeds": [{"rpm": 1500}], "loads_n_m": [4000.0], "faults": faults, "onsets_s": [0.02],
                       "instances": 1, "noise_seeds": 1}}


def test_a_dataset_varies_planetary_faults_and_names_their_targets(tmp_path):
    cfg = load_config(EXAMPLE_RIG)
    assert target_names(cfg, "gear")[-5:] == ["stage1.sun", "stage1.ring", "stage1.planet1", "stage1.planet2",
                                              "stage1.planet3"]
    assert target_names(cfg, "bearing")[-3:] == ["stage1.planet1", "stage1.planet2", "stage1.planet3"]
    assert target_shaft(cfg, "tooth_chip", "stage1.sun") == "input"
    assert target_shaft(cfg, "planet_position_error", "stage1.planet2") == "carrier"
    faults = [{"kind": "healthy"},
              {"kind": "tooth_chip", "target": "stage1.sun", "tooth": 3, "sizes": [0.5, 1.0]},
              {"kind": "planet_position_error", "target": "stage1.planet2", "sizes": [-5.0]},
              {"kind": "bearing_outer", "target": "stage1.planet1", "sizes": [0.5]}]
    spec = parse_spec(_spec(faults), "p.yaml")
    check_against_rigs(spec)
    runs = expand(spec)
    assert len(runs) == 5
    run = next(r for r in runs if r.fault_kind == "planet_position_error")
    info = write_run(run, tmp_path / "run.npz")
    data = load_npz_run(tmp_path / "run.npz")
    assert info["channel_names"] == ["time", "tacho", "acc_ring_top.y", "stage1.ring-planet1.force"]
    assert data.fault_timeline[-1][1]["faults"]["planet_position_errors"][0]["planet"] == 2
    bad = _spec([{"kind": "tooth_chip", "target": "stage1.planet7", "tooth": 1, "sizes": [0.5]}])
    with pytest.raises(ConfigError, match=r"target 'stage1.planet7' is not a gear .*stage1.planet3"):
        check_against_rigs(parse_spec(bad, "b.yaml"))

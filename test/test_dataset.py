"""gear_rig.dataset: strict specs, content-hashed runs, generation on a real two-worker Dask cluster (scheduler and
workers on 127.0.0.1, started here), determinism across worker counts, resuming, a killed generation, the index.

Dask talks TCP over loopback: run inside the loopback-only namespace, as scripts/test.sh does."""

from __future__ import annotations

import copy
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from fleet_helpers import tls_env  # noqa: E402

from gear_rig.dataset import expand, load_index, parse_spec, store  # noqa: E402
from gear_rig.dataset.cluster import local_cluster  # noqa: E402
from gear_rig.dataset.generate import generate  # noqa: E402
from gear_rig.dataset.spec import expected_runs  # noqa: E402
from gear_rig.dataset.verify import verify  # noqa: E402
from gear_rig.errors import ConfigError  # noqa: E402
from gear_rig.resources import default_config_path  # noqa: E402

RIG = str(default_config_path())
REPO = Path(__file__).resolve().parent.parent


def spec_dict(**top) -> dict:
    d = {"name": "t", "rigs": [RIG], "duration_s": 1.0, "sample_rate_hz": 4000.0, "channels": ["tacho", "acc_b1a.y"],
         "design": {"speeds": [{"rpm": 3000}], "loads_n_m": [100.0],
                    "faults": [{"kind": "healthy"},
                               {"kind": "tooth_crack", "target": "gear1", "tooth": 3, "sizes": [0.5]}],
                    "onsets_s": [0.1], "instances": 2, "noise_seeds": 1}}
    d.update(top)
    return d


def with_design(**design) -> dict:
    d = spec_dict()
    d["design"].update(design)
    return d


def hashes(out: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((out / "runs").iterdir())
            if p.suffix in (".mcap", ".npz")}


@pytest.fixture(scope="module")
def client():
    from distributed import Client
    with local_cluster(2) as cluster, Client(cluster) as c:
        assert c.scheduler.address.startswith("tls://127.0.0.1:")
        yield c


@pytest.fixture(scope="module")
def generated(client, tmp_path_factory):
    """The base spec generated once on the two-worker cluster."""
    out = tmp_path_factory.mktemp("ds") / "base"
    spec = parse_spec(spec_dict(), "base.yaml")
    summary = generate(spec, out, client, progress=False)
    return spec, out, summary


# -- the spec --------------------------------------------------------------------------------------------------------
def _scenario_with_faults(tmp: Path) -> dict:
    p = tmp / "s.yaml"
    p.write_text("events:\n  - {time_s: 0.0, speed_rpm: 1000}\n  - {time_s: 0.2, faults: {}}\n", encoding="utf-8")
    return with_design(speeds=[{"scenario": str(p)}])


BAD = [
    (lambda t: spec_dict(durations_s=1.0), "durations_s is not a known key"),
    (lambda t: with_design(faults=[{"kind": "crak", "target": "gear1", "sizes": [0.1]}]),
     r"design.faults\[0\].kind must be one of"),
    (lambda t: with_design(faults=[{"kind": "tooth_crack", "target": "gear1", "sizes": [1.5]}]),
     r"design.faults\[0\].sizes\[0\] must be in \[1e-06, 0.75\]"),
    (lambda t: with_design(faults=[{"kind": "tooth_crack", "target": "gear9", "sizes": [0.1]}]),
     r"design.faults\[0\].target 'gear9' is not a gear"),
    (lambda t: with_design(faults=[{"kind": "tooth_chip", "target": "gear1", "tooth": 99, "sizes": [0.1]}]),
     r"tooth must be < 22"),
    (lambda t: with_design(faults=[{"kind": "unbalance", "target": "gear1", "tooth": 1, "sizes": [1.0]}]),
     r"design.faults\[0\].tooth is not a known key"),
    (lambda t: spec_dict(channels=["tacho", "nope.x"]), r"channels \['nope.x'\] are not channels"),
    (lambda t: with_design(onsets_s=[2.0]), r"design.onsets_s\[0\] must be"),
    (lambda t: with_design(loads_n_m={"min": 0, "max": 10}), "needs design.mode random"),
    (lambda t: with_design(instances=10000, noise_seeds=200), "expands to 4000000 runs"),
    (lambda t: with_design(speeds=[{"rpm": 100, "ramp_rpm": [1, 2]}]), "exactly one of rpm, ramp_rpm, scenario"),
    (lambda t: spec_dict(sample_rate_hz=10.0), "sample_rate_hz must be >= 1000"),
    (lambda t: spec_dict(rigs=["missing.yaml"]), r"rigs\[0\]: cannot read rig file"),
    (lambda t: with_design(seed=3), "design.seed applies to design.mode random only"),
    (lambda t: spec_dict(format="hdf5"), "format must be one of mcap, npz"),
    (_scenario_with_faults, "sets faults"),
]


@pytest.mark.parametrize(("make", "match"), BAD)
def test_bad_specs_are_refused_with_the_key_path(make, match, tmp_path):
    with pytest.raises(ConfigError, match=match):
        parse_spec(make(tmp_path), "bad.yaml", tmp_path)


def test_a_bad_spec_stops_the_cli_before_any_work(tmp_path, capsys):
    from gear_rig.cli import main
    spec = tmp_path / "bad.yaml"
    spec.write_text(json.dumps(with_design(faults=[{"kind": "tooth_crack", "target": "gear1", "sizes": [3]}])),
                    encoding="utf-8")
    out = tmp_path / "out"
    assert main(["dataset", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.yaml: design.faults[0].sizes[0] must be in [1e-06, 0.75]" in err[0]
    assert not out.exists()


def test_run_ids_hash_the_rig_content_not_its_path(tmp_path):
    a = [r.run_id for r in expand(parse_spec(spec_dict(), "a.yaml"))]
    assert len(a) == expected_runs(parse_spec(spec_dict(), "a.yaml")) == 4 and len(set(a)) == 4
    copy_ = tmp_path / "same.yaml"
    copy_.write_text(Path(RIG).read_text(encoding="utf-8"), encoding="utf-8")
    assert [r.run_id for r in expand(parse_spec(spec_dict(rigs=[str(copy_)]), "b.yaml"))] == a
    copy_.write_text(Path(RIG).read_text(encoding="utf-8") + "\n# a comment changes the content\n", encoding="utf-8")
    assert set(r.run_id for r in expand(parse_spec(spec_dict(rigs=[str(copy_)]), "c.yaml"))).isdisjoint(a)
    assert set(r.run_id for r in expand(parse_spec(spec_dict(format="npz"), "d.yaml"))).isdisjoint(a)


def test_grid_expansion_counts_and_labels():
    d = with_design(speeds=[{"rpm": 1500}, {"ramp_rpm": [1000, 2000], "ramp_s": 0.5}], loads_n_m=[50.0, 200.0],
                    faults=[{"kind": "healthy"}, {"kind": "tooth_chip", "target": "gear3", "sizes": [0.1, 0.2]},
                            {"kind": "bearing_stiffness_loss", "target": "b2a", "sizes": [0.5]}],
                    onsets_s=[0.0, 0.5], instances=[7, 9], noise_seeds=3)
    runs = expand(parse_spec(d, "g.yaml"))
    assert len(runs) == 2 * 2 * 2 * 3 * (1 + 2 * 2 + 1 * 2)
    healthy = [r for r in runs if r.fault_kind == "healthy"]
    assert len(healthy) == 2 * 2 * 2 * 3 and all(r.onset_s is None and r.fault_size is None for r in healthy)
    assert {r.instance_seed for r in runs} == {7, 9} and {r.noise_seed for r in runs} == {0, 1, 2}
    chip = next(r for r in runs if r.fault_kind == "tooth_chip" and r.onset_s == 0.5)
    assert chip.labels()["onset_sample"] == 2000 and chip.fault_unit == "mm" and chip.fault_tooth == 0
    assert {r.speed_label for r in runs} == {"1500 rpm", "ramp 1000-2000 rpm"}


def test_random_design_is_reproducible_from_its_seed():
    d = with_design(mode="random", runs=30, seed=4, loads_n_m={"min": 10.0, "max": 300.0},
                    faults=[{"kind": "healthy"}, {"kind": "unbalance", "target": "gear2",
                                                  "sizes": {"min": 10.0, "max": 100.0}}],
                    onsets_s={"min": 0.1, "max": 0.5})
    a, b = expand(parse_spec(d, "r.yaml")), expand(parse_spec(d, "r.yaml"))
    assert [r.run_id for r in a] == [r.run_id for r in b] and len(a) == 30
    assert all(10.0 <= r.load_n_m <= 300.0 for r in a)
    assert all(10.0 <= r.fault_size <= 100.0 and 0.1 <= r.onset_s <= 0.5 for r in a if r.fault_kind != "healthy")
    d["design"]["seed"] = 5
    assert [r.run_id for r in expand(parse_spec(d, "r.yaml"))] != [r.run_id for r in a]


# -- generation on the cluster -----------------------------------------------------------------------------------
def test_generation_writes_files_index_and_labels(generated):
    spec, out, summary = generated
    assert summary.done == 4 and summary.skipped == 0 and not summary.failed and summary.workers == 2
    n, problems = verify(out)
    assert n == 4 and problems == []
    ds = load_index(out)
    assert len(ds) == 4 and (out / "index.csv").read_text().count("\n") == 5
    crack = ds.select(fault_kind="tooth_crack", instance_seed=1)
    assert len(crack) == 1
    run = crack[0]
    assert run.channel_names == ("time", "tacho", "acc_b1a.y") and run.samples.shape == (4000, 3)
    assert run.onset_sample == 400 and run.labels["fault_size"] == 0.5 and run.labels["healthy"] is False
    rec = run._run()
    assert json.loads(rec.metadata["parameters_json"])["instance_seed"] == 1
    label = rec.fault_timeline[-1][1]
    assert label["sample_index"] == 400 and label["faults"]["tooth_defects"][0]["depth_fraction"] == 0.5
    assert len(ds.select(healthy=True)) == 2 and len(ds.select(fault_size=lambda s: s > 0.4)) == 2
    with pytest.raises(KeyError, match="unknown label"):
        ds.select(colour="red")


def test_a_dataset_run_is_what_simulate_from_reproduces(generated, tmp_path):
    """Cross-check with the independent re-run path: `gear-rig simulate --from` steps the engine from the
    recorded config, settings, seed and applied actions."""
    from gear_rig.cli import main
    from gear_rig.recording.npz_run import load_npz_run
    _spec, out, _ = generated
    run = load_index(out).select(fault_kind="tooth_crack")[0]
    again = tmp_path / "again.npz"
    assert main(["simulate", "--from", str(run.path), "--out", str(again)]) == 0
    full = load_npz_run(again)
    cols = [full.channel_names.index(c) for c in run.channel_names]
    np.testing.assert_array_equal(full.samples[:, cols], run.samples)


def test_files_do_not_depend_on_the_number_of_workers(generated, tmp_path):
    from distributed import Client
    spec, out, _ = generated
    with local_cluster(1) as cluster, Client(cluster) as one:
        generate(spec, tmp_path / "one", one, progress=False)
    assert hashes(tmp_path / "one") == hashes(out) and len(hashes(out)) == 4


def test_a_resumed_generation_redoes_only_what_is_missing_or_partial(generated, client, tmp_path):
    import shutil
    spec, out, _ = generated
    resumed = tmp_path / "resumed"
    shutil.copytree(out, resumed)
    runs = expand(spec)
    (resumed / "runs" / f"{runs[0].run_id}.json").unlink()                     # data file without sidecar
    data = resumed / "runs" / runs[1].file_name
    data.write_bytes(data.read_bytes()[:1000])                                   # a partial file
    (resumed / "runs" / runs[2].file_name).unlink()                             # sidecar without data
    summary = generate(spec, resumed, client, progress=False)
    assert summary.done == 3 and summary.skipped == 1
    assert hashes(resumed) == hashes(out)
    assert verify(resumed) == (4, [])
    again = generate(spec, resumed, client, progress=False)
    assert again.done == 0 and again.skipped == 4


def test_npz_files_are_deterministic_and_hold_the_same_samples(generated, client, tmp_path):
    spec, out, _ = generated
    import dataclasses
    npz = dataclasses.replace(spec, fmt="npz")
    generate(npz, tmp_path / "a", client, progress=False)
    generate(npz, tmp_path / "b", client, progress=False)
    assert hashes(tmp_path / "a") == hashes(tmp_path / "b")
    mcap_runs = {(r.labels["fault_kind"], r.labels["instance_seed"]): r for r in load_index(out)}
    for r in load_index(tmp_path / "a"):
        assert r.path.suffix == ".npz"
        np.testing.assert_array_equal(r.samples, mcap_runs[(r.labels["fault_kind"], r.labels["instance_seed"])].samples)


def _wait_for(predicate, timeout_s: float, what: str):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def test_killing_the_command_mid_way_and_rerunning_it_completes_the_dataset(client, tmp_path):
    """SIGKILL the whole `gear-rig dataset` process group (client, embedded scheduler, workers) while runs are in
    flight; rerunning (here through --scheduler on the test's cluster) completes it, identical to an uninterrupted
    generation, and every checksum verifies."""
    d = with_design(instances=6, noise_seeds=2)           # 24 runs: with 2 workers still many in flight at the kill
    spec_path = tmp_path / "kill.yaml"
    spec_path.write_text(json.dumps(d), encoding="utf-8")
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "gear_rig.cli", "dataset", str(spec_path), "--out", str(out), "--workers", "2",
           "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, cwd=REPO)
    try:
        _wait_for(lambda: len(list((out / "runs").glob("*.json"))) >= 4 if (out / "runs").is_dir() else False,
                  120.0, "4 finished runs")
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    done_before = len(list((out / "runs").glob("*.json")))
    assert 4 <= done_before < 24
    assert not (out / "index.parquet").exists()
    rerun = subprocess.run(cmd[:-3] + ["--scheduler", client.scheduler.address, "--no-progress"], capture_output=True,
                           text=True, timeout=300, cwd=REPO, env=tls_env(client, tmp_path))
    assert rerun.returncode == 0, rerun.stderr
    assert f"{done_before} already done" in rerun.stdout or "already done" in rerun.stdout
    assert verify(out) == (24, [])
    assert not list((out / ".tmp").iterdir())
    reference = tmp_path / "reference"
    generate(parse_spec(d, "kill.yaml"), reference, client, progress=False)
    assert hashes(out) == hashes(reference)


def test_a_second_generation_into_the_same_directory_is_refused(generated, client):
    from gear_rig.errors import RecordingError
    spec, out, _ = generated
    with store.exclusive(out):
        with pytest.raises(RecordingError, match="being written by another gear-rig dataset"):
            generate(spec, out, client, progress=False)


def test_verify_reports_a_damaged_file(generated, tmp_path, capsys):
    import shutil

    from gear_rig.cli import main
    _spec, out, _ = generated
    damaged = tmp_path / "damaged"
    shutil.copytree(out, damaged)
    victim = sorted((damaged / "runs").glob("*.mcap"))[0]
    raw = bytearray(victim.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    victim.write_bytes(bytes(raw))
    assert main(["dataset", "--verify", str(damaged)]) == 1
    assert "SHA-256 differs" in capsys.readouterr().err
    assert main(["dataset", "--verify", str(out)]) == 0


def test_spec_copy_of_example_is_valid_and_has_the_issue_s_shape():
    from gear_rig.dataset import load_spec
    spec = load_spec(REPO / "config" / "datasets" / "example.yaml")
    runs = expand(spec)
    assert len(runs) == 2 * 2 * (1 + 3 * 3) * 3 * 2
    assert {r.fault_kind for r in runs} == {"healthy", "tooth_crack", "tooth_chip", "bearing_stiffness_loss"}
    assert copy.deepcopy(runs[0]) == runs[0]


def test_an_interrupt_flag_stops_the_fleet_at_the_next_finished_run(client, tmp_path):
    """The command's SIGINT handler sets generate.INTERRUPTED besides raising: the fleet loop stops on it at the next
    finished run, so a Ctrl-C whose KeyboardInterrupt is lost on its way still stops the fleet; a rerun resumes."""
    from gear_rig.dataset import generate as generate_module
    spec = parse_spec(with_design(instances=4), "flag.yaml")
    generate_module.INTERRUPTED.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            generate(spec, tmp_path / "out", client, progress=False)
    finally:
        generate_module.INTERRUPTED.clear()
    written = list((tmp_path / "out" / "runs").glob("*.json"))    # those the workers finished before it stopped
    assert len(written) < expected_runs(spec)
    end = time.monotonic() + 60             # the runs in flight finish on the workers (the command kills them)
    while any(client.processing().values()) and time.monotonic() < end:
        time.sleep(0.05)
    summary = generate(spec, tmp_path / "out", client, progress=False)   # a rerun resumes and finishes
    assert summary.done + summary.skipped == expected_runs(spec) and not summary.failed

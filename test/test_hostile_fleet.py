"""Hostile input against the fleet tools (issue 24): the embedded Dask cluster, the dataset directory's files,
a tampered or inconsistent index, sidecars and run files, documents that are not files, --scheduler addresses,
Ctrl-C, and huge specs. Each test failed before the fix it names.

Dask talks TLS over loopback: run inside the loopback-only namespace, as scripts/test.sh does."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from fleet_helpers import one_error_line, spec_dict, tls_config, with_design  # noqa: E402

from gear_rig.cli import main  # noqa: E402
from gear_rig.dataset import load_index, parse_spec, store  # noqa: E402
from gear_rig.dataset.cluster import local_cluster  # noqa: E402
from gear_rig.dataset.generate import generate  # noqa: E402
from gear_rig.dataset.index import read_rows, write_index  # noqa: E402
from gear_rig.dataset.verify import verify  # noqa: E402
from gear_rig.errors import ConfigError, RecordingError  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
ESCAPE = "/".join([".."] * 4 + ["tmp", "x", "PWNED"])        # the gear name


@pytest.fixture(scope="module")
def client():
    from distributed import Client
    with local_cluster(2) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def base(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet") / "base"
    spec = parse_spec(spec_dict(), "hostile.yaml")
    summary = generate(spec, out, client, progress=False)
    assert summary.done == 4 and not summary.failed
    return spec, out


@pytest.fixture
def ds(base, tmp_path) -> Path:
    """A fresh copy of the base dataset to tamper with."""
    out = tmp_path / "ds"
    shutil.copytree(base[1], out, symlinks=True)
    return out


def rewrite_index(out: Path, edit) -> None:
    rows = read_rows(out)
    write_index(out, edit(rows))


# -- 1. the embedded cluster is its owner's only -------------------------------------------------------------------
def test_the_embedded_cluster_admits_only_clients_with_its_certificate(client):
    import urllib.request

    from distributed import Client

    from gear_rig.dataset.cluster import temporary_security
    address = client.scheduler.address
    assert address.startswith("tls://127.0.0.1:")
    for attempt in (lambda: Client(address, timeout="3s"),                                  # no credentials
                    lambda: Client(address, timeout="3s", security=temporary_security()),  # a certificate of its own
                    lambda: Client(address.replace("tls://", "tcp://"), timeout="3s")):    # plain TCP
        with pytest.raises(Exception):  # noqa: B017, PT011 - TypeError, CommClosedError, OSError, TimeoutError
            intruder = attempt()
            intruder.submit(os.getuid).result(timeout=5)
    assert client.submit(os.getpid).result() != os.getpid()                  # its owner's client runs tasks
    port = client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.http_server.port)
    assert urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=5).status == 200
    with pytest.raises(urllib.error.HTTPError):                              # no task, log or proxy pages
        urllib.request.urlopen(f"http://127.0.0.1:{port}/info/main/workers.html", timeout=5)


# -- 2. every file the fleet tools create stays inside the dataset, never through a symlink -------------------------
def test_score_replaces_a_symlink_at_an_output_and_never_writes_through_it(client, ds, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n", encoding="utf-8")
    (ds / "score").mkdir()
    names = ("scores.md", "scores.csv", "summary.csv", "score.json", "windows.parquet", "roc_tooth_crack_gear1.png",
             "indicator_vs_size.png")
    for name in names:
        (ds / "score" / name).symlink_to(victim)
    with tls_config(client, tmp_path):
        assert main(["score", str(ds), "--scheduler", client.scheduler.address, "--no-progress"]) == 0
    assert victim.read_text(encoding="utf-8") == "precious\n"
    for name in names:
        path = ds / "score" / name
        assert not path.is_symlink() and path.is_file() and path.stat().st_size > 0, name


def test_score_refuses_a_symlinked_output_directory(ds, tmp_path, capsys):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (ds / "score").symlink_to(elsewhere)
    assert main(["score", str(ds), "--no-progress"]) == 2
    assert "is a symlink: refused" in one_error_line(capsys)
    assert list(elsewhere.iterdir()) == []


def test_file_names_made_from_the_data_cannot_leave_the_output_directory():
    from gear_rig.cli.score import safe_name
    for hostile in (ESCAPE, "/etc/passwd", "..", ".hidden", "a\x00b", "é" * 100, ""):
        name = safe_name(hostile)
        assert name and "/" not in name and "\x00" not in name and not name.startswith(".") and len(name) <= 64
        assert (Path("/out") / f"roc_x_{name}.png").parent == Path("/out")


@pytest.mark.parametrize("name", [ESCAPE, "gear 1", "gear1.y", "-gear", "a" * 65, "gear:1",
                                  "ge\u00e4r"])
def test_rig_part_names_are_restricted_at_load(name):
    from rigs import config_from_dict, mutated, set_at
    for path in (["gears", 0, "name"], ["bearings", 1, "name"], ["shafts", 2, "name"], ["meshes", 0, "name"]):
        with pytest.raises(ConfigError, match=rf"{path[0]}\[{path[1]}\]\.name must be 1-64 letters, digits"):
            config_from_dict(mutated(set_at(path, name)))


def test_lock_tmp_and_runs_are_never_followed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "lock_target"
    (out / ".lock").symlink_to(target)
    with pytest.raises(RecordingError, match="is a symlink: refused"):
        with store.exclusive(out):
            pass
    assert not target.exists()
    (out / ".lock").unlink()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("keep", encoding="utf-8")
    (out / ".tmp").symlink_to(elsewhere)
    store.prepare(out)
    assert (out / ".tmp").is_dir() and not (out / ".tmp").is_symlink()
    assert (elsewhere / "keep.txt").read_text(encoding="utf-8") == "keep"
    shutil.rmtree(out / "runs")
    (out / "runs").symlink_to(elsewhere)
    with pytest.raises(RecordingError, match="runs is a symlink: refused"):
        store.prepare(out)


# -- 3. the index against itself and its run files -----------------------------------------------------------------
def _swap_labels(rows):
    keys = ("healthy", "fault_kind", "fault_target", "fault_tooth", "fault_size", "fault_unit", "onset_s",
            "onset_sample")
    h = next(r for r in rows if r["healthy"])
    f = next(r for r in rows if not r["healthy"])
    for k in keys:
        h[k], f[k] = f[k], h[k]
    return rows


def _edit_first(key, fn, healthy=False):
    def edit(rows):
        row = next(r for r in rows if r["healthy"] is healthy)
        row[key] = fn(row[key])
        return rows
    return edit


TAMPERED = [
    ("fault size 0.5 -> 0.7", _edit_first("fault_size", lambda v: 0.7), "fault_size"),
    ("healthy and faulty labels swapped", _swap_labels, "fault_kind"),
    ("channels reordered", _edit_first("channels", lambda v: ",".join(reversed(v.split(","))), True), "channels"),
    ("sample rate doubled", _edit_first("sample_rate_hz", lambda v: 2 * v, True), "sample_rate_hz"),
]


@pytest.mark.parametrize(("what", "edit", "key"), TAMPERED, ids=[t[0] for t in TAMPERED])
def test_verify_checks_each_row_against_the_labels_inside_its_run_file(ds, what, edit, key):
    rewrite_index(ds, edit)
    n, problems = verify(ds)
    assert n == 4 and problems, what
    assert all("the index disagrees with the run file" in p for p in problems)
    assert any(f"{key}:" in p for p in problems)


def test_score_reports_rows_that_disagree_with_their_files_and_exits_non_zero(client, ds, tmp_path, capsys):
    rewrite_index(ds, _edit_first("fault_size", lambda v: 0.7))
    with tls_config(client, tmp_path):
        assert main(["score", str(ds), "--scheduler", client.scheduler.address, "--no-progress", "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "the index disagrees with the run file: fault_size: 0.7 in the index, 0.5 in the file" in err
    assert json.loads((ds / "score" / "score.json").read_text(encoding="utf-8"))["problems"]


def test_a_damaged_chunk_inside_a_worker_is_a_problem_of_score(client, ds, tmp_path, capsys):
    victim = next(r for r in load_index(ds) if not r.labels["healthy"]).path
    raw = bytearray(victim.read_bytes())
    raw[len(raw) // 2] ^= 0x10
    victim.write_bytes(bytes(raw))
    with tls_config(client, tmp_path):
        assert main(["score", str(ds), "--scheduler", client.scheduler.address, "--no-progress", "--no-plots"]) == 1
    assert "damaged:" in capsys.readouterr().err


def test_a_path_in_the_index_never_leaves_the_dataset(ds, tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:SECRET-LINE\n", encoding="utf-8")
    hostile = [os.path.relpath(secret, ds), str(secret), "/".join(["runs", "..", "..", "secret.txt"]),
               "/".join(["runs", "..", "index.csv"])]
    for path in hostile:
        rewrite_index(ds, lambda rows, p=path: [dict(rows[0], file=p)] + rows[1:])
        n, problems = verify(ds)
        assert problems and "is not runs/" in problems[0] and "SECRET" not in " ".join(problems), path
        assert main(["score", str(ds), "--no-progress"]) == 2
        line = one_error_line(capsys)
        assert "refused" in line and "SECRET" not in line


def test_a_symlinked_run_file_is_refused(ds, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET\n", encoding="utf-8")
    victim = next(iter(load_index(ds))).path
    victim.unlink()
    victim.symlink_to(secret)
    n, problems = verify(ds)
    assert any("a symlink: refused" in p for p in problems) and "SECRET" not in " ".join(problems)


def _only(healthy):
    return lambda rows: [r for r in rows if r["healthy"] is healthy]


def _drop_column(rows):
    return [{k: v for k, v in r.items() if k != "fault_kind"} for r in rows]


def _null(rows):
    rows[1]["load_n_m"] = None
    return rows


BROKEN_INDEX = [
    ("no faulty run", _only(True), "lists no faulty run"),
    ("no healthy run", _only(False), "lists no healthy run"),
    ("a row twice", lambda rows: rows + rows[:1], "listed twice"),
    ("a missing column", _drop_column, "has no column(s) fault_kind"),
    ("a NULL value", _null, "NULL in load_n_m"),
]


@pytest.mark.parametrize(("what", "edit", "words"), BROKEN_INDEX, ids=[b[0] for b in BROKEN_INDEX])
def test_a_broken_index_gives_one_line_and_a_non_zero_exit(ds, capsys, what, edit, words):
    import pyarrow as pa
    import pyarrow.parquet as pq
    rows = edit(read_rows(ds))
    pq.write_table(pa.Table.from_pylist(rows), ds / "index.parquet")   # as a hand-edited index would be
    assert main(["score", str(ds), "--no-progress"]) == 2
    assert words in one_error_line(capsys)
    if what.startswith("no "):
        return
    assert main(["dataset", "--verify", str(ds)]) == 1
    assert words in capsys.readouterr().err


def test_a_resume_redoes_a_run_whose_sidecar_was_edited(client, base, ds):
    spec, _ = base
    faulty = next(r for r in load_index(ds) if not r.labels["healthy"])
    side_path = store.sidecar_path(ds, faulty.labels["run_id"])
    side = json.loads(side_path.read_text(encoding="utf-8"))
    side["fault_size"] = 0.7
    side_path.write_text(json.dumps(side), encoding="utf-8")
    summary = generate(spec, ds, client, progress=False)
    assert summary.done == 1 and summary.skipped == 3
    assert verify(ds) == (4, [])
    assert {r.labels["fault_size"] for r in load_index(ds) if not r.labels["healthy"]} == {0.5}


def test_a_resume_redoes_a_run_file_that_carries_another_run_s_labels(client, base, ds):
    """Same size, other labels: the two instances of the healthy run swapped (their files have the same size
    only by chance, so the test makes the sidecar's size the swapped file's)."""
    spec, _ = base
    healthy = [r for r in load_index(ds) if r.labels["healthy"]]
    a, b = healthy[0], healthy[1]
    shutil.copyfile(b.path, a.path)
    side_path = store.sidecar_path(ds, a.labels["run_id"])
    side = json.loads(side_path.read_text(encoding="utf-8"))
    side["size_bytes"] = a.path.stat().st_size
    side_path.write_text(json.dumps(side), encoding="utf-8")
    summary = generate(spec, ds, client, progress=False)
    assert summary.done == 1 and summary.skipped == 3
    assert verify(ds) == (4, [])


# -- 6. documents through the bounded reader -----------------------------------------------------------------------
def _document_cases(tmp: Path) -> dict:
    fifo = tmp / "fifo"
    os.mkfifo(fifo)
    secret = tmp / "passwd"
    secret.write_text("root:x:0:0:SECRET-LINE:/root:/bin/bash\ndaemon:x:1:1::/:/bin/sh\n", encoding="utf-8")
    binary = tmp / "binary.yaml"
    binary.write_bytes(bytes(range(256)) * 4)

    def spec_with(**kw) -> Path:
        p = tmp / f"spec_{len(list(tmp.iterdir()))}.yaml"
        p.write_text(json.dumps(kw.get("d") or spec_dict(**{k: v for k, v in kw.items() if k != "d"})),
                     encoding="utf-8")
        return p

    return {
        "spec FIFO": (fifo, "not a regular file"),
        "spec /dev/zero": (Path("/dev/zero"), "not a regular file"),
        "spec binary": (binary, "is not UTF-8 text"),
        "spec is /etc/passwd-like": (secret, "document must be a mapping"),
        "rig FIFO": (spec_with(rigs=[str(fifo)]), "not a regular file"),
        "rig /dev/zero": (spec_with(rigs=["/dev/zero"]), "not a regular file"),
        "rig binary": (spec_with(rigs=[str(binary)]), "is not UTF-8 text"),
        "rig /etc/passwd-like": (spec_with(rigs=[os.path.relpath(secret, tmp)]), "document must be a mapping"),
        "scenario /dev/zero": (spec_with(d=with_design(speeds=[{"scenario": "/dev/zero"}])), "not a regular file"),
        "scenario FIFO": (spec_with(d=with_design(speeds=[{"scenario": str(fifo)}])), "not a regular file"),
    }


def test_specs_rigs_and_scenarios_are_read_with_the_bounded_reader(tmp_path):
    """In a subprocess each (a FIFO would hang the test, /dev/zero would take GBs): one line, exit 2, within a
    minute and 3 GB of address space, and nothing of the file quoted."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    for what, (spec, words) in _document_cases(tmp_path).items():
        proc = subprocess.run([sys.executable, "-m", "gear_rig.cli", "dataset", str(spec), "--out",
                               str(tmp_path / "out"), "--dry-run"], capture_output=True, text=True, timeout=60,
                              cwd=tmp_path, preexec_fn=limit)
        err = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(err) == 1, (what, proc.stderr[-2000:])
        assert words in err[0] and "SECRET" not in err[0] and "Traceback" not in err[0], (what, err[0])


# -- 8. validation gaps --------------------------------------------------------------------------------------------
def test_a_given_value_equal_to_the_default_is_still_checked():
    from gear_rig.model.schema import Section
    with pytest.raises(ConfigError, match="n must be >= 1, got 0"):
        Section({"n": 0}, "").integer("n", 0, ge=1)
    with pytest.raises(ConfigError, match="x must be > 0, got 0.0"):
        Section({"x": 0.0}, "").number("x", 0.0, gt=0)
    assert Section({}, "").integer("n", 0, ge=1) == 0          # a default the document does not give is not


@pytest.mark.parametrize(("design", "words"), [
    ({"mode": "random", "runs": 0}, "design.runs must be >= 1, got 0"),
    ({"mode": "random"}, "design.runs is required with design.mode random"),
    ({"faults": [{"kind": "healthy"}, {"kind": "bearing_outer", "target": "b1a", "sizes": [0.5, 9.0]}]},
     r"design.faults\[1\].sizes\[1\] = 9: .*half the element diameter"),
    ({"mode": "random", "runs": 10,
      "faults": [{"kind": "healthy"}, {"kind": "bearing_inner", "target": "b1a", "sizes": {"min": 0.5, "max": 9.0}}]},
     r"design.faults\[1\].sizes.max = 9: .*half the element diameter"),
])
def test_spec_gaps_are_refused_at_dry_run(tmp_path, capsys, design, words):
    import re
    spec = tmp_path / "gap.yaml"
    spec.write_text(json.dumps(with_design(**design)), encoding="utf-8")
    assert main(["dataset", str(spec), "--out", str(tmp_path / "out"), "--dry-run"]) == 2
    assert re.search(words, one_error_line(capsys))


@pytest.mark.parametrize("address", ["", "head:8786", "tcp://", "tcp://head", "tcp://head:port", "tcp://head:99999",
                                     "http://head:8786", "inproc://x", "tcp://[::1", "tls://127.0.0.1:8786",
                                     "tcp://head:8786:1", "ucx://head:1"])
def test_malformed_scheduler_addresses_give_one_line(tmp_path, capsys, address, monkeypatch):
    for var in [v for v in os.environ if v.startswith("DASK_DISTRIBUTED__COMM__TLS")]:
        monkeypatch.delenv(var)
    spec = tmp_path / "s.yaml"
    spec.write_text(json.dumps(spec_dict()), encoding="utf-8")
    assert main(["dataset", str(spec), "--out", str(tmp_path / "out"), "--scheduler", address]) == 2
    line = one_error_line(capsys)
    assert "--scheduler" in line
    assert not (tmp_path / "out").exists()


def test_ctrl_c_stops_the_dataset_command_with_one_line_and_keeps_the_finished_runs(tmp_path):
    spec = tmp_path / "long.yaml"
    spec.write_text(json.dumps(with_design(instances=20, noise_seeds=2)), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "gear_rig.cli", "dataset", str(spec), "--out", str(out),
                             "--workers", "2", "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, cwd=REPO)
    try:
        end = time.monotonic() + 120
        while not ((out / "runs").is_dir() and list((out / "runs").glob("*.json"))):
            assert time.monotonic() < end and proc.poll() is None, "no run finished within 120 s"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)      # what a terminal's Ctrl-C does: the whole foreground group
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    assert proc.returncode == 130, (stdout[-2000:], stderr[-3000:])
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr[-3000:]
    assert "gear-rig dataset: interrupted; the finished runs" in stderr
    n, problems = verify(out)
    assert n >= 1 and problems == []


# -- 11. huge specs are counted, not expanded ----------------------------------------------------------------------
def test_a_million_run_spec_is_checked_without_expanding_it(tmp_path, capsys, monkeypatch):
    from gear_rig.dataset import spec as spec_module
    big = with_design(mode="random", runs=1_000_000, seed=1, instances=1000, noise_seeds=1000)
    path = tmp_path / "big.yaml"
    path.write_text(json.dumps(big), encoding="utf-8")

    def no_expansion(*args, **kwargs):
        raise AssertionError("the dry run expanded the spec")

    monkeypatch.setattr(spec_module, "make_run", no_expansion)
    assert main(["dataset", str(path), "--out", str(tmp_path / "out"), "--dry-run"]) == 0
    assert "hostile: up to 1000000 runs, 166.667 h simulated" in capsys.readouterr().out
    monkeypatch.undo()
    made = []
    monkeypatch.setattr(spec_module, "make_run", lambda **f: made.append(1) or spec_module.RunSpec(run_id=str(
        len(made)), **f))
    runs = spec_module.iter_runs(parse_spec(big, "big.yaml"))
    first = [next(runs) for _ in range(5)]
    assert len(first) == 5 and len(made) == 5                   # lazily: five runs drawn for five asked


# -- 11. smaller ---------------------------------------------------------------------------------------------------
def test_a_sensor_without_location_is_named_not_a_python_message():
    from gear_rig.engine.base.types import SensorSpec
    from gear_rig.ros import params
    with pytest.raises(ConfigError, match=r"sensor 'a1': location is required \(a bearing"):
        SensorSpec(**{"name": "a1", "kind": "accelerometer"})
    with pytest.raises(ConfigError, match=r"sensors\[0\]: unknown key\(s\) locaton"):
        SensorSpec.from_dict({"name": "a1", "kind": "accelerometer", "locaton": "b1a"}, "sensors[0]")
    import gear_rig.engine as api  # the node's path (-p sensors:=...)
    defaults = {name: spec.default for name, spec in params.PARAMETERS.items()}
    p = params.SimParams(**{**defaults, "sensors": "[{name: a1, kind: accelerometer}]"})
    with pytest.raises(ConfigError, match="location is required"):
        params.engine_settings(api, p, None)


def test_report_of_a_truncated_recording_warns(tmp_path, capsys):
    rec = tmp_path / "rec.mcap"
    assert main(["simulate", "--duration", "0.5", "--sample-rate", "20000", "--out", str(rec)]) == 0
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(rec.read_bytes()[: rec.stat().st_size * 2 // 3])
    capsys.readouterr()
    assert main(["report", str(cut), "--plot", str(tmp_path / "report")]) == 0
    assert "was not closed properly (cut short)" in capsys.readouterr().err

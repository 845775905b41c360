"""Generating a dataset on Dask: spec -> runs -> skip the finished -> client.map / as_completed -> index.

Each task is `run_task(run, out_dir)`: a pure function of its RunSpec that simulates the run and writes its own
file and sidecar (`gear_rig.dataset.store.produce`), with BLAS limited to one thread. The client only collects
the sidecars and timings, draws the progress bar and writes the index at the end (also after failures, for the
runs that finished). Files do not depend on the order or the number of workers.
"""

from __future__ import annotations

import itertools
import json
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from gear_rig.dataset import space, store
from gear_rig.dataset.index import write_index
from gear_rig.model.schema import one_line
from gear_rig.recording.diskspace import DEFAULT_MIN_FREE_BYTES

IN_FLIGHT_PER_WORKER = 4
# Set by `gear-rig dataset`'s SIGINT handler (gear_rig/cli/dataset.py). The fleet loop also checks it at every finished
# run, so a Ctrl-C whose KeyboardInterrupt is lost on its way (one test saw a fleet run to its end, exit 0, under load)
# still stops the fleet at the next finished run.
INTERRUPTED = threading.Event()
MIN_IN_FLIGHT = 16


def run_task(run, out_dir: str, min_free_bytes: int = DEFAULT_MIN_FREE_BYTES) -> dict:
    """Simulate and write one run (on a worker); returns {"sidecar", "seconds" (wall), "cpu_s", "pid"}. The file's
    writer stops at `min_free_bytes` free (the run then fails with a DiskSpaceError)."""
    import functools
    import os

    from threadpoolctl import threadpool_limits

    from gear_rig.dataset import runner
    t0, c0 = time.perf_counter(), time.process_time()
    with threadpool_limits(limits=1):
        side = store.produce(run, Path(out_dir), functools.partial(runner.write_run, min_free_bytes=min_free_bytes))
    return {"sidecar": side, "seconds": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
            "pid": os.getpid()}


@dataclass
class Summary:
    runs: int = 0
    skipped: int = 0
    done: int = 0
    failed: list = field(default_factory=list)
    simulated_s: float = 0.0     # of the runs done now
    dataset_simulated_s: float = 0.0
    wall_s: float = 0.0
    task_s: float = 0.0          # sum of the tasks' own wall times (simulate + write + checksum)
    task_cpu_s: float = 0.0      # ... and their CPU times (less than task_s when the cores are shared or on I/O)
    bytes_written: int = 0
    workers: int = 0
    stray_files: int = 0

    def text(self) -> str:
        rate = self.done / self.wall_s * 3600 if self.wall_s > 0 else 0.0
        lines = [f"{self.runs} runs in the spec: {self.done} simulated now, {self.skipped} already done, "
                 f"{len(self.failed)} failed",
                 f"simulated {self.simulated_s / 3600:.3f} h in {self.wall_s:.1f} s wall on {self.workers} worker(s): "
                 f"{rate:.0f} runs/hour, {self.simulated_s / max(self.wall_s, 1e-9):.1f} x real time, "
                 f"{self.bytes_written / 1e6:.1f} MB written",
                 f"dataset: {self.dataset_simulated_s / 3600:.3f} h of simulated data"]
        if self.done:
            lines.append(f"per run: {self.task_s / self.done:.3f} s in the task (simulate, write, checksum), "
                         f"{self.task_cpu_s / self.done:.3f} s of it on a CPU")
        if self.stray_files:
            lines.append(f"{self.stray_files} run file(s) in the directory are not in this spec (left alone)")
        for run_id, err in self.failed[:10]:
            lines.append(f"FAILED {run_id}: {err}")
        return "\n".join(lines)


def in_flight(workers: int) -> int:
    """How many runs are submitted at a time: IN_FLIGHT_PER_WORKER per worker, at least MIN_IN_FLIGHT (each task
    carries its rig's YAML, so submitting a million at once would hold them all in the scheduler)."""
    return max(MIN_IN_FLIGHT, IN_FLIGHT_PER_WORKER * max(workers, 1))


def _run_all(client, todo, out_dir: Path, summary: Summary, bar, min_free_bytes: int) -> None:
    """Submit the runs, `in_flight` at a time, and collect them as they finish."""
    from distributed import as_completed
    window = in_flight(summary.workers)
    pending = iter(todo)
    by_key: dict = {}

    def submit(run):
        future = client.submit(run_task, run, str(out_dir.resolve()), min_free_bytes, key=f"gear_rig-run-{run.run_id}",
                               pure=False)
        by_key[future.key] = run
        return future

    queue = as_completed([submit(r) for r in itertools.islice(pending, window)])
    for future in queue:
        if INTERRUPTED.is_set():
            raise KeyboardInterrupt
        run = by_key.pop(future.key)
        try:
            result = future.result()
        except Exception as exc:  # noqa: BLE001 - one failed run must not stop the fleet
            summary.failed.append((run.run_id, f"{type(exc).__name__}: {one_line(exc, 300)}"))
        else:
            summary.done += 1
            summary.simulated_s += run.duration_s
            summary.task_s += result["seconds"]
            summary.task_cpu_s += result["cpu_s"]
            summary.bytes_written += result["sidecar"]["size_bytes"]
        future.release()
        bar.update(1)
        following = next(pending, None)
        if following is not None:
            queue.add(submit(following))


def _progress(total: int, enabled: bool):
    from tqdm import tqdm
    return tqdm(total=total, unit="run", file=sys.stderr, disable=not enabled, desc="dataset", smoothing=0.1)


def generate(spec, out_dir: Path, client, *, spec_text: str = "", progress: bool | None = None,
             verify_existing: bool = False, runs: list | None = None,
             min_free_bytes: int = DEFAULT_MIN_FREE_BYTES) -> Summary:
    """Generate every unfinished run of `spec` (or of `runs`, a subset of its expansion) into out_dir on `client`;
    write the index; return the summary. Refused before any run starts when the file system lacks the space the
    runs need (`gear_rig.dataset.space`); each run's writer stops at `min_free_bytes` free."""
    out_dir = Path(out_dir)
    with store.exclusive(out_dir):
        return _generate(spec, out_dir, client, spec_text, progress, verify_existing, runs, min_free_bytes)


def _generate(spec, out_dir: Path, client, spec_text, progress, verify_existing, runs, min_free_bytes) -> Summary:
    """Streams the spec's runs (`spec.iter_runs`): skip the finished, submit the rest `in_flight` at a time; only
    the run ids are kept (for the index and the stray-file count)."""
    from gear_rig.dataset.spec import expected_runs, iter_runs
    t0 = time.perf_counter()
    total = expected_runs(spec) if runs is None else len(runs)   # random mode: repeated draws are dropped
    source = iter_runs(spec) if runs is None else iter(list(runs))
    store.prepare(out_dir)
    summary = Summary(workers=len(client.scheduler_info().get("workers", {})))
    space.check_space(out_dir, spec, max(1, summary.workers), min_free_bytes)   # runs written at once
    bar = _progress(total, sys.stderr.isatty() if progress is None else progress)
    ids: list[str] = []

    def todo():
        for run in source:
            ids.append(run.run_id)
            summary.runs += 1
            summary.dataset_simulated_s += run.duration_s
            if store.is_finished(out_dir, run, verify=verify_existing):
                summary.skipped += 1
                bar.update(1)
                continue
            yield run

    try:
        _run_all(client, todo(), out_dir, summary, bar, min_free_bytes)
    finally:
        bar.close()
        write_index(out_dir, (s for s in (store.read_sidecar(out_dir, i) for i in ids) if s is not None))
        store.atomic_write_bytes(out_dir / store.DATASET_JSON, (json.dumps(
            {"name": spec.name, "runs": len(ids), "spec_yaml": spec_text}, indent=1) + "\n").encode("utf-8"))
    known = {f"{i}.{spec.fmt}" for i in ids}
    summary.stray_files = sum(1 for p in (out_dir / store.RUNS_DIR).iterdir()
                              if p.suffix in (".mcap", ".npz") and p.name not in known)
    summary.wall_s = time.perf_counter() - t0
    return summary

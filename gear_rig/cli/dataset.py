"""`gear-rig dataset SPEC.yaml --out DIR`: generate a labelled fleet of runs on Dask; `--verify DIR` checks one.

Layout of the spec: gear_rig.dataset.spec (docs/datasets.md). The runs go to an embedded LocalCluster (one
worker process per core) or, with --scheduler tcp://host:8786, to an existing Dask cluster whose workers see DIR.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from gear_rig.cli.common import positive_int
from gear_rig.errors import ConfigError

EPILOG = """\
examples:
  gear-rig dataset config/datasets/example.yaml --out out/example            # embedded cluster, one worker per core
  gear-rig dataset spec.yaml --out /mnt/nfs/ds --scheduler tls://head:8786    # an existing Dask cluster
  gear-rig dataset spec.yaml --out out/ds --dry-run                          # count runs, check the spec
  gear-rig dataset --verify out/example                                      # re-check every file's SHA-256
A rerun of the same command skips finished runs and redoes the ones a crash cut short.
"""


def register(sub) -> None:
    p = sub.add_parser("dataset", help="generate a labelled fleet of runs on Dask (index: Parquet + CSV)",
                       description="Expand a dataset spec into runs, simulate them on a Dask cluster (one file per "
                                   "run, MCAP by default) and write the index table.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("spec", nargs="?", help="dataset spec YAML")
    p.add_argument("--out", metavar="DIR", help="output directory (created; a rerun resumes it)")
    p.add_argument("--format", choices=("mcap", "npz"), default=None, help="override the spec's file format")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="use an existing Dask scheduler, e.g. tls://host:8786 (TLS files from Dask's config; "
                        "docs/datasets.md), instead of an embedded cluster")
    p.add_argument("--dry-run", action="store_true", help="check the spec and print what would be generated")
    p.add_argument("--verify-existing", action="store_true",
                   help="on resume, re-check finished runs' SHA-256 too (not only their size)")
    p.add_argument("--verify", metavar="DIR", default=None,
                   help="check every file of a dataset directory against its index (size and SHA-256)")
    p.add_argument("--min-free-mb", type=float, default=None, metavar="MB",
                   help="free-space floor: refuse to start when the runs would leave less, and stop a run's writer "
                        "when it is reached (0: no floor; default 256)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_dataset)


def run_dataset(args) -> int:
    """The command; Ctrl-C stops it with one line (exit 130): finished runs are kept, a rerun resumes."""
    from gear_rig.dataset.generate import INTERRUPTED

    def on_sigint(signum, frame):
        INTERRUPTED.set()          # the fleet loop checks it too (gear_rig/dataset/generate.py)
        raise KeyboardInterrupt

    INTERRUPTED.clear()
    # only where Ctrl-C would interrupt anyway (the main thread, Python's own handler; not a SIGINT ignored by the
    # shell that started this in the background)
    main = (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler)
    previous = signal.signal(signal.SIGINT, on_sigint) if main else None
    try:
        return _run_dataset(args)
    except KeyboardInterrupt:
        where = (f"; the finished runs in {args.out} are kept and a rerun resumes" if args.out and not args.verify
                 else "")
        print(f"gear-rig dataset: interrupted{where}", file=sys.stderr)
        return 130
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


def _run_dataset(args) -> int:
    from gear_rig.dataset import store
    from gear_rig.dataset.verify import verify
    if args.verify:
        if args.spec or args.out:
            raise ConfigError("--verify DIR takes no SPEC and no --out")
        n, problems = verify(Path(args.verify))
        for p in problems:
            print(f"{args.verify}: {p}", file=sys.stderr)
        print(f"{args.verify}: {n} runs checked, {len(problems)} problem(s)")
        return 1 if problems else 0
    if not args.spec or not args.out:
        raise ConfigError("give SPEC.yaml and --out DIR (or --verify DIR)")
    from gear_rig.recording.diskspace import DEFAULT_MIN_FREE_BYTES
    if args.min_free_mb is not None and not 0 <= args.min_free_mb <= 1e9:
        raise ConfigError(f"--min-free-mb must be in [0, 1e9], got {args.min_free_mb:g}")
    min_free = DEFAULT_MIN_FREE_BYTES if args.min_free_mb is None else round(args.min_free_mb * 1e6)
    import dataclasses

    from gear_rig.dataset import space
    from gear_rig.dataset.spec import expected_runs, read_spec
    from gear_rig.recording.diskspace import free_bytes
    spec, spec_text = read_spec(args.spec)
    if args.format:
        spec = dataclasses.replace(spec, fmt=args.format)
    n = expected_runs(spec)            # counted, not expanded: a million-run spec is checked in a moment
    files = space.spec_estimate(spec)[0]
    up_to = "up to " if spec.mode == "random" else ""   # repeated random draws are one run
    print(f"{spec.name}: {up_to}{n} runs, {n * spec.duration_s / 3600:.3f} h simulated, up to "
          f"{space.size_text(files)} of files (samples uncompressed) -> {args.out} "
          f"({space.size_text(free_bytes(args.out))} free there)")
    if args.dry_run:
        return 0
    from gear_rig.dataset.cluster import check_scheduler_address, dask_client
    from gear_rig.dataset.generate import generate
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)     # a malformed address: one line before anything starts
    with dask_client(args.scheduler, args.workers) as client:
        summary = generate(spec, Path(args.out), client, spec_text=spec_text,
                           progress=False if args.no_progress else None, verify_existing=args.verify_existing,
                           min_free_bytes=min_free)
    print(summary.text())
    print(f"index: {Path(args.out) / store.INDEX_PARQUET} (+ {store.INDEX_CSV})")
    return 1 if summary.failed else 0

"""The engine's second thread: the outputs of one chunk of samples (the output matrix product, the sensor chain)
are computed while the next chunk is scanned, so a run uses two cores. The per-sample kernels are compiled with
nogil and BLAS releases the GIL, so the two threads run in parallel; one worker thread keeps the chunks in order
(the sensor chain's filters carry state), and the engine waits for it before a block is returned, so the samples
are the same as computed on one thread, bit for bit.

`output_pool()` is one process-wide worker (created on first use), used when the machine has at least two cores.
`Engine.output_thread = False` keeps an engine on one thread, `use_output_thread(False)` every engine of the process
(a process that hosts several rigs, gear_rig/ros/multi_rig.py, whose engines would queue on the one worker); the
samples are the same either way."""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

_pool: ThreadPoolExecutor | None = None
_lock = threading.Lock()
_enabled = True


def _cores() -> int:
    """The cores this process may run on (its affinity, e.g. in a container), not the host's."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def use_output_thread(enabled: bool) -> None:
    """Whether the engines of this process may use the output worker (default True)."""
    global _enabled
    _enabled = bool(enabled)


def output_pool() -> ThreadPoolExecutor | None:
    """The shared output worker, or None on a one-core machine or when switched off."""
    global _pool
    if not _enabled or _cores() < 2:
        return None
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="gear-rig-outputs")
        return _pool

"""Compiled kernels: numba when it imports, the same Python functions (slow, identical arithmetic order) when not.

`njit` wraps numba.njit(cache=True, nogil=True); without numba it returns the function unchanged and the engine
says so once (a warning on the `gear_rig.engine` logger). numba's on-disk cache goes next to the package sources when
they are writable; for a read-only install it goes to NUMBA_CACHE_DIR if set, else to a per-user cache directory
(``$XDG_CACHE_HOME/gear_rig/numba`` or ``~/.cache/gear_rig/numba``), else to a temporary directory, so a read-only
install still caches. ``python -m gear_rig.engine.warm`` (run by scripts/setup_env.sh) compiles every kernel into
that cache, so no user pays the first compile (7-9 s) at start-up.

Set GEAR_RIG_NO_NUMBA=1 to force the Python fallback (tests use it to check that both give the same samples).
"""

from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

_LOG = logging.getLogger("gear_rig.engine")
_PACKAGE_DIR = Path(__file__).resolve().parent


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".gear_rig_write_probe_{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def _choose_cache_dir() -> str | None:
    """The directory numba should cache in, or None to let numba cache next to the sources."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(_PACKAGE_DIR / "__pycache__"):
        return None
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    for candidate in (base / "gear_rig" / "numba", Path(tempfile.gettempdir()) / f"gear_rig_numba_{os.getuid()}"):
        if _writable(candidate):
            return str(candidate)
    return None


def _load_numba():
    if os.environ.get("GEAR_RIG_NO_NUMBA"):
        return None, "GEAR_RIG_NO_NUMBA is set"
    cache = _choose_cache_dir()
    if cache is not None:
        os.environ["NUMBA_CACHE_DIR"] = cache
    try:
        import numba
    except Exception as exc:  # noqa: BLE001 - any import failure means: run the Python fallback
        return None, f"{type(exc).__name__}: {exc}"
    return numba, ""


numba, NUMBA_PROBLEM = _load_numba()
HAVE_NUMBA = numba is not None
_warned = False


def warn_if_slow() -> None:
    """Say once per process that the kernels run as plain Python (much slower)."""
    global _warned
    if not HAVE_NUMBA and not _warned:
        _warned = True
        _LOG.warning("numba is not available (%s): the engine runs its kernels as plain Python, far slower than "
                     "real time at 50 kHz; install the pinned numba to restore full speed", NUMBA_PROBLEM)


FASTMATH = frozenset({"reassoc", "contract"})
"""LLVM fast-math flags of the kernels: reassociation (vectorised sums) and FMA contraction only; not nnan/ninf,
so NaN and infinity checks keep working. The compiled code is fixed per machine, so the node and `simulate` still
give bit-identical samples; the Python fallback rounds differently (agrees to ~1e-12 relative)."""


def njit(fn=None, *, refcount: bool = True, exact: bool = False):
    """numba.njit(cache=True, nogil=True, fastmath=FASTMATH) when numba is there, else the function itself.

    exact=True compiles without fast-math: every element is computed by the IEEE operations the source spells, in
    its order (no reassociation, no fused multiply-add), whether it lands in a vector lane or in the scalar
    remainder of a loop, and the Python fallback gives the same bits. Kernels whose loops run over channels use it,
    so a channel's samples do not depend on which other channels are computed with it.

    refcount=False (`@njit(refcount=False)`) compiles without numba's reference counting (NRT), for kernels that
    allocate and return no arrays: with NRT, the array arguments of every njit-to-njit call and every view are
    incref'd and decref'd by atomic calls in the loop (the encoder kernel, gear_rig/engine/sensors/encoder_kernel.py,
    took 241 ns per sample with them, 45 ns without, same code). A caller compiled with NRT calls such a kernel at
    no extra cost (measured)."""
    if fn is None:
        return lambda f: njit(f, refcount=refcount, exact=exact)
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True, fastmath=False if exact else set(FASTMATH), _nrt=refcount)(fn)

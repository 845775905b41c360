"""Live fault sets of the sim node (the ``faults`` parameter): validated once, completely, in the set-parameters
callback; their tooth tables built off the loop thread, in a worker process; swapped in at a block boundary.

* ``validate``: the one validation. The text is parsed once (libyaml where PyYAML has it, with gear_rig's bounds),
  the entries are counted against MAX_LIVE_ENTRIES before any per-entry work, and then the faults get exactly the
  checks ``Engine.set_faults`` makes: ``Faults.from_dict`` and ``Faults.resolved(model)`` (the gears, teeth,
  bodies and bearings of the rig, and each defect's physical size against its tooth: a 150 mm chip or a crack of
  depth_fraction 0.94 is refused here, at the caller). The resolved Faults is what the loop applies: no second
  parse.
* ``LiveFaults``: between the callback and the loop. An accepted set whose engine rebuilds tooth-pair tables has
  them built by ``TableWorker`` (a process of its own: a worker thread would share the GIL with the loop, which
  measured p99 block times of 171 ms instead of 27 ms while 60 defects' tables were built); the loop polls once
  per block and applies the newest set whose tables are ready. A set superseded while it waits is never built;
  a set whose tables are being built when a newer one arrives is applied as soon as they are ready, and the newer
  one is built next (so sets sent faster than their tables build never starve the rig: it takes each built state
  in turn, and ``fault_state`` says which from which sample). A reset (``rebind``) discards what is being built.

Everything here but ``LiveFaults.poll`` runs on the executor thread; ``poll`` and ``apply`` on the loop thread.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from gear_rig.errors import ConfigError
from gear_rig.model.config_load import load_yaml
from gear_rig.model.schema import one_line

MAX_LIVE_FAULT_CHARS = 128 * 1024  # a 256-entry set in verbose YAML is ~30 KB; libyaml parses 128 KB in ~30 ms
MAX_LIVE_ENTRIES = 256             # entries over all lists of one live set (each list also at most 256)
FAULT_LISTS = ("tooth_defects", "added_unbalance", "bearing_stiffness_loss", "bearing_defects")


def count_entries(data: dict) -> int:
    """Entries over the fault lists of a parsed faults mapping (a list that is not a list counts 0: from_dict
    refuses it with its key path)."""
    return sum(len(v) for k in FAULT_LISTS if isinstance(v := data.get(k), list))


def parse(text: str) -> dict:
    """The ``faults`` parameter's text as a mapping (empty = healthy), parsed once with the bounded loader."""
    if not isinstance(text, str):
        raise ConfigError(f"parameter faults must be a string (YAML/JSON), got {type(text).__name__}")
    if len(text) > MAX_LIVE_FAULT_CHARS:
        raise ConfigError(f"parameter faults is {len(text)} characters long; a live set is at most "
                          f"{MAX_LIVE_FAULT_CHARS} (at most {MAX_LIVE_ENTRIES} entries)")
    data = load_yaml(text, "parameter faults", fast=True) if text.strip() else None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ConfigError(f"parameter faults must be a mapping ({', '.join(FAULT_LISTS)}), got {type(data).__name__}")
    n = count_entries(data)
    if n > MAX_LIVE_ENTRIES:
        raise ConfigError(f"parameter faults has {n} entries; a live set takes at most {MAX_LIVE_ENTRIES}")
    return data


def validate(engine_api, text: str, model):
    """The resolved engine Faults of a ``faults`` text: every check Engine.set_faults makes (module docstring);
    ConfigError naming the key path of what is wrong."""
    data = parse(text)
    try:
        faults = engine_api.Faults.from_dict(data)
        resolved = getattr(faults, "resolved", None)  # the test fake has no physical sizes
        return resolved(model) if resolved is not None else faults
    except (ValueError, TypeError, KeyError, OverflowError) as exc:  # ConfigError is a ValueError
        raise ConfigError(f"parameter {one_line(exc)}" if str(exc).startswith("faults") else
                          f"parameter faults: {one_line(exc)}") from None


@dataclass(frozen=True)
class Prepared:
    """A validated fault set ready for the loop: resolved faults and, where the engine needs them, its tables."""

    faults: object
    mesh_tables: list | None = None


class LiveFaults:
    """Accepted fault sets on their way to the loop (module docstring). ``engine``: the node's engine (tables are
    prepared when it has ``has_tooth_tables``); ``worker_args``: (config YAML, its source name, EngineSettings)."""

    def __init__(self, engine, worker_args, log) -> None:
        self._engine, self._worker_args, self._log = engine, worker_args, log
        self._lock = threading.Lock()
        self._checked: dict[str, object] = {}  # text -> resolved faults, between the two callbacks
        self._wanted: tuple[int, object] | None = None   # newest accepted set not yet sent to the worker
        self._building: int | None = None                # token of the set the worker builds
        self._building_epoch = 0
        self._ready: Prepared | None = None
        self._token = 0
        self._epoch = 0      # incremented by a reset: tables built for the engine before it are discarded
        self._worker = None
        self.superseded = 0  # accepted sets replaced by a newer one before they were applied (never applied)

    def rebind(self, engine) -> None:
        """A new engine (a reset): forget every set on its way (the parameter's value is applied anew)."""
        with self._lock:
            self._engine = engine
            self._wanted = self._ready = None
            self._token += 1
            self._epoch += 1  # a set being built is discarded when it arrives

    @property
    def needs_tables(self) -> bool:
        return bool(getattr(self._engine, "has_tooth_tables", False))

    def check(self, engine_api, text, model) -> str:
        """'' and the validated set kept for ``accept``, or the reason the set is refused."""
        try:
            faults = validate(engine_api, text, model)
        except ConfigError as exc:
            return str(exc)
        with self._lock:
            self._checked = {text: faults}
        return ""

    def accept(self, text, engine_api, model) -> None:
        """The parameter took ``text``: hand its faults on (the newest accepted set wins)."""
        with self._lock:
            faults = self._checked.pop(text, None)
        if faults is None:  # not seen by check (cannot happen through rclpy): validate now
            faults = validate(engine_api, text, model)
        with self._lock:
            self._token += 1
            if self.needs_tables:
                # a set waiting for the worker is replaced (never built); one being built or built is still applied
                self.superseded += self._wanted is not None
                self._wanted = (self._token, faults)
            else:
                self.superseded += self._ready is not None
                self._wanted, self._ready = None, Prepared(faults)

    @property
    def pending(self) -> bool:
        """True while an accepted set has not been applied yet."""
        with self._lock:
            return self._wanted is not None or self._building is not None or self._ready is not None

    def poll(self) -> Prepared | None:
        """Loop thread, once per block: collect built tables, send the newest wanted set to the worker, and return
        the set to apply now (or None)."""
        if self.needs_tables:
            self._exchange()
        with self._lock:
            ready, self._ready = self._ready, None
        return ready

    def _exchange(self) -> None:
        worker = self._worker
        if worker is not None and self._building is not None:
            result = worker.result()
            if result is not None:
                token, tables, problem = result
                with self._lock:
                    # this engine's set (no reset since it was sent), whether or not a newer one waits
                    current = token == self._building and self._building_epoch == self._epoch
                    self._building = None
                    if current and problem is None:
                        self._ready = Prepared(self._built_faults, tables)
                if problem is not None:  # the engine builds them itself, on the loop (logged)
                    self._log.error(f"tooth tables could not be built off the loop ({problem}); building them on "
                                    f"the loop thread")
                    with self._lock:
                        if current:
                            self._ready = Prepared(self._built_faults)
        with self._lock:
            wanted = self._wanted if self._building is None else None
            if wanted is not None:
                self._wanted, self._building, self._building_epoch = None, wanted[0], self._epoch
        if wanted is None:
            return
        if self._worker is None:
            from gear_rig.ros.table_worker import TableWorker
            self._worker = TableWorker(*self._worker_args)
        self._built_faults = wanted[1]
        self._worker.submit(wanted[0], wanted[1])

    def close(self) -> None:
        if self._worker is not None:
            self._worker.close()
            self._worker = None

"""The hand-over of live fault sets from the set-parameters callback to the loop (gear_rig/ros/sim_faults.py,
``LiveFaults``), with a scripted table worker in place of the worker process: which accepted set the loop applies,
in which order, and which are counted superseded. No ROS: the class is pure Python between two threads."""

from __future__ import annotations

import types

from gear_rig.ros.sim_faults import LiveFaults


class ScriptedWorker:
    """A table worker whose builds finish when the test says so."""

    def __init__(self) -> None:
        self.submitted: list[tuple[int, str]] = []
        self.finished: list[tuple[int, object, str | None]] = []

    def submit(self, token, faults) -> None:
        self.submitted.append((token, faults))

    def finish(self, problem: str | None = None) -> None:
        token, faults = self.submitted[-1]
        self.finished.append((token, f"tables of {faults}", problem))

    def result(self):
        return self.finished.pop(0) if self.finished else None

    def close(self) -> None:
        pass


class Log:
    def __init__(self) -> None:
        self.errors: list[str] = []

    def error(self, text: str) -> None:
        self.errors.append(text)


def live(tables: bool = True) -> tuple[LiveFaults, ScriptedWorker]:
    lf = LiveFaults(types.SimpleNamespace(has_tooth_tables=tables), worker_args=(), log=Log())
    worker = ScriptedWorker()
    lf._worker = worker          # the process it would spawn at the first set
    return lf, worker


def accept(lf: LiveFaults, name: str) -> None:
    lf._checked = {name: name}   # what check() keeps for accept()
    lf.accept(name, None, None)


def test_a_set_is_built_then_applied_once():
    lf, worker = live()
    accept(lf, "A")
    assert lf.poll() is None and [f for _, f in worker.submitted] == ["A"]
    assert lf.pending and lf.poll() is None          # still building
    worker.finish()
    ready = lf.poll()
    assert ready.faults == "A" and ready.mesh_tables == "tables of A"
    assert lf.poll() is None and not lf.pending and lf.superseded == 0


def test_sets_faster_than_their_tables_never_starve_the_rig():
    """A newer set arriving while one is built does not discard the one being built: it is applied when its tables
    are ready, then the newest waiting set is built; sets replaced while they wait are never built."""
    lf, worker = live()
    accept(lf, "A")
    lf.poll()                                        # A goes to the worker
    accept(lf, "B")                                  # while A is built
    accept(lf, "C")                                  # B is replaced while it waits: never built
    assert lf.superseded == 1
    worker.finish()                                  # A's tables
    first = lf.poll()
    assert first.faults == "A" and [f for _, f in worker.submitted] == ["A", "C"]
    accept(lf, "D")                                  # while C is built
    worker.finish()
    assert lf.poll().faults == "C"
    worker.finish()
    assert lf.poll().faults == "D"
    assert lf.poll() is None and not lf.pending and lf.superseded == 1


def test_a_reset_discards_the_tables_on_their_way():
    lf, worker = live()
    accept(lf, "A")
    lf.poll()
    lf.rebind(types.SimpleNamespace(has_tooth_tables=True))   # a reset while A is built
    worker.finish()
    assert lf.poll() is None and not lf.pending


def test_a_failed_build_falls_back_to_the_loop_and_is_logged():
    lf, worker = live()
    accept(lf, "A")
    lf.poll()
    worker.finish(problem="MemoryError: out of memory")
    ready = lf.poll()
    assert ready.faults == "A" and ready.mesh_tables is None
    assert "could not be built off the loop (MemoryError" in lf._log.errors[0]


def test_without_tables_the_newest_set_wins_at_the_next_block():
    lf, worker = live(tables=False)
    accept(lf, "A")
    accept(lf, "B")
    assert lf.superseded == 1 and lf.poll().faults == "B" and lf.poll() is None and worker.submitted == []

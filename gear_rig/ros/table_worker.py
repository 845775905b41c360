"""A worker process that builds the contact meshes' tooth-pair tables of live fault sets for the sim node.

The process is spawned (not forked: the node has DDS threads) at the first live fault set that needs tables. It
reads the rig from the node's YAML text, so its model is the node's (the same parse and assembly), and builds with
``gear_rig.engine.mesh.tables.build_mesh_tables`` under the node's engine settings: the same arithmetic as
``Engine.set_faults`` would run on the loop thread, in a process whose GIL the loop does not share, at a lower
priority than the node (nice +10). One request at a time: ``submit(token, resolved faults)``, then ``result()``
(non-blocking) gives ``(token, (tables, stacked kernel arrays), problem)``. No ROS import.
"""

from __future__ import annotations

import multiprocessing

JOIN_TIMEOUT_S = 5.0
NICENESS = 10  # added to the worker's nice value


def _serve(conn, config_yaml: str, source: str, settings) -> None:
    import os

    import gear_rig  # noqa: F401 - pins BLAS threads as in every gear_rig process

    try:  # the loop's real time comes first: the scheduler gives this process what the node leaves
        os.nice(NICENESS)
    except OSError:
        pass
    from gear_rig.engine.mesh.table_types import stack_tables
    from gear_rig.engine.mesh.tables import build_mesh_tables
    from gear_rig.model.assembly import assemble
    from gear_rig.model.config_load import parse_config

    model = assemble(parse_config(config_yaml, source))
    cache: dict = {}
    instance_cache: dict = {}
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        token, faults = request
        try:
            tables = build_mesh_tables(model, settings, faults, cache, instance_cache)
            if model.planetary:     # the stages' meshes after the parallel ones, as MeshContact builds them
                from gear_rig.engine.mesh.stage_tables import build_stage_tables
                tables = tables + build_stage_tables(model, settings, faults, cache, instance_cache)
            conn.send((token, (tables, stack_tables(tables) if tables else None), None))
        except Exception as exc:  # noqa: BLE001 - reported to the node, which builds them itself
            conn.send((token, None, f"{type(exc).__name__}: {exc}"))


class TableWorker:
    """The worker process and its pipe (module docstring)."""

    def __init__(self, config_yaml: str, source: str, settings) -> None:
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, config_yaml, source, settings),
                                 name="gear_rig_tables", daemon=True)
        self._proc.start()
        child.close()
        self._dead = ""
        self._token = -1

    def submit(self, token: int, faults) -> None:
        self._token = token
        try:
            self._conn.send((token, faults))
        except (OSError, ValueError) as exc:
            self._dead = f"the table worker is gone ({exc})"

    def result(self):
        """(token, tables, problem) once the worker answered, else None (never blocks)."""
        if self._dead:
            return self._token, None, self._dead
        try:
            if not self._conn.poll():
                if not self._proc.is_alive():
                    raise EOFError(f"exit code {self._proc.exitcode}")
                return None
            return self._conn.recv()
        except (EOFError, OSError) as exc:
            self._dead = f"the table worker stopped: {exc}"
            return self._token, None, self._dead

    @property
    def pid(self) -> int | None:
        return self._proc.pid

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (OSError, ValueError):
            pass
        self._proc.join(JOIN_TIMEOUT_S)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(JOIN_TIMEOUT_S)
        self._conn.close()

"""The engine's output stage (a part of `Engine`, gear_rig/engine/core/engine.py): the reused work arrays of a
block's chunks and the kept outputs of one chunk from its states, the product plan's rows (ideal channels, sensor
rows through the sensor chain, the encoders' twist rows, gear_rig/engine/core/products.py), the probe runout and
the planetary ring sensors' transfer path. Runs on the output thread (gear_rig/engine/core/pipeline.py) while the
next chunk is scanned; it reads the engine's plan, selection and chain, and writes only its chunk's rows of the
block's data and its own slot's buffers.
"""

from __future__ import annotations

import numpy as np

from gear_rig.engine.core.products import run_products


class OutputStage:
    """The output methods of `Engine` (this module's docstring); the engine holds the state they read."""

    def _buffer(self, name: str, shape: tuple[int, int], dtype=np.float64) -> np.ndarray:
        """A reused C-contiguous work array of at least `shape` (rows may be more: sliced to shape)."""
        buf = self._bufs.get(name)
        size = shape[0] * shape[1]
        if buf is None or buf.size < size or buf.dtype != dtype:
            buf = self._bufs[name] = np.empty(max(size, 1), dtype=dtype)
        return buf[:size].reshape(shape)

    def _light_outputs(self) -> bool:
        """Whether a chunk's outputs leave the output thread room for the next chunks' input products (at most eight
        product rows and eight sensor channels)."""
        return len(self._plan.rows) <= 8 and self.chain.n <= 8

    def _chunk_buffers(self, slot: int, wslot: int, n: int, nz2: int, na: int, nmc: int) -> tuple:
        """The work arrays of a chunk of n samples (X [n, nz2 + na + nmc] and its input and feedback column views,
        W [n, nz2], Pobs [n, 2 nmc], dF, F [n, nmc]), the same views for the same chunk shape. A chunk's X and F are
        read by the output thread (two sets, `slot`), W and Pobs may be computed two chunks ahead (three, `wslot`)."""
        key = (slot, wslot, n, nz2, na, nmc)
        views = self._views.get(key)
        if views is None:
            if len(self._views) > 96:
                self._views.clear()
            X = self._buffer(f"X{slot}", (n, nz2 + na + nmc))
            views = self._views[key] = (X, X[:, nz2:nz2 + na], X[:, nz2 + na:], self._buffer(f"W{wslot}", (n, nz2)),
                                        self._buffer(f"P{wslot}", (n, 2 * nmc)), self._buffer("dF", (n, nmc)),
                                        self._buffer(f"F{slot}", (n, nmc)))
        return views

    def _outputs(self, X: np.ndarray, F: np.ndarray | None, parts: dict, data: np.ndarray, pos: int, end: int,
                 slot: int) -> None:
        """The kept outputs of one chunk from its states X (and contact forces F) into data[pos:end]: ideal
        channels, the sensor chain, the encoders' twist rows (gear_rig/engine/core/products.py). Chunks must come in
        order (the chain has state)."""
        n, plan, sel = end - pos, self._plan, self.selection
        Y = self._buffer(f"Y{slot}", (n, plan.width))
        run_products(X, parts, Y)
        if self.transfer is not None:       # planetary ring sensors: the planets' passing (sensors/transfer_path.py)
            self._transfer_rows(X, F, parts, Y, pos, end, slot)
        if self._runout_y is not None:      # the probe tracks' runout, in the gap the probes measure
            Y[:, self._runout_y] += self._runout[pos:end][:, self._runout_kept]
        out = data[pos:end]
        if len(sel.ideal_cols):
            out[:, sel.ideal_cols] = Y[:, plan.ideal_y]
        if len(sel.force_cols):     # contact meshes: the tooth force of the contact law (zero when the teeth separate)
            out[:, sel.force_cols] = F[:, sel.force_meshes]
        if self.chain.n:
            self.chain.process_rows(Y, plan.sensor_y0, out, sel.sensor_col0)
        if len(plan.twist_y):
            self._twist[pos:end] = Y[:, plan.twist_y]

    def _transfer_rows(self, X, F, parts, Y, pos: int, end: int, slot: int) -> None:
        """The ring sensors' transfer path works on the layout's rows (it reads the stage meshes' forces and the ring
        sensors' rows, and turns them with the carrier): every published row's product into a full-width buffer, the
        path applied there, and the kept ideal and sensor columns of Y taken from it."""
        sel, plan = self.selection, self._plan
        Yf = self._buffer(f"YF{slot}", (end - pos, self._full_plan.width))
        run_products(X, parts["full"], Yf)
        if F is not None:
            Yf[:, self._mesh_force_rows] = F
        self.transfer.apply(Yf, self._block_phi[pos:end], self._block_load[pos:end])
        Y[:, plan.ideal_y] = Yf[:, sel.ideal_rows]
        if len(sel.sensor_rows):
            Y[:, plan.sensor_y0:plan.sensor_y0 + len(sel.sensor_rows)] = Yf[:, self.n_ideal + sel.sensor_rows]

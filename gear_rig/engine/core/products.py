"""The output product: the kept rows of a chunk, Y[k, j] = X[k] . C[j], with X [n, 2 nz + active inputs + feedback]
the scan's states and inputs and C [rows, same] the rows' coefficients, computed so that a row's samples do not depend
on which other rows are computed (outputs on demand: gear_rig/engine/core/selection.py).

A BLAS call does not give that: OpenBLAS picks its kernels by matrix shape, and its result for one column of a product
depends on how many other columns the call has (measured on this project's OpenBLAS 0.3.31: X [n, 172] @ C [172, p]
differed in the last bit between p values for odd n, in about a quarter of the cases). So the product is the compiled
`kernels.output_rows`: every row is computed by the same code, in tiles of two rows (the row count padded to even
with a zero row) by four samples whose two rows are the same expression, so a row's result is the same bits whichever
row shares its tile, and the tiles of a chunk are the same whatever is asked for (checked: `test_engine_channels.py`).
It costs about what one BLAS call over every row costs and, unlike calls of a fixed width, nothing for the rows not
asked for (`scripts/bench_engine.py --stages`, the "product" stage).

Without numba the product is BLAS in calls of one fixed width (FALLBACK_WIDTH float64 columns, the last call padded
with zero columns): the same call shape whatever is asked for, in which a column's position is a SIMD lane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_rig.engine.base import jit
from gear_rig.engine.core import kernels

FALLBACK_WIDTH = 24


@dataclass(frozen=True)
class ProductPlan:
    """Which reduced-model output rows the product computes, in order (the kept ideal rows, the kept encoders' twist
    rows, the kept sensor rows), and their columns of the result: ideal_y, twist_y, and the sensors' from sensor_y0."""

    rows: np.ndarray
    ideal_y: np.ndarray
    twist_y: np.ndarray
    sensor_y0: int

    @property
    def width(self) -> int:
        """Columns of the result: the rows, padded to even (the kernel's tiles) or to whole fallback calls."""
        n = len(self.rows)
        if not jit.HAVE_NUMBA:
            return -(-n // FALLBACK_WIDTH) * FALLBACK_WIDTH
        return n + n % 2


def make_plan(sel, n_ideal: int, n_sensor_rows: int, kept_encoders: list[int]) -> ProductPlan:
    """The plan of a ChannelSelection (gear_rig/engine/core/selection.py) on a layout with n_ideal ideal rows and
    n_sensor_rows sensor rows (the encoders' twist rows follow them, 2 per encoder; kept_encoders: their indices)."""
    ideal = np.asarray(sel.ideal_rows, dtype=np.intp)
    e0 = n_ideal + n_sensor_rows
    twist = np.array([e0 + 2 * i + d for i in kept_encoders for d in (0, 1)], dtype=np.intp)
    sensors = n_ideal + np.asarray(sel.sensor_rows, dtype=np.intp)
    head = len(ideal) + len(twist)
    return ProductPlan(np.concatenate([ideal, twist, sensors]).astype(np.intp), np.arange(len(ideal)),
                       np.arange(len(ideal), head), head)


def product_parts(plan: ProductPlan, CZ: np.ndarray, D: np.ndarray, cols: np.ndarray) -> dict:
    """The coefficients of a discrete system's kept output rows (CZ [outputs, 2 nz], D [outputs, inputs]) over the
    input columns `cols` (active inputs, then feedback), zero rows to the plan's width: {"C": [width, K]}."""
    rows = plan.rows
    K = CZ.shape[1] + len(cols)
    C = np.zeros((plan.width, K))
    if len(rows):
        C[:len(rows)] = np.hstack([CZ[rows], D[rows][:, cols]])
    return {"C": C}


def run_products(X: np.ndarray, parts: dict, Y: np.ndarray) -> None:
    """Y[:, j] = X @ C[j] for the plan's rows (Y [n, width])."""
    C = parts["C"]
    if not C.shape[0]:
        return
    if jit.HAVE_NUMBA:
        kernels.output_rows(X, C, Y)
        return
    for g in range(0, C.shape[0], FALLBACK_WIDTH):
        np.matmul(X, np.ascontiguousarray(C[g:g + FALLBACK_WIDTH].T), out=Y[:, g:g + FALLBACK_WIDTH])

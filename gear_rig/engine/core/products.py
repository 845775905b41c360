"""The output product: the published rows of a chunk, Y = X C^T with X [n, 2 nz + active inputs + feedback] the
scan's states and inputs, computed in BLAS calls of one fixed shape so that a row's samples do not depend on which
other rows are computed.

BLAS picks its kernels by matrix shape, and OpenBLAS' result for one column of a product depends on how many other
columns the call has (measured on this project's OpenBLAS 0.3.31: X [n, 172] @ C [172, p] differed in the last bit
between p values for odd n, in about a quarter of the cases). So the rows computed are packed into groups of a fixed
width (GROUP64 = 24 float64 columns, GROUP32 = 16 float32 ones: whole SIMD tiles of the kernels; the last group padded
with zero columns) and every call is [n, K] @ [K, width]: the same call shape whatever is asked for, and a column's
position inside a call is a SIMD lane, which does not change its arithmetic (checked: `test_engine_channels.py`).
Asking for a subset of channels then computes ceil(rows / width) calls instead of all of them, and the kept rows are
the same bits. A call costs about 40 us plus 4.4 us per column on this machine (X [512, 172] is packed once per call):
the default rig's 42 rows take two calls of 24 (1.25 x one call of 42), 3 rows one call of 24 (0.6 x; 0.5 x the 42 rows
in two calls). The other rows' work is not done, but a call's fixed cost is, which is why the calls are not narrower.

Precision: every row is float64 by default. `EngineSettings.sensor_product="float32"` computes the sensor rows in
float32 from X rounded to float32 (2^-24 relative): a cheaper product whose rounding error stays far below the
sensors' own noise (docs/engine.md, "Speed": at most 1.4 % of the accelerometers' noise RMS and 0.05 % of the probes'
on the default rig up to 2000 N m and 6000 rpm). OpenBLAS' float32 kernels round a row differently with the number of
rows in a call, so such a run's sensor samples depend on how it is cut into blocks to that rounding (a few ADC steps
of the 24-bit converters), which is why it is not the default; the kept-channel identity holds either way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GROUP64 = 24         # float64 columns per call (six tiles of the 4-wide double kernels)
GROUP32 = 16         # float32 columns per call (one 16-wide tile)
SENSOR_PRODUCTS = ("float32", "float64")


@dataclass(frozen=True)
class ProductPlan:
    """Which reduced-model output rows each product computes and where they land.

    rows64: rows computed in float64 (the kept ideal product rows, the kept encoders' twist rows, then the kept sensor
    rows when those are float64); rows_s: the kept sensor rows computed in float32 (empty when float64). Columns of
    the float64 result: ideal_y (the ideal rows), twist_y (the twist rows), and the sensor rows from sensor_y0 on (of
    the float64 or the float32 result, sensor_in_64)."""

    rows64: np.ndarray
    rows_s: np.ndarray
    ideal_y: np.ndarray
    twist_y: np.ndarray
    sensor_in_64: bool
    sensor_y0: int

    @property
    def n_groups64(self) -> int:
        return -(-len(self.rows64) // GROUP64)

    @property
    def n_groups_s(self) -> int:
        return -(-len(self.rows_s) // GROUP32)


def make_plan(sel, n_ideal: int, n_sensor_rows: int, kept_encoders: list[int], sensor_product: str) -> ProductPlan:
    """The plan of a ChannelSelection (gear_rig/engine/core/selection.py) on a layout with n_ideal ideal rows and
    n_sensor_rows sensor rows (the encoders' twist rows follow them, 2 per encoder; kept_encoders: their indices)."""
    if sensor_product not in SENSOR_PRODUCTS:
        raise ValueError(f"sensor_product must be one of {SENSOR_PRODUCTS}, got {sensor_product!r}")
    ideal = np.asarray(sel.ideal_rows, dtype=np.intp)
    e0 = n_ideal + n_sensor_rows
    twist = np.array([e0 + 2 * i + d for i in kept_encoders for d in (0, 1)], dtype=np.intp)
    sensors = n_ideal + np.asarray(sel.sensor_rows, dtype=np.intp)
    head = np.concatenate([ideal, twist]).astype(np.intp)
    in64 = sensor_product == "float64"
    rows64 = np.concatenate([head, sensors]).astype(np.intp) if in64 else head
    rows_s = np.zeros(0, dtype=np.intp) if in64 else sensors
    return ProductPlan(rows64, rows_s, np.arange(len(ideal)), np.arange(len(ideal), len(head)), in64,
                       len(head) if in64 else 0)


def coefficient_groups(CT: np.ndarray, dtype, width: int) -> list[np.ndarray]:
    """C^T [K, width] per group of the rows of CT [rows, K] (contiguous, in `dtype`; the last zero-padded)."""
    groups = []
    for g0 in range(0, CT.shape[0], width):
        block = CT[g0:g0 + width]
        C = np.zeros((CT.shape[1], width), dtype=dtype)
        C[:, :block.shape[0]] = block.T
        groups.append(C)
    return groups


def product_parts(plan: ProductPlan, CZ: np.ndarray, D: np.ndarray, cols: np.ndarray) -> dict:
    """The groups of a discrete system's output map (CZ [outputs, 2 nz], D [outputs, inputs]) for the input columns
    `cols` (active inputs, then feedback): {"C64": [...], "Cs": [...]}."""
    def ct(rows):
        return np.hstack([CZ[rows], D[rows][:, cols]]) if len(rows) else np.zeros((0, CZ.shape[1] + len(cols)))
    return {"C64": coefficient_groups(ct(plan.rows64), np.float64, GROUP64),
            "Cs": coefficient_groups(ct(plan.rows_s), np.float32, GROUP32)}


def run_products(X: np.ndarray, parts: dict, Y64: np.ndarray, Ys: np.ndarray | None, Xs: np.ndarray | None) -> None:
    """Y64[:, GROUP64 g: GROUP64 (g + 1)] = X @ C64[g]; Ys likewise from Xs = float32(X) (Xs filled here)."""
    for g, C in enumerate(parts["C64"]):
        np.matmul(X, C, out=Y64[:, GROUP64 * g:GROUP64 * (g + 1)])
    if parts["Cs"]:
        np.copyto(Xs, X, casting="same_kind")
        for g, C in enumerate(parts["Cs"]):
            np.matmul(Xs, C, out=Ys[:, GROUP32 * g:GROUP32 * (g + 1)])

"""What the sweep report computes from the results table: pass map, Pareto front, sensitivity.

Pure functions on the :mod:`pandas` table of :mod:`edtest.sweep.table` (a row per variant), each
testable on a hand-made table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from edtest.sweep.table import LEAD, STATUS_COLUMNS, TAIL

CONSUMPTION = "consumption_kwh_per_100km"
RANGE = "range_km"


@dataclass(frozen=True)
class PassMap:
    """Share of variants passing every check in each cell of two parameters.

    ``share[i, j]`` for ``x_values[j]`` and ``y_values[i]`` (NaN: no variant ran there), with
    ``count[i, j]`` variants in the cell (more than one when other parameters vary too).
    """

    x: str
    y: str
    x_values: list
    y_values: list
    share: np.ndarray
    count: np.ndarray


def ran(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows with a result (not ``error``)."""
    return frame[frame["status"] != "error"]


def pass_map(frame: pd.DataFrame, x: str, y: str) -> PassMap:
    """The share of passing variants over parameters ``x`` and ``y`` (their distinct values)."""
    xs = sorted(frame[x].dropna().unique().tolist(), key=_order)
    ys = sorted(frame[y].dropna().unique().tolist(), key=_order)
    share = np.full((len(ys), len(xs)), np.nan)
    count = np.zeros((len(ys), len(xs)), dtype=int)
    rows = ran(frame)
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            cell = rows[(rows[x] == xv) & (rows[y] == yv)]
            count[i, j] = len(cell)
            if len(cell):
                share[i, j] = float(cell["passed"].mean())
    return PassMap(x, y, xs, ys, share, count)


def _order(value: object) -> tuple[int, float | str]:
    return (0, float(value)) if isinstance(value, (int, float, np.number)) else (1, str(value))


def pareto_front(frame: pd.DataFrame, minimise: str = CONSUMPTION, maximise: str = RANGE
                 ) -> pd.DataFrame:
    """The variants no other variant beats on both: lower ``minimise`` and higher ``maximise``.

    Rows with a NaN in either are left out. Sorted by ``minimise``.
    """
    rows = ran(frame)
    if minimise not in rows or maximise not in rows:
        return rows.iloc[0:0]
    rows = rows[np.isfinite(rows[minimise]) & np.isfinite(rows[maximise])]
    rows = rows.sort_values([minimise, maximise], ascending=[True, False])
    keep, best = [], -math.inf
    for idx, value in zip(rows.index, rows[maximise]):
        if value > best:  # strictly longer range than every variant using less energy
            keep.append(idx)
            best = value
    return rows.loc[keep]


def metric_columns(frame: pd.DataFrame, parameters: list[str]) -> list[str]:
    """Numeric metric and measured-value columns (not parameters, status or bookkeeping)."""
    fixed = set(LEAD + STATUS_COLUMNS + TAIL + parameters)
    return [c for c in frame.columns if c not in fixed and not c.endswith(".verdict")
            and pd.api.types.is_float_dtype(frame[c])]


def numeric(frame: pd.DataFrame, column: str) -> bool:
    """The column holds numbers only (a swept parameter may be text, e.g. a cycle name)."""
    return pd.api.types.is_numeric_dtype(frame[column]) and not pd.api.types.is_bool_dtype(
        frame[column])


def sensitivity(frame: pd.DataFrame, parameters: list[str]) -> pd.DataFrame:
    """Spearman rank correlation of each metric with each numeric parameter.

    Rows: metrics that vary across the variants that ran; columns: the numeric parameters that
    vary. +1: the metric rises with the parameter in every step, -1: it falls, 0: no monotonic
    relation. Rank correlation, so it reads the same for any monotonic scale of either and
    is not pulled by one extreme variant; with the design's other parameters varying it is the
    parameter's share of the metric's ordering across the whole design.
    """
    from scipy.stats import spearmanr

    rows = ran(frame)
    params = [p for p in parameters if numeric(rows, p) and rows[p].nunique() > 1]
    metrics = [m for m in metric_columns(rows, parameters)
               if np.isfinite(rows[m]).sum() > 2 and rows[m][np.isfinite(rows[m])].nunique() > 1]
    out = pd.DataFrame(index=metrics, columns=params, dtype=float)
    for m in metrics:
        ok = np.isfinite(rows[m].to_numpy(dtype=float))
        for p in params:
            rho = spearmanr(rows[p].to_numpy(dtype=float)[ok], rows[m].to_numpy(dtype=float)[ok])
            out.loc[m, p] = float(rho.statistic)
    return out


def strongest(sens: pd.DataFrame, n: int = 12) -> pd.DataFrame:
    """The ``n`` metrics most sensitive to any parameter (largest ``|rho|``), that order."""
    if sens.empty:
        return sens
    order = sens.abs().max(axis=1).sort_values(ascending=False).index[:n]
    return sens.loc[order]

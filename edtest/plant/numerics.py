"""Numerical pieces the plant's models share, compiled into the kernel.

- :func:`bracket`: the binary search for the cell of an increasing grid that holds a value; the
  battery's :func:`~edtest.plant.battery.interp_table`, the Thevenin tables' 2-D lookup and the
  EDS map's :func:`~edtest.plant.eds.grid_cell` clamp the ends themselves and interpolate in the
  cell it returns.
- :func:`first_order_step`: the exact step of a first-order lag toward a held target, which the
  dyno's speed loop, the EDS and pack thermal nodes take.

Plain scalar code (:func:`numba.extending.register_jitable`): ordinary Python when called from
Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable


@register_jitable
def bracket(xs: np.ndarray, x: float) -> int:
    """Index ``lo`` of the cell with ``xs[lo] <= x < xs[lo + 1]``, by binary search.

    Parameters
    ----------
    xs
        Strictly increasing grid, length n >= 2 (any unit).
    x
        Value inside the grid, ``xs[0] < x < xs[n - 1]`` (the same unit); the caller clamps the
        ends (outside them the answer is 0 below, n - 2 above).

    Returns
    -------
    int
        ``lo`` in 0 .. n - 2.
    """
    lo = 0
    hi = xs.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo


@register_jitable
def first_order_step(value: float, target: float, tau_s: float, dt_s: float) -> float:
    """Exact step of dx/dt = (target - x) / tau over dt with the target held (tau <= 0: jump).

    Parameters
    ----------
    value, target
        The state now and the target it lags toward (any unit, the same for both).
    tau_s, dt_s
        Time constant and step, s.

    Returns
    -------
    float
        ``target + (value - target) exp(-dt / tau)``, or ``target`` when ``tau_s <= 0``.
    """
    if tau_s <= 0.0:
        return target
    return target + (value - target) * math.exp(-dt_s / tau_s)

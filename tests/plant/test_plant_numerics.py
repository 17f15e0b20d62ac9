"""The shared bracketing search: the cell of every value, in Python and compiled."""

import numba
import numpy as np

from edtest.plant.numerics import bracket


def test_bracket_is_the_cell_that_holds_the_value():
    rng = np.random.default_rng(14)
    compiled = numba.njit(lambda xs, x: bracket(xs, x))
    for n in (2, 3, 4, 7, 16, 33):
        xs = np.cumsum(rng.uniform(0.1, 2.0, n))
        inner = np.concatenate([xs[1:-1], rng.uniform(xs[0], xs[-1], 200),
                                np.nextafter(xs[1:], -np.inf)])
        inner = inner[(inner > xs[0]) & (inner < xs[-1])]
        for x in inner:
            expected = int(np.searchsorted(xs, x, side="right") - 1)  # xs[lo] <= x < xs[lo+1]
            assert bracket(xs, float(x)) == expected == compiled(xs, float(x))

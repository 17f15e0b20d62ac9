"""The bench's delays: command transport, measurement delay and jitter, as ring buffers.

A delay line keeps the last L vectors, one per plant tick. Reading it ``d`` seconds back at tick
k (d / dt = m + f, m whole, 0 <= f < 1) returns the linear blend

    (1 - f) v[k - m] + f v[k - m - 1]

which, for a command held from one tick to the next (zero-order hold), is exactly the mean over
the tick of the command delayed by d: for the first f of the tick the older command still
applies, for the rest the newer one. Bit fields (fault and status bits) cannot be blended; they
are taken from the nearer of the two samples.

Jitter: each tick adds u * jitter_s to each path's delay, u uniform in [0, 1). The draws come from
numpy's ``Generator`` seeded with (seed, path, block) for blocks of ``JITTER_BLOCK`` ticks, so the
draw of a tick depends only on the seed and the tick number: the compiled kernel and the
Python path, in chunks of any size, see the same delays.

The ring functions are inlined into their callers when compiled (``inline="always"``: numba's
IR, not LLVM's choice): called four times a tick, each call passed a 2-D array as seven
arguments and cost more than the few loads and stores it does. Python runs them as they are.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

JITTER_BLOCK = 1 << 16
PATH_COMMAND = 0
PATH_MEASUREMENT = 1


def ring_length(max_delay_s: float, dt_s: float) -> int:
    """Rows a delay line needs for delays up to ``max_delay_s`` at tick ``dt_s``.

    A power of two (>= floor(delay / dt) + 3), so that the row of a tick is ``tick & (n - 1)``.
    """
    need = int(math.floor(max_delay_s / dt_s + 1e-9)) + 3
    return 1 << (need - 1).bit_length()


def new_ring(length: int, fill: np.ndarray) -> np.ndarray:
    """A delay line of ``length`` rows (a power of two), each a copy of ``fill`` (before t = 0)."""
    if length < 1 or length & (length - 1):
        raise ValueError(f"delay line length must be a power of two, got {length}")
    return np.ascontiguousarray(np.tile(np.asarray(fill, dtype=np.float64), (length, 1)))


@register_jitable(inline="always")
def ring_push(buf: np.ndarray, tick: int, vec: np.ndarray) -> None:
    """Store ``vec`` as the sample of ``tick``."""
    row = tick & (buf.shape[0] - 1)
    for c in range(vec.shape[0]):
        buf[row, c] = vec[c]


@register_jitable(inline="always")
def ring_read(buf: np.ndarray, tick: int, delay_ticks: float, out: np.ndarray) -> float:
    """Blend of the samples ``delay_ticks`` before ``tick`` into ``out``; returns the fraction f.

    ``delay_ticks`` must be <= len(buf) - 2 (``ring_length`` sizes the buffer for that).
    """
    mask = buf.shape[0] - 1
    m = int(math.floor(delay_ticks))
    f = delay_ticks - m
    newer = (tick - m) & mask
    older = (tick - m - 1) & mask
    for c in range(out.shape[0]):
        out[c] = (1.0 - f) * buf[newer, c] + f * buf[older, c]
    return f


@register_jitable(inline="always")
def ring_nearest(buf: np.ndarray, tick: int, delay_ticks: float, col: int) -> float:
    """The value of column ``col`` at the sample nearest ``delay_ticks`` before ``tick``."""
    m = int(math.floor(delay_ticks + 0.5))
    return buf[(tick - m) & (buf.shape[0] - 1), col]


def jitter_units(seed: int, path: int, tick0: int, n: int) -> np.ndarray:
    """Uniform [0, 1) jitter draws for ticks ``tick0 .. tick0 + n - 1`` of one path.

    Parameters
    ----------
    seed
        ``BenchDelays.seed``.
    path
        ``PATH_COMMAND`` or ``PATH_MEASUREMENT``.
    tick0, n
        First tick and number of ticks.
    """
    out = np.empty(n, dtype=np.float64)
    if n <= 0:
        return out
    first, last = tick0 // JITTER_BLOCK, (tick0 + n - 1) // JITTER_BLOCK
    pos = 0
    for block in range(first, last + 1):
        draws = np.random.default_rng([seed, path, block]).random(JITTER_BLOCK)
        lo = max(tick0 - block * JITTER_BLOCK, 0)
        hi = min(tick0 + n - block * JITTER_BLOCK, JITTER_BLOCK)
        out[pos:pos + hi - lo] = draws[lo:hi]
        pos += hi - lo
    return out


class JitterSource:
    """The jitter draws of one bench (both paths), cached one block at a time (Python only)."""

    def __init__(self, seed: int) -> None:
        self.seed = seed
        self._blocks: dict[tuple[int, int], np.ndarray] = {}

    def _block(self, path: int, block: int) -> np.ndarray:
        key = (path, block)
        draws = self._blocks.get(key)
        if draws is None:
            if len(self._blocks) > 8:
                self._blocks.clear()
            draws = jitter_units(self.seed, path, block * JITTER_BLOCK, JITTER_BLOCK)
            self._blocks[key] = draws
        return draws

    def at(self, path: int, tick: int) -> float:
        """The draw of one tick."""
        block = tick // JITTER_BLOCK
        return float(self._block(path, block)[tick - block * JITTER_BLOCK])

    def span(self, path: int, tick0: int, n: int) -> np.ndarray:
        """The draws of ticks ``tick0 .. tick0 + n - 1`` (same values as ``jitter_units``)."""
        if n <= JITTER_BLOCK:
            first, last = tick0 // JITTER_BLOCK, (tick0 + n - 1) // JITTER_BLOCK
            if n > 0 and last - first <= 1:
                parts = [self._block(path, b) for b in range(first, last + 1)]
                joined = parts[0] if len(parts) == 1 else np.concatenate(parts)
                lo = tick0 - first * JITTER_BLOCK
                return joined[lo:lo + n].copy()
        return jitter_units(self.seed, path, tick0, n)

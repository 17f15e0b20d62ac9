"""Bench sensors: encoder quantisation, seeded noise, filters and sample-and-hold.

Noise generator
    A Lehmer (Park-Miller) generator, s <- 48271 s mod (2^31 - 1), in integer arithmetic that
    never overflows int64 (48271 (2^31 - 1) < 2^47). Its state is one float in the plant state
    (exact below 2^53), so the compiled kernel, the uncompiled kernel and the Python path draw the
    same numbers from the same seed, and a run is reproducible from ``seed``. A normal deviate is
    the Irwin-Hall sum of three uniforms, centred and scaled to unit variance (bounded at +/-3
    sigma; sensor noise needs its spectrum and size, not its far tails).

Encoder
    An incremental encoder of ``ppr`` pulses per revolution counted on all four quadrature edges
    (4 ppr counts per revolution). The speed is the count difference over the gate time (the
    sensor's sample time) divided by it: its resolution is 60 / (4 ppr T_gate) rpm (1024 ppr and
    10 ms: 1.46 rpm), and it is the mean speed over the gate, i.e. delayed by T_gate / 2.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

LEHMER_M = 2147483647  # 2^31 - 1
LEHMER_A = 48271
SQRT3_X2 = 2.0  # (sum of 3 uniforms - 1.5) has sigma 1/2


def seed_state(seed: int, stream: int) -> float:
    """The generator's initial state for a seed and a stream number (1 <= state < 2^31 - 1)."""
    s = (int(seed) * 2654435761 + int(stream) * 40503 + 12345) % (LEHMER_M - 1) + 1
    return float(s)


@register_jitable
def uniform(state: float) -> tuple[float, float]:
    """A uniform draw in (0, 1) and the generator's next state."""
    s = (LEHMER_A * int(state)) % LEHMER_M
    return s / LEHMER_M, float(s)


@register_jitable
def normal(state: float) -> tuple[float, float]:
    """An approximately standard normal draw (Irwin-Hall, n = 3) and the next state."""
    u1, state = uniform(state)
    u2, state = uniform(state)
    u3, state = uniform(state)
    return (u1 + u2 + u3 - 1.5) * SQRT3_X2, state


@register_jitable
def encoder_counts(angle_rad: float, counts_per_rev: float) -> float:
    """Whole encoder counts at a shaft angle (floor)."""
    return math.floor(angle_rad * counts_per_rev / (2.0 * math.pi))


@register_jitable
def encoder_speed_rpm(counts_now: float, counts_before: float, counts_per_rev: float,
                      gate_s: float) -> float:
    """Speed from the counts over the gate time, rpm (quantised to 60 / (counts_per_rev T_gate))."""
    return (counts_now - counts_before) / counts_per_rev / gate_s * 60.0

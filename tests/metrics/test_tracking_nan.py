"""Metrics never count a NaN sample as inside the tolerance band (issue 9, item 2)."""

from __future__ import annotations

import numpy as np

from edtest.metrics.band import band_following


def test_nan_samples_are_outside_the_band() -> None:
    t = np.arange(1000) * 0.1
    trace = np.full(1000, 30.0)
    measured = trace.copy()
    measured[500:] = np.nan  # the run went NaN half-way
    band = band_following(t, measured, trace, 0.1)
    assert band.share_pct == 50.0
    assert band.count == 1 and band.duration_s[0] == 50.0

"""The CAN contract's figures of a finished run, for its summary (docs/can.md E5, E7, G2).

Reads only the run record's ``extras`` that :meth:`edtest.bench.can.CanBench.extras` wrote.
"""

from __future__ import annotations

import math
from typing import Any


def contract_lines(extras: dict[str, Any]) -> list[str]:
    """The CAN contract figures of a run's extras for its summary: the measured feedback periods
    (E5), the BSIM's time to output on (G2), the error window when it was used (E7)."""
    lines = []
    periods = extras.get("feedback_period_s") or {}
    if periods:
        worst = max(periods.items(), key=lambda kv: abs(kv[1]["mean_s"] - kv[1]["cycle_s"])
                    if math.isfinite(kv[1]["mean_s"]) else -1.0)
        means = ", ".join(f"{name} {1e3 * p['mean_s']:.2f}" for name, p in periods.items())
        lines.append(f"  feedback period: mean {means} ms "
                     f"(worst 1-s window {worst[0]} {1e3 * worst[1]['worst_window_mean_s']:.2f} ms, limit "
                     f"± {extras.get('feedback_period_tolerance_pct', math.nan):g} %)")
    if "bsim_ready_after_s" in extras:
        lines.append(f"  battery simulator output on after {extras['bsim_ready_after_s']:.2f} s")
    window = extras.get("can_error_window")
    if window:
        errors = {n: e["checksum"] + e["counter"] for n, e in window["errors"].items()}
        lines.append(f"  CAN error window used ({window['max_errors']} in {window['frames']} frames): "
                     f"{sum(errors.values())} isolated errors absorbed"
                     + (f" ({', '.join(f'{n} {k}' for n, k in errors.items() if k)})" if any(errors.values()) else ""))
    return lines

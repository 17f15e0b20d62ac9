"""Pass map, Pareto front, sensitivity and the progress bar, on hand-made tables and clocks."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from edtest.sweep.analysis import pareto_front, pass_map, sensitivity
from edtest.sweep.progress import SweepProgress


def _table(rows):
    frame = pd.DataFrame(rows)
    frame["label"] = [f"v{i:04d}" for i in range(len(frame))]
    frame["status"] = frame.get("status", "ok")
    return frame


def test_pareto_front_keeps_only_undominated_variants():
    frame = _table([
        {"consumption_kwh_per_100km": 60.0, "range_km": 300.0},  # front: least energy
        {"consumption_kwh_per_100km": 70.0, "range_km": 350.0},  # front: longer range
        {"consumption_kwh_per_100km": 70.0, "range_km": 340.0},  # beaten by the one above
        {"consumption_kwh_per_100km": 80.0, "range_km": 320.0},  # beaten by v0001
        {"consumption_kwh_per_100km": 90.0, "range_km": 400.0},  # front: longest range
        {"consumption_kwh_per_100km": 50.0, "range_km": math.nan},  # not measured: left out
        {"consumption_kwh_per_100km": 40.0, "range_km": 500.0, "status": "error"},  # no result
    ])
    frame.loc[6, "status"] = "error"
    assert pareto_front(frame)["label"].tolist() == ["v0000", "v0001", "v0004"]


def test_pass_map_shares_per_cell():
    frame = _table([
        {"a": 1, "b": 10, "passed": True}, {"a": 1, "b": 10, "passed": False},
        {"a": 2, "b": 10, "passed": True}, {"a": 1, "b": 20, "passed": False},
    ])
    pm = pass_map(frame, "a", "b")
    assert pm.x_values == [1, 2] and pm.y_values == [10, 20]
    np.testing.assert_array_equal(pm.count, [[2, 1], [1, 0]])
    np.testing.assert_array_equal(pm.share, [[0.5, 1.0], [0.0, np.nan]])


@pytest.mark.slow
def test_sensitivity_signs_and_text_parameters():
    x = np.arange(8, dtype=float)
    frame = _table({"p": x, "q": [1.0, 2.0] * 4, "cycle.name": ["CCBC", "C-WTVC"] * 4,
                    "rising": x ** 3, "falling": -x, "flat": np.ones(8), "passed": True})
    sens = sensitivity(frame, ["p", "q", "cycle.name"])
    assert list(sens.columns) == ["p", "q"]  # a text parameter is not ranked
    assert "flat" not in sens.index  # a metric that does not move is left out
    assert sens.loc["rising", "p"] == pytest.approx(1.0)
    assert sens.loc["falling", "p"] == pytest.approx(-1.0)
    assert abs(sens.loc["rising", "q"]) < 0.5


def test_progress_line_rate_eta_and_dashboard():
    now = [100.0]
    lines: list[tuple[str, bool]] = []
    bar = SweepProgress("grid", total=10, skipped=2, write=lambda t, n: lines.append((t, n)),
                        tty=False, dashboard="http://127.0.0.1:8787/status", clock=lambda: now[0])
    assert bar.line().endswith("ETA --:--:--  dashboard http://127.0.0.1:8787/status")
    now[0] = 104.0
    bar.update(failed=False)
    bar.update(failed=True)  # within 5 s of the last line: not shown in a log
    assert bar.rate_per_s() == pytest.approx(0.5) and bar.eta_s() == pytest.approx(12.0)
    assert bar.line() == ("sweep grid [########............] 4/10 done, 1 failed, 2 skipped  "
                          "0.5/s  elapsed 0:00:04  ETA 0:00:12  dashboard "
                          "http://127.0.0.1:8787/status")
    assert len(lines) == 1 and lines[0][1]  # a new line each time in a log
    for _ in range(6):
        bar.update(failed=False)
    assert lines[-1][0].startswith("sweep grid [####################] 10/10 done, 1 failed")

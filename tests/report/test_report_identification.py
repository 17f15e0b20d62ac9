"""The report shows the latency identification: its data, the fit and the result (issue 10)."""

from __future__ import annotations

import pytest

import dataclasses
import json
import re
from pathlib import Path

import numpy as np

from edtest.bench.sim import SimBench
from edtest.checks.registry import run_checks
from edtest.metrics.core import compute_metrics
from edtest.plan import load_plan
from edtest.report.folder import write_run_folder
from edtest.report.formatting import fmt_num
from edtest.run.runner import run_test

REPO = Path(__file__).resolve().parents[2]


def _folder(tmp_path: Path, latency: str) -> Path:
    plan = load_plan(REPO / "testplans" / "ccbc_bus_quick.yaml")
    setup = plan.to_setup()
    setup = dataclasses.replace(
        setup, control=dataclasses.replace(setup.control, latency=latency, identify_s=120.0,
                                           speed_latency_s=0.05, torque_latency_s=0.06),
        termination=dataclasses.replace(setup.termination, max_time_s=60.0))
    with SimBench(setup) as bench:
        record = run_test(setup, bench, meta=plan.meta())
    metrics = compute_metrics(record)
    return write_run_folder(record, metrics, run_checks(plan, record, metrics),
                            plan_path=plan.path, out_root=tmp_path / latency, pdf=False)


@pytest.mark.slow
def test_the_identification_figure_shows_data_fit_and_result(tmp_path: Path) -> None:
    folder = _folder(tmp_path, "identify")
    assert (folder / "figures" / "latency_identification.svg").is_file()
    metrics = json.loads((folder / "summary.json").read_text())["metrics"]
    html = (folder / "report.html").read_text(encoding="utf-8")
    caption = html[html.index("Latency identification"):]
    for path in ("speed", "torque"):
        latency_ms = 1e3 * metrics[f"identified_{path}_latency_s"]["value"]
        found = re.search(rf"{path} path: latency L = ([0-9.]+) ms", caption)
        assert found, caption[:2000]
        assert found.group(1) == fmt_num(latency_ms, 3)
        assert 20.0 < latency_ms < 150.0  # the realistic plant: tens of milliseconds


@pytest.mark.slow
def test_no_identification_figure_when_the_latencies_are_given(tmp_path: Path) -> None:
    folder = _folder(tmp_path, "given")
    assert not (folder / "figures" / "latency_identification.svg").exists()
    assert "Latency identification" not in (folder / "report.html").read_text(encoding="utf-8")


def test_the_excerpt_is_the_liveliest_stretch_of_the_excitation() -> None:
    from edtest.run.identify import excerpt
    from edtest.signals import COL_CMD_SPEED_RPM, COL_TIME_S, N_CHANNELS

    rows = np.zeros((3000, N_CHANNELS))
    rows[:, COL_TIME_S] = np.arange(3000) * 0.01
    rows[2000:2400, COL_CMD_SPEED_RPM] = np.linspace(0.0, 800.0, 400)  # the only movement
    part = excerpt(rows, 0.01, length_s=5.0)
    assert len(part["time_s"]) == 500
    assert part["time_s"][0] <= 20.0 and part["time_s"][-1] >= 24.0

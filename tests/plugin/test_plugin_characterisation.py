"""The shipped characterisation plan through the plugin on the simulated bench (the done-when
command), with its run folder: the measured map CSV, the curves, summary.json's metrics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import edtest.bench.sim
import edtest.characterise.run
import edtest.plan
import edtest.report.characterisation

PLAN = Path(__file__).resolve().parents[2] / "testplans" / "bus_eds_map.yaml"


@pytest.mark.slow
def test_bus_eds_map_passes_on_sim_and_writes_its_run_folder(pytester: pytest.Pytester) -> None:
    result = pytester.runpytest_inprocess("-p", "no:hypothesispytest", "--testplan", str(PLAN),
                                          "--bench", "sim", "--report-dir", "out", "--no-pdf")
    assert result.ret == 0, result.stdout.str()
    result.assert_outcomes(passed=5)
    result.stdout.fnmatch_lines([
        "bus_eds_map: * on bench sim",
        "  stop: characterisation completed at t = * s; bench time * s, wall * s",
        "  points: 189 measured, 0 not settled, 7 skipped",
        "  high-efficiency zone * % (motoring * %, generating * %; declared map * %), peak "
        "efficiency * % at * rpm *",
        # the realistic plant's EDS is not its declared map (tests/characterise/test_realistic.py)
        "  continuous power * kW; measured vs declared map: mean 0.*, largest * efficiency points",
        "  checks: 5 passed, 0 failed",
    ])
    (folder,) = (pytester.path / "out").glob("bus_eds_map-*")
    for name in ("efficiency_map.csv", "efficiency_map_614V.csv", "points.csv", "skipped.csv",
                 "external.csv", "continuous.csv", "signals.parquet", "plan.yaml", "report.html",
                 "figures/char_map.svg", "figures/char_curves.svg",
                 "figures/char_continuous.svg"):
        assert (folder / name).is_file(), name
    summary = json.loads((folder / "summary.json").read_text())
    metrics = {k: v["value"] for k, v in summary["metrics"].items()}
    assert 0.0 < metrics["high_efficiency_zone_pct"] <= 100.0
    # the 14 x 14 grid's zone against the same integral over the map the bench simulates
    assert abs(metrics["high_efficiency_zone_pct"] - metrics["declared_map_zone_pct"]) < 0.5
    assert 90.0 < metrics["peak_efficiency_pct"] < 100.0
    assert 120.0 <= metrics["continuous_power_kw"] <= 250.0
    assert summary["verdict"] == "PASS"
    curve = {(e["speed_rpm"], e["quadrant"]): e for e in summary["characterisation"]["external"]}
    # the 250 kW envelope at the air gap, less the realistic EDS's no-load drag (friction,
    # windage, iron loss: a few N*m at 2000 rpm) at the flange
    assert 245.0 < curve[(2000.0, "motoring")]["mech_power_kw"] < 250.0
    assert len(summary["characterisation"]["points"]) == 189
    assert summary["identity"]["plan_sha256"] == edtest.plan.load_plan(PLAN).sha256
    head = (folder / "efficiency_map.csv").read_text().splitlines()[:6]
    assert any(line.startswith("# edtest-characterisation: plan=bus_eds_map plan_sha256=")
               for line in head)

"""The comparison report (paper Table 3 shape): values, best marks, files, safe labels."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from report_synth import synthetic_metrics, synthetic_record, synthetic_results

from edtest.metrics import Metric
from edtest.params import EdsParams, TestSetup, Termination
from edtest.report import write_comparison
from edtest.report.compare import entry_figures, table3


def _entry(label: str, mass_kg: float, kwh: float, t90_ms: float | None):
    setup = TestSetup(eds=EdsParams(name=f"EDS {label}", mass_kg=mass_kg),
                      termination=Termination(max_cycles=1))
    record = synthetic_record(1, 0.5, setup=setup, meta={"plan_name": f"compare_eds-{label}"})
    metrics = dict(synthetic_metrics())
    metrics["consumption_kwh_per_100km"] = Metric(kwh, "kWh/100 km", "DC side")
    if t90_ms is None:
        del metrics["torque_t90_ms"]
    else:
        metrics["torque_t90_ms"] = Metric(t90_ms, "ms", "torque step t90")
    return label, record, metrics, synthetic_results()


@pytest.fixture(scope="module")
def entries():
    return [_entry("A", 200.0, 85.2, 50.0), _entry("<script>B</script>", 211.9, 87.5, 65.0),
            _entry("C", 238.1, 89.0, None)]


def test_table3_values_and_best_marks(entries) -> None:
    figs = [entry_figures(label, rec, m) for label, rec, m, _ in entries]
    rows, info = table3(figs)
    by_key = {r["key"]: r for r in rows}
    density = by_key["torque_density_nm_per_kg"]["cells"]
    assert [c["text"] for c in density] == ["12.50", "11.80", "10.50"]  # 2500 N*m / mass
    assert [c["best"] for c in density] == [True, False, False]
    energy = by_key["consumption_kwh_per_100km"]["cells"]
    assert [c["text"] for c in energy] == ["85.2", "87.5", "89.0"]
    assert [c["best"] for c in energy] == [True, False, False]  # lower is better
    t90 = by_key["torque_t90_ms"]["cells"]
    assert [c["text"] for c in t90] == ["50", "65", "not measured"]
    assert [c["best"] for c in t90] == [True, False, False]
    # the three synthetic runs are the same drive cycle through the same 92 % EDS: a tie, all
    # marked; the best cell's efficiency is below 92 % by the 800 W auxiliary draw
    eff = by_key["peak_efficiency_pct"]["cells"]
    assert all(c["best"] for c in eff)
    assert 80.0 < eff[0]["value"] < 92.0
    assert {r["key"] for r in info} >= {"peak_torque_nm", "mass_kg", "cycles_completed"}


@pytest.mark.slow
def test_comparison_folder(entries, tmp_path: Path) -> None:
    plan = tmp_path / "compare_eds.yaml"
    plan.write_bytes(b"title: three systems\nsystems: [A, B, C]\n")
    folder = write_comparison(entries, out_root=tmp_path / "out", plan_path=plan,
                              plan_text=None, pdf=True)
    assert folder.name == "compare_eds-compare-20250102-030405"
    assert (folder / "plan.yaml").read_bytes() == plan.read_bytes()
    for name in ("comparison.html", "comparison.pdf", "comparison.json",
                 "figures/comparison_bars.svg", "figures/comparison_soc.svg"):
        assert (folder / name).is_file(), name
    html = (folder / "comparison.html").read_text(encoding="utf-8")
    assert "&lt;script&gt;B&lt;/script&gt;" in html and "<script" not in html.lower()
    assert "in the form of the paper's Table 3" in html
    # efficiency tie (3), map tie (3), density, t90, energy, and the one in the legend below
    assert html.count("★") == 3 + 3 + 1 + 1 + 1 + 1
    for svg in (folder / "figures").glob("*.svg"):
        assert "<script" not in svg.read_text(encoding="utf-8").lower()
    doc = json.loads((folder / "comparison.json").read_text(encoding="utf-8"))
    assert doc["entries"] == ["A", "<script>B</script>", "C"]
    assert doc["table"]["torque_density_nm_per_kg"]["best"] == ["A"]
    assert doc["table"]["torque_t90_ms"]["values"]["C"] is None  # not measured -> null
    assert doc["table"]["consumption_kwh_per_100km"]["values"]["<script>B</script>"] == 87.5
    assert doc["report"]["pdf_pages"] >= 2


@pytest.mark.slow
def test_unlike_entries_are_flagged(entries, tmp_path: Path) -> None:
    label, rec, m, res = entries[2]
    other = dataclasses.replace(rec, setup=dataclasses.replace(rec.setup, cycle="C-WTVC"))
    folder = write_comparison([entries[0], (label, other, m, res)], out_root=tmp_path,
                              name="unlike", pdf=False)
    html = (folder / "comparison.html").read_text(encoding="utf-8")
    assert "Not like-for-like: C: cycle C-WTVC differs from CCBC" in html

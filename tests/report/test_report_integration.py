"""The report on the real pipeline: plan -> SimBench -> runner -> metrics -> checks -> folder.

Uses the quick CCBC plan (one cycle with the torque step) and the Table 3 comparison plan cut to
one cycle per system, so that the whole chain runs in seconds.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from report_synth import assert_as_stored

from edtest.bench.sim import SimBench
from edtest.checks.registry import run_checks
from edtest.metrics.core import compute_metrics
from edtest.plan import load_plan
from edtest.report.formatting import fmt_num
from edtest.report import write_comparison, write_run_folder
from edtest.run.runner import run_test

REPO = Path(__file__).resolve().parents[2]


def _run(plan, system=None, max_cycles=None):
    setup = plan.to_setup(system)
    if max_cycles is not None:
        setup = dataclasses.replace(setup, termination=dataclasses.replace(
            setup.termination, max_cycles=max_cycles))
    with SimBench(setup) as bench:
        record = run_test(setup, bench, meta=plan.meta(system))
    metrics = compute_metrics(record)
    return record, metrics, run_checks(plan, record, metrics)


@pytest.mark.slow
def test_quick_plan_report(tmp_path: Path) -> None:
    from asammdf import MDF

    plan = load_plan(REPO / "testplans" / "ccbc_bus_quick.yaml")
    record, metrics, results = _run(plan)
    folder = write_run_folder(record, metrics, results, plan_path=plan.path,
                              plan_text=plan.text, out_root=tmp_path)
    assert folder.name.startswith(plan.name + "-")
    assert (folder / "plan.yaml").read_bytes() == plan.path.read_bytes()
    doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    assert doc["identity"]["plan_sha256"] == plan.sha256
    assert doc["identity"]["cycle_name"] == "CCBC"
    assert doc["stop"]["code"] == record.stop.code.name == "MAX_CYCLES"
    assert set(doc["metrics"]) == set(metrics)
    assert doc["metrics"]["consumption_kwh_per_100km"]["unit"] == "kWh/100 km"
    assert [c["name"] for c in doc["checks"]] == [r.name for r in results]
    expected = "PASS" if all(r.passed for r in results) else "FAIL"
    assert doc["verdict"] == expected
    assert "torque_step.svg" in {p.name for p in (folder / "figures").iterdir()}
    with MDF(folder / "signals.mf4") as mdf:
        sig = mdf.get("meas_speed_kmh")
        assert len(sig.samples) == record.n_steps
        assert_as_stored(sig.samples, record["meas_speed_kmh"], "meas_speed_kmh")
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert plan.title in html
    assert f">{fmt_num(metrics['consumption_kwh_per_100km'].value)}<" in html  # 4 significant digits
    if shutil.which("pdftotext"):
        text = subprocess.run(["pdftotext", str(folder / "report.pdf"), "-"], check=True,
                              capture_output=True, text=True).stdout
        pages = doc["report"]["pdf_pages"]
        assert f"Page 1 of {pages}" in text and plan.title in text
        assert f"Overall verdict: {expected}" in " ".join(text.split())


@pytest.mark.slow
def test_compare_plan_report(tmp_path: Path) -> None:
    plan = load_plan(REPO / "testplans" / "compare_eds.yaml")
    entries = []
    for name in plan.system_names:
        record, metrics, results = _run(plan, name, max_cycles=1)
        entries.append((name, record, metrics, results))
    folder = write_comparison(entries, out_root=tmp_path, plan_path=plan.path,
                              plan_text=plan.text, pdf=False)
    doc = json.loads((folder / "comparison.json").read_text(encoding="utf-8"))
    table = doc["table"]
    density = table["torque_density_nm_per_kg"]["values"]
    # 2500 N*m over 200.0, 211.9 and 238.1 kg: Table 3's 12.5, 11.8, 10.5 N*m/kg
    assert density["A"] == pytest.approx(12.5, abs=0.01)
    assert density["B"] == pytest.approx(11.8, abs=0.01)
    assert density["C"] == pytest.approx(10.5, abs=0.01)
    t90 = table["torque_t90_ms"]["values"]
    assert t90["A"] < t90["B"] < t90["C"]  # the systems' t90 settings are 50, 65, 80 ms
    assert table["torque_t90_ms"]["best"] == ["A"]
    assert table["torque_density_nm_per_kg"]["best"] == ["A"]
    for key in ("peak_efficiency_pct", "consumption_kwh_per_100km"):
        values = table[key]["values"]
        assert all(v is not None and v > 0 for v in values.values()), key

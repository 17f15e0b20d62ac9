"""The run folder: its files, summary.json, the plan copy, the CAN log, safe text, the PDF."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from conftest import HOSTILE_PLAN
from report_synth import synthetic_metrics, synthetic_record, synthetic_results

from edtest.report import write_run_folder
from edtest.record import StopCode, StopReason

EXPECTED_FIGURES = {"cycles.svg", "cycle_overlay.svg", "speed_zoom.svg", "torque.svg",
                    "battery.svg", "temperatures.svg", "efficiency_map.svg"}
#: A one-cycle run has no per-cycle trend figure.
ONE_CYCLE_FIGURES = EXPECTED_FIGURES - {"cycles.svg"}


@pytest.mark.slow
def test_folder_layout(hostile_folder: Path) -> None:
    assert hostile_folder.parent.name == "out"
    assert hostile_folder.name == "hostile-20250102-030405"  # <plan>-<run start, UTC>
    names = {p.name for p in hostile_folder.iterdir()}
    assert {"report.html", "report.pdf", "signals.mf4", "signals.parquet", "summary.json",
            "plan.yaml", "figures", "bench_can.asc"} <= names
    assert {p.name for p in (hostile_folder / "figures").glob("*.svg")} == EXPECTED_FIGURES


@pytest.mark.slow
def test_plan_copy_is_byte_identical(hostile_folder: Path) -> None:
    assert (hostile_folder / "plan.yaml").read_bytes() == HOSTILE_PLAN.encode("utf-8")


@pytest.mark.slow
def test_summary_is_complete(hostile_folder: Path) -> None:
    doc = json.loads((hostile_folder / "summary.json").read_text(encoding="utf-8"))
    assert doc["schema"] == "edtest.summary/1"
    assert doc["verdict"] == "FAIL"  # speed_band fails in the synthetic results
    metrics = synthetic_metrics()
    assert set(doc["metrics"]) == set(metrics)
    for key, m in metrics.items():
        assert doc["metrics"][key] == {"value": m.value, "unit": m.unit,
                                       "description": m.description}
    checks = {c["name"]: c for c in doc["checks"]}
    assert checks["energy_consumption"]["measured"] == 118.23
    assert checks["energy_consumption"]["limit"] == "<= 130.0"
    assert checks["energy_consumption"]["unit"] == "kWh/100 km"
    assert checks["speed_band"]["verdict"] == "FAIL"
    assert doc["stop"]["code"] == "MAX_CYCLES"
    assert doc["stop"]["aborted"] is False
    # the data files' storage: float32 on the shipped DBC's grid (a record that does not say)
    assert doc["recording"]["full_precision"] is False
    assert doc["recording"]["storage_grid"]["meas_speed_rpm"] == 0.0625
    assert "soc" not in doc["recording"]["storage_grid"]
    assert doc["identity"]["title"] == "<script>alert(1)</script>"
    assert doc["identity"]["cycle_name"] == "CCBC"
    # the set-up as a nested dict, SI values as the run used them
    assert doc["setup"]["vehicle"]["curb_mass_kg"] == 12000.0
    assert doc["setup"]["battery"]["ocv_soc"][0] == 0.0
    assert doc["setup"]["termination"]["max_cycles"] == 2
    # Table 2 rows, deviation in percentage points
    assert [r["deviation_pp"] for r in doc["road_test"]] == [-0.5, -0.6, -0.7, 0.4]
    # loop timing in ms, CAN log listed
    assert doc["timing"]["p99_ms"] == pytest.approx(0.85)
    assert doc["can_log"]["name"] == "bench_can.asc"
    files = {f["name"]: f for f in doc["files"]}
    assert {"report.html", "report.pdf", "signals.mf4", "signals.parquet", "plan.yaml",
            "bench_can.asc"} <= set(files)
    assert files["signals.mf4"]["bytes"] == (hostile_folder / "signals.mf4").stat().st_size
    assert len(files["signals.mf4"]["sha256"]) == 64
    # the time of each step of writing the folder, and when each data file was done
    timing, writer = doc["report"]["timing_s"], doc["report"]["data_files"]
    assert {"reduce", "figures", "interactive", "data_files_wait", "html", "pdf"} <= set(timing)
    assert writer["mode"] in ("process", "thread")
    # started by write_run_folder here: done before the HTML (which shows their hashes)
    assert 0 < writer["signals.parquet_done"] <= timing["total"] - timing["html"] - timing["pdf"]
    assert 0 < writer["signals.mf4_done"] <= timing["total"] - timing["html"] - timing["pdf"]


@pytest.mark.slow
def test_plan_text_is_escaped_everywhere(hostile_folder: Path) -> None:
    html = (hostile_folder / "report.html").read_text(encoding="utf-8")
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "&lt;/pre&gt;&lt;script&gt;alert(3)&lt;/script&gt;" in html  # in the plan appendix
    assert "Lab &lt;b&gt;3&lt;/b&gt; &amp; Co" in html
    # the only scripts are the report's own: plotly.js once, then the interactive figures
    scripts = re.findall(r"<script[^>]*>(.*?)</script>", html, flags=re.S | re.I)
    assert len(scripts) == 2 and html.lower().count("<script") == 2
    assert "alert(" not in scripts[1] and "edtestPlot(" in scripts[1]
    assert "<img src=x" not in html
    for svg in (hostile_folder / "figures").glob("*.svg"):
        assert "<script" not in svg.read_text(encoding="utf-8").lower()


@pytest.mark.slow
def test_html_has_the_sections_a_reader_needs(hostile_folder: Path) -> None:
    html = (hostile_folder / "report.html").read_text(encoding="utf-8")
    for text in ("Overall verdict", "FAIL", "Stop reason", "cycle count reached: 2 cycles",
                 "Plan SHA-256", "in the form of the paper's Table 1",
                 "Curb mass", "m<sub>a</sub>", "12000", "Regeneration rule", "physical",
                 "Controller latency estimate", "80", "Road-test comparison",
                 "Low Speed, High Torque", "92.5", "93.0", "-0.5", "kWh/100 km",
                 "DC side", "SAE J2951", "0.85", "bench_can.asc", "signals.mf4"):
        assert text in html, text
    assert html.count("<figure") == len(EXPECTED_FIGURES)
    assert html.count("<figcaption>") == len(EXPECTED_FIGURES)


@pytest.mark.slow
def test_stylesheet_is_print_ready(hostile_folder: Path) -> None:
    html = (hostile_folder / "report.html").read_text(encoding="utf-8")
    assert "size: A4" in html
    assert 'content: "Page " counter(page) " of " counter(pages)' in html
    assert "thead { display: table-header-group; }" in html
    assert "page-break-inside: avoid" in html and "break-inside: avoid" in html


def _pdf_text(pdf: Path) -> str | None:
    """The PDF's text with form feeds between pages (pdftotext), or None without poppler."""
    if shutil.which("pdftotext") is None:
        return None
    return subprocess.run(["pdftotext", "-layout", str(pdf), "-"], check=True,
                          capture_output=True, text=True).stdout


@pytest.mark.slow
def test_pdf_text_and_page_count(hostile_folder: Path) -> None:
    doc = json.loads((hostile_folder / "summary.json").read_text(encoding="utf-8"))
    pages = doc["report"]["pdf_pages"]
    assert 8 <= pages <= 24
    text = _pdf_text(hostile_folder / "report.pdf")
    if text is None:  # no poppler: count the pages by rendering the HTML again with WeasyPrint
        from weasyprint import HTML

        document = HTML(filename=str(hostile_folder / "report.html")).render()
        assert len(document.pages) == pages
        pytest.skip("pdftotext not installed: page count checked with WeasyPrint, text not")
    page_texts = text.split("\f")
    assert len([p for p in page_texts if p.strip()]) == pages
    first = page_texts[0]
    assert "Electric drive system bench test report" in first
    assert "<script>alert(1)</script>" in first  # the title, printed as text
    assert "Overall verdict:" in first and "FAIL" in first
    assert "Stop reason:" in first
    assert "Page 1 of " + str(pages) in first
    assert f"Page {pages} of {pages}" in page_texts[pages - 1]
    assert "Appendix: the plan as run" in text
    assert re.search(r"Curb mass\s+m\s?a\s+12000\s+kg", text)


@pytest.mark.slow
def test_aborted_run_says_why(tmp_path: Path) -> None:
    stop = StopReason(StopCode.LIMIT_CURRENT, "over-current limit: 702.4 A > 650.0 A at "
                      "t = 812.31 s", 812.31, 0)
    record = synthetic_record(1, 0.5, stop=stop, meta={"plan_name": "abort"})
    folder = write_run_folder(record, synthetic_metrics(), synthetic_results()[:1],
                              plan_path=None, plan_text="title: abort\n", out_root=tmp_path,
                              pdf=False)
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "ABORTED" in html
    assert "over-current limit: 702.4 A &gt; 650.0 A at t = 812.31 s" in html
    doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    assert doc["verdict"] == "ABORTED"
    assert doc["stop"]["code"] == "LIMIT_CURRENT" and doc["stop"]["aborted"] is True
    assert not (folder / "report.pdf").exists()
    assert (folder / "plan.yaml").read_bytes() == b"title: abort\n"


@pytest.mark.slow
def test_optional_figures_appear_only_with_their_data(tmp_path: Path) -> None:
    record = synthetic_record(1, 0.1, meta={"plan_name": "extras"})
    baseline = synthetic_record(1, 0.1, speed_lag_steps=8)
    record.extras["baseline_none"] = baseline
    record.extras["torque_step"] = {"time_s": [0.0, 0.01, 0.02, 0.03],
                                    "cmd_torque_nm": [0.0, 1000.0, 1000.0, 1000.0],
                                    "meas_torque_nm": [0.0, 200.0, 700.0, 950.0]}
    folder = write_run_folder(record, synthetic_metrics(), [], plan_path=None, plan_text=None,
                              out_root=tmp_path, pdf=False)
    figs = {p.name for p in (folder / "figures").glob("*.svg")}
    assert figs == ONE_CYCLE_FIGURES | {"preview_vs_none.svg", "torque_step.svg"}
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "Preview control against no preview" in html
    assert "NO CHECKS" in html  # no checks: nothing verified, not a PASS
    assert not (folder / "plan.yaml").exists()


@pytest.mark.slow
def test_generated_names_never_collide(tmp_path: Path) -> None:
    record = synthetic_record(1, 1.0, meta={"plan_name": "a plan/with:odd chars"})
    a = write_run_folder(record, {}, [], plan_path=None, out_root=tmp_path, pdf=False)
    b = write_run_folder(record, {}, [], plan_path=None, out_root=tmp_path, pdf=False)
    assert a.name == "a_plan_with_odd_chars-20250102-030405"
    assert b.name == a.name + "-2"


@pytest.mark.slow
def test_a_run_stopped_before_its_first_sample_still_gets_a_report(tmp_path: Path) -> None:
    stop = StopReason(StopCode.FAULT, "device fault: EDS fault bit 3 during the torque step",
                      0.0, 0)
    record = synthetic_record(1, 0.5, stop=stop, meta={"plan_name": "empty"})
    record.data = record.data[:0]
    record.cycles_completed = 0
    folder = write_run_folder(record, {}, [], plan_path=None, plan_text="x: 1\n",
                              out_root=tmp_path, pdf=False)
    doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    assert doc["verdict"] == "ABORTED" and doc["identity"]["n_steps"] == 0
    from asammdf import MDF

    with MDF(folder / "signals.mf4") as mdf:
        assert len(mdf.get("soc").samples) == 0

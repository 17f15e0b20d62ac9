"""The report as a reader sees it: report.html in headless Chromium, report.pdf page by page.

Chromium (Debian ``chromium``) and poppler-utils (``pdftoppm``, ``pdftotext``) are installed by
``.ci/run``; without them these tests are skipped with the reason.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest
from layout_probe import browser_layout, chromium, pdf_pages
from report_synth import synthetic_metrics, synthetic_record, synthetic_results

from edtest.report import write_run_folder
from edtest.vectors import STATUS_CURRENT_LIMITED

#: CI installs both (.ci/run) and sets this: there a missing tool is a failure, not a skip.
REQUIRED = os.environ.get("EDTEST_REQUIRE_BROWSER") == "1"
needs_chromium = pytest.mark.skipif(chromium() is None and not REQUIRED,
                                    reason="chromium not installed")
needs_poppler = pytest.mark.skipif(shutil.which("pdftoppm") is None and not REQUIRED,
                                   reason="pdftoppm (poppler-utils) not installed")


@pytest.fixture(scope="module")
def depletion_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A six-cycle run that stops inside its seventh, with limited stretches and a baseline."""
    from edtest.record import StopCode, StopReason
    from edtest.signals import COL_CYCLE_INDEX, COL_STATUS_BITS

    record = synthetic_record(7, 0.1, meta={"plan_name": "depletion",
                                            "zoom_window_s": [100.0, 400.0]})
    d = record.data
    cut = int((d[:, COL_CYCLE_INDEX] < 6).sum()) + 500  # 50 s into cycle 7
    record.data = d[:cut]
    record.cycles_completed = 6
    record.stop = StopReason(StopCode.SOC_THRESHOLD, "SOC threshold reached: SOC 20.00 % <= "
                             "20.00 %", float(record.data[-1, 0]), 6)
    record.data[1500:1620, COL_STATUS_BITS] = STATUS_CURRENT_LIMITED  # 12 s at 150 s
    record.extras["baseline_none"] = synthetic_record(1, 0.1, speed_lag_steps=8)
    root = tmp_path_factory.mktemp("depletion")
    return write_run_folder(record, synthetic_metrics(), synthetic_results(), plan_path=None,
                            plan_text="title: depletion\n", out_root=root)


@pytest.mark.slow
@needs_chromium
@pytest.mark.parametrize("width_px", [1280, 820])
def test_html_layout_in_chromium(depletion_folder: Path, width_px: int) -> None:
    probe = browser_layout(depletion_folder, width_px)
    assert probe["errors"] == []
    assert probe["scrollWidth"] <= probe["viewport"], "the page scrolls sideways"
    figures = (depletion_folder / "report.html").read_text(encoding="utf-8").count("<figure ")
    assert len(probe["images"]) == figures == 8  # every figure, the preview comparison too
    assert all(i["ok"] for i in probe["images"]), probe["images"]  # each one loaded
    assert all(i["right"] <= probe["bodyRight"] + 1 for i in probe["images"])
    assert probe["tables"] and all(t["right"] <= probe["bodyRight"] + 1 and t["overflow"] <= 1
                                   for t in probe["tables"]), probe["tables"]
    names = {f["name"]: f["lines"] for f in probe["filenames"]}
    assert "signals.parquet" in names and "figures/cycle_overlay.svg" in names
    assert all(lines == 1 for lines in names.values()), names  # no name broken mid-word
    plots = {p["id"]: p for p in probe["plots"]}
    assert set(plots) == {"iv-cycles", "iv-window", "iv-run"}
    assert all(p["drawn"] and p["height"] > 300 for p in plots.values()), plots


def _forced_break_after(pages: list, k: int) -> bool:
    """Page k+1 starts a section that begins on a new page (or page k is the last)."""
    starts = ("1 Test set-up", "Appendix: the plan as run")
    return k + 1 == len(pages) or bool(pages[k + 1].lines) and pages[k + 1].lines[0].strip(
    ).startswith(starts)


@pytest.mark.slow
@needs_poppler
def test_pdf_pages_are_neither_empty_nor_half_empty(depletion_folder: Path) -> None:
    pages = pdf_pages(depletion_folder / "report.pdf")
    assert len(pages) >= 8
    for k, page in enumerate(pages):
        assert page.ink_share > 0.03 and len(page.lines) >= 3, (
            f"page {page.number} is (nearly) empty: {page.lines}")
        if k + 1 < len(pages):
            assert len(page.lines) >= 5, f"page {page.number} holds a few lines only"
        figures = any(ln.lstrip().startswith("Figure ") for ln in page.lines)
        if not figures and not _forced_break_after(pages, k):  # a figure is never split
            assert page.ink_end > 0.6, (
                f"page {page.number} ends at {page.ink_end:.0%} of its height, "
                f"with no section break after it: {page.lines[-3:]}")


@pytest.mark.slow
@needs_poppler
def test_no_page_holds_a_lone_leftover_table_row(depletion_folder: Path) -> None:
    pages = pdf_pages(depletion_folder / "report.pdf")
    for k, page in enumerate(pages):
        if page.ink_end < 0.25:  # a short page: only before a new section or at the end
            assert _forced_break_after(pages, k), f"page {page.number}: {page.lines}"
    html = (depletion_folder / "report.html").read_text(encoding="utf-8")
    assert '<tbody class="keep">' in html  # a long table's last rows are kept together


@pytest.mark.slow
def test_html_holds_plotly_once_and_no_network_reference(depletion_folder: Path) -> None:
    html = (depletion_folder / "report.html").read_text(encoding="utf-8")
    assert len(re.findall(r"plotly\.js v\d", html)) == 1  # inlined once, not per figure
    assert html.count('class="iv"') == 3 and html.count('edtestPlot("iv-') == 3
    assert not re.search(r"<script[^>]+src=", html)  # nothing to fetch: opens without a server
    figures = html.rsplit("<script>", 1)[1]  # the figures' data: nothing to load from anywhere
    assert "edtestPlot(" in figures and "http" not in figures
    assert "@media print { .interactive { display: none; } }" in html

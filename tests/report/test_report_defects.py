"""One regression test per defect a reader found in the main job's report (issue 13).

Each test looks where the defect was visible: the figure's artists, its caption, the HTML text.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from report_synth import REPO, synthetic_metrics, synthetic_record, synthetic_results

import edtest
from edtest.report import plotstyle as ps
from edtest.report.cyclestats import cycle_stats, limited_spans
from edtest.report.figures import RunPlots
from edtest.report.figures_more import SHARE_AREAS, SHARE_FILLS
from edtest.signals import COL_CYCLE_TIME_S, COL_MEAS_TORQUE_NM, COL_STATUS_BITS, COL_TIME_S
from edtest.vectors import STATUS_CURRENT_LIMITED


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory):
    """A 3-cycle run, zoom window [100, 160] s, a current-limited stretch of 8 s in cycle 1
    in which the torque misses the demand by 400 N·m, a baseline without preview; its figures
    drawn with the layout check on."""
    record = synthetic_record(3, 0.1, meta={"zoom_window_s": [100.0, 160.0]})
    d = record.data
    sel = (d[:, COL_TIME_S] >= 120.0) & (d[:, COL_TIME_S] < 128.0)
    d[sel, COL_STATUS_BITS] = STATUS_CURRENT_LIMITED
    d[sel, COL_MEAS_TORQUE_NM] += 400.0
    record.extras["baseline_none"] = synthetic_record(1, 0.1, speed_lag_steps=8)
    folder = tmp_path_factory.mktemp("defects")
    ps.CHECK_LAYOUT = True
    try:
        plots = RunPlots(record, folder, synthetic_results())
        specs = plots.all()
        problems = dict(ps.LAYOUT_PROBLEMS)
    finally:
        ps.CHECK_LAYOUT = False
        ps.LAYOUT_PROBLEMS.clear()
    return record, plots, {Path(s.file).name: s for s in specs}, problems


@pytest.mark.slow
def test_a_depletion_run_is_shown_cycle_by_cycle_not_as_one_block(run) -> None:
    record, plots, specs, _ = run
    assert "speed_run.svg" not in specs  # the whole-run speed trace is gone
    assert {"cycles.svg", "cycle_overlay.svg"} <= set(specs)
    st = plots.stats
    assert list(st.number) == [1, 2, 3] and st.complete.all()
    # per-cycle values from the samples of each cycle, by hand for cycle 2
    d = record.data[st.start[1]:st.stop[1]]
    err = d[:, 10] - d[:, 3]  # meas_speed_kmh - demand_speed_kmh
    assert st.speed_rms_kmh[1] == pytest.approx(np.sqrt(np.mean(err ** 2)), rel=1e-12)
    assert st.soc_end_pct[1] == pytest.approx(d[-1, 15] * 100.0)
    # the overlay is on the cycle's own time axis
    assert "Cycles 1, 2 and 3 on the cycle's own time axis" in specs["cycle_overlay.svg"].caption
    assert np.all(record.data[:, COL_CYCLE_TIME_S] <= st.duration_s[0] + 1e-9)


@pytest.mark.slow
def test_the_plans_zoom_window_reaches_the_zoomed_figures(run) -> None:
    record, plots, specs, _ = run
    assert [(w.t0_s, w.t1_s) for w in plots.windows] == [
        (pytest.approx(100.0), pytest.approx(160.0)),
        (pytest.approx(100.0 + 2 * plots.stats.duration_s[0]),
         pytest.approx(160.0 + 2 * plots.stats.duration_s[0]))]
    assert "ycle time 100–160 s (the plan's report.zoom_window_s)" in specs["speed_zoom.svg"].caption
    from edtest.plan import load_plan

    assert load_plan(REPO / "testplans" / "ccbc_bus.yaml").meta()["zoom_window_s"] == [0.0, 300.0]


@pytest.mark.slow
def test_limited_stretches_are_shaded_named_and_the_torque_error_explained(run) -> None:
    record, plots, specs, _ = run
    spans = limited_spans(record, slice(None), record.data[:, COL_TIME_S])
    assert [(s.name, round(s.t0_s, 1), round(s.t1_s, 1)) for s in spans] == [
        ("battery simulator at its current limit", 120.0, 128.0)]
    caption = specs["torque.svg"].caption
    assert "shaded: battery simulator at its current limit: 1 stretch, 8.0 s in all" in caption
    note = plots.stats.torque_note
    assert note["limited_max_nm"] > 400.0 - 1e-6 and note["limited_s"] == pytest.approx(8.0)
    assert "misses the demand by up to" in caption and "torque_max_error_nm" in caption


@pytest.mark.slow
def test_no_figure_has_text_outside_it_a_legend_over_data_or_a_trace_off_its_axis(run) -> None:
    _, _, specs, problems = run
    assert set(problems) == set(specs)  # every figure was checked
    assert problems == {name: [] for name in specs}


def test_the_layout_check_sees_the_defects_it_guards_against() -> None:
    with ps.style():
        fig, axes = ps.new_figure(6.0)
        ax = axes[0, 0]
        ax.plot(np.arange(100.0), np.linspace(0, 10, 100), label="error, no preview")
        ax.plot(np.arange(100.0), np.full(100, 2.5), label="error, preview")
        ax.set_ylim(0, 5)  # the first trace runs off the top
        ax.legend(loc="center")  # and under the legend
        ax.set_xlabel("x" * 400)  # a label far wider than the figure
        problems = ps.layout_problems(fig)
    assert any("runs outside the y limits" in p for p in problems)
    assert any("legend covers line" in p for p in problems)
    assert any("outside the figure" in p for p in problems)


@pytest.mark.slow
def test_contour_labels_stay_above_the_operating_points_and_classes_differ(run) -> None:
    # the layout check above covers "label covered by markers"; the legend classes: each
    # at least twice the area and one shade darker than the one below
    assert all(b >= 2 * a for a, b in zip(SHARE_AREAS, SHARE_AREAS[1:]))
    assert len(set(SHARE_FILLS)) == len(SHARE_FILLS)
    greys = [int(f[1:3], 16) for f in SHARE_FILLS]
    assert greys == sorted(greys, reverse=True)


@pytest.fixture(scope="module")
def html(run, tmp_path_factory: pytest.TempPathFactory) -> str:
    from edtest.report import write_run_folder

    record = run[0]
    folder = write_run_folder(record, synthetic_metrics(), synthetic_results(), plan_path=None,
                              plan_text="title: t\n", out_root=tmp_path_factory.mktemp("h"),
                              pdf=False)
    return (folder / "report.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_no_absolute_path_of_the_run_machine_in_the_report(html: str) -> None:
    package = str(Path(edtest.__file__).resolve().parent)
    assert package not in html and str(REPO) not in html
    assert not re.search(r"/(home|root|tmp|work|usr)/", html.split("<script>")[0])
    assert "edtest/data/eds/" in html  # the map as shipped, relative to the package


@pytest.mark.slow
def test_symbols_are_subscripted_not_underscored(html: str) -> None:
    setup = html.split("1 Test set-up")[1].split("2 Verdicts")[0]
    text = re.sub(r"<[^>]+>", "", setup)
    assert "η_T" not in text and not re.search(r"\b[A-Za-zηδ]_[A-Za-z0-9(]", text), text
    assert "F·r·η<sub>T</sub>/i<sub>0</sub>" in setup


@pytest.mark.slow
def test_file_names_never_break_mid_word(html: str) -> None:
    css = html.split("<style>")[1].split("</style>")[0]
    rule = re.search(r"td\.filename \{([^}]*)\}", css)
    assert rule and "white-space: nowrap" in rule.group(1)
    assert not re.search(r"td\.mono[^{]*\{[^}]*break-all", css)  # only hashes break anywhere
    assert '<td class="filename">signals.parquet</td>' in html


@pytest.mark.slow
def test_one_wording_for_the_cycles_a_run_drove(tmp_path: Path) -> None:
    from edtest.record import StopCode, StopReason
    from edtest.report import write_run_folder
    from edtest.report.identity import cycles_text

    record = synthetic_record(3, 0.5)
    record.data = record.data[: int(record.data.shape[0] * 0.8)]  # stopped inside cycle 3
    record.cycles_completed = 2
    record.stop = StopReason(StopCode.SOC_THRESHOLD, "SOC threshold reached", 0.0, 2)
    into = record.data[-1, COL_CYCLE_TIME_S]
    assert cycles_text(record) == f"2 whole cycles, stopped {into:.0f} s into cycle 3"
    folder = write_run_folder(record, synthetic_metrics(), [], plan_path=None, plan_text="t: 1\n",
                              out_root=tmp_path, pdf=False)
    text = (folder / "report.html").read_text(encoding="utf-8")
    assert cycles_text(record) in text
    assert not re.search(r"\d+ cycles driven", text) and "whole cycles completed:" not in text
    assert "after 2 cycle(s)" not in text


def test_plan_comments_cite_only_files_in_the_repository() -> None:
    cited = set()
    for plan in (REPO / "testplans").rglob("*.yaml"):
        for line in plan.read_text(encoding="utf-8").splitlines():
            if "#" in line:
                cited |= set(re.findall(r"[\w./-]+\.md\b", line.split("#", 1)[1]))
    assert cited, "the plans cite no document at all"
    missing = sorted(c for c in cited if not (REPO / c).is_file() and not list(REPO.rglob(c)))
    assert missing == []

"""The live progress line: overwriting itself on a terminal, cycle count estimated from SOC."""

from __future__ import annotations

import pytest

from edtest.params import Termination, TestSetup
from edtest.progress import ProgressLine
from edtest.report.formatting import hms


class Terminal:
    """Collects what the progress line writes, as the terminal would show it."""

    def __init__(self) -> None:
        self.out: list[str] = []

    def write(self, text: str, newline: bool) -> None:
        self.out.append(text + ("\n" if newline else ""))


def test_on_a_terminal_the_line_overwrites_itself(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ProgressLine, "TTY_EVERY_S", 0.0)
    term = Terminal()
    progress = ProgressLine("bus", TestSetup(), term.write, tty=True)
    progress(0, 1.0, 1.0, 99.0)
    progress(1, 0.98, 2.0, 98.0)  # 2 % per cycle; 78 % left above 20 % -> 39 more: ~40
    progress.close()
    assert term.out[0].startswith("\redtest bus: cycle 1 of ?  SOC 100.0 %  elapsed 0:00:01")
    assert term.out[1].startswith("\redtest bus: cycle 2 of ~40  SOC 98.0 %  elapsed 0:00:02  ETA 0:01:38")
    assert all("\n" not in text for text in term.out)
    assert term.out[-1].strip() == ""  # the line is cleared at the end


def test_off_a_terminal_at_most_one_line_per_period() -> None:
    term = Terminal()
    setup = TestSetup(termination=Termination(max_cycles=3))
    progress = ProgressLine("bus", setup, term.write, tty=False)
    for k in range(5):
        progress(k % 3, 1.0 - 0.01 * k, float(k), 10.0)  # within milliseconds of each other
    progress.close()
    assert term.out == ["edtest bus: cycle 1 of 3  SOC 100.0 %  elapsed 0:00:00  ETA 0:00:10\n"]


def test_hms() -> None:
    assert hms(3725.4) == "1:02:05"
    assert hms(float("nan")) == "--:--:--"


def test_phases_after_the_cycles_end_with_their_time_and_leave_no_stale_line(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ProgressLine, "TTY_EVERY_S", 0.0)
    term = Terminal()
    progress = ProgressLine("bus", TestSetup(), term.write, tty=True)
    progress(0, 1.0, 1.0, 9.0)
    progress(40, 0.2, 18.0, 0.0)  # the last cycle: "ETA 0:00:00"
    with progress.phase("metrics", done="40 whole cycles, stopped 479 s into cycle 41, SOC 20.0 %"):
        pass
    with progress.phase("comparison cycle without preview"):
        progress(0, 1.0, 0.1, 5.0)  # the comparison run's own progress: not a new cycle line
    with progress.phase("report"):
        pass
    progress.close()
    screen = "".join(term.out)
    lines = [seg.split("\r")[-1].strip() for seg in screen.split("\n")]  # what stays on screen
    assert lines[0].startswith("edtest bus: cycles done: 40 whole cycles, stopped 479 s into "
                               "cycle 41, SOC 20.0 %, 0:00:18")
    assert lines[1].startswith("edtest bus: metrics done in ")
    assert lines[2].startswith("edtest bus: comparison cycle without preview done in ")
    assert lines[3].startswith("edtest bus: report done in ")
    assert lines[4] == ""  # nothing left on the live line
    assert "cycle 1 of" not in screen.split("cycles done")[1]  # no stray line of the extra run
    assert "edtest bus: report …" in screen  # shown while it ran


def test_phases_off_a_terminal_are_one_line_each() -> None:
    term = Terminal()
    progress = ProgressLine("bus", TestSetup(termination=Termination(max_cycles=2)), term.write,
                            tty=False)
    progress(1, 0.9, 3.0, 0.0)
    with progress.phase("report"):
        pass
    progress.close()
    assert term.out[1] == "edtest bus: cycles done: 2 driven, SOC 90.0 %, 0:00:03\n"
    assert term.out[2].startswith("edtest bus: report done in ") and len(term.out) == 3


def test_a_progress_stream_that_goes_away_does_not_stop_the_run(tmp_path) -> None:
    """`edtest run PLAN 2>&1 | head`: once the reader is gone, writing the progress fails; the
    run (on a real bench: the test) goes on to its end, unshown."""
    from pathlib import Path

    from edtest.session_run import run_plan_file

    class ClosedPipe:
        writes = 0

        def isatty(self) -> bool:
            return False

        def write(self, text: str) -> int:
            ClosedPipe.writes += 1
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self) -> None:
            pass

    plan = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"
    outcome = run_plan_file(plan, report_dir=None, progress_stream=ClosedPipe())
    (run,) = outcome.runs
    assert run.error is None and run.record is not None
    assert run.record.stop.code.name == "MAX_CYCLES"
    assert ClosedPipe.writes == 1  # tried once, then left alone

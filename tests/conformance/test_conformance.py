"""The conformance test (docs/can.md F1-F5, D1-D9) in real time on python-can's virtual interface:
the shipped emulator through the pytest items (what CI runs), the second device set written from
the specification, and a device that breaks clauses, named with them.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from edtest.bench.profile import load_profile
from edtest.cli import main
from edtest.conformance import conformance_of_spec

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from spec_devices import SpecDevices


def _only_jitter_not_judged(report) -> None:
    """Clauses the host could not judge: only the jitter, and only with the host's lateness named."""
    for r in report.not_judged():
        assert (r.clause == "F2" and r.title == "jitter" and "host overloaded" in r.measured) or (
            r.clause.startswith("D") and "the tester's own commands paused" in r.measured)


@pytest.mark.slow
def test_the_shipped_emulator_conforms_through_the_pytest_items(pytester: pytest.Pytester) -> None:
    # in a subprocess: an in-process run would drop the compiled modules it imported (contourpy)
    def run() -> pytest.RunResult:
        return pytester.runpytest_subprocess("--conformance", "--bench", "virtual", "-p", "no:cacheprovider", "-rs")

    result = run()
    if any("the tester's own commands paused" in line for line in result.stdout.lines):
        # INCONCLUSIVE (the host paused the tester itself, so no D clause was judged): once
        # more, as the report tells a lab to do; every assertion below holds for that run
        result = run()
    outcomes = result.parseoutcomes()
    assert outcomes.get("failed", 0) == 0, result.stdout.str()
    assert outcomes.get("passed", 0) + outcomes.get("skipped", 0) == 68
    assert outcomes.get("passed", 0) >= 63
    skipped = [line for line in result.stdout.lines if line.startswith("SKIPPED")]
    assert all(("F2" in line and "host overloaded" in line) or "the tester's own commands paused" in line
               for line in skipped)


@pytest.mark.slow
def test_the_second_device_set_conforms() -> None:
    report = conformance_of_spec("virtual", devices=lambda bus, profile: SpecDevices(bus, profile))
    assert report.passed, report.text()
    _only_jitter_not_judged(report)
    by = {(r.clause, r.subject, r.title): r for r in report.results}
    ramp = by[("D1", "DYNO", "RampDown: standstill at 1000 rpm/s from the measured speed, set-point ignored")]
    assert re.search(r"from (2[6-9]\d|30\d) rpm", ramp.measured)  # the first frame of the ramp
    # its battery simulator pre-charges (300 ms) and its DC link decays while Off: both allowed (D3)
    t_on = by[("D3", "BSIM", "mode echo run after the command (bsim_on)")].measured
    assert 280 <= int(t_on.split()[0]) <= 400


@pytest.mark.slow
def test_a_device_that_breaks_clauses_is_named_with_them() -> None:
    report = conformance_of_spec(
        "virtual", devices=lambda bus, profile: SpecDevices(bus, profile, period_factor=2.0,
                                                            echo_stuck={"eds": "idle"}))
    assert not report.passed
    failed = {(r.clause, r.subject, r.title) for r in report.failures()}
    for name in ("DynoFb", "EdsFb", "EdsDcLink", "EdsTemp", "BsimFb"):
        assert ("F2", name, "period") in failed
    # (a host that paused the tester leaves the D clauses not judged, and says so)
    assert ("D4", "EDS", "mode echo run after the command (speed)") in failed or not report.conclusive
    assert ("D5", "DYNO", "no fault flag in normal operation") not in failed  # the rest still conforms
    period = next(r for r in report.results if (r.clause, r.subject, r.title) == ("F2", "DynoFb", "period"))
    mean_ms = float(period.measured.split()[1])
    assert 19.0 <= mean_ms <= 22.0 and period.limit == "10 ms ± 5 %"  # 20 ms, as the device sends
    assert "DOES NOT CONFORM: DynoFb F2 (period)" in report.text()
    assert "EDS D4 (mode echo run after the command (speed))" in report.text() or not report.conclusive


def test_the_command_line_on_a_missing_interface_is_one_line(capsys: pytest.CaptureFixture) -> None:
    assert main(["conformance", "--bench", "can0"]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("edtest: bench can0:")


@pytest.mark.slow
def test_a_lab_dbc_is_tested_through_its_profile() -> None:
    lab = Path(__file__).resolve().parents[1] / "bench" / "data" / "lab_profile.yaml"
    report = conformance_of_spec("virtual", lab)  # 29-bit ids, 20 ms feedback, no RampDown, no BSIM mode
    assert report.passed, report.text()
    subjects = {r.subject for r in report.results if r.clause == "F2"}
    assert subjects == {"LB_DYN_ACT", "LB_INV_ACT", "LB_BAT_ACT"}
    f1 = next(r for r in report.results if r.clause == "F1" and r.subject == "LB_DYN_ACT")
    assert f1.passed and f1.limit.startswith("29-bit")
    assert not any(r.title.startswith("RampDown") for r in report.results)
    for r in report.not_judged():
        assert r.title == "jitter" or (r.subject == "BSIM" and "reset at the bench" in r.measured) or (
            "the tester's own commands paused" in r.measured)


def _judged_periods(gaps_s: list[float], *, on_host: bool = False,
                    stall: tuple[float, float] | None = None,
                    device_late: list[tuple[float, float]] = ()) -> tuple[dict, str]:
    """The F2 results of one feedback message whose frames came at the given intervals (from
    t = 1 s), the devices on the tester's host or not, the tester itself woken ``stall[1]`` s late
    at ``stall[0]`` (else 0.5 ms late throughout), the devices' own late wake-ups
    ``device_late`` ((deadline, lateness), s)."""
    import numpy as np

    from edtest.bench.profile import load_profile
    from edtest.conformance.frame_clauses import judge_frames
    from edtest.conformance.judging import Judge
    from edtest.conformance.sequence import SPEC
    from edtest.conformance.tester import Frame, Trace

    profile = load_profile()
    codec = profile.feedback[0]
    stamps = np.concatenate([[1.0], 1.0 + np.cumsum(gaps_s)])
    ticks = [0.01 * k for k in range(int(stamps[-1] / 0.01) + 2)]
    late = [stall[1] if stall is not None and abs(t - stall[0]) < 1e-9 else 0.0005 for t in ticks]
    trace = Trace(frames=[Frame(t, t, codec, codec.frame_id, codec.is_extended_id,
                                codec.message.length, bytes(codec.message.length), None)
                          for t in stamps],
                  phases={"listen": (0.0, 2.0)}, lateness_s=late, lateness_at_s=ticks,
                  devices_on_host=on_host, device_late_s=list(device_late))
    j = Judge(trace, profile, SPEC, {})
    judge_frames(j)
    return {(r.title, r.subject): r for r in j.results if r.clause == "F2"}, codec.name


def test_a_dropout_is_the_jitter_clauses_and_a_slow_rate_the_periods() -> None:
    """A 10 ms sender that was silent for 1.2 s once (the host stalled) keeps its period and
    breaks the no-interval-above-5-T limit; a 20 ms sender breaks the period."""
    by, name = _judged_periods([0.010] * 300 + [1.2] + [0.010] * 300)
    assert by[("period", name)].passed and "1 longer than 50 ms" in by[("period", name)].measured
    assert not by[("jitter", name)].passed
    by, name = _judged_periods([0.020] * 300)
    assert not by[("period", name)].passed and by[("period", name)].measured.startswith("mean 20.00")


def _fault_trace(rx_lag_s: float, stamp_step_s: float = 0.0):
    """A silent 'lost' phase from t = 10 s: the dynamometer's feedback every 10 ms on the bus,
    its fault flag from 110 ms on; the tester dequeued the frames from 100 to 200 ms
    ``rx_lag_s`` late (the host did not schedule it); the interface's clock is the epoch (plus
    ``stamp_step_s`` from 150 ms on: the system clock set)."""
    from edtest.bench.codec import Decoded
    from edtest.bench.profile import load_profile
    from edtest.conformance.tester import Frame, Trace, on_tester_clock

    codec = load_profile().message_for("dyno_fault")
    epoch = 1.7e9
    frames = []
    for k in range(50):
        t_bus = 10.0 + 0.01 * k
        lag = 3e-5 + (rx_lag_s if 10 <= k < 20 else 0.0)
        step = stamp_step_s if k >= 15 else 0.0
        decoded = Decoded({"dyno_fault": k >= 11}, None, True)
        frames.append(Frame(t_bus + lag, epoch + t_bus + step, codec, codec.frame_id,
                            codec.is_extended_id, codec.message.length, bytes(8), decoded,
                            t_bus + lag))
    trace = Trace(frames=frames, phases={"lost": (10.0, 10.5)})
    on_tester_clock(trace)
    return trace


def test_reaction_times_are_judged_at_bus_time_not_when_the_tester_read_the_frame() -> None:
    from edtest.conformance.judging import first_time, series

    # the tester read the frames 70 ms late: the fault flag still counts at 110 ms, as on the bus
    late = _fault_trace(0.070)
    assert first_time(series(late.frames, "dyno_fault"), bool, 10.0) == pytest.approx(0.110, abs=1e-4)
    # at receipt it would have been 180 ms, outside D8's 60-150 ms
    rx = [(f.rx_s, f.decoded.values["dyno_fault"]) for f in late.frames]
    assert first_time(rx, bool, 10.0) == pytest.approx(0.180, abs=1e-4)
    # a timestamp that jumps back by a second (the clock set) is not believed: receipt time
    stepped = _fault_trace(0.0, stamp_step_s=-1.0)
    assert [f.t_s == f.rx_s for f in stepped.frames][14:16] == [False, True]
    assert first_time(series(stepped.frames, "dyno_fault"), bool, 10.0) == pytest.approx(0.110, abs=1e-4)



def test_a_dropout_while_the_host_stalled_the_tester_too_is_not_judged_on_the_virtual_bench() -> None:
    gaps = [0.010] * 400 + [0.054] + [0.010] * 400  # one interval of 54 ms, from t = 5.0 s
    by, name = _judged_periods(gaps, on_host=True, stall=(5.01, 0.040))
    stalled = by[("jitter", name)]
    assert not stalled.passed and not stalled.judged  # the host stopped devices and tester alike
    assert "max 54.0 ms" in stalled.measured and "host overloaded" in stalled.measured
    assert "40 ms late within each gap" in stalled.measured
    # the tester on time: the devices paused on their own, a dropout (fails)
    by, name = _judged_periods(gaps, on_host=True, stall=(5.01, 0.001))
    assert not by[("jitter", name)].passed and by[("jitter", name)].judged
    assert "host" not in by[("jitter", name)].measured
    # the devices' own thread (the shipped emulator notes its late wake-ups) not run by the host
    by, name = _judged_periods(gaps, on_host=True, device_late=[(5.01, 0.044)])
    assert not by[("jitter", name)].judged
    assert "the devices' own thread woke up 44 ms late" in by[("jitter", name)].measured
    # devices on their own hardware: their frames' timing is theirs, whatever the tester's host did
    by, name = _judged_periods(gaps, on_host=False, stall=(5.01, 0.040),
                               device_late=[(5.01, 0.044)])
    assert not by[("jitter", name)].passed and by[("jitter", name)].judged


def test_the_emulator_notes_the_ticks_it_woke_up_late_for() -> None:
    import threading
    import time

    from edtest.bench.emulator import LATE_WAKEUP_S, BenchEmulator
    from edtest.bench.factory import open_bus
    from edtest.params import TestSetup

    emulator = BenchEmulator(TestSetup(), open_bus("virtual:late-wakeups"), load_profile())
    real_sleep = time.sleep
    calls = {"n": 0}

    def sleep(s: float) -> None:  # the host does not run the thread for 60 ms once
        calls["n"] += 1
        real_sleep(s + (0.060 if calls["n"] == 20 else 0.0))

    stop = threading.Event()
    threading.Timer(0.5, stop.set).start()
    time.sleep, t0 = sleep, time.perf_counter()
    try:
        emulator.run(stop)
    finally:
        time.sleep = real_sleep
        emulator.bus.shutdown()
    late = [(t - t0, x) for t, x in emulator.late_wakeups]
    assert any(0.15 <= t <= 0.30 and 0.055 <= x <= 0.2 for t, x in late), late
    assert all(x > LATE_WAKEUP_S for _, x in late)

"""The judgement of a conformance trace against the clauses of ``docs/can.md``.

:func:`judge` turns the :class:`~edtest.conformance.tester.Trace` of the sequence
(:func:`edtest.conformance.sequence.sequence`) into one
:class:`~edtest.conformance.judging.ClauseResult` per clause and device, each with its measured
value and limit: the frame clauses (:mod:`~edtest.conformance.frame_clauses`), the devices in
normal operation (:mod:`~edtest.conformance.device_clauses`) and their faults
(:mod:`~edtest.conformance.fault_clauses`).
"""

from __future__ import annotations

from edtest.bench.profile import BenchProfile
from edtest.conformance.device_clauses import judge_devices
from edtest.conformance.fault_clauses import judge_faults
from edtest.conformance.frame_clauses import judge_frames
from edtest.conformance.judging import ClauseResult, Judge
from edtest.conformance.sequence import SEQUENCE_SPEED_RPM, SEQUENCE_TORQUE_NM, SPEC, Spec, sequence_for
from edtest.conformance.tester import Trace


def clause_names(profile: BenchProfile) -> list[str]:
    """The names of the clauses :func:`judge` gives for ``profile``, in order (before any run:
    the sequence judged on an empty trace), as ``"<clause> <subject>: <title>"``."""
    cmd = {
        "ocv_v": 1.0,
        "resistance_ohm": 0.0,
        "speed_rpm": SEQUENCE_SPEED_RPM,
        "torque_nm": SEQUENCE_TORQUE_NM,
        "ramp_rate": profile.safe_stop.dyno_ramp_rate_rpm_per_s,
    }
    trace = Trace(
        phases={p.name: (0.0, 0.0) for p in sequence_for(profile, 1.0, 0.0, 0.0, speed_rpm=1.0, torque_nm=1.0)}
    )
    return [r.name for r in judge(trace, profile, cmd)]


def judge(trace: Trace, profile: BenchProfile, cmd: dict[str, float], spec: Spec = SPEC) -> list[ClauseResult]:
    """Every clause the trace can show, judged. ``cmd``: ``ocv_v``, ``resistance_ohm``,
    ``speed_rpm``, ``torque_nm``, ``ramp_rate`` of the sequence."""
    j = Judge(trace, profile, spec, cmd)
    judge_frames(j)
    judge_devices(j)
    judge_faults(j)
    if trace.max_send_gap_s > spec.watchdog_early_s:  # the host paused the tester's own commands
        why = (
            f" (not judged: the tester's own commands paused {trace.max_send_gap_s * 1e3:.0f} ms on this "
            f"host, so a device's watchdog (D8) may rightly have tripped)"
        )
        for r in j.results:
            if r.clause.startswith("D"):
                r.measured, r.judged = r.measured + why, False
    return j.results

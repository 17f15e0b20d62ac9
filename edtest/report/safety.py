"""The safety record of a run for the report and summary.json: the safe-stop sequence, the bench
fault, the last CAN frames (what docs/can.md and docs/safety.md promise), read from
``record.extras`` of the finished run."""

from __future__ import annotations

from typing import Any

from edtest.record import RunRecord


def safety_record(record: RunRecord) -> dict[str, Any]:
    """``{"safe_stop", "bench_fault", "last_frames", "loop_stalls"}`` (None where the bench
    kept none: the simulated bench has no CAN frames and stops in its kernel)."""
    x = record.extras
    return {key: x.get(key) for key in ("safe_stop", "bench_fault", "last_frames", "loop_stalls")}


def safe_stop_rows(record: RunRecord) -> list[tuple[str, str, str]]:
    """The report's safe-stop table: (label, value, css class); empty when there was none."""
    ss = record.extras.get("safe_stop")
    if not ss:
        return []

    def values(d: dict[str, Any] | None) -> str:
        if not d:
            return "not recorded"
        def one(v: Any, unit: str) -> str:
            return "n/a" if v is None else f"{v:.1f} {unit}"
        return (f"{one(d.get('speed_rpm'), 'rpm')}, {one(d.get('torque_nm'), 'N·m')}, "
                f"{one(d.get('dc_current_a'), 'A')}")

    phases = " → ".join(f"{p['phase']} ({p['start_s']:.2f} s)" for p in ss.get("phases", []))
    duration = ss.get("duration_s")
    rows = [
        ("Reason", str(ss.get("reason", "")), ""),
        ("Outcome", str(ss.get("outcome", "")), "fail" if ss.get("escalation") else ""),
        ("Escalation", str(ss.get("escalation") or "none"), ""),
        ("Ramp from", f"{ss.get('ramp_from_rpm')} rpm ({ss.get('ramp_from')}) at "
                      f"{ss.get('rules', {}).get('ramp_rate_rpm_per_s')} rpm/s", ""),
        ("Measured at the start", values(ss.get("start")), ""),
        ("Measured at the end", values(ss.get("end")), ""),
        ("Phases", phases, ""),
        ("Duration", "not finished" if duration is None else f"{duration:.3f} s", ""),
    ]
    if ss.get("send_errors"):
        rows.append(("CAN writes that failed", "; ".join(ss["send_errors"][:5]), "fail"))
    return rows

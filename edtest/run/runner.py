"""The test run: cycle -> demand -> (torque step) -> cycles repeated to the SOC threshold.

``run_test(setup, bench)`` is the one place that joins the stages: it loads the cycle, resamples
it to the control step, computes the motor demand with ``edtest.vehicle.compute_demand``, runs
the optional torque-step test, then repeats the cycle on the bench (``edtest.run.loop``) until
the battery model's SOC reaches the threshold, the cycle count or the time limit, or a limit,
fault, lost feedback or Ctrl-C stops it; ``bench.safe_stop`` is called on every stop that is not
a normal end. The returned :class:`RunRecord` keeps every recorded row.

A whole depletion run of the Table 1 bus on CCBC from a shell::

    python -m edtest.run.runner            # options: --cycle, --mode, --max-cycles
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import sys
from dataclasses import replace
from typing import Any

import numpy as np

import edtest
from edtest.bench.base import Bench
from edtest.constants import J_PER_KWH, PCT_PER_UNIT, S_PER_H
from edtest.control.preview import (
    D_CYCLE_TIME_S,
    D_SPEED_KMH,
    D_SPEED_RPM,
    D_TORQUE_NM,
    N_DEMAND,
)
from edtest.control.system import ControlSystem, make_control
from edtest.cycles import load_cycle
from edtest.params import Termination, TestSetup
from edtest.record import RecordData, RunRecord, StopCode, StopReason
from edtest.run.block import demand_block, run_phase
from edtest.run.identify import identify_latency, with_identified
from edtest.run.loop import Progress, Recording, StreamedRecording, drive_cycles, initial_recording
from edtest.run.recorder import ResumePoint, StreamSink
from edtest.run.stream import RunStream, close_stream, unpack_recording
from edtest.signals import (
    COL_CMD_TORQUE_NM,
    COL_MEAS_TORQUE_NM,
    COL_TIME_S,
    DBC_STEP,
    N_CHANNELS,
    grid_meta,
    storage_quanta,
)
from edtest.vectors import MEAS_TORQUE_NM
from edtest.vehicle import compute_demand, vehicle_speed_kmh

#: Torque-step test: speed ramp rate, settling time before the step and after the return, s.
STEP_RAMP_RPM_PER_S = 1000.0
STEP_SETTLE_S = 1.0


def _lookahead_rows(setup: TestSetup) -> int:
    c = setup.control
    return int(math.ceil(max(c.speed_latency_s, c.torque_latency_s) / c.dt_s)) + 3


def _first_measurement(bench: Bench, control: ControlSystem) -> None:
    """Prepare the bench (battery simulator set, drives disabled) and read it once."""
    control.meas[:] = bench.exchange(control.prepared_command())


def torque_step_block(setup: TestSetup) -> tuple[np.ndarray, int, int]:
    """Demand rows of the torque-step test and the (first, last) rows its extras keep.

    Speed ramps to ``speed_rpm`` at ``STEP_RAMP_RPM_PER_S`` with ``from_torque_nm``, settles,
    steps the torque to ``to_torque_nm`` for ``hold_s``, returns, and ramps the speed back to 0.
    """
    step, dt = setup.torque_step, setup.control.dt_s
    assert step is not None
    ramp = int(math.ceil(abs(step.speed_rpm) / STEP_RAMP_RPM_PER_S / dt))
    settle, hold = int(round(STEP_SETTLE_S / dt)), int(round(step.hold_s / dt))
    rpm = np.concatenate([np.linspace(0.0, step.speed_rpm, ramp + 1)[1:],
                          np.full(settle + hold + settle, step.speed_rpm),
                          np.linspace(step.speed_rpm, 0.0, ramp + 1)[1:], np.zeros(settle)])
    torque = np.full(rpm.size, step.from_torque_nm)
    torque[ramp + settle: ramp + settle + hold] = step.to_torque_nm
    block = np.zeros((rpm.size, N_DEMAND), dtype=np.float64)
    block[:, D_CYCLE_TIME_S] = np.arange(rpm.size) * dt
    block[:, D_SPEED_RPM] = rpm
    block[:, D_SPEED_KMH] = vehicle_speed_kmh(rpm, setup.vehicle)
    block[:, D_TORQUE_NM] = torque
    return block, ramp, ramp + settle + hold


def run_torque_step(setup: TestSetup, bench: Bench
                    ) -> tuple[dict[str, np.ndarray], StopReason | None, np.ndarray, np.ndarray]:
    """The torque-step test (controller ``none``, its own SOC bookkeeping).

    Returns the extras dict ``{"time_s", "cmd_torque_nm", "meas_torque_nm", "step_time_s"}``
    (time from the start of the kept window), the stop reason if a limit or fault stopped it,
    the rows it recorded (``N_CHANNELS`` columns; the record's rows when it stopped) and the
    newest measurement (the cycles start from it, without a new prepared step between).
    """
    step_setup = replace(setup, termination=Termination(soc_threshold=-math.inf),
                         control=replace(setup.control, mode="none"))
    control = make_control(step_setup)
    _first_measurement(bench, control)
    bench.begin_phase("torque_step")
    block, first, last = torque_step_block(setup)
    rows, code, message = run_phase(bench, block, control)
    steps = rows.shape[0]
    window = rows[first:min(last, steps)]
    extras = {
        "time_s": window[:, COL_TIME_S] - window[0, COL_TIME_S] if len(window) else np.zeros(0),
        "cmd_torque_nm": window[:, COL_CMD_TORQUE_NM].copy(),
        "meas_torque_nm": window[:, COL_MEAS_TORQUE_NM].copy(),
        "step_time_s": float(STEP_SETTLE_S),
    }
    if code != 0:
        t = (steps - 1) * setup.control.dt_s
        what = message or StopCode(code).name
        return extras, StopReason(StopCode(code), f"torque step: {what} at "
                                  f"t = {t:.2f} s (torque {control.meas[MEAS_TORQUE_NM]:.1f} N*m)",
                                  t, 0), rows, control.meas.copy()
    return extras, None, rows, control.meas.copy()


def _identify(setup: TestSetup, bench: Bench
              ) -> tuple[TestSetup, dict[str, Any], StopReason | None, np.ndarray]:
    """Identify the latencies on the bench (``edtest.run.identify``); the setup that uses them,
    the identification's extras, its stop (None: it ran to its end) and its rows."""
    ident, stop, rows = identify_latency(setup, bench)
    if ident is None:
        return setup, {}, stop, rows
    return with_identified(setup, ident), ident.extras(), None, rows


def _with_bench_fault(stop: StopReason, extras: dict[str, Any]) -> StopReason:
    """The stop with the one-line detail of the fault the bench latched (``extras["bench_fault"]``
    of a CAN bench: which message, which counter, when) appended, when it is that stop's cause."""
    fault = extras.get("bench_fault")
    if fault and stop.code.name == fault.get("code"):
        stop = replace(stop, message=f"{stop.message}: {fault['message']}")
    escalation = (extras.get("safe_stop") or {}).get("escalation")
    if escalation:  # the safe stop itself failed: the record says so in its stop line
        stop = replace(stop, message=f"{stop.message}; {escalation}; emergency stop")
    return stop


def run_test(setup: TestSetup, bench: Bench, *, meta: dict[str, Any] | None = None,
             progress: Progress | None = None, chunk_s: float = 10.0,
             stream: RunStream | None = None, resume: ResumePoint | None = None) -> RunRecord:
    """Run a whole test on a bench and return its record.

    Parameters
    ----------
    setup
        What to run (cycle, vehicle, EDS, battery, control, limits, termination, torque step).
    bench
        Any :class:`~edtest.bench.base.Bench` (``SimBench``, a CAN bench).
    meta
        Identity for the report (plan name, path, hash, ...); the run adds bench, cycle, time.
    progress
        ``progress(cycle_index, soc, elapsed_s, eta_s)``, called between chunks.
    chunk_s
        Simulated (or real) time per ``run_block`` call, s: the progress and Ctrl-C granularity
        (at most the stream's flush interval when streaming).
    stream
        Stream the rows and the cycle-end states to the run folder as the run goes
        (:mod:`edtest.run.stream`); the caller closes it.
    resume
        Continue an interrupted run from its last completed cycle (:mod:`edtest.run.recorder`):
        the rows so far, the control and bench state; the torque step is not run again.
    """
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    cycle = load_cycle(setup.cycle, speed_unit=setup.cycle_speed_unit)
    demand = compute_demand(cycle.resample(setup.control.dt_s), setup.vehicle, setup.conversion,
                            setup.eds)
    block = demand_block(demand)
    extras: dict[str, Any] = {}
    identity = getattr(bench, "identity", None)
    record_meta: dict[str, Any] = {
        "edtest_version": edtest.__version__,
        "bench_kind": getattr(identity, "kind", type(bench).__name__),
        "bench_description": getattr(identity, "description", ""),
        "cycle_name": cycle.name,
        "cycle_source": cycle.source,
        "cycle_sha256": cycle.sha256,
        "cycle_duration_s": block.shape[0] * setup.control.dt_s,
        "started_utc": started,
        "wall_s": math.nan,
        "controller": setup.control.mode,
        "regen_rule": demand.regen_rule,
    }
    quanta = storage_quanta(getattr(identity, "signal_step", DBC_STEP))
    record_meta["storage_grid"] = grid_meta(quanta)  # the data files' grid, name -> quantum
    record_meta.update(meta or {})
    if stream is not None:
        stream.quanta = quanta
    if stream is not None and resume is None:
        stream.note({"kind": "meta", "meta": record_meta})
    stop_early: StopReason | None = None
    early_phase, step_rows = "", np.zeros((0, N_CHANNELS))
    if setup.control.latency == "identify":  # before the run (again on resume: a restarted bench)
        setup, extras["latency_identification"], stop_early, step_rows = _identify(setup, bench)
        early_phase = "latency_identification"
        if stream is not None and stop_early is None:
            stream.note({"kind": "latency_identification",
                         "extras": extras["latency_identification"]})
    control = make_control(setup)
    meas_after_step: np.ndarray | None = None
    if resume is not None:
        if resume.torque_step is not None:
            extras["torque_step"] = resume.torque_step
    elif stop_early is None and setup.torque_step is not None:
        extras["torque_step"], stop_early, step_rows, meas_after_step = run_torque_step(setup, bench)
        early_phase = "torque_step"
        if stream is not None:
            stream.note({"kind": "torque_step", "extras": extras["torque_step"]})
    data: RecordData | None
    if stop_early is None:
        # allocated before the first step; a streamed run keeps only the chunk being driven
        recording: Recording
        if stream is not None:
            recording = StreamedRecording(block.shape[0],
                                          0 if resume is None else resume.rows.shape[0])
        else:
            recording = initial_recording(block.shape[0], setup.termination)
        if resume is not None and stream is None:
            recording.ensure(resume.rows.shape[0] + block.shape[0], populate_pages=True)
            recording.reserve(resume.rows.shape[0])[:] = np.asarray(resume.rows)
            recording.commit(resume.rows.shape[0])
        restored = resume is not None and resume.restore(control, bench)
        if not restored and meas_after_step is None:
            _first_measurement(bench, control)
        elif not restored:  # the drives stay on from the torque step into the cycles: no Off/On
            control.meas[:] = meas_after_step
        bench.begin_phase("cycles")
        if stream is not None:
            chunk_s = min(chunk_s, stream.flush_s)
        chunk = max(1, int(round(chunk_s / setup.control.dt_s)))
        result = drive_cycles(bench, control, block, _lookahead_rows(setup), setup.termination,
                              chunk_steps=chunk, progress=progress, recording=recording,
                              sink=None if stream is None else StreamSink(stream, bench),
                              first_cycle=0 if resume is None else resume.next_cycle)
        data, stop, done, wall = result.data, result.stop, result.cycles_completed, result.wall_s
    else:  # stopped before the cycles: that phase's rows are the record's (extras say which)
        data, stop, done, wall = step_rows, stop_early, 0, 0.0
        extras["stopped_in_phase"] = early_phase
    if stop.aborted:
        bench.safe_stop(stop.message)
    extras.update(bench.extras())
    stop = _with_bench_fault(stop, extras)
    if stream is not None:
        stream.note({"kind": "end", "code": stop.code.name, "message": stop.message,
                     "time_s": stop.time_s, "cycle_index": stop.cycle_index,
                     "cycles_completed": done, "wall_s": wall,
                     "unmeasured": extras.get("unmeasured") or {}})
    record_meta["wall_s"] = wall
    if data is None:  # streamed: the record reads its channels back from the run folder
        assert stream is not None
        failed = close_stream(stream)  # the rows the writer wrote are kept
        if failed:
            extras["stream_error"] = failed
        data, _ = unpack_recording(stream.folder)
    return RunRecord(setup=setup, data=data, dt_s=setup.control.dt_s, stop=stop,
                     cycles_completed=done, meta=record_meta, extras=extras)


def summary(record: RunRecord) -> dict[str, float]:
    """The headline figures of a run (DC side), computed from the record alone."""
    dt = record.dt_s
    power = record["dc_power_w"]
    out_kwh = float(np.sum(np.maximum(power, 0.0)) * dt / J_PER_KWH)
    in_kwh = float(np.sum(np.maximum(-power, 0.0)) * dt / J_PER_KWH)
    trace_km = float(np.sum(record["demand_speed_kmh"]) * dt / S_PER_H)
    err = record["meas_speed_kmh"] - record["demand_speed_kmh"]
    last = record.n_steps - 1
    frac = 0.0
    period = float(record.meta.get("cycle_duration_s", math.nan))
    if record.n_steps and record.cycles_completed <= int(record["cycle_index"][last]):
        frac = float(record["cycle_time_s"][last] + dt) / period
    return {
        "cycles": record.cycles_completed + frac,
        "soc_final": float(record["soc"][last]) if record.n_steps else math.nan,
        "dc_out_kwh": out_kwh,
        "dc_in_kwh": in_kwh,
        "trace_km": trace_km,
        "kwh_per_100km_dc": (out_kwh - in_kwh) / trace_km * 100.0 if trace_km else math.nan,
        "regen_share_pct": in_kwh / out_kwh * PCT_PER_UNIT if out_kwh else math.nan,
        "speed_rms_kmh": float(np.sqrt(np.mean(err * err))) if record.n_steps else math.nan,
        "steps": float(record.n_steps),
    }


def run_depletion(setup: TestSetup | None = None, *, quiet: bool = False) -> RunRecord:
    """A whole depletion run on the simulated bench, printing a summary; returns the record."""
    from edtest.bench.sim import SimBench

    setup = setup or TestSetup()
    with SimBench(setup) as bench:
        record = run_test(setup, bench)
    if not quiet:
        s = summary(record)
        print(f"{setup.cycle} on the simulated bench, controller {setup.control.mode}: "
              f"{record.stop.message}")
        print(f"  cycles to stop {s['cycles']:.2f} ({record.cycles_completed} whole), "
              f"SOC {s['soc_final'] * PCT_PER_UNIT:.2f} %, {s['trace_km']:.1f} km, "
              f"{record.n_steps} steps in {record.meta['wall_s']:.2f} s")
        print(f"  DC out {s['dc_out_kwh']:.1f} kWh, back in {s['dc_in_kwh']:.1f} kWh "
              f"(regenerated share {s['regen_share_pct']:.1f} %), "
              f"{s['kwh_per_100km_dc']:.1f} kWh/100 km (DC side)")
        print(f"  speed tracking RMS {s['speed_rms_kmh']:.3f} km/h")
    return record


def main(argv: list[str] | None = None) -> int:
    """``python -m edtest.run.runner``: a depletion run of the Table 1 bus on the sim bench."""
    parser = argparse.ArgumentParser(prog="python -m edtest.run.runner", description=main.__doc__)
    parser.add_argument("--cycle", default="CCBC")
    parser.add_argument("--mode", choices=("preview", "none"), default="preview")
    parser.add_argument("--max-cycles", type=int, default=None)
    args = parser.parse_args(argv)
    base = TestSetup()
    setup = replace(base, cycle=args.cycle, control=replace(base.control, mode=args.mode),
                    termination=replace(base.termination, max_cycles=args.max_cycles))
    record = run_depletion(setup)
    return 0 if not record.stop.aborted else 1


if __name__ == "__main__":
    sys.exit(main())

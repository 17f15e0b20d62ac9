"""Safety timings: the safe stop from 2,000 rpm and fault -> safe state, lock-step and real time.

Run: ``python benchmarks/safety.py`` (``--repeat N`` real-time repetitions, default 3).

All on ``--bench virtual`` (CanBench + the bench emulator on python-can's virtual interface),
the Table 1 bus set-up (``edtest.params`` defaults). The shaft is first driven to 2,000 rpm at
1,000 rpm/s with 150 N*m, then:

``stop``      ``bench.safe_stop`` from 2,000 rpm (a normal safe stop: ramp, standstill, idle).
``eds_fault`` the emulator raises the motor controller's fault flag; the bench latches it at the
              next feedback frame and starts the sequence; then the runner's ``safe_stop``.
``runaway``   the dynamometer stops following (accelerates at 2,000 rpm/s, deaf to its commands);
              the ramp is not followed, the bench escalates to the emergency stop.
``sigterm``   real time only: SIGTERM to this process while running (edtest's handler, as in a
              plan run), caught as the run loop does, then ``safe_stop``.

Times, s, on the bench clock (lock-step: steps x dt; real time: the wall clock):

``to_safe_frame_s``   the fault (or the stop request) -> the first frame of the safe state
                      (zero torque, 0 A limits, the ramp);
``to_safe_state_s``   the fault -> the end of the sequence (standstill measured and every device
                      idle, or the emergency stop held until standstill);
``duration_s``        the sequence itself (start -> end).

The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import threading
import time
from dataclasses import replace
from typing import Any

from edtest.bench.emulator import Injection, prepared_command
from edtest.bench.factory import open_virtual_bench
from edtest.interrupts import stop_signals_handled
from edtest.params import TestSetup
from edtest.vectors import CMD_ENABLE, CMD_SPEED_RPM, CMD_TORQUE_NM, MEAS_FAULT_BITS, MEAS_SPEED_RPM

SETUP = TestSetup()
RPM = 2000.0


def _spin(bench: Any, steps: int = 230) -> float:
    """Drive to 2,000 rpm; return the measured speed."""
    cmd = prepared_command(SETUP)
    cmd[CMD_ENABLE] = 1.0
    meas = None
    for k in range(steps):
        cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM] = min(10.0 * k, RPM), 150.0
        meas = bench.exchange(cmd)
    return float(meas[MEAS_SPEED_RPM])


def _hold_until_fault(bench: Any, max_steps: int = 1000) -> None:
    cmd = prepared_command(SETUP)
    cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM] = 1.0, RPM, 150.0
    for _ in range(max_steps):
        meas = bench.exchange(cmd)
        if meas[MEAS_FAULT_BITS] or abs(meas[MEAS_SPEED_RPM]) > SETUP.limits.max_speed_rpm:
            return


def case(kind: str, realtime: bool) -> dict[str, Any]:
    """One measured stop."""
    # plant time of the fault: after the spin-up (2.3 s) and a little settling; in real time the
    # emulator's clock starts when it is opened, up to the start-up wait (1 s) before the bench's
    fault_at = 4.0 if realtime else 2.6
    injections = {"eds_fault": [Injection("device_fault", fault_at, "eds")],
                  "runaway": [Injection("runaway", fault_at, "dyno", value=2000.0)]}.get(kind, [])
    bench = open_virtual_bench(SETUP, realtime=realtime, injections=injections)
    out: dict[str, Any] = {"case": kind, "mode": "real time" if realtime else "lock-step"}
    with bench:
        out["speed_at_start_rpm"] = round(_spin(bench), 1)
        wall0 = time.perf_counter()
        if kind == "stop":
            t_fault = bench.now_s()
            bench.safe_stop("benchmark: stop from 2000 rpm")
        elif kind == "sigterm":
            with stop_signals_handled():
                timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGTERM))
                t_fault = None
                timer.start()
                try:
                    _hold_until_fault(bench, 10_000)
                except KeyboardInterrupt:
                    t_fault = bench.now_s()
                bench.safe_stop("benchmark: SIGTERM")
                timer.join()
        else:
            _hold_until_fault(bench)
            t_fault = fault_at if not realtime else None
            if kind == "runaway":
                # the trip is the over-speed limit (the control step's monitor): now
                t_fault = bench.now_s()
            elif realtime:
                t_fault = bench.fault.time_s - SETUP.control.dt_s if bench.fault else None
            bench.safe_stop(f"benchmark: {kind}")
        wall = time.perf_counter() - wall0
        ss = bench.extras()["safe_stop"]
        end_speed = float(bench.emulator.meas[MEAS_SPEED_RPM])
    start, end = ss["start_s"], ss["end_s"]
    out.update({
        "outcome": ss["outcome"], "escalation": ss["escalation"],
        "ramp_from_rpm": ss["ramp_from_rpm"],
        "to_safe_frame_s": None if t_fault is None else round(start - t_fault + SETUP.control.dt_s, 3),
        "to_safe_state_s": None if t_fault is None or end is None else round(end - t_fault, 3),
        "duration_s": ss["duration_s"], "wall_s": round(wall, 3),
        "end_speed_rpm": round(end_speed, 1),
    })
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="real-time repetitions per case")
    args = parser.parse_args()
    load = os.getloadavg()
    rows = [case(k, False) for k in ("stop", "eds_fault", "runaway")]
    for _ in range(args.repeat):
        rows += [case(k, True) for k in ("stop", "eds_fault", "runaway", "sigterm")]
    for r in rows:
        print(f"{r['mode']:9s} {r['case']:9s} from {r['speed_at_start_rpm']:7.1f} rpm: "
              f"{r['outcome']:15s} first safe frame {r['to_safe_frame_s']} s, safe state "
              f"{r['to_safe_state_s']} s, sequence {r['duration_s']} s, end {r['end_speed_rpm']} rpm"
              + (f" ({r['escalation']})" if r["escalation"] else ""))

    def summary(mode: str, kind: str, key: str) -> float | None:
        vals = [r[key] for r in rows if r["mode"] == mode and r["case"] == kind and r[key] is not None]
        return max(vals) if vals else None

    result = {"load_avg_1_5_15": [round(x, 2) for x in load], "repeat": args.repeat}
    for mode in ("lock-step", "real time"):
        for kind in ("stop", "eds_fault", "runaway", "sigterm"):
            for key in ("to_safe_frame_s", "to_safe_state_s", "duration_s"):
                v = summary(mode, kind, key)
                if v is not None:
                    result[f"{mode.replace(' ', '_').replace('-', '_')}.{kind}.{key}.max"] = v
    print(json.dumps(result))


if __name__ == "__main__":
    main()

"""The latency identification run: the cycle's start without preview, then the fit.

``identify_latency(setup, bench)`` drives the first ``control.identify_s`` seconds of the plan's
cycle with controller ``none`` (its own SOC bookkeeping, like the torque step), ramps the speed
back to 0, and fits the speed and torque path latencies from the recorded commands and
measurements (``edtest.control.identify.fit_delay``). It works on any bench: the run goes
through ``edtest.run.block.run_block`` like the test itself. ``run_test`` calls it before the torque step
and the cycles when the plan says ``control.latency: identify``; ``edtest identify PLAN`` runs
it alone and prints the plan lines.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from edtest.control.identify import LatencyFit, fit_delay
from edtest.control.preview import D_CYCLE_TIME_S, D_SPEED_KMH, D_SPEED_RPM, D_TORQUE_NM
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.params import Termination, TestSetup
from edtest.record import STOP_TEXT, StopCode, StopReason
from edtest.run.block import demand_block, run_phase
from edtest.signals import (
    COL_CMD_SPEED_RPM,
    COL_CMD_TORQUE_NM,
    COL_MEAS_SPEED_RPM,
    COL_MEAS_TORQUE_NM,
    COL_STATUS_BITS,
    COL_TIME_S,
)
from edtest.vehicle import compute_demand, vehicle_speed_kmh

#: Ramp-down after the excitation, rpm/s, and the settling time at standstill, s.
RAMP_RPM_PER_S = 1000.0
SETTLE_S = 1.0
#: Length of the excerpt of the excitation the report shows (its liveliest stretch), s.
EXCERPT_S = 2.0


@dataclass(frozen=True)
class LatencyIdentification:
    """The identification's result: both paths' fits and the excitation it used."""

    speed: LatencyFit
    torque: LatencyFit
    excitation_s: float
    excerpt: dict[str, list[float]] = field(default_factory=dict)
    method: str = ("the cycle's first seconds driven without preview; delay of the measurement "
                   "behind the command by least squares (edtest.control.identify)")

    def extras(self) -> dict[str, Any]:
        """Plain data for the run record's extras (and the report): both fits (with their
        residual curves), the excitation's length and an excerpt of its data."""
        return {"speed": asdict(self.speed), "torque": asdict(self.torque),
                "excitation_s": self.excitation_s, "excerpt": self.excerpt,
                "method": self.method}


def excerpt(rows: np.ndarray, dt_s: float, length_s: float = EXCERPT_S) -> dict[str, list[float]]:
    """The liveliest ``length_s`` of the excitation (largest spread of the speed command):
    time from the excitation's start (s), speed commands and measurements (rpm), torque
    commands and measurements (N*m), every sample."""
    n = min(rows.shape[0], max(2, int(round(length_s / dt_s))))
    if rows.shape[0] == 0:
        return {}
    cmd = rows[:, COL_CMD_SPEED_RPM]
    starts = np.arange(0, rows.shape[0] - n + 1, max(1, n // 4))
    first = int(starts[np.argmax([np.ptp(cmd[a:a + n]) for a in starts])])
    sl = slice(first, first + n)
    return {"time_s": rows[sl, COL_TIME_S].tolist(),
            "cmd_speed_rpm": rows[sl, COL_CMD_SPEED_RPM].tolist(),
            "meas_speed_rpm": rows[sl, COL_MEAS_SPEED_RPM].tolist(),
            "cmd_torque_nm": rows[sl, COL_CMD_TORQUE_NM].tolist(),
            "meas_torque_nm": rows[sl, COL_MEAS_TORQUE_NM].tolist()}


def excitation_block(setup: TestSetup) -> tuple[np.ndarray, int]:
    """Demand rows of the excitation (cycle start + ramp to 0 + settle) and its fitted length."""
    dt = setup.control.dt_s
    cycle = load_cycle(setup.cycle, speed_unit=setup.cycle_speed_unit)
    demand = compute_demand(cycle.resample(dt), setup.vehicle, setup.conversion, setup.eds)
    block = demand_block(demand)
    n = min(block.shape[0], max(10, int(round(setup.control.identify_s / dt))))
    head = block[:n]
    last_rpm = float(head[-1, D_SPEED_RPM])
    ramp = int(math.ceil(abs(last_rpm) / RAMP_RPM_PER_S / dt)) + 1
    tail = np.zeros((ramp + int(round(SETTLE_S / dt)), head.shape[1]))
    tail[:ramp, D_SPEED_RPM] = np.linspace(last_rpm, 0.0, ramp + 1)[1:]
    tail[:, D_SPEED_KMH] = vehicle_speed_kmh(tail[:, D_SPEED_RPM], setup.vehicle)
    out = np.concatenate([head, tail])
    out[:, D_CYCLE_TIME_S] = np.arange(out.shape[0]) * dt
    out[n:, D_TORQUE_NM] = 0.0
    return np.ascontiguousarray(out), n


def identify_latency(setup: TestSetup, bench: Any, *, max_delay_s: float = 0.4
                     ) -> tuple[LatencyIdentification | None, StopReason | None, np.ndarray]:
    """Run the excitation on ``bench`` and fit both latencies.

    Returns the identification (None when a limit, a fault, an error or the operator stopped
    the excitation), that stop, and the excitation's recorded rows (float64[n, N_CHANNELS]:
    the run record's rows when it stopped there).
    """
    run_setup = replace(setup, termination=Termination(soc_threshold=-math.inf),
                        control=replace(setup.control, mode="none"))
    control = make_control(run_setup)
    control.meas[:] = bench.exchange(control.prepared_command())
    bench.begin_phase("latency_identification")
    block, n_fit = excitation_block(setup)
    out, code, message = run_phase(bench, block, control)
    if code != 0:
        t_stop = (out.shape[0] - 1) * setup.control.dt_s
        what = message or STOP_TEXT[StopCode(code)]
        return None, StopReason(StopCode(code), f"latency identification: {what} at "
                                f"t = {t_stop:.2f} s", t_stop, 0), out
    rows = out[:n_fit]
    dt = setup.control.dt_s
    t = rows[:, COL_TIME_S]
    # rows where a limit acted (status bits: torque, current, power, dyno) show the limit, not
    # the delay: left out, with a margin of the largest delay searched
    limited = rows[:, COL_STATUS_BITS] != 0.0
    margin = int(math.ceil(max_delay_s / dt))
    near = np.convolve(limited.astype(float), np.ones(2 * margin + 1), mode="same") > 0.0
    speed = fit_delay(t, rows[:, COL_CMD_SPEED_RPM], rows[:, COL_MEAS_SPEED_RPM], dt, max_delay_s,
                      valid=~near)
    torque = fit_delay(t, rows[:, COL_CMD_TORQUE_NM], rows[:, COL_MEAS_TORQUE_NM], dt,
                       max_delay_s, valid=~near)
    return LatencyIdentification(speed, torque, n_fit * dt, excerpt(rows, dt)), None, out


def with_identified(setup: TestSetup, ident: LatencyIdentification | dict[str, Any]) -> TestSetup:
    """The setup with the controller's latency estimates set to the identified ones (from the
    identification, or its :meth:`LatencyIdentification.extras` as a run folder keeps them)."""
    data = ident.extras() if isinstance(ident, LatencyIdentification) else ident
    return replace(setup, control=replace(
        setup.control, speed_latency_s=float(data["speed"]["latency_s"]),
        torque_latency_s=float(data["torque"]["latency_s"])))

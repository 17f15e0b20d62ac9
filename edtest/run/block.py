"""One block of control steps on any bench: the bench's own runner, or the shared loop in Python.

:func:`run_block` is what the run loop calls for each chunk. A backend with a block runner of
its own (:meth:`edtest.bench.base.Bench.run_block`; SimBench: one compiled kernel) runs it;
every other backend gets :func:`python_block`: the shared control step
(:func:`edtest.control.system.control_step`), then :meth:`~edtest.bench.base.Bench.exchange`,
step after step (what CanBench uses, paced in real time). :func:`demand_block` turns a cycle's
demand into the rows those blocks read (the runner's and the identification's).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from edtest.bench.base import Bench
from edtest.control.preview import (
    D_BRAKE_POWER_W,
    D_CYCLE_TIME_S,
    D_SPEED_KMH,
    D_SPEED_RPM,
    D_TORQUE_NM,
    N_DEMAND,
)
from edtest.control.system import ControlSystem, control_step
from edtest.record import StopCode
from edtest.signals import N_CHANNELS


def demand_block(demand: Any) -> np.ndarray:
    """One cycle's demand as control-step rows (``D_*`` columns), the final sample left out.

    The cycle repeats with period = its duration: its last sample is the next repetition's
    first (both at t = duration), so the block holds samples 0 .. n-2.
    """
    n = len(demand.time_s) - 1 if len(demand.time_s) > 1 else 1
    block = np.zeros((n, N_DEMAND), dtype=np.float64)
    block[:, D_CYCLE_TIME_S] = demand.time_s[:n]
    block[:, D_SPEED_KMH] = demand.speed_kmh[:n]
    block[:, D_SPEED_RPM] = demand.motor_speed_rpm[:n]
    block[:, D_TORQUE_NM] = demand.motor_torque_nm[:n]
    block[:, D_BRAKE_POWER_W] = demand.brake_power_w[:n]
    return block


def python_block(bench: Bench, demand: np.ndarray, n_steps: int, control: ControlSystem,
                 out: np.ndarray) -> tuple[int, int]:
    """Run up to ``n_steps`` control steps: the shared control step, then ``bench.exchange``.

    Parameters
    ----------
    bench
        Any bench; only its :meth:`~edtest.bench.base.Bench.exchange` is used.
    demand
        Demand block, float64[n_steps + look-ahead, N_DEMAND]
        (``edtest.control.preview.D_*`` columns).
    n_steps
        Steps to run (fewer if the control step reports a stop).
    control
        The control system (``edtest.control.system.make_control``); its ``meas`` must hold
        the newest measurement, its state is advanced in place.
    out
        Recording rows, float[>= n_steps, N_CHANNELS]; row k is written at step k.

    Returns
    -------
    (steps, stop_code)
        Rows written and the stop code of the last step (0: none). On Ctrl-C the
        ``KeyboardInterrupt`` propagates; ``control.step`` counts the rows written.
    """
    model, state, meas, cmd = control.model, control.state, control.meas, control.cmd
    for k in range(n_steps):
        code = control_step(k, demand, model, state, meas, cmd, out[k])
        if code != 0:
            return k + 1, code
        meas[:] = bench.exchange(cmd)
    return n_steps, 0


def run_block(bench: Bench, demand: np.ndarray, n_steps: int, control: ControlSystem,
              out: np.ndarray) -> tuple[int, int]:
    """Run up to ``n_steps`` control steps on ``bench``: its own block runner, or :func:`python_block`.

    Parameters and result as :func:`python_block`.
    """
    result = bench.run_block(demand, n_steps, control, out)
    if result is None:
        return python_block(bench, demand, n_steps, control, out)
    return result


def run_phase(bench: Bench, block: np.ndarray, control: ControlSystem
              ) -> tuple[np.ndarray, int, str]:
    """Run a whole phase before the cycles (latency identification, torque step) on ``bench``.

    The phase's demand ``block`` (float64[n, N_DEMAND]) is padded with its last row for the
    look-ahead. Ctrl-C, SIGTERM, SIGHUP and any error in the loop stop it like a limit does:
    the rows recorded so far are kept and the caller stops the bench safely.

    Returns
    -------
    (rows, stop_code, message)
        The recorded rows, float64[steps, N_CHANNELS]; the stop code (0: the phase ran to its
        end; ``StopCode.INTERRUPTED`` or ``StopCode.ERROR`` for an exception); for those two,
        the one-line reason ("" otherwise).
    """
    pad = np.concatenate([block, np.repeat(block[-1:], 4, axis=0)])
    out = np.zeros((block.shape[0], N_CHANNELS), dtype=np.float64)
    message = ""
    try:
        steps, code = run_block(bench, pad, block.shape[0], control, out)
    except KeyboardInterrupt as interrupt:  # Ctrl-C, SIGTERM, SIGHUP: the record is kept
        steps, code = control.step, int(StopCode.INTERRUPTED)
        message = f"interrupted by the operator ({getattr(interrupt, 'name', 'SIGINT')})"
    except Exception as error:  # noqa: BLE001 - a failed CAN write, a bug: stop safely, keep it
        steps, code = control.step, int(StopCode.ERROR)
        message = f"error in the run loop: {type(error).__name__}: {error}"
    return out[:steps], code, message

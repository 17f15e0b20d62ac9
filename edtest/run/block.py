"""One block of control steps on any bench: the bench's own runner, or the shared loop in Python.

:func:`run_block` is what the run loop calls for each chunk. A backend with a block runner of
its own (:meth:`edtest.bench.base.Bench.run_block`; SimBench: one compiled kernel) runs it;
every other backend gets :func:`python_block`: the shared control step
(:func:`edtest.control.system.control_step`), then :meth:`~edtest.bench.base.Bench.exchange`,
step after step (what CanBench uses, paced in real time).
"""

from __future__ import annotations

import numpy as np

from edtest.bench.base import Bench
from edtest.control.system import ControlSystem, control_step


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

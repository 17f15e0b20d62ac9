"""The control system between steps (:class:`ControlSystem`) and how a test setup makes it.

:func:`make_control` packs the setup's control, battery and termination parameters (with the
values derived from them) into the float slots of :mod:`edtest.control.layout` and starts the
state at the plan's initial SOC, step 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from edtest.constants import J_PER_WH, M_PER_KM
from edtest.control.battery_state import battery_command
from edtest.control.layout import CONTROL_PARAMS, CONTROL_STATE, CP, CS, ControlConstants, ControlDerived, ControlVars
from edtest.control.monitor import limit_vector
from edtest.control.preview import MODES
from edtest.errors import ModelError
from edtest.params import BatteryParams, TestSetup
from edtest.plant.battery import (
    SOC_BASES,
    charge_capacity_as,
)
from edtest.plant.battery_models import MODEL_THEVENIN, battery_model
from edtest.plant.thevenin import MAX_PAIRS
from edtest.vectors import (
    CMD_ENABLE,
    N_CMD,
    N_MEAS,
)
from edtest.vehicle import vehicle_speed_kmh


@dataclass
class ControlSystem:
    """The control system's plain state between steps.

    Attributes
    ----------
    model
        Parameters (constant during a run).
    state
        float64[N_CS]: step count, SOC, cycle index, last stop code, its value and limit.
    meas
        float64[N_MEAS]: the newest measurement from the bench.
    cmd
        float64[N_CMD]: the command of the current step.
    """

    model: ControlConstants
    state: np.ndarray
    meas: np.ndarray
    cmd: np.ndarray

    @property
    def soc(self) -> float:
        """Battery model SOC, 0..1."""
        return float(self.state[CS.SOC])

    @property
    def step(self) -> int:
        """Control steps done since the run started."""
        return int(self.state[CS.STEP])

    @property
    def time_s(self) -> float:
        """Time of the next step, s."""
        return self.step * float(self.model.p[CP.DT_S])

    @property
    def cycle_index(self) -> int:
        """Index of the cycle being driven."""
        return int(self.state[CS.CYCLE_INDEX])

    @cycle_index.setter
    def cycle_index(self, value: int) -> None:
        self.state[CS.CYCLE_INDEX] = value

    def prepared_command(self) -> np.ndarray:
        """The command before the test starts: battery simulator set for the SOC, enable 0."""
        cmd = np.zeros(N_CMD, dtype=np.float64)
        battery_command(self.model, self.state, self.soc, cmd)
        cmd[CMD_ENABLE] = 0.0
        return cmd


def make_control(setup: TestSetup, *, mode: str | None = None) -> ControlSystem:
    """The control system for a setup, at SOC = ``battery.initial_soc`` and step 0.

    Parameters
    ----------
    setup
        The test setup (control, battery, limits, termination, vehicle).
    mode
        Override of ``setup.control.mode`` (``"none"`` or ``"preview"``), e.g. for a torque step.
    """
    c, b, term = setup.control, setup.battery, setup.termination
    derived = ControlDerived(
        mode=MODES[mode or c.mode],
        speed_latency_ticks=c.speed_latency_s / c.dt_s,
        torque_latency_ticks=c.torque_latency_s / c.dt_s,
        capacity_j=b.capacity_wh * J_PER_WH,
        max_time_s=math.inf if term.max_time_s is None else term.max_time_s,
        kmh_per_rpm=float(vehicle_speed_kmh(1.0, setup.vehicle)),
        trace_lost_s=math.inf if term.trace_lost_after_s is None else term.trace_lost_after_s,
        max_distance_m=math.inf if term.max_distance_km is None else term.max_distance_km * M_PER_KM,
        stop_on_request=1.0 if term.stop_on_request else 0.0,
        soc_basis=float(_soc_basis(b.soc_basis)),
        capacity_as=charge_capacity_as(b.capacity_wh * J_PER_WH, b.ocv_soc, b.ocv_v),
        **_thevenin_slots(b))
    p = CONTROL_PARAMS.pack(control=c, battery=b, termination=term, derived=derived)
    model = ControlConstants(p, limit_vector(setup.limits), np.asarray(b.ocv_soc, dtype=np.float64),
                             np.asarray(b.ocv_v, dtype=np.float64), *_thevenin_tables(b))
    th = b.thevenin
    pack_temp = (th.thermal.initial_temp_c if th is not None and th.thermal is not None
                 else th.temp_c[0] if th is not None else ControlVars.pack_temp_c)
    state = CONTROL_STATE.pack(state=ControlVars(soc=b.initial_soc, pack_temp_c=pack_temp))
    return ControlSystem(model, state, np.zeros(N_MEAS, dtype=np.float64),
                         np.zeros(N_CMD, dtype=np.float64))


def _soc_basis(name: str) -> int:
    try:
        return SOC_BASES[name]
    except KeyError:
        raise ModelError(f"battery.soc_basis {name!r}: expected one of "
                         f"{', '.join(SOC_BASES)}") from None


def _thevenin_slots(b: BatteryParams) -> dict[str, float]:
    """The battery model's slots of ``ControlDerived``."""
    th = b.thevenin
    model = battery_model(b.model)
    if model.code == MODEL_THEVENIN and th is None:
        raise ModelError(f"battery.model {b.model}: the Thevenin tables (battery.thevenin) are missing")
    thermal = th.thermal if th is not None else None
    return dict(battery_model=float(model.code),
                rc_pairs=float(th.pairs) if th is not None and model.code == MODEL_THEVENIN else 0.0,
                ocv_table_2d=1.0 if th is not None and th.ocv_v is not None else 0.0,
                pack_thermal=1.0 if thermal is not None else 0.0,
                pack_heat_capacity_j_per_k=thermal.heat_capacity_j_per_k if thermal else 1.0,
                pack_thermal_resistance_k_per_w=thermal.thermal_resistance_k_per_w if thermal else 1.0,
                pack_ambient_temp_c=thermal.ambient_temp_c if thermal else 25.0)


def _thevenin_tables(b: BatteryParams) -> tuple[np.ndarray, ...]:
    """(soc, temp, ocv[soc, temp], r0[soc, temp], r[soc, 3], tau[soc, 3]) for ControlConstants."""
    th = b.thevenin
    if th is None:
        one = np.zeros(1)
        return one, one.copy(), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, MAX_PAIRS)), \
            np.ones((1, MAX_PAIRS))
    n = len(th.soc)
    r = np.zeros((n, MAX_PAIRS))
    tau = np.ones((n, MAX_PAIRS))
    r[:, :th.pairs] = np.asarray(th.r_ohm, dtype=np.float64)
    tau[:, :th.pairs] = np.asarray(th.tau_s, dtype=np.float64)
    ocv = (np.asarray(th.ocv_v, dtype=np.float64) if th.ocv_v is not None
           else np.zeros((n, len(th.temp_c))))
    return (np.asarray(th.soc, dtype=np.float64), np.asarray(th.temp_c, dtype=np.float64), ocv,
            np.asarray(th.r0_ohm, dtype=np.float64), r, tau)

"""The battery simulator's state from the control system's battery model, each step.

:func:`battery_command` writes the simulator's set-points for the model's SOC (OCV(SOC) and R,
or the Thevenin model's OCV(SOC, T) less its RC overpotentials and R0(SOC, T)) and its current
limits; :func:`thevenin_update` advances the RC pairs and the pack temperature at the measured
current. Both run inside :func:`edtest.control.system.control_step` (compiled or not).
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from edtest.control.layout import CP, CS, ControlConstants
from edtest.plant.battery import (
    charge_limit_a,
    interp_table,
    ocv_v,
)
from edtest.plant.battery_models import MODEL_THEVENIN
from edtest.plant.thevenin import interp_2d, pack_temp_step, rc_step
from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
)


@register_jitable(inline="always")  # into control_step when compiled (ControlConstants: 10 arrays)
def battery_command(cm: ControlConstants, cs: np.ndarray, soc: float, cmd: np.ndarray) -> float:
    """Write the battery simulator's state for this SOC into ``cmd``; returns OCV, V.

    R_int: voltage set-point OCV(SOC), resistance R. Thevenin: set-point OCV(SOC, T) minus the RC
    overpotentials, resistance R0(SOC, T) (the simulator adds the ohmic drop).
    """
    p = cm.p
    if p[CP.BATTERY_MODEL] == MODEL_THEVENIN:
        temp = cs[CS.PACK_TEMP_C]
        if p[CP.OCV_TABLE_2D] > 0.5:
            ocv = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_ocv)
        else:
            ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
        cmd[CMD_BAT_VOLTAGE_V] = ocv - (cs[CS.V_RC1_V] + cs[CS.V_RC2_V] + cs[CS.V_RC3_V])
        cmd[CMD_BAT_RESISTANCE_OHM] = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_r0)
    else:
        ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
        cmd[CMD_BAT_VOLTAGE_V] = ocv
        cmd[CMD_BAT_RESISTANCE_OHM] = p[CP.BAT_RESISTANCE_OHM]
    cs[CS.OCV_V] = ocv
    cmd[CMD_BAT_MAX_DISCHARGE_A] = p[CP.BAT_MAX_DISCHARGE_CURRENT_A]
    cmd[CMD_BAT_MAX_CHARGE_A] = charge_limit_a(soc, p[CP.BAT_MAX_CHARGE_CURRENT_A],
                                               p[CP.BAT_CHARGE_TAPER_START_SOC])
    return ocv


@register_jitable
def thevenin_update(cm: ControlConstants, cs: np.ndarray, soc: float, current_a: float,
                    dt_s: float) -> None:
    """Advance the RC pairs and the pack temperature over the last step at the measured current."""
    p = cm.p
    temp = cs[CS.PACK_TEMP_C]
    r0 = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_r0)
    heat = current_a * current_a * r0
    for k in range(int(p[CP.RC_PAIRS])):
        r = interp_table(soc, cm.th_soc, cm.th_r[:, k])
        tau = interp_table(soc, cm.th_soc, cm.th_tau[:, k])
        v = rc_step(cs[CS.V_RC1_V + k], current_a, r, tau, dt_s)
        cs[CS.V_RC1_V + k] = v
        if r > 0.0:
            heat += v * v / r
    if p[CP.PACK_THERMAL] > 0.5:
        cs[CS.PACK_TEMP_C] = pack_temp_step(temp, heat, p[CP.PACK_AMBIENT_TEMP_C],
                                            p[CP.PACK_THERMAL_RESISTANCE_K_PER_W],
                                            p[CP.PACK_HEAT_CAPACITY_J_PER_K], dt_s)

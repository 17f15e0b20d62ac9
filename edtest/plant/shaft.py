"""The bench's shaft line as two masses: EDS rotor, dyno side, and the coupling between them.

Referred to the motor shaft (omega_1 = EDS rotor speed, omega_2 = dyno-side speed, both rad/s;
theta = phi_1 - phi_2 the twist of the coupling, rad)::

    J_1 d(omega_1)/dt = T_eds - T_c              T_eds: the EDS's torque at its shaft end
    J_2 d(omega_2)/dt = T_c + T_dyno             T_dyno: the dyno's torque at the motor shaft
    d(theta)/dt = omega_1 - omega_2
    T_c = k theta + c (omega_1 - omega_2)        the coupling torque, what the in-line flange reads

k is the torsional stiffness of the line (couplings, flange, shafts in series), c its damping,
set from a damping ratio zeta: c = 2 zeta sqrt(k J_eff), J_eff = J_1 J_2 / (J_1 + J_2). The
torsional mode lies at f_0 = sqrt(k / J_eff) / (2 pi).

The system is linear, so one sub-step h with both torques held (zero-order hold) is stepped
exactly: x+ = A x + B u with x = (omega_1, omega_2, theta), u = (T_eds, T_dyno), A = e^(F h) and
B = int_0^h e^(F s) ds G from the matrix exponential of the augmented system (``shaft_zoh``,
Python, once per plant). The step itself (``shaft_step``) is 15 multiplications, stable for any
stiffness and sub-step.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable
from scipy.linalg import expm

#: Length of the flattened (A, B) pair: A row-major 3 x 3, then B row-major 3 x 2.
N_SHAFT_ZOH = 15


def damping_nm_s_per_rad(stiffness_nm_per_rad: float, damping_ratio: float, j1_kgm2: float,
                         j2_kgm2: float) -> float:
    """Coupling damping c = 2 zeta sqrt(k J_eff), N*m*s/rad."""
    j_eff = j1_kgm2 * j2_kgm2 / (j1_kgm2 + j2_kgm2)
    return 2.0 * damping_ratio * math.sqrt(stiffness_nm_per_rad * j_eff)


def torsional_frequency_hz(stiffness_nm_per_rad: float, j1_kgm2: float, j2_kgm2: float) -> float:
    """Undamped torsional mode of the two-mass line, Hz."""
    j_eff = j1_kgm2 * j2_kgm2 / (j1_kgm2 + j2_kgm2)
    return math.sqrt(stiffness_nm_per_rad / j_eff) / (2.0 * math.pi)


def shaft_zoh(j1_kgm2: float, j2_kgm2: float, stiffness_nm_per_rad: float,
              damping_nm_s_per_rad_: float, h_s: float) -> np.ndarray:
    """The exact zero-order-hold step matrices (A, B) of the two-mass line, flattened.

    Parameters
    ----------
    j1_kgm2, j2_kgm2
        EDS rotor and dyno-side inertia at the motor shaft, kg*m^2.
    stiffness_nm_per_rad, damping_nm_s_per_rad_
        Coupling stiffness k (N*m/rad) and damping c (N*m*s/rad).
    h_s
        Sub-step, s.

    Returns
    -------
    numpy.ndarray
        float64[N_SHAFT_ZOH]: A (3 x 3, row-major) then B (3 x 2, row-major).
    """
    k, c = stiffness_nm_per_rad, damping_nm_s_per_rad_
    f = np.array([[-c / j1_kgm2, c / j1_kgm2, -k / j1_kgm2],
                  [c / j2_kgm2, -c / j2_kgm2, k / j2_kgm2],
                  [1.0, -1.0, 0.0]])
    g = np.array([[1.0 / j1_kgm2, 0.0], [0.0, 1.0 / j2_kgm2], [0.0, 0.0]])
    aug = np.zeros((5, 5))
    aug[:3, :3] = f
    aug[:3, 3:] = g
    e = expm(aug * h_s)
    return np.concatenate([e[:3, :3].ravel(), e[:3, 3:].ravel()]).astype(np.float64)


@register_jitable
def shaft_step(zoh: np.ndarray, off: int, w1: float, w2: float, theta: float, t_eds: float,
               t_dyno: float) -> tuple[float, float, float]:
    """One exact sub-step of the shaft line: (omega_1, omega_2, theta) after it.

    Parameters
    ----------
    zoh
        Vector holding ``shaft_zoh``'s 15 values from index ``off``.
    off
        Index of A[0, 0] in ``zoh``.
    w1, w2, theta
        Rotor speed, dyno-side speed (rad/s) and coupling twist (rad) at the sub-step's start.
    t_eds, t_dyno
        EDS and dyno torques held over the sub-step (motor shaft), N*m.
    """
    a = zoh
    o = off
    n1 = (a[o] * w1 + a[o + 1] * w2 + a[o + 2] * theta
          + a[o + 9] * t_eds + a[o + 10] * t_dyno)
    n2 = (a[o + 3] * w1 + a[o + 4] * w2 + a[o + 5] * theta
          + a[o + 11] * t_eds + a[o + 12] * t_dyno)
    n3 = (a[o + 6] * w1 + a[o + 7] * w2 + a[o + 8] * theta
          + a[o + 13] * t_eds + a[o + 14] * t_dyno)
    return n1, n2, n3


@register_jitable
def coupling_torque_nm(stiffness_nm_per_rad: float, damping: float, w1: float, w2: float,
                       theta: float) -> float:
    """T_c = k theta + c (omega_1 - omega_2): the torque in the coupling (the flange), N*m."""
    return stiffness_nm_per_rad * theta + damping * (w1 - w2)

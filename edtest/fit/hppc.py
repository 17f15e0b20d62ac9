"""R0 and RC pairs per SOC from a hybrid pulse power characterisation (HPPC) test.

Input: a CSV with ``time_s``, ``current_a`` (+ = discharge) and ``voltage_v``, recorded from a
full, rested pack, and the capacity (Ah). The SOC of every sample comes from coulomb counting
from SOC = 100 %.

Each *discharge pulse* (current above ``min_current_a`` for at most ``max_pulse_s``, after a rest)
is fitted with the Thevenin model of :mod:`edtest.plant.thevenin`, over the pulse and the rest
that follows it (up to the next change of current)::

    V_k = OCV_0 + k_OCV (SOC_k - SOC_0) - I_k R0 - sum_i v_i,k
    v_i,k = exp(-dt/tau_i) v_i,k-1 + R_i (1 - exp(-dt/tau_i)) I_k     (v_i = 0 after the rest)

with :func:`scipy.optimize.least_squares` (bounded: R >= 0, dt/2 <= tau <= 20 x the window).
The current of sample k is taken as held over the interval before it. The fit error is the RMS
voltage residual of each pulse, mV. Results are sorted by SOC, highest first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from edtest.errors import InputError
from edtest.plant.thevenin import MAX_PAIRS, rc_step

COLUMNS = ("time_s", "current_a", "voltage_v")
S_PER_H = 3600.0


@dataclass(frozen=True)
class Hppc:
    """An HPPC record: samples in time order (s, A + = discharge, V)."""

    time_s: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray


@dataclass(frozen=True)
class PulseFit:
    """The model identified from one discharge pulse."""

    soc_pct: float  # SOC at the pulse start (coulomb counting), %
    current_a: float  # mean pulse current, A
    r0_ohm: float
    r_ohm: tuple[float, ...]  # one per RC pair, fastest first
    tau_s: tuple[float, ...]
    ocv_v: float  # rested voltage before the pulse
    rms_mv: float  # RMS voltage residual over the window
    samples: int


def read_hppc_csv(path: str | Path) -> Hppc:
    """Read an HPPC CSV (``time_s``, ``current_a``, ``voltage_v``).

    Raises
    ------
    InputError
        Naming the file, the line and the column, for a missing column, a value that is not a
        finite number, or a time that does not increase.
    """
    import pandas as pd

    path = Path(path)
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as error:
        raise InputError(f"cannot read the HPPC CSV ({error})", file=path) from None
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"expected columns {', '.join(COLUMNS)}, missing {', '.join(missing)} "
                         f"(got {', '.join(map(str, frame.columns))})", file=path, line=1)
    arrays = []
    for column in COLUMNS:
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            row = int(bad[0])
            raise InputError(f"expected a finite number, got {str(frame[column].iloc[row])!r}",
                             file=path, line=row + 2, field=column)
        arrays.append(values)
    t, i, v = arrays
    if t.size < 3:
        raise InputError(f"expected at least 3 samples, got {t.size}", file=path)
    step = np.flatnonzero(np.diff(t) <= 0)
    if step.size:
        row = int(step[0]) + 1
        raise InputError(f"expected increasing time, got {t[row]:g} s after {t[row - 1]:g} s",
                         file=path, line=row + 2, field="time_s")
    return Hppc(t, i, v)


def soc_by_coulomb_counting(data: Hppc, capacity_ah: float, initial_soc: float = 1.0) -> np.ndarray:
    """SOC (0..1) at every sample, from ``initial_soc`` and the current held before each sample."""
    dt = np.diff(data.time_s, prepend=data.time_s[0])
    return initial_soc - np.cumsum(data.current_a * dt) / (capacity_ah * S_PER_H)


def find_pulses(data: Hppc, *, min_current_a: float, max_pulse_s: float = 60.0,
                min_rest_s: float = 10.0) -> list[tuple[int, int, int]]:
    """Discharge pulses as (first pulse sample, first sample after it, end of its rest window).

    A pulse is a run of samples with current > ``min_current_a``, preceded by at least
    ``min_rest_s`` of rest (|I| <= min_current_a / 10) and lasting at most ``max_pulse_s``; its
    window runs to the next sample where the rest after it ends.
    """
    on = data.current_a > min_current_a
    rest = np.abs(data.current_a) <= min_current_a / 10.0
    t = data.time_s
    pulses = []
    k = 1
    n = t.size
    while k < n:
        if on[k] and not on[k - 1]:
            start = k
            end = start
            while end < n and on[end]:
                end += 1
            j = start - 1
            while j > 0 and rest[j - 1]:
                j -= 1
            rested = rest[start - 1] and t[start - 1] - t[j] >= min_rest_s
            window = end
            while window < n and rest[window]:
                window += 1
            if rested and t[end - 1] - t[start - 1] <= max_pulse_s and window - end >= 3:
                pulses.append((start, end, window))
            k = end
        else:
            k += 1
    return pulses


def model_voltage(theta: np.ndarray, t: np.ndarray, i: np.ndarray, soc: np.ndarray,
                  pairs: int) -> np.ndarray:
    """The Thevenin model's voltage over a window (sample 0 rested), parameters ``theta``.

    ``theta`` = [OCV_0, k_OCV, R0, R_1, ln tau_1, ..., R_n, ln tau_n].
    """
    ocv0, k_ocv, r0 = theta[0], theta[1], theta[2]
    r = theta[3::2][:pairs]
    tau = np.exp(theta[4::2][:pairs])
    v_rc = np.zeros(pairs)
    out = np.empty(t.size)
    out[0] = ocv0 - i[0] * r0
    for k in range(1, t.size):
        dt = t[k] - t[k - 1]
        for p in range(pairs):
            v_rc[p] = rc_step(v_rc[p], i[k], r[p], tau[p], dt)
        out[k] = ocv0 + k_ocv * (soc[k] - soc[0]) - i[k] * r0 - v_rc.sum()
    return out


def fit_pulse(data: Hppc, soc: np.ndarray, pulse: tuple[int, int, int], pairs: int) -> PulseFit:
    """Fit R0 and ``pairs`` RC pairs to one pulse window (see the module docstring)."""
    start, end, window = pulse
    sl = slice(start - 1, window)
    t, i, v, s = data.time_s[sl], data.current_a[sl], data.voltage_v[sl], soc[sl]
    i_pulse = float(np.mean(data.current_a[start:end]))
    span = float(t[-1] - t[0])
    dt_min = float(np.min(np.diff(t)))
    ocv0 = float(v[0])
    r0_guess = max((ocv0 - float(v[1])) / i_pulse, 1e-6)
    total = max((ocv0 - float(data.voltage_v[end - 1])) / i_pulse - r0_guess, 1e-6)
    pulse_s = float(t[end - start] - t[0])
    taus = np.geomspace(max(2 * dt_min, pulse_s / 10.0), max(span / 3.0, 4 * dt_min), pairs)
    theta0 = [ocv0, 0.0, r0_guess]
    lo = [ocv0 - 0.2 * abs(ocv0) - 1.0, -10.0 * abs(ocv0) - 1.0, 0.0]
    hi = [ocv0 + 0.2 * abs(ocv0) + 1.0, 10.0 * abs(ocv0) + 1.0, np.inf]
    for tau in taus:
        theta0 += [total / pairs, math.log(tau)]
        lo += [0.0, math.log(dt_min / 2.0)]
        hi += [np.inf, math.log(20.0 * span)]
    fit = least_squares(lambda th: model_voltage(th, t, i, s, pairs) - v, np.array(theta0),
                        bounds=(np.array(lo), np.array(hi)), x_scale="jac", method="trf",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    th = fit.x
    order = np.argsort(th[4::2][:pairs])
    r = tuple(float(th[3 + 2 * p]) for p in order)
    tau = tuple(float(math.exp(th[4 + 2 * p])) for p in order)
    rms = float(np.sqrt(np.mean(fit.fun ** 2)))
    return PulseFit(soc_pct=float(soc[start - 1]) * 100.0, current_a=i_pulse, r0_ohm=float(th[2]),
                    r_ohm=r, tau_s=tau, ocv_v=ocv0, rms_mv=rms * 1000.0, samples=int(t.size))


def fit_hppc(data: Hppc, capacity_ah: float, pairs: int, *,
             min_current_a: float | None = None, max_pulse_s: float = 60.0) -> list[PulseFit]:
    """Identify R0 and the RC pairs at every discharge pulse of an HPPC record.

    Parameters
    ----------
    data
        The record (:func:`read_hppc_csv`).
    capacity_ah
        Pack capacity, Ah (SOC by coulomb counting from 100 %).
    pairs
        RC pairs, 1..3.
    min_current_a
        Current above which a sample is in a pulse; default C/20 of the capacity.
    max_pulse_s
        Longest discharge that is a pulse (longer ones are the SOC steps between pulses).

    Raises
    ------
    InputError
        For a bad ``pairs`` or capacity, or a record without a usable pulse.
    """
    if not 1 <= pairs <= MAX_PAIRS:
        raise InputError(f"expected 1 to {MAX_PAIRS} RC pairs, got {pairs}", field="--pairs")
    if not capacity_ah > 0:
        raise InputError(f"expected a capacity > 0 Ah, got {capacity_ah:g}", field="--capacity-ah")
    threshold = capacity_ah / 20.0 if min_current_a is None else min_current_a
    soc = soc_by_coulomb_counting(data, capacity_ah)
    pulses = find_pulses(data, min_current_a=threshold, max_pulse_s=max_pulse_s)
    if not pulses:
        raise InputError(f"no discharge pulse found (current > {threshold:g} A for at most "
                         f"{max_pulse_s:g} s after a rest, then a rest)", field="current_a")
    fits = [fit_pulse(data, soc, p, pairs) for p in pulses]
    return sorted(fits, key=lambda f: -f.soc_pct)


def as_json(fits: list[PulseFit]) -> dict[str, object]:
    """The ``--json`` object: per identified pulse SOC, R0, R and tau of each pair, fit error."""
    return {
        "soc_pct": [round(f.soc_pct, 3) for f in fits],
        "r0_ohm": [f.r0_ohm for f in fits],
        "r_ohm": [list(f.r_ohm) for f in fits],
        "tau_s": [list(f.tau_s) for f in fits],
        "ocv_v": [f.ocv_v for f in fits],
        "rms_mv": [f.rms_mv for f in fits],
    }


def plan_block(fits: list[PulseFit], temp_c: float) -> str:
    """The plan's ``battery:`` keys for this model (SOC increasing, one temperature)."""
    rows = sorted(fits, key=lambda f: f.soc_pct)

    def vec(values: list[float], digits: int) -> str:
        return "[" + ", ".join(f"{v:.{digits}g}" for v in values) + "]"

    lines = [
        "  model: thevenin",
        "  thevenin:",
        f"    # identified by edtest fit-battery from {len(rows)} discharge pulses at {temp_c:g} degC",
        f"    soc_pct: {vec([f.soc_pct for f in rows], 5)}",
        f"    temp_c: [{temp_c:g}]",
        "    ocv_v: [" + ", ".join(f"[{f.ocv_v:.6g}]" for f in rows) + "]   # rested, per SOC",
        "    r0_ohm: [" + ", ".join(f"[{f.r0_ohm:.5g}]" for f in rows) + "]",
        "    r_ohm: [" + ", ".join(vec(list(f.r_ohm), 5) for f in rows) + "]",
        "    tau_s: [" + ", ".join(vec(list(f.tau_s), 5) for f in rows) + "]",
        "    # thermal: {heat_capacity_j_per_k: ..., thermal_resistance_k_per_w: ..., "
        "ambient_temp_c: ..., initial_temp_c: ...}   (the pack's; not identifiable from HPPC)",
    ]
    return "\n".join(lines)


def fit_battery_command(csv: str, pairs: int, capacity_ah: float, *, as_json_out: bool,
                        temp_c: float = 25.0, max_pulse_s: float = 60.0) -> int:
    """``edtest fit-battery HPPC.csv --pairs N --capacity-ah Q [--json]``."""
    import json

    data = read_hppc_csv(csv)
    fits = fit_hppc(data, capacity_ah, pairs, max_pulse_s=max_pulse_s)
    if as_json_out:
        print(json.dumps(as_json(fits)))
        return 0
    head = f"{'SOC %':>7s} {'I A':>8s} {'R0 mOhm':>9s}" + "".join(
        f" {'R' + str(p + 1) + ' mOhm':>9s} {'tau' + str(p + 1) + ' s':>8s}" for p in range(pairs))
    print(f"{csv}: {len(fits)} discharge pulses, {pairs} RC pair(s), capacity {capacity_ah:g} Ah")
    print(head + f" {'fit error mV':>13s}")
    for f in fits:
        cells = "".join(f" {r * 1e3:9.3f} {tau:8.2f}" for r, tau in zip(f.r_ohm, f.tau_s, strict=False))
        print(f"{f.soc_pct:7.2f} {f.current_a:8.1f} {f.r0_ohm * 1e3:9.3f}{cells} {f.rms_mv:13.3f}")
    worst = max(fits, key=lambda f: f.rms_mv)
    print(f"fit error: RMS {np.sqrt(np.mean([f.rms_mv ** 2 for f in fits])):.3f} mV over all pulses, "
          f"worst {worst.rms_mv:.3f} mV at SOC {worst.soc_pct:.1f} %")
    print("\nplan block (under battery:):")
    print(plan_block(fits, temp_c))
    return 0

"""The plan's demand against the envelopes of what runs it, before any run (``plan validate``).

The motor demand of the plan's cycle (:func:`edtest.vehicle.compute_demand`, on the cycle's own
samples) is compared with

- the EDS envelope (maximum speed; T_max(omega) = min(T_peak, P_peak / omega) when motoring,
  min(T_regen, P_regen / omega) when regenerating),
- the limit monitor's speed and torque limits (``limits``),
- the dynamometer's maximum speed and torque (``plant.dyno``; both at the motor shaft, as the
  plant applies them: the dyno must hold the EDS torque plus the rotor's and its own inertia),
- the efficiency map's speed and torque range (beyond it the plant holds eta at the map's edge),
- the battery's power at its minimum voltage (``min_voltage_v`` x ``max_discharge_current_a``),
- and, under the paper's regeneration rule, the energy the cycle spends.

Each problem is a :class:`Finding` placed at the file and line of the plan value it concerns
(the value the demand exceeds). **Errors** mean the plan cannot be run as written (a speed above
the EDS's, the dyno's or the limit monitor's maximum; a torque above the dyno's rating or the
limit monitor's): ``plan validate`` and a run refuse it. **Warnings** are true but runnable: the
EDS is torque-limited for part of the cycle, the map is clamped, the battery is short at its
minimum voltage, the paper rule recovers more than the cycle spends. Every message gives the
numbers: the demand, where in the cycle, the limit, and how long and how much energy is affected.

Energies and times use the forward-difference convention of
:func:`edtest.vehicle.demand_summary`: sample k holds on [t_k, t_k+1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from edtest.constants import J_PER_KWH, KMH_PER_MPS, PCT_PER_UNIT, W_PER_KW
from edtest.errors import EdtestError, PlanError
from edtest.params import TestSetup
from edtest.plan.yamlfile import PathKey, dotted
from edtest.vehicle import Demand

Severity = Literal["error", "warning"]
#: ``place(path)`` -> (file, line) of the plan value at ``path`` (line None when unknown).
Place = Callable[[PathKey], tuple[str, int | None]]


@dataclass(frozen=True)
class Finding:
    """One envelope problem of a plan.

    Attributes
    ----------
    severity
        ``"error"`` (the plan cannot be run as written) or ``"warning"``.
    field
        Dotted plan path of the value concerned, e.g. ``eds.max_power_kw``.
    message
        What the cycle demands, where, and what the limit gives, with units.
    file, line
        Where that value was written (the plan, or its vehicle file); line None when unknown.
    """

    severity: Severity
    field: str
    message: str
    file: str
    line: int | None = None

    def error(self) -> PlanError:
        """This finding as a :class:`~edtest.errors.PlanError` (for a refusal)."""
        return PlanError(self.message, file=self.file, line=self.line, field=self.field)

    def format(self) -> str:
        """One line: ``plan.yaml:31 eds.max_power_kw: [warning: ]the cycle demands ...``."""
        where = self.file + (f":{self.line}" if self.line else "")
        prefix = "warning: " if self.severity == "warning" else ""
        return f"{where} {self.field}: {prefix}{self.message}"


@dataclass(frozen=True)
class _Ctx:
    """The demand of one cycle with the envelope values it is compared with (SI)."""

    demand: Demand
    setup: TestSetup
    hold_s: np.ndarray  # how long each sample holds, s (0 for the last)
    omega_radps: np.ndarray
    delivered_nm: np.ndarray  # the demand clipped to the EDS envelope
    t_max_nm: np.ndarray  # motoring limit at each sample (0 above max speed)
    t_min_nm: np.ndarray  # regen limit at each sample (<= 0)

    def at(self, k: int) -> str:
        """``t = 612.0 s`` of sample ``k``."""
        return f"t = {self.demand.time_s[k]:.1f} s"


def context(demand: Demand, setup: TestSetup) -> _Ctx:
    """The demand with its hold times and the EDS envelope at each sample."""
    eds = setup.eds
    t = demand.time_s
    hold = np.append(np.diff(t), 0.0)
    w = demand.motor_speed_radps
    with np.errstate(divide="ignore"):
        t_max = np.minimum(eds.max_torque_nm, np.where(w > 0, eds.max_power_w / w, np.inf))
        t_min = -np.minimum(eds.max_regen_torque_nm,
                            np.where(w > 0, eds.max_regen_power_w / w, np.inf))
    t_max = np.where(demand.motor_speed_rpm >= eds.max_speed_rpm, 0.0, t_max)
    delivered = np.clip(demand.motor_torque_nm, t_min, t_max)
    return _Ctx(demand, setup, hold, w, delivered, t_max, t_min)


def _kwh(power_w: np.ndarray, hold_s: np.ndarray) -> float:
    return float(np.sum(power_w * hold_s) / J_PER_KWH)


def _pct(part: float, whole: float) -> float:
    return PCT_PER_UNIT * part / whole if whole > 0 else 0.0


# --- speeds and torques the bench cannot run ------------------------------------------------
def speed_findings(c: _Ctx, eds_at: PathKey, place: Place) -> list[Finding]:
    """Errors: the demand's peak speed above the EDS's, the dyno's or the limit monitor's maximum.

    ``eds_at`` is the plan path of the EDS section (``("eds",)`` or ``("systems", i, "eds")``).
    """
    d, s = c.demand, c.setup
    k = int(np.argmax(d.motor_speed_rpm))
    peak_rpm = float(d.motor_speed_rpm[k])
    demand = f"the cycle demands {peak_rpm:.1f} rpm at {c.at(k)} ({d.speed_kmh[k]:.1f} km/h)"
    out = []
    for path, limit_rpm, what in (
            (eds_at + ("max_speed_rpm",), s.eds.max_speed_rpm, "the EDS gives {} rpm"),
            (("plant", "dyno", "max_speed_rpm"), s.dyno.max_speed_rpm,
             "the dyno gives {} rpm at the motor shaft"),
            (("limits", "max_speed_rpm"), s.limits.max_speed_rpm,
             "the limit monitor stops the run above {} rpm")):
        if peak_rpm > limit_rpm:
            over_s = float(np.sum(c.hold_s[d.motor_speed_rpm > limit_rpm]))
            out.append(_finding("error", path, place,
                                f"{demand}, {what.format(f'{limit_rpm:.1f}')} (above it for "
                                f"{over_s:.1f} s of the cycle)"))
    return out


def dyno_torque_nm(c: _Ctx) -> np.ndarray:
    """Torque the dyno must apply at the motor shaft to follow the cycle's speed, N*m.

    T_dm = (J_rotor + J_dyno) d(omega)/dt - T_eds, with T_eds the demand within the EDS envelope
    and d(omega)/dt by forward difference (0 at the last sample).
    """
    w, t = c.omega_radps, c.demand.time_s
    alpha = np.zeros_like(w)
    alpha[:-1] = np.diff(w) / np.diff(t)
    inertia = c.setup.eds.rotor_inertia_kgm2 + c.setup.dyno.inertia_kgm2
    return inertia * alpha - c.delivered_nm


def torque_findings(c: _Ctx, place: Place) -> list[Finding]:
    """Errors: the dyno's torque beyond its rating, the EDS torque beyond the limit monitor's."""
    s = c.setup
    out = []
    t_dm = dyno_torque_nm(c)
    k = int(np.argmax(np.abs(t_dm)))
    if abs(t_dm[k]) > s.dyno.max_torque_nm:
        inertia_nm = t_dm[k] + c.delivered_nm[k]
        over_s = float(np.sum(c.hold_s[np.abs(t_dm) > s.dyno.max_torque_nm]))
        out.append(_finding("error", ("plant", "dyno", "max_torque_nm"), place,
                            f"the dyno must apply {abs(t_dm[k]):.1f} N*m at the motor shaft at "
                            f"{c.at(k)} (EDS torque {c.delivered_nm[k]:.1f} N*m, inertia torque "
                            f"(J_rotor + J_dyno) d(omega)/dt {inertia_nm:.1f} N*m), its rating is "
                            f"{s.dyno.max_torque_nm:.1f} N*m "
                            f"(above it for {over_s:.1f} s of the cycle)"))
    k = int(np.argmax(np.abs(c.delivered_nm)))
    if abs(c.delivered_nm[k]) > s.limits.max_torque_nm:
        out.append(_finding("error", ("limits", "max_torque_nm"), place,
                            f"the EDS delivers {c.delivered_nm[k]:.1f} N*m at {c.at(k)}, the limit "
                            f"monitor stops the run above {s.limits.max_torque_nm:.1f} N*m"))
    return out


# --- the EDS envelope: torque-limited parts of the cycle ------------------------------------
def eds_findings(c: _Ctx, eds_at: PathKey, place: Place) -> list[Finding]:
    """Warnings: the demand beyond the EDS's torque or power (motoring and regenerating).

    Each names the peak demand, the limit, how long that limit binds and the share of the
    demanded (motoring or regenerated) shaft energy the EDS does not deliver.
    """
    d, eds = c.demand, c.setup.eds
    w, torque = c.omega_radps, d.motor_torque_nm
    power_w = torque * w
    running = d.motor_speed_rpm < eds.max_speed_rpm  # above it: the speed error says it
    drive_base = eds.max_torque_nm * w <= eds.max_power_w
    regen_base = eds.max_regen_torque_nm * w <= eds.max_regen_power_w
    out = []
    for sign, base, limit, kind in ((1.0, drive_base, c.t_max_nm, "motoring"),
                                    (-1.0, regen_base, c.t_min_nm, "regenerated")):
        short = running & (sign * (torque - limit) > 0.0)
        total_kwh = _kwh(np.maximum(sign * power_w, 0.0), c.hold_s)
        for torque_bound, key in ((True, "max_torque_nm"), (False, "max_power_kw")):
            if sign < 0:
                key = key.replace("max_", "max_regen_")
            where = short & (base if torque_bound else ~base)
            if not where.any():
                continue
            lost_kwh = _kwh(np.where(where, sign * (torque - limit) * w, 0.0), c.hold_s)
            if torque_bound:
                k = int(np.argmax(np.where(where, sign * torque, -np.inf)))
                peak, gives = f"{torque[k]:.1f} N*m", f"{sign * getattr(eds, key):.1f} N*m"
            else:
                k = int(np.argmax(np.where(where, sign * power_w, -np.inf)))
                peak = f"{power_w[k] / W_PER_KW:.1f} kW"
                gives = f"{sign * getattr(eds, key.replace('_kw', '_w')) / W_PER_KW:.1f} kW"
            out.append(_finding(
                "warning", eds_at + (key,), place,
                f"the cycle demands {peak} at {c.at(k)}, the EDS gives {gives} (torque-limited "
                f"for {float(np.sum(c.hold_s[where])):.1f} s, "
                f"{_pct(lost_kwh, total_kwh):.1f} % of the {kind} energy)"))
    return out


# --- the efficiency map's range --------------------------------------------------------------
def map_findings(c: _Ctx, speed_rpm: np.ndarray, torque_nm: np.ndarray, eds_at: PathKey,
                 place: Place) -> list[Finding]:
    """Warnings: the EDS envelope reaches beyond the map's speeds or torques (clamped there).

    Parameters
    ----------
    speed_rpm, torque_nm
        The map's grid axes, rpm and N*m.
    """
    eds, d = c.setup.eds, c.demand
    path = eds_at + ("efficiency_map_file",)
    out = []
    n_top = float(speed_rpm[-1])
    if eds.max_speed_rpm > n_top:
        beyond = d.motor_speed_rpm > n_top
        out.append(_finding("warning", path, place,
                            f"the map covers {speed_rpm[0]:.1f} to {n_top:.1f} rpm, the EDS runs to "
                            f"{eds.max_speed_rpm:.1f} rpm: beyond the map eta is held at its edge "
                            f"(the cycle spends {float(np.sum(c.hold_s[beyond])):.1f} s beyond it; "
                            f"its peak is {float(d.motor_speed_rpm.max()):.1f} rpm)"))
    t_lo, t_hi = float(torque_nm[0]), float(torque_nm[-1])
    if eds.max_torque_nm > t_hi or -eds.max_regen_torque_nm < t_lo:
        beyond = (c.delivered_nm > t_hi) | (c.delivered_nm < t_lo)
        out.append(_finding("warning", path, place,
                            f"the map covers {t_lo:.1f} to {t_hi:.1f} N*m, the EDS runs from "
                            f"{-eds.max_regen_torque_nm:.1f} to {eds.max_torque_nm:.1f} N*m: "
                            f"beyond the map eta is held at its edge (the cycle spends "
                            f"{float(np.sum(c.hold_s[beyond])):.1f} s beyond it)"))
    return out


# --- the battery at its minimum voltage ------------------------------------------------------
def electrical_power_w(c: _Ctx, eta: np.ndarray) -> np.ndarray:
    """DC power the EDS draws for the delivered demand, W (+ = drawn): P / eta motoring,
    P eta regenerating, with ``eta`` the map's efficiency at each sample."""
    mech_w = c.delivered_nm * c.omega_radps
    return np.where(mech_w > 0.0, mech_w / eta, mech_w * eta)


def _cells(grid: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell index and fraction of each ``x`` on ``grid``, clamped to its ends (as
    :func:`edtest.plant.eds.grid_cell`, vectorised)."""
    i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    return i, np.clip((x - grid[i]) / (grid[i + 1] - grid[i]), 0.0, 1.0)


def map_eta(speed_rpm: np.ndarray, torque_nm: np.ndarray, map_speed_rpm: np.ndarray,
            map_torque_nm: np.ndarray, map_eta_grid: np.ndarray) -> np.ndarray:
    """eta(N, T) at each sample: the plant's bilinear map lookup, clamped to the map's edges
    (:func:`edtest.plant.eds.map_efficiency` on arrays; rpm, N*m)."""
    i, fi = _cells(map_speed_rpm, np.abs(speed_rpm))
    j, fj = _cells(map_torque_nm, torque_nm)
    g = map_eta_grid
    return ((1.0 - fi) * ((1.0 - fj) * g[i, j] + fj * g[i, j + 1])
            + fi * ((1.0 - fj) * g[i + 1, j] + fj * g[i + 1, j + 1]))


def battery_findings(c: _Ctx, eta: np.ndarray, place: Place) -> list[Finding]:
    """Warning: the EDS's peak DC power above what the battery gives at its minimum voltage."""
    b = c.setup.battery
    dc_w = electrical_power_w(c, eta)
    available_w = b.min_voltage_v * b.max_discharge_current_a
    k = int(np.argmax(dc_w))
    if dc_w[k] <= available_w:
        return []
    short_s = float(np.sum(c.hold_s[dc_w > available_w]))
    return [_finding("warning", ("battery", "max_discharge_current_a"), place,
                     f"the EDS draws up to {dc_w[k] / W_PER_KW:.1f} kW at {c.at(k)} "
                     f"({c.delivered_nm[k] * c.omega_radps[k] / W_PER_KW:.1f} kW at the shaft, "
                     f"eta {eta[k] * PCT_PER_UNIT:.1f} % from the map), the battery gives "
                     f"{b.min_voltage_v:.1f} V x {b.max_discharge_current_a:.1f} A = "
                     f"{available_w / W_PER_KW:.1f} kW at its minimum voltage (short for "
                     f"{short_s:.1f} s of the cycle)")]


# --- the paper's regeneration rule -----------------------------------------------------------
def regen_findings(c: _Ctx, place: Place) -> list[Finding]:
    """Warning: under the paper rule, the cycle recovers more shaft energy than it spends."""
    conv = c.setup.conversion
    if conv.regen_rule != "paper":
        return []
    power_w = c.delivered_nm * c.omega_radps
    spent_kwh = _kwh(np.maximum(power_w, 0.0), c.hold_s)
    recovered_kwh = _kwh(np.maximum(-power_w, 0.0), c.hold_s)
    if recovered_kwh <= spent_kwh:
        return []
    v_mps = c.demand.speed_kmh / KMH_PER_MPS
    braking_kwh = _kwh(np.maximum(-c.demand.force_n, 0.0) * v_mps, c.hold_s)
    return [_finding("warning", ("conversion", "regen_torque_nm"), place,
                     f"the paper rule with T_k = {conv.regen_torque_nm:.1f} N*m recovers "
                     f"{recovered_kwh:.2f} kWh at the shaft a cycle, more than the "
                     f"{spent_kwh:.2f} kWh it spends ({_pct(recovered_kwh, spent_kwh):.1f} %; "
                     f"braking frees {braking_kwh:.2f} kWh at the wheels): the battery gains "
                     "charge over the cycle")]


def torque_step_findings(setup: TestSetup, eds_at: PathKey, place: Place) -> list[Finding]:
    """Errors: a torque step the bench cannot run as written.

    The step's speed must be inside the EDS, dyno and limit-monitor speeds, and both its torques
    inside the EDS envelope at that speed (the constant-torque / constant-power curve; a torque
    the EDS cannot give is no step response, it is the envelope's clip) and inside the limit
    monitor's torque.
    """
    from edtest.constants import RPM_PER_RADPS
    from edtest.plant.eds import torque_envelope

    step, eds = setup.torque_step, setup.eds
    if step is None:
        return []
    out = []
    speed_max = min(eds.max_speed_rpm, setup.dyno.max_speed_rpm, setup.limits.max_speed_rpm)
    if abs(step.speed_rpm) >= speed_max:
        out.append(_finding("error", ("torque_step", "speed_rpm"), place,
                            f"the torque step runs at {step.speed_rpm:.1f} rpm, the bench allows "
                            f"below {speed_max:.1f} rpm (EDS {eds.max_speed_rpm:.1f}, dyno "
                            f"{setup.dyno.max_speed_rpm:.1f}, limit monitor "
                            f"{setup.limits.max_speed_rpm:.1f} rpm)"))
        return out
    t_max, t_min = torque_envelope(step.speed_rpm / RPM_PER_RADPS, eds.max_torque_nm,
                                   eds.max_power_w, eds.max_speed_rpm / RPM_PER_RADPS,
                                   eds.max_regen_torque_nm, eds.max_regen_power_w)
    for key in ("from_torque_nm", "to_torque_nm"):
        torque = float(getattr(step, key))
        if not t_min <= torque <= t_max:
            out.append(_finding("error", ("torque_step", key), place,
                                f"{torque:.1f} N*m at {step.speed_rpm:.1f} rpm is outside the EDS "
                                f"envelope there ({t_min:.1f} ... {t_max:.1f} N*m, "
                                f"{dotted(eds_at)}): the EDS would clip the step"))
        elif abs(torque) > setup.limits.max_torque_nm:
            out.append(_finding("error", ("torque_step", key), place,
                                f"{torque:.1f} N*m: the limit monitor stops the run above "
                                f"{setup.limits.max_torque_nm:.1f} N*m"))
    return out


def _finding(severity: Severity, path: PathKey, place: Place, message: str) -> Finding:
    file, line = place(path)
    return Finding(severity, dotted(path), message, file, line)


# --- a whole plan ----------------------------------------------------------------------------
def setup_findings(setup: TestSetup, place: Place, eds_at: PathKey = ("eds",)) -> list[Finding]:
    """Every envelope finding of one drive system's setup (errors first, then warnings).

    Parameters
    ----------
    setup
        The run's SI setup (:meth:`edtest.plan.Plan.to_setup`).
    place
        Where a plan value was written: ``place(("eds", "max_power_kw"))`` -> (file, line).
    eds_at
        The plan path of this drive system's EDS section.

    Raises
    ------
    EdtestError
        The cycle, the map or a vehicle value cannot be used (the loader reports those first).
    """
    from edtest.cycles import load_cycle
    from edtest.plant.eds import map_arrays
    from edtest.vehicle import compute_demand

    cycle = load_cycle(setup.cycle, speed_unit=setup.cycle_speed_unit)
    c = context(compute_demand(cycle, setup.vehicle, setup.conversion, setup.eds), setup)
    speed_rpm, torque_nm, eta_grid = map_arrays(setup.eds)
    eta = map_eta(c.demand.motor_speed_rpm, c.delivered_nm, speed_rpm, torque_nm, eta_grid)
    found = (speed_findings(c, eds_at, place) + torque_findings(c, place)
             + eds_findings(c, eds_at, place) + map_findings(c, speed_rpm, torque_nm, eds_at, place)
             + battery_findings(c, eta, place) + regen_findings(c, place)
             + torque_step_findings(setup, eds_at, place))
    return sorted(found, key=lambda f: f.severity != "error")


def plan_findings(plan: Any) -> list[Finding]:
    """Every envelope finding of a loaded cycle plan, for each of its drive systems.

    A characterisation plan has no cycle: no findings. A comparison plan's systems are checked
    one by one; a finding they share (the dyno, the battery) is given once.
    """
    if getattr(plan, "kind", "cycle") != "cycle":
        return []
    marks, file = plan.source.marks, str(plan.path)

    def place(path: PathKey) -> tuple[str, int | None]:
        where = marks.value(tuple(path))
        return (where.file, where.line) if where else (file, None)

    systems: list[tuple[str | None, PathKey]] = [(None, ("eds",))]
    if plan.systems:
        systems = [(s.name, ("systems", i, "eds")) for i, s in enumerate(plan.systems)]
    out: list[Finding] = []
    for name, eds_at in systems:
        try:
            found = setup_findings(plan.to_setup(name), place, eds_at)
        except EdtestError as error:  # not expected after load_plan: say it, never a traceback
            found = [Finding("error", dotted(eds_at), f"cannot compute the demand: {error}", file)]
        out += [f for f in found if f not in out]
    return sorted(out, key=lambda f: f.severity != "error")


def refuse_errors(findings: list[Finding]) -> list[Finding]:
    """Raise the error findings (one :class:`PlanError`, or ``PlanErrors`` for several); return
    the warnings."""
    from edtest.plan.messages import raise_all

    raise_all([f.error() for f in findings if f.severity == "error"])
    return [f for f in findings if f.severity == "warning"]

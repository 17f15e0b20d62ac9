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

The checks are :mod:`~edtest.plan.envelope_drive` (speeds, torques, the EDS envelope, the map's
range, the torque step) and :mod:`~edtest.plan.envelope_power` (battery power, regeneration), on
the shared :mod:`~edtest.plan.findings`; this module runs them for a whole plan.

Energies and times use the forward-difference convention of
:func:`edtest.vehicle.demand_summary`: sample k holds on [t_k, t_k+1).
"""

from __future__ import annotations

from typing import Any

from edtest.errors import EdtestError
from edtest.params import TestSetup
from edtest.plan.envelope_drive import eds_findings, map_findings, speed_findings, torque_findings, torque_step_findings
from edtest.plan.envelope_power import battery_findings, map_eta, regen_findings
from edtest.plan.findings import Finding, Place, context
from edtest.plan.yamlfile import PathKey, dotted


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

    A characterisation plan has no cycle: its set-point speeds are checked against the EDS, the
    limit monitor and the dynamometer (:func:`characterisation_findings`). A comparison plan's
    systems are checked one by one; a finding they share (the dyno, the battery) is given once.
    """
    kind = getattr(plan, "kind", "cycle")
    if kind not in ("cycle", "characterisation"):
        return []
    marks, file = plan.source.marks, str(plan.path)

    def place(path: PathKey) -> tuple[str, int | None]:
        where = marks.value(tuple(path))
        return (where.file, where.line) if where else (file, None)

    if kind == "characterisation":
        return characterisation_findings(plan, place)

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


def characterisation_findings(plan: Any, place: Place) -> list[Finding]:
    """A characterisation plan's set-point speeds above the EDS's maximum speed, the limit
    monitor's or the dynamometer's: errors (such a grid point drives the bench into its
    over-speed limit instead of measuring; points above the envelope's torque are skipped, not
    those above its speed)."""
    c = plan.characterisation
    ceilings = sorted([
        (float(plan.eds.max_speed_rpm), "eds.max_speed_rpm", "the EDS gives"),
        (float(plan.limits.max_speed_rpm), "limits.max_speed_rpm",
         "the limit monitor stops the run above"),
        (float(plan.plant.dyno.max_speed_rpm), "plant.dyno.max_speed_rpm", "the dynamometer gives"),
    ])
    limit, name, gives = ceilings[0]
    asked: list[tuple[PathKey, float]] = [
        (("characterisation", "map", "speeds_rpm"), max(c.map.speeds_rpm)),
        (("characterisation", "thermal", "precondition_speed_rpm"), c.thermal.precondition_speed_rpm),
        (("characterisation", "thermal", "cool_down_speed_rpm"), c.thermal.cool_down_speed_rpm),
    ]
    if c.external is not None:
        asked.append((("characterisation", "external", "speeds_rpm"), max(c.external.speeds_rpm)))
    if c.continuous is not None:
        asked.append((("characterisation", "continuous", "speed_rpm"), c.continuous.speed_rpm))
    out = []
    for path, speed in asked:
        if speed > limit:
            where, line = place(path)
            out.append(Finding("error", dotted(path), f"the plan asks for {speed:g} rpm, {gives} "
                               f"{limit:g} rpm ({name})", where, line))
    return out


def refuse_errors(findings: list[Finding]) -> list[Finding]:
    """Raise the error findings (one :class:`PlanError`, or ``PlanErrors`` for several); return
    the warnings."""
    from edtest.plan.messages import raise_all

    raise_all([f.error() for f in findings if f.severity == "error"])
    return [f for f in findings if f.severity == "warning"]

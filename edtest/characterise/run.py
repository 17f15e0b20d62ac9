"""Run a characterisation plan on an open bench: the whole sequence, into a :class:`CharRecord`.

::

    with open_bench("sim", plan.to_setup()) as bench:
        record = run_characterisation(plan, bench, meta=plan.meta())

The order: preconditioning, the map sweep (every voltage, every point in the grid's order), the
external characteristic, the continuous-power search. A stop (a limit, a fault, Ctrl-C) ends the
sequence; the bench is brought to its safe state and everything measured so far is kept.
"""

from __future__ import annotations

import datetime as _dt
import math
import re
import time
from collections.abc import Callable
from typing import Any

import edtest
from edtest.bench.base import Bench
from edtest.characterise.driver import BenchStopped, SetpointDriver, new_recording
from edtest.characterise.grid import build_grid
from edtest.characterise.record import CharRecord
from edtest.characterise.sweep import Sequencer
from edtest.constants import PCT_PER_UNIT
from edtest.record import StopCode, StopReason

#: ``progress(text)`` between points.
Progress = Callable[[str], None]


def expected_bench_s(plan: Any, n_points: int) -> float:
    """A first guess of the sweep's bench time, s (sizes the recording)."""
    m = plan.characterisation.map
    return n_points * (m.settle.window_s + m.measure_s + 2.0) + 600.0


def run_characterisation(plan: Any, bench: Bench, *, meta: dict[str, Any] | None = None,
                         progress: Progress | None = None, instruments: Any = None,
                         instruments_source: str = "plan") -> CharRecord:
    """Run the plan's characterisation on ``bench`` and return its record.

    ``instruments`` (an ``InstrumentsModel``) replaces the plan's instrument accuracies, e.g. with
    the bench profile's (:func:`bench_instruments`); ``instruments_source`` says where they are
    from, for the report.
    """
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    wall0 = time.perf_counter()
    c = plan.characterisation
    setup = plan.to_setup()
    m = c.map
    points, skipped = build_grid(m.dc_voltages_v, m.speeds_rpm, torques_nm=m.torque.torques_nm,
                                 fractions=m.torque.fractions, eds=setup.eds, dyno=setup.dyno)
    recording = new_recording(expected_bench_s(plan, len(points)), setup.control.dt_s)
    driver = SetpointDriver(bench, setup, recording)
    instruments = instruments or c.instruments
    seq = Sequencer(driver, setup, c, instruments)
    record = CharRecord(setup=setup, stop=StopReason(StopCode.RUNNING, "running", 0.0, 0),
                        skipped=skipped, dt_s=setup.control.dt_s)
    phase = "preconditioning"
    try:
        seq.precondition()
        phase = "map sweep"
        for k, point in enumerate(points):
            record.points.append(seq.measure_point(point))
            if progress is not None:
                progress(f"map point {k + 1} of {len(points)}  bench time {driver.time_s:.0f} s")
        phase = "external characteristic"
        record.external = seq.external(
            None if progress is None else lambda what, k, n: progress(f"{what} {k} of {n}"))
        phase = "continuous power"
        record.continuous = seq.continuous(  # kept as 1 s means, not at full rate
            None if progress is None else lambda what, k, n: progress(f"{what}: attempt {k}"))
        t = driver.time_s
        record.stop = StopReason(StopCode.MAX_TIME, f"characterisation completed at t = {t:.1f} s",
                                 t, 0)
        seq.d.ramp_to(0.0, 0.0, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
    except BenchStopped as stopped:
        record.stop = StopReason(stopped.stop.code, f"{phase}: {stopped.stop.message}",
                                 stopped.stop.time_s, 0)
        bench.safe_stop(record.stop.message)
    record.pauses = seq.pauses
    record.data = recording.data().copy()
    record.extras.update(bench.extras())
    identity = getattr(bench, "identity", None)
    volts = ", ".join(f"{v:g}" for v in m.dc_voltages_v)
    record.meta = {
        "edtest_version": edtest.__version__,
        "bench_kind": getattr(identity, "kind", type(bench).__name__),
        "bench_description": re.sub(  # the battery simulator holds a voltage: no pack to name
            r", battery [^,]*kWh", f", battery simulator in voltage mode ({volts} V)",
            getattr(identity, "description", "")),
        "cycle_name": "steady-state characterisation",
        "started_utc": started,
        "bench_time_s": driver.time_s,
        "wall_s": time.perf_counter() - wall0,
        "controller": "set-points (dyno speed, EDS torque, battery simulator voltage)",
        **(meta or {}),
    }
    record.settings = {
        "dc_voltages_v": list(m.dc_voltages_v),
        "threshold": c.high_efficiency_threshold_pct / PCT_PER_UNIT,
        "settle": m.settle.model_dump(), "measure_s": m.measure_s,
        "map_torques_nm": _map_torques(plan, setup),
        "instruments": instruments.model_dump(), "instruments_source": instruments_source,
        "continuous": None if c.continuous is None else c.continuous.model_dump(),
        "external": None if c.external is None else c.external.model_dump(),
        "n_grid": len(points) + len(skipped),
    }
    return record


def _map_torques(plan: Any, setup: Any) -> list[float]:
    m = plan.characterisation.map
    if m.map_torques_nm is not None:
        return list(m.map_torques_nm)
    if m.torque.torques_nm is not None:
        return list(m.torque.torques_nm)
    eds = setup.eds
    return [f * eds.max_torque_nm if f > 0 else f * eds.max_regen_torque_nm
            for f in m.torque.fractions if not math.isclose(f, 0.0)]


def bench_instruments(plan: Any, profile: Any) -> tuple[Any, str]:
    """The instrument accuracies of a run: the plan's, with the bench profile's keys replacing
    them; and where they are from.

    Raises
    ------
    ProfileError
        A key or value of the profile's ``instruments`` that the plan's section does not take.
    """
    from pydantic import ValidationError

    from edtest.errors import ProfileError

    base = plan.characterisation.instruments
    if not getattr(profile, "instruments", None):
        return base, "plan"
    try:
        merged = type(base).model_validate({**base.model_dump(), **profile.instruments})
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(x) for x in first["loc"])
        raise ProfileError(f"instruments.{where}: {first['msg']}", file=profile.path) from None
    return merged, f"bench profile {profile.path}"

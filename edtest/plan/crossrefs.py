"""What refers to what in a valid plan: names that must exist, sections a check needs.

Run by the loader after the schema has passed, so every value here has its type; each problem is
one :class:`~edtest.errors.PlanError` at the line of the reference that does not resolve.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from edtest.checks.registry import get_check_type
from edtest.errors import PlanError
from edtest.plan.messages import suggest
from edtest.plan.yamlfile import Marks, PathKey, dotted


def _err(message: str, marks: Marks, path: PathKey, file: Path) -> PlanError:
    w = marks.value(path)
    return PlanError(message, file=w.file if w else file, line=w.line if w else None,
                     field=dotted(path))


def _duplicates(names: Iterable[str], what: str, at: str, sub: str, marks: Marks,
                file: Path) -> list[PlanError]:
    seen: dict[str, int] = {}
    out = []
    for i, name in enumerate(names):
        if name in seen:
            first = marks.value((at, seen[name], sub))
            line = f" (first on line {first.line})" if first else ""
            out.append(_err(f"duplicate {what} {name!r}{line}", marks, (at, i, sub), file))
        else:
            seen[name] = i
    return out


def _weight_classes(cycle: str) -> dict[str, Any] | None:
    """Vehicle classes with segment weights for a built-in cycle (None: no segments)."""
    from edtest.cycles import cycle_segments, find_builtin, weight_classes

    builtin = find_builtin(cycle)
    if builtin is None or cycle_segments(builtin.name) is None:
        return None
    return weight_classes(builtin.name)


def cross_check(plan: Any, marks: Marks, file: Path) -> list[PlanError]:
    """Every unresolved reference of a schema-valid :class:`~edtest.plan.Plan`."""
    errors: list[PlanError] = []
    points = [p.name for p in plan.operating_points]
    errors += _duplicates(points, "operating point", "operating_points", "name", marks, file)
    errors += _duplicates([c.name for c in plan.checks], "check name", "checks", "name", marks, file)
    errors += _duplicates([s.name for s in plan.systems], "system name", "systems", "name", marks, file)

    road_points: list[str] = []
    if plan.road_test is not None:
        for i, row in enumerate(plan.road_test.rows):
            road_points.append(row.point)
            if row.point not in points:
                defined = suggest(row.point, points) if points else "; no operating_points defined"
                errors.append(_err(f"unknown operating point {row.point!r}{defined}", marks,
                                   ("road_test", "rows", i, "point"), file))
        errors += _duplicates(road_points, "road-test row for", "road_test", "point", marks, file)

    if plan.termination.soc_threshold_pct >= plan.battery.initial_soc_pct:
        errors.append(_err(f"expected a threshold below the initial SOC "
                           f"({plan.battery.initial_soc_pct:g} %), got "
                           f"{plan.termination.soc_threshold_pct:g}", marks,
                           ("termination", "soc_threshold_pct"), file))

    classes = _weight_classes(plan.cycle.name) if plan.cycle.name else None
    if plan.cycle.vehicle_class is not None:
        if classes is None:
            errors.append(_err(f"cycle {plan.cycle.name or plan.cycle.path!r} has no segment "
                               "weighting, so no vehicle class applies", marks,
                               ("cycle", "vehicle_class"), file))
        elif plan.cycle.vehicle_class not in classes:
            errors.append(_err(f"unknown vehicle class {plan.cycle.vehicle_class!r} for "
                               f"{plan.cycle.name}" + suggest(plan.cycle.vehicle_class, classes),
                               marks, ("cycle", "vehicle_class"), file))

    for i, check in enumerate(plan.checks):
        ctype = get_check_type(check.type)
        for section in ctype.requires if ctype else ():
            if getattr(plan, section, None) in (None, []):
                errors.append(_err(f"check type {check.type!r} needs a {section} section in the "
                                   "plan", marks, ("checks", i, "type"), file))
        for j, name in enumerate(getattr(check, "points", None) or []):
            if name not in road_points:
                errors.append(_err(f"no road-test row for {name!r}" + suggest(name, road_points),
                                   marks, ("checks", i, "points", j), file))
        if check.type == "cwtvc_weighted_consumption":
            vclass = getattr(check, "vehicle_class", None) or plan.cycle.vehicle_class
            if classes is None:
                errors.append(_err(f"needs a cycle with segments (C-WTVC), got "
                                   f"{plan.cycle.name or plan.cycle.path!r}", marks,
                                   ("checks", i, "type"), file))
            elif vclass is None:
                errors.append(_err("needs a vehicle class (cycle.vehicle_class or the check's "
                                   "vehicle_class)" + suggest("", classes), marks,
                                   ("checks", i, "type"), file))
            elif vclass not in classes:
                errors.append(_err(f"unknown vehicle class {vclass!r}" + suggest(vclass, classes),
                                   marks, ("checks", i, "vehicle_class"), file))
    errors += _allocation(plan, marks, file)
    return errors


#: The most one cycle's recording (or the torque step's) may take: steps x channels x 8 bytes.
MAX_BLOCK_BYTES = 4e9


def _allocation(plan: Any, marks: Marks, file: Path) -> list[PlanError]:
    """What the run will allocate, refused up front when one block is beyond
    :data:`MAX_BLOCK_BYTES` (a cycle CSV with a huge time gap, a tiny control step)."""
    from edtest.cycles import load_cycle
    from edtest.errors import InputError
    from edtest.signals import N_CHANNELS

    dt = plan.control.step_s
    out = []
    try:
        source = plan.cycle.path if plan.cycle.path is not None else str(plan.cycle.name)
        duration = load_cycle(source, speed_unit=plan.cycle.speed_unit).duration_s
    except (InputError, OSError, ValueError):
        duration = 0.0  # the cycle's own check reports it
    for what, seconds, at in (("one cycle", duration, ("cycle",)),
                              ("the torque step", _torque_step_s(plan), ("torque_step", "hold_s"))):
        n_bytes = seconds / dt * N_CHANNELS * 8
        if n_bytes > MAX_BLOCK_BYTES:
            out.append(_err(f"{what} ({seconds:,.0f} s at a {dt * 1e3:g} ms step) would record "
                            f"{seconds / dt:,.0f} steps x {N_CHANNELS} channels x 8 bytes = "
                            f"{n_bytes / 1e9:,.1f} GB; the limit is {MAX_BLOCK_BYTES / 1e9:g} GB "
                            "(check the cycle's time column and control.step_s)", marks, at, file))
    return out


def _torque_step_s(plan: Any) -> float:
    step = getattr(plan, "torque_step", None)
    return 0.0 if step is None else float(step.hold_s) + 2.0 * abs(step.speed_rpm) / 1000.0 + 3.0



"""The check registry: each check type is declared data (a parameter model) plus one validator.

A plan lists checks as data::

    checks:
      - name: cycle_following
        type: cycle_band
        min_share_pct: 99.0
        band_kmh: 2.0

``type`` picks a registered :class:`CheckType`; the other keys are that type's parameters, checked
by its pydantic model (unknown keys are errors). A validator is a small function registered with
:func:`register`::

    @register("speed_rms", SpeedRmsParams)
    def speed_rms(params: SpeedRmsParams, ctx: CheckContext) -> CheckResult: ...

It reads the run record and metrics in ``ctx`` and returns a :class:`CheckResult` with the
measured value, the limit as text, the unit and a one-line message. :func:`run_checks` runs a
plan's checks. A check type that needs a completed run (``needs_completed_run=True``) fails,
saying so, when the run was aborted.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from edtest.checks.reference import OperatingPoint, RoadTestRow
from edtest.checks.result import CheckResult
from edtest.metrics import Metric
from edtest.record import STOP_TEXT, RunRecord


class CheckParams(BaseModel):
    """Parameters common to every check; each type adds its own (``type`` is its Literal name)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$", max_length=64,
                      description="the check's name: the pytest item and the report row")
    type: str
    description: str = Field("", description="what the check is for (free text)")


@dataclass(frozen=True)
class Reference:
    """Plan data a check may compare against: operating regions, road-test table, weighting."""

    operating_points: dict[str, OperatingPoint] = field(default_factory=dict)
    road_test: tuple[RoadTestRow, ...] = ()
    road_test_source: str = ""
    vehicle_class: str | None = None


@dataclass
class CheckContext:
    """What a validator sees: the run record, its metrics and the plan's reference data."""

    record: RunRecord
    metrics: dict[str, Metric]
    reference: Reference = field(default_factory=Reference)
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    def metric(self, key: str) -> float:
        """The value of metric ``key`` (NaN when absent)."""
        m = self.metrics.get(key)
        return float(m.value) if m is not None else math.nan

    def why_missing(self, key: str) -> str:
        """Why metric ``key`` is not a number (its description), for a failing message."""
        m = self.metrics.get(key)
        if m is None:
            return f"metric {key} was not computed"
        text = m.description
        at = text.find("(not available")
        if at < 0:
            return text
        reason = text[at + 1:]  # "not available: ...)", the closing parenthesis its own
        return reason[:-1] if reason.endswith(")") else reason

    def cached(self, key: str, compute: Callable[[], Any]) -> Any:
        """A value computed once per run (e.g. a band analysis shared by several checks)."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]


P = TypeVar("P", bound=CheckParams)
Validator = Callable[[Any, CheckContext], CheckResult]


@dataclass(frozen=True)
class CheckType:
    """A registered check type."""

    name: str
    params: type[CheckParams]
    validate: Validator
    needs_completed_run: bool
    doc: str
    requires: tuple[str, ...] = ()


_REGISTRY: dict[str, CheckType] = {}


def register(type_name: str, params: type[P], *, needs_completed_run: bool = True,
             requires: tuple[str, ...] = ()) -> Callable[[Callable[[P, CheckContext], CheckResult]],
                                                         Callable[[P, CheckContext], CheckResult]]:
    """Register a validator for check type ``type_name`` with parameter model ``params``.

    Parameters
    ----------
    type_name
        The ``type:`` a plan writes.
    params
        A :class:`CheckParams` subclass whose ``type`` field is ``Literal[type_name]``.
    needs_completed_run
        When True, an aborted run fails this check without evaluating it.
    requires
        Plan sections the check needs (``"road_test"``, ``"torque_step"``); the plan loader
        reports a plan that has the check but not the section.
    """
    annotation = params.model_fields["type"].annotation
    if getattr(annotation, "__args__", None) != (type_name,):
        raise TypeError(f"{params.__name__}.type must be Literal[{type_name!r}]")

    def decorate(func: Callable[[P, CheckContext], CheckResult]
                 ) -> Callable[[P, CheckContext], CheckResult]:
        old = _REGISTRY.get(type_name)
        if old is not None and _origin(old.validate) != _origin(func):  # a re-import is fine
            raise ValueError(f"check type {type_name!r} is already registered "
                             f"(by {_origin(old.validate)})")
        doc = (func.__doc__ or "").strip()
        _REGISTRY[type_name] = CheckType(type_name, params, func, needs_completed_run, doc,
                                         tuple(requires))
        return func

    return decorate


def _origin(func: Callable[..., Any]) -> str:
    return f"{func.__module__}.{func.__qualname__}"


def check_types() -> dict[str, CheckType]:
    """Every registered check type, by name (the built-in ones are always registered)."""
    _load_builtins()
    return dict(_REGISTRY)


def get_check_type(type_name: str) -> CheckType | None:
    """The registered check type ``type_name``, or None."""
    _load_builtins()
    return _REGISTRY.get(type_name)


def _load_builtins() -> None:
    """Import every check-type module of the ``edtest.checks`` entry points (edtest's own too)."""
    from edtest.plugins import load_check_modules

    load_check_modules()


# --- results ----------------------------------------------------------------------------------
def fmt(value: float | None, digits: int = 4) -> str:
    """A number for people, ``digits`` significant: ``118.2``, ``0.0123``, ``12345``, ``n/a``."""
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{value:.{digits}g}" if abs(value) < 10 ** digits else f"{value:.0f}"


def result(params: CheckParams, passed: bool, measured: float, limit: str, unit: str,
           what: str, details: dict[str, Any] | None = None, note: str = "") -> CheckResult:
    """Build a :class:`CheckResult` with the standard one-line message.

    The message reads ``"<name>: <what> <measured> <unit> (limit <limit> <unit>): pass"``, plus
    ``note`` when given.
    """
    unit_text = f" {unit}" if unit and unit != "1" else ""
    message = (f"{params.name}: {what} {fmt(measured)}{unit_text} (limit {limit}{unit_text}): "
               f"{'pass' if passed else 'FAIL'}")
    if note:
        message += f"; {note}"
    return CheckResult(name=params.name, type=params.type, passed=bool(passed),
                       measured=float(measured) if measured is not None else math.nan,
                       limit=limit, unit=unit, message=message, details=dict(details or {}))


def _aborted_result(params: CheckParams, record: RunRecord) -> CheckResult:
    stop = record.stop
    why = stop.message or STOP_TEXT.get(stop.code, str(stop.code))
    message = (f"{params.name}: not evaluated: the run was aborted ({why}, at t = "
               f"{stop.time_s:.1f} s) and this check needs a completed run: FAIL")
    return CheckResult(name=params.name, type=params.type, passed=False, measured=math.nan,
                       limit="completed run", unit="", message=message,
                       details={"aborted": True, "stop_reason": why})


def run_check(params: CheckParams, ctx: CheckContext) -> CheckResult:
    """Run one check against the context."""
    ctype = get_check_type(params.type)
    if ctype is None:
        raise KeyError(f"check type {params.type!r} is not registered")
    if ctype.needs_completed_run and ctx.record.stop.aborted:
        return _aborted_result(params, ctx.record)
    return ctype.validate(params, ctx)


def run_checks(plan_checks: Any, record: RunRecord, metrics: dict[str, Metric], *,
               reference: Reference | None = None) -> list[CheckResult]:
    """Run a plan's checks against a run.

    Parameters
    ----------
    plan_checks
        A loaded :class:`~edtest.plan.Plan` (its checks and reference data are used), or a
        sequence of :class:`CheckParams`.
    record
        The run.
    metrics
        ``edtest.metrics.core.compute_metrics(record)``.
    reference
        Operating points and road-test table (taken from the plan when ``plan_checks`` is one).

    Returns
    -------
    list of CheckResult
        One per check, in plan order.
    """
    checks: Iterable[CheckParams]
    if hasattr(plan_checks, "checks") and hasattr(plan_checks, "reference"):
        checks = plan_checks.checks
        reference = reference if reference is not None else plan_checks.reference()
    else:
        checks = plan_checks
    ctx = CheckContext(record, metrics, reference or Reference())
    return [run_check(c, ctx) for c in checks]


def detail_lines(res: CheckResult) -> list[str]:
    """A check's table rows for people (the road-test comparison), one line each; [] if none."""
    rows = res.details.get("rows") if isinstance(res.details, dict) else None
    if not rows:
        return []
    out = [f"  {'operating point':30s} {'bench %':>8s} {'road %':>8s} {'dev. %':>8s}  verdict"]
    for r in rows:
        out.append(f"  {str(r.get('label') or r.get('point')):30s} {fmt(r.get('bench_pct')):>8s} "
                   f"{fmt(r.get('road_test_pct')):>8s} {fmt(r.get('deviation_pct')):>8s}  "
                   f"{'pass' if r.get('passed') else 'FAIL'} {r.get('reason') or ''}".rstrip())
    return out


def describe_types() -> Sequence[tuple[str, str, list[tuple[str, str, str]]]]:
    """(type, doc, [(parameter, type, description)]) for every check type, for docs and --help."""
    out = []
    for name, ctype in sorted(check_types().items()):
        rows = []
        for pname, f in ctype.params.model_fields.items():
            if pname in ("name", "type", "description"):
                continue
            rows.append((pname, str(f.annotation).replace("typing.", ""), f.description or ""))
        out.append((name, ctype.doc.split("\n")[0], rows))
    return out

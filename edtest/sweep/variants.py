"""A sweep's variants: the design (full grid or Latin hypercube), each validated as a plan.

Each variant is the base plan with the swept keys set (merged after the plan's vehicle file, so a
vehicle-file value is changed too), loaded by :func:`edtest.plan.load_plan` like any plan: a bad
value is an error that names the sweep file's line, the field, and the variant's values, before
anything runs. A variant's key (:attr:`Variant.key`) is the SHA-256 of the validated plan and of
the files it reads: a restarted sweep recognises the variants it has finished by it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from edtest.errors import PlanError
from edtest.plan import load_plan
from edtest.plan.messages import raise_all
from edtest.plan.yamlfile import Marks, Where
from edtest.sweep.model import Parameter, Scalar, Sweep, _number

#: At most this many variant errors are listed (the rest are counted).
MAX_ERRORS_SHOWN = 20


@dataclass
class Variant:
    """One point of the design: its index, its parameter values, its plan and its key."""

    index: int
    values: dict[str, Scalar]
    plan: Any  # edtest.plan.Plan
    key: str  # SHA-256 (hex) of the variant's plan and the files it reads

    @property
    def label(self) -> str:
        """``v0007``."""
        return f"v{self.index:04d}"

    def describe(self) -> str:
        """``variant 7 (vehicle.payload_kg=2500, vehicle.final_drive_ratio=6.5)``."""
        return f"variant {self.index} ({describe_values(self.values)})"


def describe_values(values: dict[str, Scalar]) -> str:
    """``vehicle.payload_kg=2500, vehicle.final_drive_ratio=6.5``."""
    return ", ".join(f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in values.items())


def design_points(sweep: Sweep) -> list[tuple[dict[str, Scalar], dict[str, int | None]]]:
    """The design's points: each the parameter values and, per parameter, the index of the value
    in its list (None for a value drawn from an interval), in a stable order."""
    params = sweep.parameters
    if sweep.model.design == "grid":
        out: list[tuple[dict[str, Scalar], dict[str, int | None]]] = []
        for combo in itertools.product(*(range(len(p.values)) for p in params)):
            out.append(({p.name: p.values[i] for p, i in zip(params, combo)},
                        {p.name: i for p, i in zip(params, combo)}))
        return out
    return _latin_hypercube(params, int(sweep.model.samples or 1), int(sweep.model.seed or 0))


def _latin_hypercube(params: list[Parameter], n: int, seed: int
                     ) -> list[tuple[dict[str, Scalar], dict[str, int | None]]]:
    """``n`` points of a Latin hypercube (scipy.stats.qmc, seeded): an interval maps the unit
    coordinate linearly, a list of values picks the value in whose stratum it falls."""
    from scipy.stats import qmc

    unit = qmc.LatinHypercube(d=len(params), seed=seed).random(n)
    out = []
    for row in unit:
        values: dict[str, Scalar] = {}
        index: dict[str, int | None] = {}
        for p, u in zip(params, row):
            if p.interval is not None:
                low, high = p.interval
                values[p.name] = _number(low + float(u) * (high - low), p.integer)
                index[p.name] = None
            else:
                i = min(int(u * len(p.values)), len(p.values) - 1)
                values[p.name], index[p.name] = p.values[i], i
        out.append((values, index))
    return out


def overrides(sweep: Sweep, values: dict[str, Scalar], index: dict[str, int | None]
              ) -> tuple[dict[str, Any], Marks]:
    """The variant's values as a nested mapping, with marks at the sweep file's lines."""
    data: dict[str, Any] = {}
    marks = Marks()
    by_name = {p.name: p for p in sweep.parameters}
    for name, value in values.items():
        p = by_name[name]
        node = data
        for depth, part in enumerate(p.path[:-1]):
            node = node.setdefault(part, {})
            marks.keys.setdefault(p.path[:depth + 1], p.where)
            marks.values.setdefault(p.path[:depth + 1], p.where)
        node[p.path[-1]] = value
        at = Where(str(sweep.path), p.line_of(index[name]))
        marks.values[p.path] = at
        marks.keys[p.path] = at
    return data, marks


def plan_key(plan: Any) -> str:
    """SHA-256 of a validated plan (every value, as validated) and of each file it reads."""
    h = hashlib.sha256()
    h.update(json.dumps(plan.model_dump(mode="json", exclude={"report"}), sort_keys=True,
                        default=str).encode())
    for tag, path in sorted(plan.source.files.items()):
        h.update(f"\n{tag}:".encode())
        h.update(_file_sha256(Path(path)).encode())
    return h.hexdigest()


_FILE_HASHES: dict[tuple[str, int, int], str] = {}


def _file_sha256(path: Path) -> str:
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    if key not in _FILE_HASHES:
        _FILE_HASHES[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return _FILE_HASHES[key]


def build_variants(sweep: Sweep) -> list[Variant]:
    """Every variant of the sweep, each validated as a plan.

    Raises
    ------
    PlanError
        The base plan is wrong, or is a comparison plan; or one or more variants do not validate:
        one line per error, naming the sweep file's line, the field and the variant's values.
    """
    base = load_plan(sweep.plan_path)  # the base plan's own errors first, once
    if base.systems:
        raise PlanError("a sweep's base plan must be a plain plan, not a comparison (systems:); "
                        "sweep eds keys instead, e.g. eds.efficiency_map_file: [a.csv, b.csv]",
                        file=sweep.path, line=sweep.plan_line, field="plan")
    _check_paths(sweep, base)
    variants: list[Variant] = []
    errors: list[PlanError] = []
    failed = 0
    for i, (values, index) in enumerate(design_points(sweep)):
        try:
            plan = load_plan(sweep.plan_path, overrides(sweep, values, index))
        except PlanError as error:
            failed += 1
            for e in getattr(error, "errors", [error]):
                if len(errors) < MAX_ERRORS_SHOWN:
                    errors.append(PlanError(f"{e.message} (in variant {i}: "
                                            f"{describe_values(values)})", file=e.file,
                                            line=e.line, field=e.field))
            continue
        variants.append(Variant(i, values, plan, plan_key(plan)))
    if failed > MAX_ERRORS_SHOWN:
        errors.append(PlanError(f"{failed} of {failed + len(variants)} variants do not validate "
                                f"(the first {MAX_ERRORS_SHOWN} errors are shown)",
                                file=sweep.path, line=None))
    raise_all(errors)
    return variants


def _check_paths(sweep: Sweep, base: Any) -> None:
    """Each swept key names a key of the plan (a did-you-mean otherwise)."""
    from edtest.plan.messages import fields_at, suggest
    from edtest.plan.model import Plan

    errors = []
    for p in sweep.parameters:
        if p.path[0] in ("checks", "systems", "operating_points"):
            errors.append(PlanError(f"a sweep varies plan sections, not list items ({p.path[0]}); "
                                    "change the base plan instead", file=sweep.path,
                                    line=p.where.line, field=f"parameters.{p.name}"))
            continue
        for depth in range(1, len(p.path) + 1):
            allowed = fields_at(Plan, p.path[:depth - 1])
            if allowed is None or p.path[depth - 1] not in allowed:
                shown = ".".join(p.path[:depth])
                hint = suggest(p.path[depth - 1], allowed or [])
                errors.append(PlanError(f"not a plan key: {shown}{hint}", file=sweep.path,
                                        line=p.where.line, field=f"parameters.{p.name}"))
                break
    raise_all(errors)

"""``summary.json``: the run's results for machines.

Layout (schema ``edtest.summary/1``)::

    {"schema", "identity": {...}, "verdict": "PASS|FAIL|ABORTED|NO CHECKS",
     "stop": {"code", "text", "message", "time_s", "cycle_index", "aborted"},
     "checks": [{"name", "type", "passed", "measured", "limit", "unit", "message", "details"}],
     "metrics": {key: {"value", "unit", "description"}},
     "road_test": [Table 2 rows], "setup": {TestSetup as nested dict},
     "timing": {...}, "can_log": {...} | null, "files": [{"name", "bytes", "sha256"}],
     "report": {...}, "safety": {...},
     "recording": {"full_precision", "storage_grid": {channel: quantum}}}

NaN and infinities become ``null`` (JSON has no NaN); numpy scalars and arrays become numbers and
lists; enums their name; paths strings.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.fsutil import atomic_write_text
from edtest.metrics import Metric

SCHEMA = "edtest.summary/1"


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data (NaN/inf -> None)."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set)):
        return [jsonable(v) for v in value]
    if hasattr(value, "isoformat"):
        return value.isoformat()
    return str(value)


def check_entry(r: CheckResult) -> dict[str, Any]:
    """One check result for the summary."""
    return {
        "name": r.name, "type": r.type, "passed": bool(r.passed),
        "verdict": "PASS" if r.passed else "FAIL", "measured": jsonable(r.measured),
        "limit": r.limit, "unit": r.unit, "message": r.message, "details": jsonable(r.details),
    }


def metric_entries(metrics: dict[str, Metric]) -> dict[str, dict[str, Any]]:
    """Every metric with value, unit and description."""
    return {k: {"value": jsonable(m.value), "unit": m.unit, "description": m.description}
            for k, m in metrics.items()}


def build_summary(
    *, identity: dict[str, Any], verdict: str, stop: dict[str, Any], results: list[CheckResult],
    metrics: dict[str, Metric], road_test: list[dict[str, Any]], setup: Any,
    timing: dict[str, Any] | None, can_log: dict[str, Any] | None, files: list[dict[str, Any]],
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The summary document as a dict (see the module docstring)."""
    doc = {
        "schema": SCHEMA,
        "identity": jsonable(identity),
        "verdict": verdict,
        "stop": jsonable(stop),
        "checks": [check_entry(r) for r in results],
        "metrics": metric_entries(metrics),
        "road_test": jsonable(road_test),
        "setup": jsonable(setup),
        "timing": jsonable(timing),
        "can_log": jsonable(can_log),
        "files": jsonable(files),
    }
    if extra:
        doc.update(jsonable(extra))
    return doc


def write_summary(doc: dict[str, Any], path: Path) -> Path:
    """Write ``doc`` as indented UTF-8 JSON (strict: no NaN)."""
    atomic_write_text(path, json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False) + "\n")
    return path

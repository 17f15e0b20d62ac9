"""What was tested, what came out, and why the run ended: the facts on page one.

Everything here is plain data (str, float, lists of rows) for the templates and for
``summary.json``; the templates escape every string (jinja2 autoescape), so plan text such as a
title ``<script>alert(1)</script>`` is printed as text.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import edtest
from edtest.checks.result import CheckResult
from edtest.record import STOP_TEXT, RunRecord


@dataclass(frozen=True)
class PlanCopy:
    """The plan exactly as run: its bytes, their SHA-256, and where they came from.

    Attributes
    ----------
    content
        The plan file's bytes (empty when the run had no plan file).
    sha256
        SHA-256 of ``content`` (hex), or ``""``.
    source
        Path the bytes were read from, or ``"plan text held by the run"``.
    name
        The plan's file name (``ccbc_bus.yaml``), or ``""``.
    warning
        Set when the plan file on disk no longer matches the hash recorded at run time.
    """

    content: bytes
    sha256: str
    source: str
    name: str
    warning: str = ""


def sha256_of(data: bytes) -> str:
    """Hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def resolve_plan(meta: dict[str, Any], plan_path: Path | None, plan_text: str | None) -> PlanCopy:
    """Find the plan bytes that were run.

    The run's ``meta["plan_sha256"]`` (hash taken when the plan was loaded) decides: of the file
    at ``plan_path`` and ``plan_text``, the one whose hash matches is the plan as run. Without a
    recorded hash the file wins (it is byte-exact), then the text. When neither matches, the text
    the run held is used and the report carries a warning.
    """
    recorded = str(meta.get("plan_sha256") or "").lower()
    path = Path(plan_path) if plan_path is not None else None
    if path is None and meta.get("plan_path"):
        path = Path(str(meta["plan_path"]))
    name = path.name if path is not None else ""
    candidates: list[tuple[bytes, str]] = []
    if path is not None and path.is_file():
        candidates.append((path.read_bytes(), str(path)))
    if plan_text is not None:
        candidates.append((plan_text.encode("utf-8"), "plan text held by the run"))
    if not candidates:
        return PlanCopy(b"", "", "", name, "no plan file or plan text was given to the report")
    if recorded:
        for content, source in candidates:
            if sha256_of(content) == recorded:
                return PlanCopy(content, recorded, source, name)
        content, source = candidates[-1]
        return PlanCopy(
            content,
            sha256_of(content),
            source,
            name,
            f"the plan's SHA-256 at run time was {recorded}; the plan available to the report "
            f"({source}) hashes to {sha256_of(content)}",
        )
    content, source = candidates[0]
    return PlanCopy(content, sha256_of(content), source, name)


def overall_verdict(record: RunRecord, results: list[CheckResult]) -> str:
    """``ABORTED`` (the run did not end normally), ``FAIL`` (a check failed), else ``PASS``.

    A run with no checks at all is ``NO CHECKS``: nothing was verified, so nothing passed.
    """
    if record.stop.aborted:
        return "ABORTED"
    if any(not r.passed for r in results):
        return "FAIL"
    if not results:
        return "NO CHECKS"
    return "PASS"


def stop_info(record: RunRecord) -> dict[str, Any]:
    """The stop reason: code name, text, the one-line message, time and cycle, aborted flag."""
    stop = record.stop
    text = STOP_TEXT.get(stop.code, stop.code.name)
    message = (stop.message or "").strip()
    line = message if message.lower().startswith(text.lower()) else (
        f"{text}: {message}" if message else text)
    return {
        "line": line,
        "code": stop.code.name,
        "text": text,
        "message": stop.message,
        "time_s": float(stop.time_s),
        "cycle_index": int(stop.cycle_index),
        "cycle_number": int(stop.cycle_index) + 1,
        "aborted": bool(stop.aborted),
    }


def _text(meta: dict[str, Any], key: str, default: str = "") -> str:
    value = meta.get(key)
    return default if value is None or value == "" else str(value)


def identity(record: RunRecord, plan: PlanCopy, generated_utc: datetime | None = None) -> dict[str, Any]:
    """The test identity for page one and ``summary.json``.

    Keys: ``title``, ``plan_name``, ``plan_file``, ``plan_sha256``, ``plan_warning``,
    ``edtest_version``, ``cycle_name``, ``cycle_source``, ``cycle_sha256``, ``bench_kind``,
    ``bench_description``, ``started_utc``, ``generated_utc``, ``wall_s``, ``lab``, ``operator``,
    ``notes``, ``eds_name``, ``vehicle_name``, ``duration_s``, ``n_steps``, ``dt_s``.
    Missing identity fields are ``""`` (the report prints "not recorded").
    """
    meta = record.meta
    generated = generated_utc or datetime.now(timezone.utc)
    plan_name = _text(meta, "plan_name") or (Path(plan.name).stem if plan.name else "")
    return {
        "title": _text(meta, "title") or plan_name,
        "plan_name": plan_name,
        "plan_file": plan.name,
        "plan_sha256": plan.sha256 or _text(meta, "plan_sha256"),
        "plan_warning": plan.warning,
        "edtest_version": _text(meta, "edtest_version") or edtest.__version__,
        "report_edtest_version": edtest.__version__,
        "cycle_name": _text(meta, "cycle_name") or str(record.setup.cycle),
        "cycle_source": _text(meta, "cycle_source"),
        "cycle_sha256": _text(meta, "cycle_sha256"),
        "bench_kind": _text(meta, "bench_kind"),
        "bench_description": _text(meta, "bench_description"),
        "started_utc": readable_utc(_text(meta, "started_utc")),
        "generated_utc": readable_utc(generated.isoformat()),
        "wall_s": meta.get("wall_s"),
        "lab": _text(meta, "lab"),
        "operator": _text(meta, "operator"),
        "notes": _text(meta, "notes"),
        "eds_name": record.setup.eds.name,
        "vehicle_name": record.setup.vehicle.name,
        "duration_s": float(record.duration_s),
        "n_steps": int(record.n_steps),
        "dt_s": float(record.dt_s),
        "cycles_completed": int(record.cycles_completed),
    }


def parse_utc(text: str) -> datetime | None:
    """An ISO 8601 time (``Z`` allowed) as an aware datetime in UTC; None if empty or unparseable.

    A time written without a timezone is taken to be UTC already (edtest writes ``started_utc``
    in UTC); one with an offset is converted to UTC.
    """
    if not text:
        return None
    try:
        when = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        return None
    if when.tzinfo is None:
        return when.replace(tzinfo=timezone.utc)
    return when.astimezone(timezone.utc)


def readable_utc(text: str) -> str:
    """An ISO 8601 time as ``2025-01-02 03:04:05 UTC`` (unparseable text is returned as is)."""
    when = parse_utc(text)
    return when.strftime("%Y-%m-%d %H:%M:%S UTC") if when is not None else text


def run_timestamp(meta: dict[str, Any]) -> str:
    """``YYYYmmdd-HHMMSS`` (UTC) of the run start from ``meta["started_utc"]``, else of now."""
    when = parse_utc(str(meta.get("started_utc") or "")) or datetime.now(timezone.utc)
    return when.strftime("%Y%m%d-%H%M%S")

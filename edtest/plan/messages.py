"""Turn pydantic validation errors into one line each: ``plan.yaml:42 vehicle.mass_kg: ...``.

Each error is placed with the :class:`~edtest.plan.yamlfile.Marks` of the data it came from (the
file and line of the offending value, or of the key for an unknown key, or of the enclosing
mapping for a missing key), and its message says what was expected and what was given. Unknown
keys and unknown names get a did-you-mean from :mod:`difflib`.
"""

from __future__ import annotations

import difflib
import types
import typing
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from edtest.errors import PlanError
from edtest.plan.yamlfile import Marks, PathKey, dotted


class PlanErrors(PlanError):
    """Several plan errors at once; ``str()`` gives one line per error, in file order."""

    def __init__(self, errors: Sequence[PlanError]) -> None:
        self.errors = list(errors)
        first = self.errors[0]
        super().__init__(first.message, file=first.file, line=first.line, field=first.field)

    def format(self) -> str:
        return "\n".join(e.format() for e in getattr(self, "errors", [])) or super().format()


def raise_all(errors: Sequence[PlanError]) -> None:
    """Raise nothing for no errors, the error itself for one, :class:`PlanErrors` for several."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        ordered = sorted(errors, key=lambda e: (e.file or "", e.line or 0))
        raise PlanErrors(ordered)


def suggest(word: str, candidates: Iterable[str]) -> str:
    """``"; did you mean 'mass_kg'?"`` or ``"; expected one of: a, b, c"``."""
    candidates = sorted({str(c) for c in candidates})
    match = difflib.get_close_matches(str(word), candidates, n=1, cutoff=0.6)
    if match:
        return f"; did you mean '{match[0]}'?"
    if not candidates:
        return ""
    shown = ", ".join(candidates[:12]) + (", ..." if len(candidates) > 12 else "")
    return f"; expected one of: {shown}"


def show(value: Any) -> str:
    """A given value as the message prints it (YAML-ish: ``-5``, ``'abc'``, ``null``, a list)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        text = repr(value)
        return text if len(text) <= 40 else f"a list of {len(value)} items"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _num(x: Any) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)


def describe(err: dict[str, Any], allowed: Sequence[str] | None) -> str:
    """What was expected and what was given, for one pydantic error dict."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = show(err.get("input"))
    bounds = {"greater_than": ("> ", "gt"), "greater_than_equal": (">= ", "ge"),
              "less_than": ("< ", "lt"), "less_than_equal": ("<= ", "le")}
    if kind in bounds:
        op, key = bounds[kind]
        return f"expected a number {op}{_num(ctx.get(key))}, got {got}"
    if kind == "finite_number":
        return f"expected a finite number, got {got}"
    if kind in ("float_type", "float_parsing"):
        return f"expected a number, got {got}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return f"expected a whole number, got {got}"
    if kind in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {got}"
    if kind in ("string_type", "string_sub_type"):
        return f"expected text, got {got}"
    if kind == "string_pattern_mismatch":
        return f"expected a plain name (letters, digits, _ . -), got {got}"
    if kind in ("string_too_long", "string_too_short"):
        return f"expected text of {ctx.get('max_length') or ctx.get('min_length')} characters " \
               f"at {'most' if kind == 'string_too_long' else 'least'}, got {got}"
    if kind == "literal_error":
        given = err.get("input")
        expected = str(ctx.get("expected", "")).replace(" or ", ", ")
        options = [o.strip().strip("'") for o in expected.split(",")]
        hint = suggest(given, options) if isinstance(given, str) else ""
        hint = hint if hint.startswith("; did") else ""
        return f"expected {ctx.get('expected')}, got {got}{hint}"
    if kind == "missing":
        return "missing (required)"
    if kind == "extra_forbidden":
        return "unknown key" + suggest(str(err["loc"][-1]), allowed or [])
    if kind in ("list_type", "tuple_type"):
        return f"expected a list, got {got}"
    if kind in ("dict_type", "model_type", "model_attributes_type", "dataclass_type"):
        return f"expected a mapping of keys, got {got}"
    if kind == "too_short":
        return f"expected at least {ctx.get('min_length')} items, got {ctx.get('actual_length')}"
    if kind == "too_long":
        return f"expected at most {ctx.get('max_length')} items, got {ctx.get('actual_length')}"
    if kind in ("value_error", "assertion_error"):
        msg = str(err.get("msg", ""))
        for prefix in ("Value error, ", "Assertion failed, "):
            msg = msg.removeprefix(prefix)
        return msg
    return f"{err.get('msg', 'invalid value')}, got {got}"


def data_path(loc: Sequence[Any], data: Any, missing: bool) -> PathKey:
    """The path into the data for a pydantic ``loc`` (dropping loc parts that are not data keys)."""
    out: list[Any] = []
    cur = data
    for i, part in enumerate(loc):
        if isinstance(cur, dict) and part in cur:
            out.append(part)
            cur = cur[part]
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            out.append(part)
            cur = cur[part]
        elif i == len(loc) - 1 and missing:
            out.append(part)
    return tuple(out)


def _unwrap(tp: Any) -> Any:
    """Strip Annotated and Optional from a type annotation."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
                return models[0] if len(models) == 1 else tp
            tp = args[0]
        else:
            return tp


def fields_at(model: type[BaseModel], path: PathKey) -> list[str] | None:
    """The field names of the model found by walking ``path`` from ``model``, or None."""
    tp: Any = model
    for part in path:
        tp = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            f = tp.model_fields.get(part) if isinstance(part, str) else None
            if f is None:
                return None
            tp = f.annotation
        elif typing.get_origin(tp) in (list, tuple) and isinstance(part, int):
            tp = typing.get_args(tp)[0]
        elif typing.get_origin(tp) is dict:
            tp = typing.get_args(tp)[1]
        else:
            return None
    tp = _unwrap(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return list(tp.model_fields)
    return None


def from_validation_error(error: ValidationError, model: type[BaseModel], data: Any, marks: Marks,
                          file: str | Path, prefix: PathKey = ()) -> list[PlanError]:
    """One :class:`PlanError` per pydantic error, placed at its file and line.

    Parameters
    ----------
    error
        The pydantic error.
    model
        The model that was validated (to list allowed keys for a did-you-mean).
    data
        The data that was validated.
    marks
        Positions of the whole file's data.
    file
        The file to name when a position is unknown.
    prefix
        Path of ``data`` inside the marked tree (a check validated on its own: ``("checks", 3)``).
    """
    out: list[PlanError] = []
    seen: set[tuple[str, str]] = set()
    errs = error.errors(include_url=False)
    # a misspelt key gives "unknown key; did you mean X" and "X: missing": keep only the first
    meant = set()
    for err in errs:
        if err["type"] == "extra_forbidden":
            path = data_path(err["loc"], data, missing=False)
            hint = suggest(str(path[-1]) if path else "", fields_at(model, path[:-1]) or [])
            if hint.startswith("; did you mean '"):
                meant.add(tuple(prefix) + path[:-1] + (hint[len("; did you mean '"):-2],))
    for err in errs:
        kind = err["type"]
        path = data_path(err["loc"], data, missing=kind == "missing")
        allowed = fields_at(model, path[:-1]) if kind == "extra_forbidden" else None
        full = tuple(prefix) + path
        if kind == "missing" and full in meant:
            continue
        if kind == "extra_forbidden":
            where = marks.key(full)
        elif kind == "missing":
            where = marks.key(full[:-1]) if full[:-1] else None
        else:
            where = marks.value(full)
        message = describe(err, allowed)
        field = dotted(full) or None
        key = (field or "", message)
        if key in seen:
            continue
        seen.add(key)
        out.append(PlanError(message, file=where.file if where else file,
                             line=where.line if where else None, field=field))
    return out

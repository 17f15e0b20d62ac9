"""A bench profile's YAML read with the line of every key, and pydantic errors as one line.

:func:`read_yaml` composes the YAML (PyYAML ``SafeLoader``) and returns the plain data with a
table path -> 1-based line (``("commands", "DynoCmd", "signals")`` -> 21); duplicate keys, which
PyYAML would silently overwrite, are errors. :func:`validation_error` turns a pydantic
``ValidationError`` into ``profile.yaml:21 commands.DynoCmd.signals.x: ...``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from edtest.errors import ProfileError
from edtest.yamlmarks import build, compose


def read_yaml(text: str, path: Path) -> tuple[Any, dict[tuple, int]]:
    """Parse YAML to plain data plus the 1-based line of every key (path tuple -> line).

    A mapping entry's path maps to the line of its key, a list item's to the line where it starts.
    Merge keys (``<<``) are not resolved and keys are taken as PyYAML constructs them.
    """
    try:
        node = compose(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = getattr(error, "problem", None) or str(error)
        raise ProfileError(f"not valid YAML: {problem}", file=path,
                           line=mark.line + 1 if mark else None) from None
    if node is None:
        return None, {}
    tree = build(node, file=str(path), error=ProfileError, merge_keys=False, plain_keys=False,
                 duplicate_message=lambda key, first: f"duplicate key {key!r}",
                 field_name=lambda at: ".".join(str(p) for p in at))
    return tree.data, {**tree.value_lines, **tree.key_lines}


def line_of(lines: dict[tuple, int], at: tuple) -> int | None:
    """The line of ``at``, or of its nearest ancestor that was written."""
    while at not in lines and at:
        at = at[:-1]
    return lines.get(at)


def validation_error(error: ValidationError, data: Any, lines: dict[tuple, int], path: Path,
                     allowed_keys: Callable[[tuple], str]) -> ProfileError:
    """The first (most specific) pydantic error as one ProfileError line with file and line."""
    errors = sorted(error.errors(), key=lambda e: -len(e["loc"]))
    first = errors[0]
    at: tuple = ()
    node = data
    for part in first["loc"]:  # keep the parts that are keys of the data (drop union tags)
        if isinstance(node, dict) and part in node:
            at, node = at + (part,), node[part]
    field = ".".join(str(p) for p in at) or None
    given = first.get("input")
    if first["type"] == "extra_forbidden":
        message = f"unknown key (expected one of: {allowed_keys(at)})"
    elif first["type"] == "missing":
        message = f"missing key {first['loc'][-1]!r}"
        field = ".".join(str(p) for p in at + (first["loc"][-1],))
    elif len(errors) > 1 and errors[1]["loc"][: len(at)] == first["loc"][: len(at)] and "str" in (
        str(p) for p in first["loc"]
    ):
        message = f"expected a DBC signal name or a mapping, got {given!r}"
    else:
        message = f"{first['msg'].lower()}, got {given!r}"
    if isinstance(given, bool) or any(isinstance(k, bool) for k in (given if isinstance(given, dict) else ())):
        message += " (YAML reads on/off/yes/no as true/false: quote it)"
    return ProfileError(message, file=path, line=line_of(lines, at), field=field)

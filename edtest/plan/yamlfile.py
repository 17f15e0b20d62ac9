"""YAML files read with the line of every key and value, so errors can say ``plan.yaml:42``.

:func:`read_yaml` parses a file with :mod:`edtest.yamlmarks` (a PyYAML ``SafeLoader`` that keeps
each node's start mark) and returns the plain data together with a :class:`Marks` table:
for each path into the data (``("vehicle", "mass_kg")``, ``("checks", 3, "limit_pct")``) the file
and the 1-based line of the value and of its key. Duplicate keys, which PyYAML would silently
overwrite, are errors here.

Data from two files can be merged (a vehicle file under a plan's own sections) with
:func:`merge`; the marks keep pointing at the file each value came from.
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from edtest.errors import PlanError
from edtest.fsutil import regular_file_problem
from edtest.yamlmarks import MAX_YAML_CHARS, MarkedLoader, PathKey, build, compose, dotted

__all__ = ["MarkedLoader", "Marks", "PathKey", "Where", "YamlFile", "dotted", "merge", "read_yaml"]


@dataclass
class Where:
    """Where one value (or key) was written: file and 1-based line."""

    file: str
    line: int


@dataclass
class Marks:
    """Source positions of every value and key in a data tree, keyed by path tuples."""

    values: dict[PathKey, Where] = field(default_factory=dict)
    keys: dict[PathKey, Where] = field(default_factory=dict)

    def value(self, path: PathKey) -> Where | None:
        """Position of the value at ``path``, or of its nearest written ancestor."""
        return _nearest(self.values, path)

    def key(self, path: PathKey) -> Where | None:
        """Position of the key at ``path`` (falls back to its value, then to an ancestor)."""
        where = self.keys.get(tuple(path))
        return where if where is not None else self.value(path)

    def moved(self, src: PathKey, dst: PathKey) -> Marks:
        """A copy of the marks under ``src`` re-rooted at ``dst`` (for merged sub-trees)."""
        out = Marks()
        n = len(src)
        for table, target in ((self.values, out.values), (self.keys, out.keys)):
            for path, where in table.items():
                if path[:n] == tuple(src):
                    target[tuple(dst) + path[n:]] = where
        return out

    def update(self, other: Marks) -> None:
        """Add (and override with) the positions of ``other``."""
        self.values.update(other.values)
        self.keys.update(other.keys)


def _nearest(table: dict[PathKey, Where], path: PathKey) -> Where | None:
    path = tuple(path)
    while True:
        if path in table:
            return table[path]
        if not path:
            return None
        path = path[:-1]


@dataclass
class YamlFile:
    """A parsed YAML file: its data, the marks, its exact text and SHA-256 of its bytes."""

    path: Path
    data: Any
    marks: Marks
    text: str
    sha256: str

    @property
    def kind(self) -> str | None:
        """What the top-level keys say the file is: ``"sweep file"`` (a base ``plan:`` and the
        ``parameters:`` it varies, no ``vehicle:`` or ``cycle:``), ``"test plan"`` (a section only
        a plan has: ``cycle:``, ``checks:`` or ``characterisation:``), else None (a vehicle file
        has neither); for the loader given the wrong kind of file to say so in one line."""
        top = set(self.data)  # (read_yaml: a mapping)
        if {"plan", "parameters"} <= top and not {"vehicle", "cycle"} & top:
            return "sweep file"
        if {"cycle", "checks", "characterisation"} & top:
            return "test plan"
        return None


def read_yaml(path: Path, *, what: str = "plan", raw: bytes | None = None) -> YamlFile:
    """Read a YAML file, keeping the line of every key and value.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for the "file not found" message (``"plan"``, ``"vehicle file"``).
    raw
        The file's bytes as they were, read in place of the file (a run folder's plan as run,
        :func:`edtest.plan.load_plan`); ``path`` then only names them.

    Raises
    ------
    PlanError
        The file is missing or unreadable, is not valid YAML (with its line), has a duplicate key,
        or its top level is not a mapping.
    """
    path = Path(path)
    if raw is None:
        raw = _read_bytes(path, what)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise PlanError(f"not UTF-8 text (byte {error.start})", file=path) from None
    sha256 = hashlib.sha256(raw).hexdigest()
    cached = _PARSED.get((str(path), sha256))
    if cached is not None:  # the same bytes parsed before (a sweep's variants): a fresh copy
        data, marks = copy.deepcopy(cached)
        return YamlFile(path, data, marks, text, sha256)
    marks = Marks()
    try:
        node = compose(text)
        data = {} if node is None else _build(node, marks, str(path))
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = error.problem or "invalid YAML"
        raise PlanError(f"YAML syntax error: {problem}", file=path, line=line) from None
    except yaml.YAMLError as error:
        raise PlanError(f"YAML error: {error}", file=path) from None
    if not isinstance(data, dict):
        raise PlanError(f"expected a mapping of keys at the top level, got {type(data).__name__}",
                        file=path, line=1)
    if len(_PARSED) >= _PARSED_MAX:
        _PARSED.pop(next(iter(_PARSED)))
    _PARSED[(str(path), sha256)] = copy.deepcopy((data, marks))
    return YamlFile(path, data, marks, text, sha256)


def _read_bytes(path: Path, what: str) -> bytes:
    problem = regular_file_problem(path, MAX_YAML_CHARS * 4)
    if problem is not None and problem != "not found":
        raise PlanError(f"{what} {problem}", file=path)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise PlanError(f"{what} not found", file=path) from None
    except OSError as error:
        raise PlanError(f"cannot read {what}: {error.strerror}", file=path) from None


#: Parsed files by (path as given, SHA-256 of the bytes): PyYAML's pure-Python composer costs
#: ~20 ms a file, and a sweep validates the same base plan once per variant.
_PARSED: dict[tuple[str, str], tuple[Any, Marks]] = {}
_PARSED_MAX = 32


def _build(node: yaml.Node, marks: Marks, file: str) -> Any:
    """Turn a composed node into plain data, recording each value's and key's line in ``marks``.

    Merge keys (``<<``) are resolved, keys must be plain names, and a duplicate key names the line
    it was first written on.
    """
    tree = build(node, file=file, error=PlanError, merge_keys=True, plain_keys=True,
                 duplicate_message=_duplicate_message)
    marks.values.update((path, Where(file, line)) for path, line in tree.value_lines.items())
    marks.keys.update((path, Where(file, line)) for path, line in tree.key_lines.items())
    return tree.data


def _duplicate_message(key: Any, first_line: int) -> str:
    return f"duplicate key (first written on line {first_line})"


def merge(base: dict[str, Any], base_marks: Marks, over: dict[str, Any], over_marks: Marks,
          at: PathKey = ()) -> tuple[dict[str, Any], Marks]:
    """Deep-merge mapping ``over`` onto ``base`` (keys of ``over`` win), merging their marks.

    Both marks tables are rooted at the same place: ``at`` is the path of ``base`` and ``over``
    in them. Mappings merge key by key; lists and scalars are replaced whole.

    Returns
    -------
    data, marks
        The merged mapping, and marks in which every value points at the file it came from.
    """
    marks = Marks()
    marks.update(base_marks)
    return _merge_into(base, over, tuple(at), marks, over_marks), marks


def _merge_into(base: dict[str, Any], over: dict[str, Any], at: PathKey, marks: Marks,
                over_marks: Marks) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        sub = at + (key,)
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge_into(out[key], value, sub, marks, over_marks)
            for table, src in ((marks.values, over_marks.values), (marks.keys, over_marks.keys)):
                if sub in src:
                    table[sub] = src[sub]
        else:
            out[key] = value
            for table in (marks.values, marks.keys):
                for path in [p for p in table if p[: len(sub)] == sub]:
                    del table[path]
            marks.update(over_marks.moved(sub, sub))
    return out

"""Where the shipped cycle library and test plans are, in a clone and in an installed package.

A clone (or an editable install) has them at the repository root, ``cycles/`` and
``testplans/``; a non-editable install carries copies in ``edtest/_shipped/`` (``setup.py``
copies them at build time). :func:`resolve_plan_path` lets a plan be named the way the design
card writes it: ``--testplan ccbc_bus.yaml`` finds ``testplans/ccbc_bus.yaml``.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def shipped_dir(name: str) -> Path:
    """``<repo>/<name>`` of a clone, else the installed copy ``edtest/_shipped/<name>``."""
    installed = _PACKAGE / "_shipped" / name
    if installed.is_dir():
        return installed
    return _PACKAGE.parent / name


def plans_dir() -> Path:
    """The shipped test plans' folder."""
    return shipped_dir("testplans")


def shipped_plans() -> list[Path]:
    """Every shipped plan (``testplans/*.yaml``), sorted by name."""
    folder = plans_dir()
    return sorted(folder.glob("*.yaml")) if folder.is_dir() else []


def resolve_plan_path(text: str | Path, base: Path | None = None) -> Path:
    """The plan file ``text`` names: as given (relative to ``base``, default the working
    directory) when it exists, else ``<base>/testplans/<text>``, else the shipped plan of that
    name; otherwise the path as given (the caller reports it missing)."""
    given = Path(text)
    base = Path.cwd() if base is None else base
    path = given if given.is_absolute() else base / given
    if path.is_file() or given.is_absolute():
        return path
    for candidate in (base / "testplans" / given, plans_dir() / given):
        if candidate.is_file():
            return candidate
    return path

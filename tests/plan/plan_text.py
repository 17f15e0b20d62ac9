"""Finding a line in a plan's text (the plan tests assert file:line messages)."""

from __future__ import annotations


def line_of(text: str, needle: str) -> int:
    """1-based line of the first line containing ``needle``."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)

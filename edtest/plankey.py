"""``plan_key``: a parameter field that is also a plan key of the same name.

The parameter records (:mod:`edtest.params`, :mod:`edtest.params_plant`) declare their plan keys
with it; the plan's sections are generated from those fields
(:func:`edtest.plan.sections.section_of`).
"""

from __future__ import annotations

from dataclasses import field
from typing import Any


def plan_key(default: Any, *, doc: str = "", optional: bool = False, **bounds: float) -> Any:
    """A field that is also a plan key of the same name: its default and its plan constraints.

    ``bounds`` are pydantic's numeric bounds (``gt``, ``ge``, ``lt``, ``le``); ``optional``: the
    plan may leave the key out (the default applies), else a plan must state it. The plan's
    section is generated from the dataclass (:func:`edtest.plan.sections.section_of`), so a new
    parameter is this one field plus its use.
    """
    return field(default=default, metadata={"plan": {"doc": doc, "optional": optional, **bounds}})

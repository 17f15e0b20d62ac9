"""Float-slot layouts generated from dataclasses: one source for a vector's names, units and order.

The compiled kernel reads its parameters and state as plain float64 vectors indexed by integer
constants. Writing those constants by hand (``P_EDS_MAX_TORQUE_NM = 0``, ...) copies every
parameter once more; here a :class:`Layout` is generated from the parameter dataclasses of
:mod:`edtest.params` (and from small dataclasses for derived values and state): every ``float``
field becomes one slot, in field order, named ``PREFIX + FIELD`` in upper case, with the unit
read from the field name's unit suffix (``_nm`` -> N*m, ``_radps`` -> rad/s, ...)::

    PLANT = Layout("PlantSlots", eds=(EdsParams, "EDS_"), dyno=(DynoParams, "DYNO_"))
    P = PLANT.index                 # P.EDS_MAX_TORQUE_NM == 0, P.DYNO_INERTIA_KGM2 == ...
    p = PLANT.pack(eds=setup.eds, dyno=setup.dyno)

``index`` is a namedtuple of plain ints: numba freezes a global namedtuple as a constant, so
``p[P.EDS_MAX_TORQUE_NM]`` compiles to a fixed offset, exactly like a hand-written int constant.
A new parameter is one field in its dataclass; its slot, name and unit follow. This module
imports nothing from edtest.
"""

from __future__ import annotations

import dataclasses
from collections import namedtuple
from typing import Any

import numpy as np

#: Unit suffixes of field names (longest match first), and the unit they mean.
_UNITS: tuple[tuple[str, str], ...] = (
    ("_nm_per_a", "N*m/A"), ("_j_per_k", "J/K"), ("_k_per_w", "K/W"), ("_kmh_per_rpm", "(km/h)/rpm"),
    ("_kgm2", "kg*m^2"), ("_radps", "rad/s"), ("_ticks", "ticks"), ("_rpm", "rpm"),
    ("_kmh", "km/h"), ("_nm", "N*m"), ("_kwh", "kWh"), ("_wh", "Wh"), ("_kw", "kW"), ("_hz", "Hz"),
    ("_ohm", "ohm"), ("_kg", "kg"), ("_m2", "m^2"), ("_mps2", "m/s^2"), ("_m", "m"), ("_s", "s"),
    ("_c", "degC"), ("_a", "A"), ("_v", "V"), ("_w", "W"), ("_j", "J"), ("_f", "F"),
)


def unit_of(name: str) -> str:
    """The unit a field name's suffix states (``"max_torque_nm"`` -> ``"N*m"``), else ``"1"``."""
    lower = name.lower()
    for suffix, unit in _UNITS:
        if lower.endswith(suffix):
            return unit
    return "1"


@dataclasses.dataclass(frozen=True)
class Slot:
    """One slot of a float vector."""

    name: str  # the constant's name, e.g. "EDS_MAX_TORQUE_NM"
    group: str  # the keyword of the record it is packed from, e.g. "eds"
    field: str  # the record's field, e.g. "max_torque_nm"
    unit: str


def float_fields(cls: type) -> list[str]:
    """The fields of a dataclass annotated exactly ``float``, in declaration order."""
    return [f.name for f in dataclasses.fields(cls) if f.type in (float, "float")]


class Layout:
    """A float vector's slots, generated from dataclasses (see the module docstring).

    Parameters
    ----------
    title
        Name of the index namedtuple (shows in reprs and numba's type names).
    **groups
        ``keyword=(dataclass, prefix)``: the ``float`` fields of each dataclass, in order, named
        ``prefix + field`` in upper case. :meth:`pack` takes one record per keyword.
    """

    def __init__(self, title: str, **groups: tuple[type, str]) -> None:
        slots: list[Slot] = []
        for group, (cls, prefix) in groups.items():
            for name in float_fields(cls):
                slots.append(Slot((prefix + name).upper(), group, name, unit_of(name)))
        names = [s.name for s in slots]
        duplicate = sorted({n for n in names if names.count(n) > 1})
        if duplicate:
            raise ValueError(f"layout {title}: slot names {duplicate} come from two groups")
        self.title = title
        self.slots: tuple[Slot, ...] = tuple(slots)
        self.groups = dict(groups)
        #: namedtuple of ints: ``index.NAME`` is the slot of NAME (numba: a frozen constant).
        self.index: Any = namedtuple(title, names)(*range(len(names)))  # type: ignore[misc]

    def __len__(self) -> int:
        return len(self.slots)

    @property
    def names(self) -> tuple[str, ...]:
        """Slot names in order."""
        return tuple(s.name for s in self.slots)

    def pack(self, **records: object) -> np.ndarray:
        """The vector, float64[len(self)], from one record per group keyword."""
        missing = sorted(set(self.groups) - set(records))
        extra = sorted(set(records) - set(self.groups))
        if missing or extra:
            raise TypeError(f"layout {self.title}: records missing {missing}, unexpected {extra}")
        v = np.zeros(len(self.slots), dtype=np.float64)
        for i, s in enumerate(self.slots):
            v[i] = float(getattr(records[s.group], s.field))
        return v

    def unpack(self, vector: np.ndarray) -> dict[str, float]:
        """``{slot name: value}`` of a vector of this layout (for messages and tests)."""
        return {s.name: float(vector[i]) for i, s in enumerate(self.slots)}

    def table(self) -> list[tuple[int, str, str, str]]:
        """(index, name, unit, source ``group.field``) of every slot, for documentation."""
        return [(i, s.name, s.unit, f"{s.group}.{s.field}") for i, s in enumerate(self.slots)]

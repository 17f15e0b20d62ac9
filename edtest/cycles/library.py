"""The built-in cycle library: names, aliases, files and provenance.

The CSV files live in ``<repo>/cycles/`` (override with the environment variable
``EDTEST_CYCLES_DIR``); ``cycles/README.md`` there is the full provenance note for each.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

#: Environment variable that points the built-in library at another folder.
CYCLES_DIR_ENV = "EDTEST_CYCLES_DIR"


@dataclass(frozen=True)
class BuiltinCycle:
    """One cycle of the library."""

    name: str
    file: str
    aliases: tuple[str, ...]
    standard: str
    source: str


BUILTINS: tuple[BuiltinCycle, ...] = (
    BuiltinCycle(
        "CCBC", "CCBC.csv", (),
        "China City Bus Cycle; GB/T 19754, GB/T 18386 (city buses)",
        "GitHub sicilyala/project-data standard_driving_cycles/mat-data/Standard_ChinaCity.mat "
        "(commit 419e10d), m/s x 3.6; no licence stated; see cycles/README.md",
    ),
    BuiltinCycle(
        "C-WTVC", "C-WTVC.csv", ("CWTVC",),
        "China World Transient Vehicle Cycle; GB/T 27840, GB/T 19754-2021, GB/T 18386.2",
        "GitHub keeper-feather/auto_vehicle_RL_public state_data/CWTVC.xlsx (commit 7992a82), "
        "km/h; no licence stated; see cycles/README.md",
    ),
    BuiltinCycle(
        "NEDC", "NEDC.csv", (),
        "New European Driving Cycle; UNECE R83 / R101 (reference)",
        "GitHub keeper-feather/auto_vehicle_RL_public state_data/NEDC.xlsx (commit 7992a82), "
        "km/h; no licence stated; see cycles/README.md",
    ),
    BuiltinCycle(
        "WLTC_class3b", "WLTC_class3b.csv", ("WLTC",),
        "WLTC class 3b; UN GTR No. 15 (reference)",
        "FASTSim 2.1.5 (NREL, Apache-2.0) fastsim/resources/cycles/wltc_3b.csv, m/s x 3.6; "
        "see cycles/README.md",
    ),
    BuiltinCycle(
        "UDDS", "UDDS.csv", (),
        "US EPA Urban Dynamometer Driving Schedule; 40 CFR 86 App. I (reference)",
        "FASTSim 2.1.5 (NREL, Apache-2.0) fastsim/resources/cycles/udds.csv, m/s x 3.6; "
        "see cycles/README.md",
    ),
    BuiltinCycle(
        "HWFET", "HWFET.csv", (),
        "US EPA Highway Fuel Economy Test; 40 CFR 600 App. I (reference)",
        "FASTSim 2.1.5 (NREL, Apache-2.0) fastsim/resources/cycles/hwfet.csv, m/s x 3.6; "
        "see cycles/README.md",
    ),
)

_BY_KEY: dict[str, BuiltinCycle] = {}
for _cycle in BUILTINS:
    for _key in (_cycle.name, *_cycle.aliases):
        _BY_KEY[_key.upper()] = _cycle


def builtin_names() -> list[str]:
    """Canonical names of the built-in cycles, in library order."""
    return [c.name for c in BUILTINS]


def builtin_keys() -> list[str]:
    """Every accepted built-in name and alias (for did-you-mean suggestions)."""
    return [key for c in BUILTINS for key in (c.name, *c.aliases)]


def find_builtin(name: str) -> BuiltinCycle | None:
    """The built-in cycle called ``name`` (case-insensitive, aliases accepted), or None."""
    return _BY_KEY.get(name.strip().upper())


def cycles_dir() -> Path:
    """Folder of the built-in CSVs: ``$EDTEST_CYCLES_DIR``, else ``<repo>/cycles`` or, installed,
    the package's copy (:func:`edtest.shipped.shipped_dir`)."""
    from edtest.shipped import shipped_dir

    override = os.environ.get(CYCLES_DIR_ENV)
    if override:
        return Path(override).expanduser().resolve()
    return shipped_dir("cycles")

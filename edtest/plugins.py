"""Plug-ins: benches, check types and battery models found through package entry points.

edtest finds its extensions with :func:`importlib.metadata.entry_points`, in three groups:

==========================  =====================================================================
group                       an entry point names
==========================  =====================================================================
``edtest.benches``          a bench factory ``(args, setup, request) -> Bench`` (see
                            :class:`BenchRequest`); ``--bench NAME:ARGS`` calls the one named NAME
``edtest.checks``           a module whose import registers check types
                            (:func:`edtest.checks.registry.register`)
``edtest.battery_models``   a :class:`edtest.plant.battery_models.BatteryModelSpec`
==========================  =====================================================================

edtest's own benches (``sim``, ``virtual``, ``socketcan``, ``can``), check types and battery
models are registered exactly so, in edtest's ``pyproject.toml``: a lab's own bench adapter (an
AVL, HORIBA or NI bench) is a package of its own with, e.g.::

    [project.entry-points."edtest.benches"]
    avl = "mylab_avl.bench:open_bench"

and ``--bench avl:192.168.0.10`` runs a plan on it, with no change in edtest.
``edtest plugins`` lists what is installed. This module imports nothing above the ground floor:
:func:`edtest.bench.factory.open_bench` and :mod:`edtest.checks.registry` use it.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from typing import Any

from edtest.errors import BenchConnectionError

GROUP_BENCHES = "edtest.benches"
GROUP_CHECKS = "edtest.checks"
GROUP_BATTERY_MODELS = "edtest.battery_models"
GROUPS = (GROUP_BENCHES, GROUP_CHECKS, GROUP_BATTERY_MODELS)

#: The bench a bare ``--bench NAME`` (no colon) means when NAME is not a registered bench:
#: SocketCAN channel NAME (``can0``), as python-can users expect.
BARE_NAME_BENCH = "socketcan"
#: The bench that takes any python-can interface name (``pcan:PCAN_USBBUS1``, ``kvaser:0``).
PYTHON_CAN_BENCH = "can"


@dataclass(frozen=True)
class BenchRequest:
    """What a bench factory gets beside its ``ARGS`` and the setup.

    Attributes
    ----------
    spec
        The whole ``--bench`` spec as the user gave it (for messages and the report).
    log_dir
        Where a bench that logs traffic puts its log (the report folder); None: its choice.
    realtime
        Pace on the wall clock (True), lock-step (False), or the bench's default (None).
    profile
        CAN benches: bench profile (path, or a loaded ``BenchProfile``); None: the shipped one.
    """

    spec: str
    log_dir: Path | None = None
    realtime: bool | None = None
    profile: Any = None


#: A bench factory: ``factory(args, setup, request) -> Bench`` (edtest.bench.base.Bench).
BenchFactory = Callable[[str, Any, BenchRequest], Any]


def _group(group: str) -> dict[str, EntryPoint]:
    found: dict[str, EntryPoint] = {}
    for ep in entry_points(group=group):
        found.setdefault(ep.name, ep)  # the first distribution on sys.path wins, as for imports
    return found


def benches() -> dict[str, EntryPoint]:
    """Installed bench factories, by name."""
    return _group(GROUP_BENCHES)


def check_modules() -> dict[str, EntryPoint]:
    """Installed check-type modules, by name."""
    return _group(GROUP_CHECKS)


def battery_models() -> dict[str, EntryPoint]:
    """Installed battery models, by name."""
    return _group(GROUP_BATTERY_MODELS)


def check_bare_name(spec: str, benches: tuple[str, ...] = ("sim", "virtual")) -> None:
    """A bare ``--bench`` name (no ``:``) that is no installed bench is a SocketCAN channel only
    when it is named like one (can0, vcan1, slcan0) or this machine has a network interface of
    that name; anything else (``simm``) is one line listing the choices.

    Raises
    ------
    BenchConnectionError
        The name is neither.
    """
    import can  # python-can only when a bare name is judged

    name = spec.strip()
    if re.fullmatch(r"(v|sl|x)?can\d+", name) or (
            "/" not in name and Path("/sys/class/net", name).exists()):
        return
    close = difflib.get_close_matches(name, list(benches) + ["can0", "vcan0"], n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise BenchConnectionError(
        f"bench {spec}: not a bench{hint}; expected {', '.join(benches)}, a SocketCAN channel "
        "(can0, vcan0, slcan0, or a CAN interface of this machine) or <interface>:<channel> "
        f"with interface one of {', '.join(sorted(can.interfaces.VALID_INTERFACES))}")


def resolve_bench(spec: str) -> tuple[EntryPoint, str]:
    """``--bench`` spec -> (the bench's entry point, its ARGS).

    ``NAME:ARGS`` names a registered bench; a bare ``NAME`` is that bench with no ARGS if one is
    registered, else SocketCAN channel NAME (``can0``); an unregistered NAME that is a python-can
    interface goes to the ``can`` bench with the whole spec (``pcan:PCAN_USBBUS1``).

    Raises
    ------
    BenchConnectionError
        One line naming the spec and the benches that are installed.
    """
    text = spec.strip()
    if not text:
        raise BenchConnectionError("bench: empty --bench spec (expected sim, virtual, can0, "
                                   "<interface>:<channel> or NAME:ARGS of an installed bench)")
    found = benches()
    name, sep, args = text.partition(":")
    if name in found:
        return found[name], args
    if not sep and BARE_NAME_BENCH in found:
        check_bare_name(spec, tuple(sorted(n for n in found if n != BARE_NAME_BENCH)))
        return found[BARE_NAME_BENCH], text
    import can

    interfaces = can.interfaces.VALID_INTERFACES
    if PYTHON_CAN_BENCH in found and name in interfaces:
        return found[PYTHON_CAN_BENCH], text
    installed = ", ".join(sorted(found)) or "none (is edtest installed? pip install -e .)"
    raise BenchConnectionError(
        f"bench {spec}: python-can has no interface {name!r} (known: {', '.join(sorted(interfaces))}) "
        f"and no installed edtest bench is called {name!r} (installed: {installed}; "
        f"`edtest plugins` lists them)")


def load_check_modules() -> list[str]:
    """Import every installed check-type module (their import registers the types)."""
    loaded = []
    for name, ep in sorted(check_modules().items()):
        ep.load()
        loaded.append(name)
    return loaded


def describe() -> list[tuple[str, str, str, str]]:
    """(group, name, target, distribution) of every installed plug-in, for ``edtest plugins``."""
    rows = []
    for group in GROUPS:
        for name, ep in sorted(_group(group).items()):
            dist = ep.dist.name if ep.dist is not None else "?"
            version = ep.dist.version if ep.dist is not None else ""
            rows.append((group, name, ep.value, f"{dist} {version}".strip()))
    return rows


def plugins_command() -> int:
    """``edtest plugins``: what is installed in each group."""
    rows = describe()
    for group in GROUPS:
        print(f"{group}:")
        mine = [r for r in rows if r[0] == group]
        if not mine:
            print("  (none)")
        width = max((len(r[1]) for r in mine), default=0)
        for _, name, target, dist in mine:
            print(f"  {name:<{width}}  {target}  [{dist}]")
    return 0

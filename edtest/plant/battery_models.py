"""The battery models the control system can run, registered as ``edtest.battery_models``.

Each entry point names a :class:`BatteryModelSpec`. The compiled control step knows the models
by their ``code``; a plug-in model maps its own parameters onto one of them (``base``), e.g. a
lab's model with its own table format that yields Thevenin tables.
"""

from __future__ import annotations

from dataclasses import dataclass

MODEL_RINT = 0
MODEL_THEVENIN = 1


@dataclass(frozen=True)
class BatteryModelSpec:
    """A battery model: its name in plans, the kernel's code for it, and what it is."""

    name: str
    code: int
    doc: str


RINT = BatteryModelSpec("rint", MODEL_RINT,
                        "internal-resistance model: U = OCV(SOC) - I R (the paper's battery)")
THEVENIN = BatteryModelSpec("thevenin", MODEL_THEVENIN,
                            "Thevenin model: OCV(SOC, T), R0(SOC, T), 1-3 RC pairs, pack temperature")


def battery_model(name: str) -> BatteryModelSpec:
    """The installed battery model ``name`` (entry point group ``edtest.battery_models``).

    Raises
    ------
    KeyError
        With the installed names, for an unknown one.
    """
    from edtest.plugins import battery_models

    found = battery_models()
    if name not in found:
        raise KeyError(f"battery model {name!r} is not installed (installed: {', '.join(sorted(found))})")
    spec = found[name].load()
    if not isinstance(spec, BatteryModelSpec) or spec.code not in (MODEL_RINT, MODEL_THEVENIN):
        raise KeyError(f"battery model {name!r} ({found[name].value}) is no BatteryModelSpec "
                       f"the control step can run")
    return spec

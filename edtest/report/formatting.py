"""How numbers and units appear in the report: one place, used by tables, captions and templates.

Every number the report prints goes through :func:`fmt_num`; every unit through :func:`fmt_unit`
(``N*m`` -> ``N·m``, ``degC`` -> ``°C``, dimensionless ``1`` -> ``–``).
"""

from __future__ import annotations

import math
import re
from typing import Any

#: Recorded/metric unit spellings -> how a reader expects them in print.
_UNIT_TEXT: dict[str, str] = {
    "N*m": "N·m",
    "Nm": "N·m",
    "degC": "°C",
    "deg C": "°C",
    "1": "–",
    "": "–",
    "-": "–",
    "m2": "m²",
    "m^2": "m²",
    "kg*m2": "kg·m²",
    "kgm2": "kg·m²",
    "N*m/kg": "N·m/kg",
    "N*m/A": "N·m/A",
    "m/s2": "m/s²",
    "m/s^2": "m/s²",
    "km/h/s": "km/h/s",
    "kWh/100km": "kWh/100 km",
}


def fmt_unit(unit: str | None) -> str:
    """A unit as printed: ``"N*m"`` -> ``"N·m"``, ``"degC"`` -> ``"°C"``, ``"1"`` -> ``"–"``."""
    if unit is None:
        return "–"
    unit = str(unit).strip()
    if unit in _UNIT_TEXT:
        return _UNIT_TEXT[unit]
    return unit.replace("N*m", "N·m").replace("degC", "°C").replace("*", "·")


def is_number(value: Any) -> bool:
    """True for real numbers (bool excluded)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) or _is_np_number(value)


def _is_np_number(value: Any) -> bool:
    try:
        import numpy as np

        return isinstance(value, (np.integer, np.floating))
    except ImportError:  # pragma: no cover
        return False


def fmt_num(value: Any, digits: int = 4, *, signed: bool = False) -> str:
    """A number for print: ``digits`` significant digits, no exponent for 1e-4 <= |v| < 1e9.

    ``None`` and NaN print as ``"–"`` (not measured); integers print whole; infinities as ``∞``.

    Examples
    --------
    >>> fmt_num(12000.0), fmt_num(0.008), fmt_num(94.2), fmt_num(-0.5, signed=True)
    ('12000', '0.008', '94.2', '-0.5')
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not is_number(value):
        return str(value)
    v = float(value)
    if math.isnan(v):
        return "–"
    if math.isinf(v):
        return ("+" if signed and v > 0 else "") + ("∞" if v > 0 else "-∞")
    sign = "+" if signed and v > 0 else ""
    if float(v).is_integer() and abs(v) < 1e15:
        return f"{sign}{int(v)}"
    a = abs(v)
    if a >= 10 ** digits:
        text = f"{v:.0f}"
    elif a >= 1e-4:
        decimals = max(0, digits - 1 - math.floor(math.log10(a)))
        text = f"{v:.{decimals}f}".rstrip("0").rstrip(".")
    else:
        text = f"{v:.{digits - 1}e}"
    return f"{sign}{text}"


def fmt_fixed(value: Any, decimals: int = 1, *, signed: bool = False) -> str:
    """A number with a fixed number of decimals (tables whose column reads as one scale)."""
    if value is None or (is_number(value) and math.isnan(float(value))):
        return "–"
    if not is_number(value):
        return str(value)
    return f"{float(value):+.{decimals}f}" if signed else f"{float(value):.{decimals}f}"


def fmt_qty(value: Any, unit: str | None, digits: int = 4) -> str:
    """A number with its unit, e.g. ``"118.2 kWh/100 km"``; dimensionless values print bare."""
    text = fmt_num(value, digits)
    u = fmt_unit(unit)
    return text if u == "–" or text == "–" else f"{text} {u}"


def fmt_bytes(size: int | None) -> str:
    """A file size in B, kB, MB or GB (decimal prefixes, as file managers show)."""
    if size is None:
        return "–"
    for unit, step in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= step:
            return f"{size / step:.1f} {unit}"
    return f"{size} B"


def safe_filename(text: str, default: str = "run") -> str:
    """A folder/file name part from free text: letters, digits, ``.``, ``_``, ``-`` only."""
    cleaned = re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._-")
    return cleaned[:80] or default


def mpl_text(text: Any) -> str:
    """Free text for a matplotlib label: shown literally (no mathtext, no markup)."""
    return str(text).replace("$", r"\$")


def hms(seconds: float | None) -> str:
    """``h:mm:ss`` of a duration in s (``--:--:--`` when unknown)."""
    if seconds is None or not math.isfinite(seconds):
        return "--:--:--"
    s = int(round(max(0.0, seconds)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"

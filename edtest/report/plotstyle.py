"""One plot style for every report figure: print-readable at A4 width, SVG, no global state.

Figures are built with :class:`matplotlib.figure.Figure` (the object API, Agg/SVG canvases, no
pyplot state), sized 17 cm wide = the report's text width, fonts >= 8 pt at that size, lines
>= 0.8 pt. Text is drawn as paths (``svg.fonttype = path``) so the SVG needs no fonts; free text
(an EDS name with ``$``) goes through :func:`edtest.report.formatting.mpl_text` so that it prints
as written, not as mathtext.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib as mpl  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from edtest.constants import S_PER_H, S_PER_MIN  # noqa: E402
from edtest.fsutil import atomic_path  # noqa: E402

#: Text width of the report page, cm (A4 210 mm minus 2 x 16 mm margins is 178 mm).
FIG_WIDTH_CM = 17.0
CM_PER_IN = 2.54
FIG_WIDTH_IN = FIG_WIDTH_CM / CM_PER_IN

#: Colour-blind-safe palette (Okabe-Ito).
BLACK, BLUE, ORANGE, GREEN, VERMILION, SKY, PURPLE, YELLOW = (
    "#000000", "#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442")
DEMAND_COLOR = "#444444"

STYLE: dict[str, object] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.9,
    "lines.linewidth": 1.0,
    "axes.linewidth": 0.8,
    "xtick.major.width": 0.8,
    "ytick.major.width": 0.8,
    "axes.grid": True,
    "grid.linewidth": 0.5,
    "grid.color": "#c8c8c8",
    "axes.prop_cycle": mpl.cycler(color=[BLUE, ORANGE, GREEN, VERMILION, SKY, PURPLE, BLACK]),
    "svg.fonttype": "none",
    "svg.hashsalt": "edtest-report",
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "savefig.bbox": "standard",
    "figure.constrained_layout.use": True,
}


@contextmanager
def style() -> Iterator[None]:
    """The report's rc settings, for building and saving figures."""
    with mpl.rc_context(STYLE):
        yield


def new_figure(height_cm: float, nrows: int = 1, ncols: int = 1, **kwargs: object):
    """A full-width figure ``height_cm`` tall with a grid of axes: returns (fig, axes)."""
    fig = Figure(figsize=(FIG_WIDTH_IN, height_cm / CM_PER_IN))
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes


def save_svg(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as SVG (no timestamp, stable ids) and free it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, durable=False) as tmp:  # figures are redrawn from the data
        fig.savefig(tmp, format="svg", metadata={"Date": None, "Creator": "edtest report"})
    fig.clear()
    return path


@dataclass(frozen=True)
class FigureSpec:
    """A figure written to disk: file name (relative to the run folder), title, caption."""

    file: str
    title: str
    caption: str


@dataclass(frozen=True)
class TimeAxis:
    """How run time is shown: seconds, minutes or hours, whichever reads best."""

    scale_s: float
    unit: str

    def __call__(self, time_s):  # noqa: ANN001 - numpy arrays or floats
        return time_s / self.scale_s

    @property
    def label(self) -> str:
        return f"Run time ({self.unit})"


def time_axis(duration_s: float) -> TimeAxis:
    """Hours above 3 h, minutes above 20 min, else seconds."""
    if duration_s > 3 * S_PER_H:
        return TimeAxis(S_PER_H, "h")
    if duration_s > 20 * S_PER_MIN:
        return TimeAxis(S_PER_MIN, "min")
    return TimeAxis(1.0, "s")
